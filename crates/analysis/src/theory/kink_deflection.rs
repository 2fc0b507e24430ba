//! The single short kink model of the tube's deflection at the barrier (paper Sec. IV B 2,
//! eqs. (Comv); docs/theory.md).
//!
//! A clamped tube (length L = 2N d, along Z at s = 0) carries a confostack of curvature κ
//! (1/d) whose polymorphic phase jumps once, by 2π/P, at a kink of zero width at s_k:
//! φ(s) = 0 for s < s_k and 2π/P after. Then
//!
//!   θX(s) = κ ∫₀ˢ cos φ,  θY(s) = κ ∫₀ˢ sin φ,  X(s) = ∫₀ˢ sin θX,  Y(s) = ∫₀ˢ sin θY,
//!
//! and in the co-moving frame, turned by Φ = atan2(Y(L), X(L)) so that the end lies in the
//! xz plane, y(s) = −X sin Φ + Y cos Φ. The kink sits in segment n = 1 … N (one segment =
//! one dimer = 2d, spanning [2(n−1)d, 2nd]) at its centre s_k = (2n − 1)d, each with weight
//! 1/N, and the model curve is √⟨y²(s)⟩ over the N positions.
//!
//! θ is piecewise linear, so each piece of X and Y is integrated exactly:
//! ∫₀^Δ sin(α + βt) dt = Δ sin(α + βΔ/2) sinc(βΔ/2). The tests check this against a
//! refined trapezoid rule and against the small-angle closed form.

use super::{require_at_least, require_nonnegative, Result};
use serde::Serialize;
use std::f64::consts::PI;

/// √⟨y²(s)⟩ of the single short kink model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KinkDeflection {
    /// Curvature κ, 1/d.
    pub kappa: f64,
    /// Sections N; L = 2N d.
    pub sections: u32,
    /// Protofilaments P; the kink's jump is 2π/P.
    pub p: u32,
    /// Kink positions s_k = (2n − 1)d, n = 1 … N, d.
    pub kink_positions: Vec<f64>,
    /// Arc lengths s, d: k d/`points_per_d` from 0 to L.
    pub s: Vec<f64>,
    /// √⟨y²(s)⟩ over the kink positions, d.
    pub rms_y: Vec<f64>,
    /// The largest √⟨y²⟩ on the grid, d.
    pub max: f64,
    /// Where it is, d.
    pub s_at_max: f64,
}

fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    }
}

/// ∫₀^Δ sin(α + βt) dt, exact.
fn int_sin(alpha: f64, beta: f64, delta: f64) -> f64 {
    let half = 0.5 * beta * delta;
    delta * (alpha + half).sin() * sinc(half)
}

/// (X(s), Y(s)) of the clamped centre line with one kink of jump `jump` (rad) at `s_kink`,
/// curvature κ; exact (module doc). Lengths in d.
pub fn kinked_centerline(kappa: f64, jump: f64, s_kink: f64, s: f64) -> (f64, f64) {
    let before = s.min(s_kink).max(0.0);
    let x0 = int_sin(0.0, kappa, before);
    if s <= s_kink {
        return (x0, 0.0);
    }
    let after = s - s_kink.max(0.0);
    let theta_x0 = kappa * s_kink.max(0.0);
    let (sj, cj) = jump.sin_cos();
    (
        x0 + int_sin(theta_x0, kappa * cj, after),
        int_sin(0.0, kappa * sj, after),
    )
}

/// y(s) on `s` for one kink at `s_kink` on a tube of the given length, in the co-moving
/// frame of eqs. (Comv): Φ = atan2(Y(L), X(L)), y = −X sin Φ + Y cos Φ. Lengths in d.
pub fn comoving_deflection(kappa: f64, p: u32, length: f64, s_kink: f64, s: &[f64]) -> Vec<f64> {
    let jump = 2.0 * PI / f64::from(p.max(1));
    let (xl, yl) = kinked_centerline(kappa, jump, s_kink, length);
    let phi = yl.atan2(xl);
    let (sp, cp) = phi.sin_cos();
    s.iter()
        .map(|&si| {
            let (x, y) = kinked_centerline(kappa, jump, s_kink, si);
            -x * sp + y * cp
        })
        .collect()
}

/// The model curve √⟨y²(s)⟩ for curvature κ ≥ 0 (1/d), N ≥ 1 sections, P ≥ 1, on the grid
/// s = k/`points_per_d` d (`points_per_d` ≥ 1; 1 gives the rings s_k = k d, k = 0 … 2N).
pub fn kink_deflection(
    kappa: f64,
    sections: u32,
    p: u32,
    points_per_d: u32,
) -> Result<KinkDeflection> {
    require_nonnegative("kappa", kappa)?;
    require_at_least("sections", sections, 1, "at least 1")?;
    require_at_least("P", p, 1, "at least 1")?;
    require_at_least("points_per_d", points_per_d, 1, "at least 1")?;
    let length = 2.0 * f64::from(sections);
    let npts = 2 * sections * points_per_d + 1;
    let s: Vec<f64> = (0..npts)
        .map(|k| f64::from(k) / f64::from(points_per_d))
        .collect();
    let kink_positions: Vec<f64> = (1..=sections).map(|n| f64::from(2 * n - 1)).collect();
    let mut sum = vec![0.0; s.len()];
    for &sk in &kink_positions {
        for (acc, y) in sum
            .iter_mut()
            .zip(comoving_deflection(kappa, p, length, sk, &s))
        {
            *acc += y * y;
        }
    }
    let rms_y: Vec<f64> = sum
        .iter()
        .map(|&v| (v / f64::from(sections)).sqrt())
        .collect();
    let (imax, &max) =
        rms_y.iter().enumerate().fold(
            (0, &0.0),
            |best, (i, v)| if *v > *best.1 { (i, v) } else { best },
        );
    Ok(KinkDeflection {
        kappa,
        sections,
        p,
        kink_positions,
        s_at_max: s[imax],
        s,
        rms_y,
        max,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// X, Y by the cumulative trapezoid rule on `m` steps per d, from θ sampled directly.
    fn trapezoid_centerline(
        kappa: f64,
        jump: f64,
        s_kink: f64,
        s_end: f64,
        m: usize,
    ) -> (f64, f64) {
        let n = (s_end * m as f64).round() as usize;
        let h = s_end / n as f64;
        let theta = |s: f64| {
            let before = s.min(s_kink);
            let after = (s - s_kink).max(0.0);
            (
                kappa * (before + jump.cos() * after),
                kappa * jump.sin() * after,
            )
        };
        let (mut x, mut y) = (0.0, 0.0);
        for i in 0..n {
            let (a, b) = (theta(i as f64 * h), theta((i + 1) as f64 * h));
            x += 0.5 * h * (a.0.sin() + b.0.sin());
            y += 0.5 * h * (a.1.sin() + b.1.sin());
        }
        (x, y)
    }

    #[test]
    fn exact_pieces_match_a_converging_trapezoid_rule() {
        let (kappa, jump) = (0.05, 2.0 * PI / 13.0);
        let (sk, s) = (13.0, 40.0); // the kink on a grid node, so the trapezoid is O(h²)
        let exact = kinked_centerline(kappa, jump, sk, s);
        let mut last_err = f64::INFINITY;
        for m in [10, 20, 40, 80] {
            let t = trapezoid_centerline(kappa, jump, sk, s, m);
            let err = (t.0 - exact.0).abs() + (t.1 - exact.1).abs();
            assert!(err < last_err / 3.5, "m = {m}: {err} vs {last_err}");
            last_err = err;
        }
        assert!(last_err < 1e-5 * exact.0.abs());
    }

    #[test]
    fn small_angles_give_the_parabolas() {
        // sin θ ≈ θ: X = κ s_k²/2 + κ s_k (s−s_k) + κ cos(2π/P)(s−s_k)²/2, Y = κ sin(2π/P)(s−s_k)²/2.
        let (kappa, jump, sk, s) = (1e-6, 2.0 * PI / 13.0, 7.0, 30.0);
        let (x, y) = kinked_centerline(kappa, jump, sk, s);
        let d = s - sk;
        let xw = kappa * (sk * sk / 2.0 + sk * d + jump.cos() * d * d / 2.0);
        let yw = kappa * jump.sin() * d * d / 2.0;
        assert!((x / xw - 1.0).abs() < 1e-9 && (y / yw - 1.0).abs() < 1e-9);
    }

    #[test]
    fn deflection_vanishes_for_planar_shapes() {
        // A kink at the free end leaves a plane arc: y ≡ 0 in the co-moving frame.
        let s: Vec<f64> = (0..=40).map(f64::from).collect();
        let y = comoving_deflection(0.03, 13, 40.0, 40.0, &s);
        assert!(y.iter().all(|v| v.abs() < 1e-12));
        // A kink at the clamp turns the whole arc; X = ∫ sin θX and Y = ∫ sin θY are taken
        // independently (eqs. (Comv)), so the arc is plane only up to O((κL)²).
        let y = comoving_deflection(1e-4, 13, 40.0, 0.0, &s);
        let x_end = kinked_centerline(1e-4, 2.0 * PI / 13.0, 0.0, 40.0).0;
        assert!(y.iter().all(|v| v.abs() < 1e-4 * x_end.abs()));
        // No curvature: no deflection at all.
        let d = kink_deflection(0.0, 20, 13, 1).unwrap();
        assert!(d.rms_y.iter().all(|&v| v == 0.0));
        // The ends of the tube are on the xz plane by construction: y(0) = y(L) = 0.
        let d = kink_deflection(0.02, 20, 13, 1).unwrap();
        assert!(d.rms_y[0] == 0.0 && d.rms_y[40] < 1e-12);
        assert_eq!(d.s.len(), 41);
        assert!(d.max > 0.0 && d.s_at_max > 0.0 && d.s_at_max < 40.0);
    }

    #[test]
    fn rms_is_the_mean_over_kink_positions() {
        // Rebuilt by hand from comoving_deflection at s = 10 for N = 5, and small-angle
        // scaling: √⟨y²⟩ is proportional to κ for κL ≪ 1.
        let d = kink_deflection(0.04, 5, 13, 2).unwrap();
        assert_eq!(d.kink_positions, vec![1.0, 3.0, 5.0, 7.0, 9.0]);
        let mean: f64 = d
            .kink_positions
            .iter()
            .map(|&sk| comoving_deflection(0.04, 13, 10.0, sk, &[6.5])[0].powi(2))
            .sum::<f64>()
            / 5.0;
        assert!((d.rms_y[13] - mean.sqrt()).abs() < 1e-15 && d.s[13] == 6.5);
        let a = kink_deflection(1e-5, 20, 13, 1).unwrap();
        let b = kink_deflection(2e-5, 20, 13, 1).unwrap();
        assert!((b.max / a.max - 2.0).abs() < 1e-6);
        // A finer grid does not lower the maximum and moves it by less than a ring.
        let fine = kink_deflection(0.02, 20, 13, 8).unwrap();
        let coarse = kink_deflection(0.02, 20, 13, 1).unwrap();
        assert!(fine.max >= coarse.max && (fine.s_at_max - coarse.s_at_max).abs() <= 1.0);
    }

    #[test]
    fn invalid_inputs_are_errors() {
        assert!(kink_deflection(-0.1, 20, 13, 1).is_err());
        assert!(kink_deflection(f64::NAN, 20, 13, 1).is_err());
        assert!(kink_deflection(0.1, 0, 13, 1).is_err());
        assert!(kink_deflection(0.1, 20, 0, 1).is_err());
        assert!(kink_deflection(0.1, 20, 13, 0).is_err());
    }
}
