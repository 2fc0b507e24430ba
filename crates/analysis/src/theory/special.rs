//! Special functions needed by the theory, in the Abramowitz & Stegun (A&S) conventions.
//!
//! - Complete elliptic integrals of the first and second kind of PARAMETER m = k²
//!   (A&S 17.3): K(m) = ∫₀^{π/2} dθ/√(1 − m sin²θ), E(m) = ∫₀^{π/2} √(1 − m sin²θ) dθ,
//!   by the arithmetic-geometric mean (A&S 17.6): a₀ = 1, b₀ = √(1−m), c₀ = √m,
//!   K = π/(2 a_∞), E = K (1 − Σₙ 2^{n−1} cₙ²).
//!   The `*_complement` forms take m₁ = 1 − m, so that K and E stay accurate as m → 1
//!   (K ≈ ln(4/√m₁)), where 1 − m cannot be formed in floating point.
//! - Jacobi elliptic functions sn, cn, dn(u | m) by the descending Landen transformation
//!   (A&S 16.4): run the AGM to N steps, φ_N = 2^N a_N u,
//!   φ_{n−1} = (φ_n + asin(cₙ/aₙ sin φₙ))/2, then sn = sin φ₀, cn = cos φ₀ and
//!   dn = √(m₁ + m cn²) (A&S's dn = cos φ₀/cos(φ₁ − φ₀) is 0/0 where cn = 0, m small).
//! - Modified Bessel function of the first kind of order zero (A&S 9.6.12, 9.7.1):
//!   I0(x) = Σ_k (x²/4)^k/(k!)² for |x| ≤ 20, and
//!   I0(x) ≈ e^x/√(2πx) Σ_k [(2k−1)!!]²/(k! (8x)^k) above, with the scaled
//!   e^(−|x|) I0(x) available so that large arguments do not overflow.
//!
//! No crate on crates.io has all three (the `ellip` crate has K and E but no Jacobi
//! functions); they are short, and tested here against tables and identities.

use std::f64::consts::PI;

/// The AGM sequence for parameter m = 1 − m₁: returns (a_N, [(aₙ, cₙ)] for n = 0..=N).
fn agm_sequence(m1: f64) -> (f64, Vec<(f64, f64)>) {
    let mut a = 1.0_f64;
    let mut b = m1.sqrt();
    let mut seq = vec![(1.0, (1.0 - m1).max(0.0).sqrt())];
    for _ in 0..64 {
        let c = 0.5 * (a - b);
        let an = 0.5 * (a + b);
        b = (a * b).sqrt();
        a = an;
        seq.push((a, c));
        if c.abs() <= f64::EPSILON * a {
            break;
        }
    }
    (a, seq)
}

/// Complete elliptic integrals (K(m), E(m)) given the complementary parameter
/// m₁ = 1 − m ∈ [0, 1] (A&S 17.3.1, 17.3.3; AGM, A&S 17.6).
///
/// Dimensionless. At m₁ = 0 (m = 1) returns (∞, 1). Outside [0, 1] returns (NaN, NaN).
pub fn ellip_ke_complement(m1: f64) -> (f64, f64) {
    if !(0.0..=1.0).contains(&m1) {
        return (f64::NAN, f64::NAN);
    }
    if m1 == 0.0 {
        return (f64::INFINITY, 1.0);
    }
    let (a, seq) = agm_sequence(m1);
    let k = PI / (2.0 * a);
    // Σ 2^{n−1} cₙ², with c₀² = m = 1 − m₁ formed exactly from m₁.
    let mut sum = 0.5 * (1.0 - m1);
    let mut weight = 0.5;
    for &(_, c) in &seq[1..] {
        weight *= 2.0;
        sum += weight * c * c;
    }
    (k, k * (1.0 - sum))
}

/// Complete elliptic integral of the first kind K(m) of parameter m = k² ∈ [0, 1]
/// (A&S 17.3.1). K(0) = π/2, K(1) = ∞; NaN outside [0, 1].
pub fn ellip_k(m: f64) -> f64 {
    if !(0.0..=1.0).contains(&m) {
        return f64::NAN;
    }
    ellip_ke_complement(1.0 - m).0
}

/// Complete elliptic integral of the second kind E(m) of parameter m = k² ∈ [0, 1]
/// (A&S 17.3.3). E(0) = π/2, E(1) = 1; NaN outside [0, 1].
pub fn ellip_e(m: f64) -> f64 {
    if !(0.0..=1.0).contains(&m) {
        return f64::NAN;
    }
    if m == 1.0 {
        return 1.0;
    }
    ellip_ke_complement(1.0 - m).1
}

/// Jacobi elliptic functions (sn, cn, dn)(u | m) with m = 1 − m₁, given the complementary
/// parameter m₁ ∈ [0, 1] (A&S 16.1, descending Landen transformation A&S 16.4; dn from dn² = m₁ + m cn²).
///
/// m₁ = 1 gives (sin u, cos u, 1); m₁ = 0 gives (tanh u, sech u, sech u). NaN outside
/// [0, 1].
pub fn jacobi_sncndn_complement(u: f64, m1: f64) -> (f64, f64, f64) {
    if !(0.0..=1.0).contains(&m1) || !u.is_finite() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    if m1 == 1.0 {
        return (u.sin(), u.cos(), 1.0);
    }
    if m1 == 0.0 {
        let sech = 1.0 / u.cosh();
        return (u.tanh(), sech, sech);
    }
    let (_, seq) = agm_sequence(m1);
    let n = seq.len() - 1;
    let (a_n, _) = seq[n];
    let mut phi = 2f64.powi(n as i32) * a_n * u;
    for i in (1..=n).rev() {
        let (a, c) = seq[i];
        phi = 0.5 * (phi + (c / a * phi.sin()).asin());
    }
    let (sn, cn) = phi.sin_cos();
    // dn² = 1 − m sn² = m₁ + m cn²: a sum of two non-negative terms, well conditioned
    // everywhere, unlike A&S's cos φ₀/cos(φ₁ − φ₀), which is 0/0 where cn = 0 and m is small.
    let dn = (m1 + (1.0 - m1) * cn * cn).sqrt();
    (sn, cn, dn)
}

/// Jacobi elliptic functions (sn, cn, dn)(u | m) of parameter m = k² ∈ [0, 1]
/// (A&S 16.1). For m close to 1 prefer [`jacobi_sncndn_complement`].
pub fn jacobi_sncndn(u: f64, m: f64) -> (f64, f64, f64) {
    if !(0.0..=1.0).contains(&m) {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    jacobi_sncndn_complement(u, 1.0 - m)
}

/// Below this |x| the power series of I0 is used, above it the asymptotic series.
const I0_SERIES_MAX: f64 = 20.0;

/// Power series I0(x) = Σ_k (x²/4)^k/(k!)² (A&S 9.6.12). All terms are positive, so it is
/// accurate for any x; it is used for |x| ≤ 20 and in the tests.
pub(crate) fn bessel_i0_series(x: f64) -> f64 {
    let q = 0.25 * x * x;
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut k = 1.0;
    while term > f64::EPSILON * sum * 0.1 {
        term *= q / (k * k);
        sum += term;
        k += 1.0;
    }
    sum
}

/// Asymptotic series √(2πx) e^(−x) I0(x) ≈ Σ_k [(2k−1)!!]²/(k! (8x)^k) (A&S 9.7.1), summed
/// to its smallest term; accurate to rounding for x ≥ 20.
pub(crate) fn bessel_i0_asymptotic_scaled(x: f64) -> f64 {
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut k = 1.0;
    loop {
        let next = term * (2.0 * k - 1.0) * (2.0 * k - 1.0) / (8.0 * k * x);
        if next >= term || next < f64::EPSILON * sum * 0.1 {
            break;
        }
        term = next;
        sum += term;
        k += 1.0;
    }
    sum / (2.0 * PI * x).sqrt()
}

/// Exponentially scaled modified Bessel function e^(−|x|) I0(x) (A&S Table 9.8 tabulates
/// it). Dimensionless, even in x, finite for every finite x; 0 at ±∞, NaN for NaN.
pub fn bessel_i0e(x: f64) -> f64 {
    let ax = x.abs();
    if ax.is_nan() {
        return f64::NAN;
    }
    if ax.is_infinite() {
        return 0.0;
    }
    if ax <= I0_SERIES_MAX {
        bessel_i0_series(ax) * (-ax).exp()
    } else {
        bessel_i0_asymptotic_scaled(ax)
    }
}

/// Modified Bessel function of the first kind of order zero I0(x) (A&S 9.6.12).
/// Dimensionless, even in x, I0(0) = 1; overflows to ∞ above |x| ≈ 713; NaN for NaN.
pub fn bessel_i0(x: f64) -> f64 {
    let ax = x.abs();
    if ax.is_nan() {
        return f64::NAN;
    }
    if ax.is_infinite() {
        return f64::INFINITY;
    }
    if ax <= I0_SERIES_MAX {
        bessel_i0_series(ax)
    } else {
        bessel_i0_asymptotic_scaled(ax) * ax.exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Neither function loops on a value outside the reals (a NaN once did, forever).
    #[test]
    fn i0_of_nan_and_infinity() {
        assert!(bessel_i0(f64::NAN).is_nan());
        assert!(bessel_i0e(f64::NAN).is_nan());
        assert_eq!(bessel_i0(f64::INFINITY), f64::INFINITY);
        assert_eq!(bessel_i0(f64::NEG_INFINITY), f64::INFINITY);
        assert_eq!(bessel_i0e(f64::INFINITY), 0.0);
        assert_eq!(bessel_i0(800.0), f64::INFINITY);
    }
    use std::f64::consts::FRAC_PI_2;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    /// K and E by the trapezoid rule on the periodic integrand, exponentially convergent:
    /// an independent route to the same integrals.
    fn ke_by_quadrature(m: f64) -> (f64, f64) {
        let n = 4000;
        let h = PI / n as f64;
        let (mut k, mut e) = (0.0, 0.0);
        for i in 0..n {
            let s = (i as f64 * h).sin();
            let w = (1.0 - m * s * s).sqrt();
            k += 1.0 / w;
            e += w;
        }
        (0.5 * k * h, 0.5 * e * h)
    }

    #[test]
    fn elliptic_integrals_match_tables() {
        // A&S Table 17.1 at modular angles 30°, 45°, 60° (m = sin²α = 0.25, 0.5, 0.75),
        // and m = 0.1, 0.9, 0.99; the digits agree with mpmath 1.3.0 at 30 digits.
        let table = [
            (0.1, 1.612_441_348_720_219_4, 1.530_757_636_897_763_2),
            (0.25, 1.685_750_354_812_596, 1.467_462_209_339_427_2),
            (0.5, 1.854_074_677_301_371_9, 1.350_643_881_047_675_5),
            (0.75, 2.156_515_647_499_643_2, 1.211_056_027_568_459_5),
            (0.9, 2.578_092_113_348_173_2, 1.104_774_732_704_073_3),
            (0.99, 3.695_637_362_989_874_7, 1.015_993_545_025_224),
        ];
        for (m, k, e) in table {
            assert!(rel(ellip_k(m), k) < 1e-14, "K({m}) = {}", ellip_k(m));
            assert!(rel(ellip_e(m), e) < 1e-14, "E({m}) = {}", ellip_e(m));
            let (kq, eq) = ke_by_quadrature(m);
            assert!(rel(ellip_k(m), kq) < 1e-12 && rel(ellip_e(m), eq) < 1e-12);
        }
    }

    #[test]
    fn elliptic_integrals_limits_and_legendre_relation() {
        assert!(rel(ellip_k(0.0), FRAC_PI_2) < 1e-15);
        assert!(rel(ellip_e(0.0), FRAC_PI_2) < 1e-15);
        assert_eq!(ellip_e(1.0), 1.0);
        assert!(ellip_k(1.0).is_infinite());
        assert!(ellip_k(1.5).is_nan() && ellip_e(-0.1).is_nan());
        // Legendre's relation E K' + E' K − K K' = π/2 (A&S 17.3.13).
        for m in [1e-8, 0.01, 0.3, 0.5, 0.77, 0.999, 1.0 - 1e-9] {
            let (k, e) = ellip_ke_complement(1.0 - m);
            let (kp, ep) = ellip_ke_complement(m);
            let lhs = e * kp + ep * k - k * kp;
            assert!((lhs - FRAC_PI_2).abs() < 1e-12, "m = {m}: {lhs}");
        }
        // Near m = 1: K ≈ ln(4/k') + (k'²/4)(ln(4/k') − 1) (A&S 17.3.26), E ≈ 1 + (k'²/2)(ln(4/k') − 1/2).
        for m1 in [1e-12, 1e-30, 1e-100, 1e-300] {
            let (k, e) = ellip_ke_complement(m1);
            let l = (4.0 / m1.sqrt()).ln();
            assert!(
                rel(k, l + 0.25 * m1 * (l - 1.0)) < 1e-13,
                "K at m1 = {m1}: {k} vs {l}"
            );
            assert!(
                rel(e, 1.0 + 0.5 * m1 * (l - 0.5)) < 1e-14,
                "E at m1 = {m1}: {e}"
            );
        }
    }

    #[test]
    fn jacobi_functions_match_reference_values() {
        // (u, m, sn, cn, dn) from mpmath 1.3.0 ellipfun at 30 digits.
        let table = [
            (
                0.3,
                0.2,
                0.294_676_335_681_071_8,
                0.955_597_120_752_033_4,
                0.991_278_553_907_989_7,
            ),
            (
                1.0,
                0.5,
                0.803_001_824_895_643_9,
                0.595_976_567_672_140_7,
                0.823_161_001_631_596_3,
            ),
            (
                2.0,
                0.9,
                0.981_615_869_518_493_8,
                0.190_867_191_286_117_47,
                0.364_399_857_626_901_7,
            ),
            (
                0.7,
                0.999,
                0.604_407_789_523_721_2,
                0.796_675_105_650_383_1,
                0.796_904_343_531_321_2,
            ),
            (
                3.5,
                0.3,
                -0.072_139_572_427_708_26,
                -0.997_394_546_851_920_3,
                0.999_219_077_393_433_4,
            ),
        ];
        for (u, m, sn, cn, dn) in table {
            let (s, c, d) = jacobi_sncndn(u, m);
            assert!((s - sn).abs() < 1e-13, "sn({u}|{m}) = {s}");
            assert!((c - cn).abs() < 1e-13, "cn({u}|{m}) = {c}");
            assert!((d - dn).abs() < 1e-13, "dn({u}|{m}) = {d}");
        }
    }

    #[test]
    fn jacobi_identities_and_special_values() {
        for &m in &[0.0, 1e-6, 0.2, 0.5, 0.9, 0.999_999, 1.0] {
            for i in -20..=20 {
                let u = 0.37 * i as f64;
                let (s, c, d) = jacobi_sncndn(u, m);
                assert!(
                    (s * s + c * c - 1.0).abs() < 1e-14,
                    "sn²+cn² at u={u}, m={m}"
                );
                assert!(
                    (d * d + m * s * s - 1.0).abs() < 1e-14,
                    "dn²+m sn² at u={u}, m={m}"
                );
                // d sn/du = cn dn, by a central difference.
                let h = 1e-5;
                let ds = (jacobi_sncndn(u + h, m).0 - jacobi_sncndn(u - h, m).0) / (2.0 * h);
                assert!((ds - c * d).abs() < 1e-8, "sn' at u={u}, m={m}");
            }
        }
        // sn(K) = 1, cn(K) = 0, dn(K) = k'; sn(K/2) = 1/√(1 + k') (A&S 16.5).
        for m1 in [0.9, 0.5, 0.1, 1e-6, 1e-20] {
            let (k, _) = ellip_ke_complement(m1);
            let (s, c, d) = jacobi_sncndn_complement(k, m1);
            assert!((s - 1.0).abs() < 1e-13 && c.abs() < 1e-7 && (d - m1.sqrt()).abs() < 1e-7);
            let (s2, _, _) = jacobi_sncndn_complement(0.5 * k, m1);
            assert!(
                (s2 - 1.0 / (1.0 + m1.sqrt()).sqrt()).abs() < 1e-13,
                "sn(K/2) at m1={m1}"
            );
        }
        let (s, c, d) = jacobi_sncndn(0.8, 0.0);
        assert!((s - 0.8f64.sin()).abs() < 1e-15 && (c - 0.8f64.cos()).abs() < 1e-15 && d == 1.0);
        let (s, _, d) = jacobi_sncndn(0.8, 1.0);
        assert!((s - 0.8f64.tanh()).abs() < 1e-15 && (d - 1.0 / 0.8f64.cosh()).abs() < 1e-15);
    }

    #[test]
    fn bessel_i0_matches_table_and_integral() {
        // A&S Table 9.8 gives e^(−x) I0(x); digits here from mpmath 1.3.0 at 30 digits
        // (they agree with the table's 10 at x = 1, 2, 5, 10, 20).
        let table = [
            (0.5, 0.645_035_270_449_150_1),
            (1.0, 0.465_759_607_593_640_4),
            (2.0, 0.308_508_322_553_671),
            (5.0, 0.183_540_812_609_328_35),
            (10.0, 0.127_833_337_163_428_6),
            (20.0, 0.089_780_311_884_826_02),
            (30.0, 0.073_145_946_482_237_3),
            (50.0, 0.056_561_626_647_454_19),
        ];
        for (x, v) in table {
            assert!(
                rel(bessel_i0e(x), v) < 1e-14,
                "I0e({x}) = {}",
                bessel_i0e(x)
            );
            assert!(rel(bessel_i0e(-x), v) < 1e-14);
            assert!(rel(bessel_i0(x), v * x.exp()) < 1e-14);
        }
        assert_eq!(bessel_i0(0.0), 1.0);
        // Integral representation I0(x) = (1/π) ∫₀^π e^{x cos θ} dθ, trapezoid rule
        // (exponentially accurate for this periodic integrand).
        for x in [0.3_f64, 3.0, 12.0, 19.0, 21.0, 40.0] {
            let n = 2000;
            let h = PI / n as f64;
            let mut s = 0.5 * (1.0 + (-2.0 * x).exp());
            for i in 1..n {
                s += (x * ((i as f64 * h).cos() - 1.0)).exp();
            }
            let i0e_quad = s * h / PI;
            assert!(rel(bessel_i0e(x), i0e_quad) < 1e-13, "x = {x}");
        }
        // The two series agree where both are accurate.
        for x in [20.0, 25.0, 35.0] {
            let series = bessel_i0_series(x) * (-x).exp();
            assert!(
                rel(series, bessel_i0_asymptotic_scaled(x)) < 1e-14,
                "x = {x}"
            );
        }
    }
}
