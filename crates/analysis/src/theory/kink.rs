//! The confostack kink: the barrier-crossing state of a confostack of length L
//! (paper Sec. IV B 1, eq. (barrier), Appendix C; docs/theory.md).
//!
//! The polymorphic phase φ(s), s ∈ [−L/2, L/2] (s and L in d), has the energy (kB·T0)
//!
//!   ΔE(φ) = ∫ { (Cp/2) φ′² + (W/2) [1 + cos(Pφ)] } ds,
//!
//! with stiffness Cp (kB·T0·d) and barrier density W (kB·T0/d), minimised with free ends
//! φ′(±L/2) = 0 among odd profiles through the top of the barrier, φ(0) = 0. With
//! ψ = Pφ, C̃p = Cp/P² and ℓ = √(2C̃p/W) = √(2Cp/(P²W)) (d), the Euler–Lagrange equation is
//! the pendulum ℓ²ψ″ = −sin ψ. Two regimes:
//!
//! - L ≤ πℓ: only ψ ≡ 0 (the confostack turns as a block): ΔE = W L.
//! - L > πℓ: ψ(s) = 2 arcsin(k sn(s/ℓ | k²)) (evaluated as 2 atan2(k sn, dn)), φ = ψ/P, with the paper's m = 1/k² > 1,
//!   fixed by L = 2ℓ K(1/m) (the ends sit at the turning points sn = ±1). Its energy is
//!   (eq. (deltaEapp)) ΔE = (C̃p/ℓ) [8 E(1/m) − 4 (m−1)/m K(1/m)].
//!
//! K, E and sn take the PARAMETER k² = 1/m (A&S). As L → ∞, m → 1⁺, ΔE → 8C̃p/ℓ and the
//! profile becomes the kink φ(s) = (4 arctan e^((s−s₀)/ℓ) − π)/P; at L = πℓ (m → ∞) the
//! two regimes meet, ΔE = πWℓ = 2πC̃p/ℓ.
//!
//! The closed form is the integral worked out: with ψ′ = 2k cn/ℓ and
//! 1 + cos ψ = 2(1 − k² sn²), the integrand is (C̃p/ℓ²)(2 + 2k² − 4k² sn²), and
//! ∫_{−K}^{K} sn² du = 2(K − E)/k² gives the paper's expression. [`solve_kink`] returns both
//! the energy integrated directly along the profile ([`KinkSolution::barrier`], the one to
//! use) and the paper's closed form ([`KinkSolution::barrier_closed_form`]); they agree to
//! rounding (tested).
//!
//! m is found from K(k²) = L/(2ℓ) by bisection on ln(1 − k²) = ln((m−1)/m), which keeps
//! full precision as m → 1 (where K diverges like ln(4/k′)) and as m → ∞ (L → πℓ⁺).

use super::special::{ellip_ke_complement, jacobi_sncndn_complement};
use super::{require_at_least, require_positive, Result};
use serde::Serialize;
use std::f64::consts::{FRAC_PI_2, PI};

/// Inputs of the kink model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KinkParams {
    /// Polymorphic stiffness Cp, kB·T0·d (> 0).
    pub cp: f64,
    /// Barrier density W, kB·T0/d (> 0): the potential is (W/2)(1 + cos Pφ) per length.
    pub w: f64,
    /// Confostack length L, d (> 0); L = 2N d for a tube of N sections.
    pub length: f64,
    /// Number of protofilaments P (≥ 1).
    pub p: u32,
}

impl KinkParams {
    /// Checks Cp, W, L > 0 and P ≥ 1.
    pub fn validate(&self) -> Result<()> {
        require_positive("Cp", self.cp)?;
        require_positive("W", self.w)?;
        require_positive("L", self.length)?;
        require_at_least("P", self.p, 1, "at least 1")
    }

    /// C̃p = Cp/P², kB·T0·d.
    pub fn cp_tilde(&self) -> f64 {
        self.cp / f64::from(self.p).powi(2)
    }

    /// ℓ = √(2Cp/(P²W)), d.
    pub fn ell(&self) -> f64 {
        (2.0 * self.cp_tilde() / self.w).sqrt()
    }
}

/// Which solution is the barrier-crossing state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum KinkRegime {
    /// L ≤ πℓ: φ ≡ 0, the confostack crosses as a block.
    Uniform,
    /// L > πℓ: the elliptic kink profile.
    Kink,
}

/// The barrier-crossing state of a confostack.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KinkSolution {
    /// The inputs.
    pub params: KinkParams,
    /// ℓ = √(2Cp/(P²W)), d.
    pub ell: f64,
    /// C̃p = Cp/P², kB·T0·d.
    pub cp_tilde: f64,
    /// πℓ, the length where the kink appears, d.
    pub critical_length: f64,
    /// Uniform or kink.
    pub regime: KinkRegime,
    /// The paper's m = 1/k² > 1 (kink regime only); rounds to 1 for very long tubes,
    /// where [`KinkSolution::m_complement`] keeps the precision.
    pub m: Option<f64>,
    /// (m − 1)/m = 1 − k², the complementary parameter (kink regime only; 0 when L/ℓ is
    /// so large, ≳ 710, that it underflows: the infinite-length kink).
    pub m_complement: Option<f64>,
    /// ΔE integrated directly along the profile (Gauss–Legendre), kB·T0: the result.
    pub barrier: f64,
    /// ΔE from the paper's closed form eq. (deltaEapp) (W L in the uniform regime), kB·T0.
    pub barrier_closed_form: f64,
    /// W L, the energy of the uniform state at this length, kB·T0.
    pub barrier_uniform: f64,
    /// 8C̃p/ℓ, the infinite-length plateau, kB·T0.
    pub barrier_plateau: f64,
}

/// A sampled profile φ(s).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KinkProfile {
    /// Arc length s ∈ [−L/2, L/2], d.
    pub s: Vec<f64>,
    /// Polymorphic phase φ(s), rad.
    pub phi: Vec<f64>,
}

/// The paper's closed form ΔE(m) = (C̃p/ℓ)[8E(1/m) − 4(m−1)/m K(1/m)] (eq. (deltaEapp)),
/// given the complementary parameter m₁ = (m−1)/m ∈ [0, 1]; kB·T0.
pub fn barrier_closed_form(cp_tilde: f64, ell: f64, m_complement: f64) -> f64 {
    if m_complement == 0.0 {
        return 8.0 * cp_tilde / ell;
    }
    let (k, e) = ellip_ke_complement(m_complement);
    cp_tilde / ell * (8.0 * e - 4.0 * m_complement * k)
}

/// The infinite-length kink φ(s) = (4 arctan e^((s−s₀)/ℓ) − π)/P (eq. (confokink)), rad.
pub fn arctan_kink(s: f64, s0: f64, ell: f64, p: u32) -> f64 {
    (4.0 * ((s - s0) / ell).exp().atan() - PI) / f64::from(p)
}

/// Finds m₁ = 1 − k² with K = `half_length_over_ell` (> π/2), by bisection on ln m₁.
fn solve_m_complement(half_length_over_ell: f64) -> f64 {
    let target = half_length_over_ell;
    let mut lo = f64::MIN_POSITIVE.ln(); // K here ≈ 355.5
    if ellip_ke_complement(lo.exp()).0 < target {
        return 0.0;
    }
    let mut hi = 0.0; // m₁ = 1: K = π/2 < target
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        // K decreases as m₁ grows.
        if ellip_ke_complement(mid.exp()).0 > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi)).exp()
}

impl KinkSolution {
    /// φ(s), rad, for s in [−L/2, L/2] (0 in the uniform regime).
    pub fn phi(&self, s: f64) -> f64 {
        match self.m_complement {
            None => 0.0,
            Some(m1) => {
                // sin(ψ/2) = k sn and cos(ψ/2) = dn, so ψ/2 = atan2(k sn, dn): the same as
                // the paper's arcsin(k sn), without arcsin's loss of digits near ±1.
                let k = (1.0 - m1).sqrt();
                let (sn, _, dn) = jacobi_sncndn_complement(s / self.ell, m1);
                2.0 * (k * sn).atan2(dn) / f64::from(self.params.p)
            }
        }
    }

    /// φ′(s) = 2k cn(s/ℓ | k²)/(Pℓ), rad/d (0 in the uniform regime).
    pub fn phi_prime(&self, s: f64) -> f64 {
        match self.m_complement {
            None => 0.0,
            Some(m1) => {
                let k = (1.0 - m1).sqrt();
                let (_, cn, _) = jacobi_sncndn_complement(s / self.ell, m1);
                2.0 * k * cn / (f64::from(self.params.p) * self.ell)
            }
        }
    }

    /// The profile at `points` (≥ 2) evenly spaced s from −L/2 to L/2.
    pub fn profile(&self, points: usize) -> KinkProfile {
        let n = points.max(2);
        let l = self.params.length;
        let s: Vec<f64> = (0..n)
            .map(|i| -0.5 * l + l * i as f64 / (n - 1) as f64)
            .collect();
        let phi = s.iter().map(|&x| self.phi(x)).collect();
        KinkProfile { s, phi }
    }

    /// ΔE(φ) along this solution's profile, by composite 8-point Gauss–Legendre with the
    /// exact φ′, kB·T0.
    fn integrate_energy(&self) -> f64 {
        let p = &self.params;
        let pf = f64::from(p.p);
        let half = 0.5 * p.length;
        let panels = ((4.0 * p.length / self.ell).ceil() as usize).clamp(64, 20_000);
        let h = half / panels as f64;
        let mut sum = 0.0;
        for i in 0..panels {
            let mid = (i as f64 + 0.5) * h;
            for (x, w) in GAUSS_LEGENDRE_8 {
                for sign in [-1.0, 1.0] {
                    let s = mid + sign * 0.5 * h * x;
                    let dphi = self.phi_prime(s);
                    let density =
                        0.5 * p.cp * dphi * dphi + 0.5 * p.w * (1.0 + (pf * self.phi(s)).cos());
                    sum += 0.5 * h * w * density;
                }
            }
        }
        // The integrand is even in s: twice the half-line.
        2.0 * sum
    }
}

/// The 8-point Gauss–Legendre rule on [−1, 1]: (positive node, weight); each node is used
/// with both signs. (A&S Table 25.4.)
const GAUSS_LEGENDRE_8: [(f64, f64); 4] = [
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
];

/// The barrier-crossing state for the given Cp, W, L, P (module doc): regime, m, profile
/// (through [`KinkSolution::phi`]) and ΔE both integrated and in the paper's closed form.
pub fn solve_kink(params: &KinkParams) -> Result<KinkSolution> {
    params.validate()?;
    let ell = params.ell();
    let cp_tilde = params.cp_tilde();
    let critical_length = PI * ell;
    let uniform = params.w * params.length;
    let half_over_ell = 0.5 * params.length / ell;
    let (regime, m1) = if half_over_ell <= FRAC_PI_2 {
        (KinkRegime::Uniform, None)
    } else {
        (KinkRegime::Kink, Some(solve_m_complement(half_over_ell)))
    };
    let mut sol = KinkSolution {
        params: *params,
        ell,
        cp_tilde,
        critical_length,
        regime,
        m: m1.map(|m1| 1.0 / (1.0 - m1)),
        m_complement: m1,
        barrier: f64::NAN,
        barrier_closed_form: match m1 {
            None => uniform,
            Some(m1) => barrier_closed_form(cp_tilde, ell, m1),
        },
        barrier_uniform: uniform,
        barrier_plateau: 8.0 * cp_tilde / ell,
    };
    sol.barrier = sol.integrate_energy();
    Ok(sol)
}

/// ΔE(φ) of a sampled profile (any φ, e.g. from a simulation): trapezoid rule for the
/// potential and midpoint differences for (Cp/2)φ′², kB·T0. `s` increasing, same length
/// as `phi`, at least 2 points.
pub fn energy_functional(cp: f64, w: f64, p: u32, s: &[f64], phi: &[f64]) -> Result<f64> {
    require_positive("Cp", cp)?;
    require_positive("W", w)?;
    require_at_least("P", p, 1, "at least 1")?;
    if s.len() != phi.len() || s.len() < 2 {
        return Err(super::TheoryError::NoSolution(
            "a profile needs s and phi of the same length, at least 2".into(),
        ));
    }
    let pf = f64::from(p);
    let mut e = 0.0;
    for i in 0..s.len() - 1 {
        let h = s[i + 1] - s[i];
        if h.is_nan() || h <= 0.0 {
            return Err(super::TheoryError::NoSolution(
                "profile s must increase strictly".into(),
            ));
        }
        let d = (phi[i + 1] - phi[i]) / h;
        let v = |x: f64| 0.5 * w * (1.0 + (pf * x).cos());
        e += h * (0.5 * cp * d * d + 0.5 * (v(phi[i]) + v(phi[i + 1])));
    }
    Ok(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(length: f64) -> KinkParams {
        KinkParams {
            cp: 2000.0,
            w: 1.3,
            length,
            p: 13,
        }
    }

    #[test]
    fn gauss_legendre_is_exact_to_degree_15() {
        for deg in 0..=15 {
            let mut q = 0.0;
            for (x, w) in GAUSS_LEGENDRE_8 {
                q += w * (x.powi(deg) + (-x).powi(deg));
            }
            let exact = if deg % 2 == 0 {
                2.0 / (deg as f64 + 1.0)
            } else {
                0.0
            };
            assert!((q - exact).abs() < 1e-15, "degree {deg}: {q}");
        }
    }

    #[test]
    fn length_condition_and_boundary_conditions_hold() {
        let ell = params(1.0).ell();
        for ratio in [3.2, 4.0, 6.0, 10.0, 30.0, 100.0] {
            let sol = solve_kink(&params(ratio * ell)).unwrap();
            assert_eq!(sol.regime, KinkRegime::Kink);
            let m1 = sol.m_complement.unwrap();
            let (k, _) = ellip_ke_complement(m1);
            assert!(
                (2.0 * ell * k - ratio * ell).abs() < 1e-9 * ratio * ell,
                "L = {ratio} ℓ"
            );
            let half = 0.5 * ratio * ell;
            // Free ends: φ′(±L/2) = 0, and φ(±L/2) = ±(2/P) arcsin(1/√m).
            assert!(sol.phi_prime(half).abs() < 1e-7 && sol.phi_prime(-half).abs() < 1e-7);
            let m = sol.m.unwrap();
            let end = 2.0 / 13.0 * (1.0 / m.sqrt()).asin();
            assert!((sol.phi(half) - end).abs() < 1e-8 && (sol.phi(-half) + end).abs() < 1e-8);
            // Euler–Lagrange ℓ²ψ″ = −sin ψ by the fourth-order central difference.
            for s in [-0.3 * half, 0.1 * half, 0.7 * half] {
                let h = 0.05 * ell;
                let psi = |x: f64| 13.0 * sol.phi(x);
                let d2 = (-psi(s + 2.0 * h) + 16.0 * psi(s + h) - 30.0 * psi(s)
                    + 16.0 * psi(s - h)
                    - psi(s - 2.0 * h))
                    / (12.0 * h * h);
                assert!(
                    (ell * ell * d2 + psi(s).sin()).abs() < 1e-5,
                    "EL at s = {s}, L = {ratio} ℓ: {}",
                    ell * ell * d2 + psi(s).sin()
                );
                // φ′ against a central difference of φ.
                let h = 1e-4 * ell;
                let d1 = (sol.phi(s + h) - sol.phi(s - h)) / (2.0 * h);
                assert!((d1 - sol.phi_prime(s)).abs() < 1e-7 * (1.0 / ell));
            }
        }
    }

    #[test]
    fn paper_closed_form_agrees_with_direct_integration() {
        let ell = params(1.0).ell();
        for ratio in [PI * 1.000_01, 3.2, 3.5, 5.0, 8.0, 20.0, 60.0, 200.0, 800.0] {
            let sol = solve_kink(&params(ratio * ell)).unwrap();
            let rel = (sol.barrier - sol.barrier_closed_form).abs() / sol.barrier_closed_form;
            assert!(
                rel < 1e-11,
                "L = {ratio} ℓ: {} vs {}",
                sol.barrier,
                sol.barrier_closed_form
            );
            // The kink is below the uniform state wherever it exists.
            assert!(sol.barrier <= sol.barrier_uniform * (1.0 + 1e-12));
        }
        // And the sampled-profile integral converges to the same number.
        let sol = solve_kink(&params(7.0 * ell)).unwrap();
        let prof = sol.profile(20_001);
        let e = energy_functional(2000.0, 1.3, 13, &prof.s, &prof.phi).unwrap();
        assert!(
            (e - sol.barrier).abs() < 1e-6 * sol.barrier,
            "{e} vs {}",
            sol.barrier
        );
    }

    #[test]
    fn limits_of_the_barrier() {
        let p = params(1.0);
        let (ell, ct) = (p.ell(), p.cp_tilde());
        // Continuity at L = πℓ: W L = πWℓ = 2πC̃p/ℓ from both sides.
        assert!((p.w * PI * ell - 2.0 * PI * ct / ell).abs() < 1e-12 * p.w * ell);
        let below = solve_kink(&params(PI * ell * (1.0 - 1e-9))).unwrap();
        let above = solve_kink(&params(PI * ell * (1.0 + 1e-9))).unwrap();
        assert_eq!(
            (below.regime, above.regime),
            (KinkRegime::Uniform, KinkRegime::Kink)
        );
        let target = 2.0 * PI * ct / ell;
        assert!((below.barrier - target).abs() < 1e-8 * target);
        assert!(
            (above.barrier - target).abs() < 1e-8 * target,
            "{}",
            above.barrier
        );
        assert!(above.m.unwrap() > 1e6);
        // L → ∞: 8C̃p/ℓ, with E(1/m) − 1 ≈ (m₁/2)(ln(4/√m₁) − 1/2) → 0.
        for ratio in [40.0, 100.0, 1000.0] {
            let sol = solve_kink(&params(ratio * ell)).unwrap();
            assert!(
                (sol.barrier - 8.0 * ct / ell).abs() < 1e-10 * sol.barrier,
                "L = {ratio} ℓ"
            );
        }
        // Below πℓ: W L exactly.
        let u = solve_kink(&params(2.0 * ell)).unwrap();
        assert_eq!(u.regime, KinkRegime::Uniform);
        assert!((u.barrier - 2.0 * ell * p.w).abs() < 1e-12 * u.barrier);
        assert!(u.m.is_none() && u.phi(0.3) == 0.0);
        // ΔE(L) rises monotonically from 2πC̃p/ℓ to 8C̃p/ℓ.
        let mut last = 0.0;
        for i in 0..60 {
            let sol = solve_kink(&params(ell * (PI + 0.2 * i as f64))).unwrap();
            assert!(sol.barrier >= last);
            last = sol.barrier;
        }
    }

    #[test]
    fn long_profile_is_the_arctan_kink() {
        let ell = params(1.0).ell();
        for ratio in [40.0, 2000.0] {
            let sol = solve_kink(&params(ratio * ell)).unwrap();
            for i in -40..=40 {
                let s = 0.25 * ell * i as f64;
                let d = sol.phi(s) - arctan_kink(s, 0.0, ell, 13);
                assert!(d.abs() < 1e-12, "L = {ratio} ℓ, s = {s}: {d}");
            }
        }
        // At L = 8ℓ the profile is already within 1e-3 rad·P of the kink, not equal to it.
        let sol = solve_kink(&params(8.0 * ell)).unwrap();
        let d = (sol.phi(3.0 * ell) - arctan_kink(3.0 * ell, 0.0, ell, 13)).abs();
        assert!(d > 1e-6 && d < 1e-2, "{d}");
    }

    /// Minimises the discretised functional on [0, L/2] with ψ(0) = 0 and a free end by
    /// damped Newton (tridiagonal Hessian): an independent route to the barrier.
    fn discrete_minimum(p: &KinkParams, n: usize) -> f64 {
        let ct = p.cp_tilde();
        let h = 0.5 * p.length / n as f64;
        // Trapezoid weights of the potential on nodes 0..=n.
        let wt = |i: usize| if i == n { 0.5 * h } else { h };
        let energy = |psi: &[f64]| {
            let mut e = 0.5 * h * 0.5 * p.w * 2.0; // node 0, ψ = 0
            for i in 1..=n {
                let d = (psi[i] - psi[i - 1]) / h;
                e += h * 0.5 * ct * d * d + wt(i) * 0.5 * p.w * (1.0 + psi[i].cos());
            }
            2.0 * e
        };
        let mut psi: Vec<f64> = (0..=n)
            .map(|i| 0.9 * PI * (0.5 * PI * i as f64 / n as f64).sin())
            .collect();
        for _ in 0..100 {
            // Gradient and tridiagonal Hessian in the unknowns ψ₁..ψₙ (ψ₀ = 0 fixed).
            let mut g = vec![0.0; n + 1];
            let mut diag = vec![0.0; n + 1];
            let off = -ct / h; // ∂²/∂ψᵢ∂ψᵢ₊₁ of the half energy
            for i in 1..=n {
                let left = (psi[i] - psi[i - 1]) / h * ct;
                let right = if i < n {
                    (psi[i + 1] - psi[i]) / h * ct
                } else {
                    0.0
                };
                g[i] = left - right - wt(i) * 0.5 * p.w * psi[i].sin();
                diag[i] = ct / h * if i < n { 2.0 } else { 1.0 } - wt(i) * 0.5 * p.w * psi[i].cos();
            }
            // Thomas algorithm for H d = −g.
            let mut c = vec![0.0; n + 1];
            let mut r = vec![0.0; n + 1];
            let mut ok = true;
            for i in 1..=n {
                let denom = diag[i] - if i > 1 { off * c[i - 1] } else { 0.0 };
                if denom <= 0.0 {
                    ok = false;
                    break;
                }
                c[i] = off / denom;
                r[i] = (-g[i] - if i > 1 { off * r[i - 1] } else { 0.0 }) / denom;
            }
            let mut d = vec![0.0; n + 1];
            if ok {
                for i in (1..=n).rev() {
                    d[i] = r[i] - if i < n { c[i] * d[i + 1] } else { 0.0 };
                }
            } else {
                for i in 1..=n {
                    d[i] = -g[i];
                }
            }
            let e0 = energy(&psi);
            let mut t = 1.0;
            loop {
                let trial: Vec<f64> = psi.iter().zip(&d).map(|(a, b)| a + t * b).collect();
                if energy(&trial) <= e0 || t < 1e-12 {
                    psi = trial;
                    break;
                }
                t *= 0.5;
            }
            if g.iter().map(|x| x.abs()).fold(0.0, f64::max) < 1e-12 {
                break;
            }
        }
        energy(&psi)
    }

    #[test]
    fn direct_minimisation_of_the_functional_gives_the_barrier() {
        let ell = params(1.0).ell();
        for ratio in [4.0, 9.0] {
            let p = params(ratio * ell);
            let sol = solve_kink(&p).unwrap();
            let e = discrete_minimum(&p, 4000);
            assert!(
                (e - sol.barrier).abs() < 1e-5 * sol.barrier,
                "L = {ratio} ℓ: {e} vs {}",
                sol.barrier
            );
        }
        // Below πℓ the discrete minimum collapses to ψ ≡ 0, energy W L.
        let p = params(2.5 * ell);
        let e = discrete_minimum(&p, 2000);
        assert!((e - p.w * p.length).abs() < 1e-6 * e, "{e}");
    }

    #[test]
    fn invalid_inputs_are_errors() {
        assert!(solve_kink(&KinkParams {
            cp: -1.0,
            ..params(10.0)
        })
        .is_err());
        assert!(solve_kink(&KinkParams {
            w: 0.0,
            ..params(10.0)
        })
        .is_err());
        assert!(solve_kink(&KinkParams {
            length: f64::NAN,
            ..params(10.0)
        })
        .is_err());
        assert!(solve_kink(&KinkParams {
            p: 0,
            ..params(10.0)
        })
        .is_err());
        assert!(energy_functional(1.0, 1.0, 13, &[0.0, 1.0], &[0.0]).is_err());
        assert!(energy_functional(1.0, 1.0, 13, &[0.0, 0.0], &[0.0, 0.0]).is_err());
    }
}
