//! Derived figures of the hinge double well (paper eq. (anharmonic), Appendix A;
//! docs/model.md, *The hinge*).
//!
//! A hinge (a B₂ edge) of sine s costs E₂(s) = A s⁴ + B s³ + C s² (kB·T0; no factor ½),
//! the core's one law of the hinge ([`Hinge`]), which the force kernel evaluates too.
//! Its stationary points are s = 0 and the roots of E₂′/s = 4A s² + 3B s + 2C:
//!
//!   s± = (−3B ± √(9B² − 32AC)) / (8A),
//!
//! the curved minimum s* (E₂″ > 0) and the barrier s_b between it and the straight state
//! (E₂″ < 0), with E₂″(s) = 12A s² + 6B s + 2C. Figures: depth ΔG = E₂(0) − E₂(s*),
//! barrier δG = E₂(s_b) − E₂(0), curvature E₂″(s*), the effective harmonic rigidity μb2
//! defined by E₂ ≈ (μb2/2)(s − s*)² (so μb2 = E₂″(s*)), and the free dimer angle
//! asin |s*| in degrees. A lattice may count each hinge's potential more than once: the
//! default "crossed" split sums two meshes, so every hinge has multiplicity 2 (zigzag and
//! uniform: 1), and ΔG, δG, E₂″ and μb2 scale with it; s* and s_b do not.
//!
//! Per hinge, with the default A, B, C = 3350, 2960, 290: s* = −0.5892, ΔG = 101.04,
//! δG = 0.489 at s = −0.0735, E₂″ = 4072 (twice: ΔG ≈ 202, δG ≈ 0.98, the paper's
//! "200" and "1"; the paper's μb2 ≈ 2000 is E₂″/2).

use super::{require_at_least, require_finite, require_positive, Result, TheoryError};
use polytube_core::energy::laws::{Hinge, Stationary};
use serde::Serialize;

/// How the lattice's squares are split (docs/model.md), which sets how often each hinge's
/// potential is counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum HingeSplit {
    /// Both diagonals: two meshes, each hinge counted twice.
    Crossed,
    /// One diagonal per square, alternating: each hinge once.
    Zigzag,
    /// Rising diagonal everywhere: each hinge once.
    Uniform,
}

impl HingeSplit {
    /// How many times a hinge's potential is counted: 2 for crossed, 1 otherwise.
    pub fn multiplicity(self) -> u32 {
        match self {
            HingeSplit::Crossed => 2,
            HingeSplit::Zigzag | HingeSplit::Uniform => 1,
        }
    }
}

/// The hinge's derived figures, for the given multiplicity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HingeFigures {
    /// A, kB·T0.
    pub a: f64,
    /// B, kB·T0.
    pub b: f64,
    /// C, kB·T0.
    pub c: f64,
    /// Times the potential is counted per hinge (energies below include it).
    pub multiplicity: u32,
    /// The curved minimum s* (a sine).
    pub s_min: f64,
    /// ΔG = multiplicity · (E₂(0) − E₂(s*)), kB·T0 (negative if the curved state is above the straight one).
    pub depth: f64,
    /// Position s_b of the barrier between s = 0 and s*.
    pub s_barrier: f64,
    /// δG = multiplicity · (E₂(s_b) − E₂(0)), kB·T0.
    pub barrier: f64,
    /// multiplicity · E₂″(s*), kB·T0.
    pub curvature: f64,
    /// Effective harmonic rigidity μb2 = multiplicity · E₂″(s*), kB·T0 (E ≈ (μb2/2)(s − s*)²).
    pub mu_b2: f64,
    /// asin |s*| in degrees (None if |s*| > 1: no such angle).
    pub free_dimer_angle_deg: Option<f64>,
}

/// E₂(s) = A s⁴ + B s³ + C s², kB·T0 (the core's law, [`Hinge`]).
pub fn hinge_energy(a: f64, b: f64, c: f64, s: f64) -> f64 {
    Hinge::new(a, b, c).energy(s)
}

/// E₂″(s) = 12A s² + 6B s + 2C, kB·T0 ([`Hinge::curvature`]).
pub fn hinge_curvature(a: f64, b: f64, c: f64, s: f64) -> f64 {
    Hinge::new(a, b, c).curvature(s)
}

/// The figures of A s⁴ + B s³ + C s² (module doc), counted `multiplicity` ≥ 1 times.
/// Needs A > 0 (bounded below), C > 0 (the straight state a minimum) and 9B² > 32AC
/// (a second, curved minimum); otherwise an error says which fails.
pub fn hinge_figures(a: f64, b: f64, c: f64, multiplicity: u32) -> Result<HingeFigures> {
    require_positive("A", a)?;
    require_finite("B", b)?;
    require_positive("C", c)?;
    require_at_least("multiplicity", multiplicity, 1, "at least 1")?;
    let law = Hinge::new(a, b, c);
    let Some(Stationary {
        curved: far,
        barrier: near,
    }) = law.stationary()
    else {
        return Err(TheoryError::NoSolution(format!(
            "no curved minimum: 9B² − 32AC = {} ≤ 0",
            law.discriminant()
        )));
    };
    let m = f64::from(multiplicity);
    let e0 = 0.0;
    let curvature = law.curvature(far);
    Ok(HingeFigures {
        a,
        b,
        c,
        multiplicity,
        s_min: far,
        depth: m * (e0 - law.energy(far)),
        s_barrier: near,
        barrier: m * (law.energy(near) - e0),
        curvature: m * curvature,
        mu_b2: m * curvature,
        free_dimer_angle_deg: (far.abs() <= 1.0).then(|| far.abs().asin().to_degrees()),
    })
}

/// The figures for a lattice split ([`HingeSplit::multiplicity`]).
pub fn hinge_figures_for(a: f64, b: f64, c: f64, split: HingeSplit) -> Result<HingeFigures> {
    hinge_figures(a, b, c, split.multiplicity())
}

#[cfg(test)]
mod tests {
    use super::super::poly;
    use super::*;

    const A: f64 = 3350.0;
    const B: f64 = 2960.0;
    const C: f64 = 290.0;

    /// Golden-section search for a minimum of f on [lo, hi].
    fn golden(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..200 {
            let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
            if f(x1) < f(x2) {
                hi = x2;
            } else {
                lo = x1;
            }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn spec_figures_per_hinge() {
        let h = hinge_figures(A, B, C, 1).unwrap();
        assert!((h.s_min + 0.5892).abs() < 5e-5, "{}", h.s_min);
        assert!((h.depth - 101.04).abs() < 5e-3, "{}", h.depth);
        assert!((h.s_barrier + 0.0735).abs() < 5e-5, "{}", h.s_barrier);
        assert!((h.barrier - 0.489).abs() < 5e-4, "{}", h.barrier);
        assert!((h.curvature - 4072.0).abs() < 0.5, "{}", h.curvature);
        // The paper's "36°" and s̄₂ = −0.588.
        assert!((h.free_dimer_angle_deg.unwrap() - 36.1).abs() < 0.05);
        let crossed = hinge_figures_for(A, B, C, HingeSplit::Crossed).unwrap();
        assert_eq!(crossed.multiplicity, 2);
        assert!(
            (crossed.depth - 2.0 * h.depth).abs() < 1e-12
                && (crossed.barrier - 2.0 * h.barrier).abs() < 1e-12
        );
        assert_eq!(crossed.s_min, h.s_min);
        assert_eq!(hinge_figures_for(A, B, C, HingeSplit::Zigzag).unwrap(), h);
    }

    #[test]
    fn independent_root_finding_and_searches_agree() {
        for (a, b, c) in [(A, B, C), (1000.0, -900.0, 100.0), (2.0, 5.0, 1.0)] {
            let h = hinge_figures(a, b, c, 1).unwrap();
            // Bisection roots of E′ = 4A s³ + 3B s² + 2C s.
            let roots = poly::real_roots(&[0.0, 2.0 * c, 3.0 * b, 4.0 * a]);
            assert_eq!(roots.len(), 3, "{roots:?}");
            let nonzero: Vec<f64> = roots.iter().copied().filter(|r| r.abs() > 1e-9).collect();
            let (rmin, rbar) = if nonzero[0].abs() > nonzero[1].abs() {
                (nonzero[0], nonzero[1])
            } else {
                (nonzero[1], nonzero[0])
            };
            assert!((rmin - h.s_min).abs() < 1e-12 && (rbar - h.s_barrier).abs() < 1e-12);
            // Golden-section: the minimum beyond the barrier, the maximum between 0 and it.
            let e = |s: f64| hinge_energy(a, b, c, s);
            let (lo, hi) = if h.s_min < 0.0 {
                (2.0 * h.s_min, h.s_barrier)
            } else {
                (h.s_barrier, 2.0 * h.s_min)
            };
            let smin = golden(e, lo, hi);
            assert!((smin - h.s_min).abs() < 1e-6, "{smin} vs {}", h.s_min);
            let (lo, hi) = if h.s_min < 0.0 {
                (h.s_min, 0.0)
            } else {
                (0.0, h.s_min)
            };
            let sbar = golden(|s| -e(s), lo, hi);
            assert!((sbar - h.s_barrier).abs() < 1e-6);
            // Curvature by a central second difference.
            let dh = 1e-4;
            let d2 = (e(h.s_min + dh) - 2.0 * e(h.s_min) + e(h.s_min - dh)) / (dh * dh);
            assert!((d2 - h.curvature).abs() < 1e-5 * h.curvature.abs());
            assert!(h.curvature > 0.0 && hinge_curvature(a, b, c, h.s_barrier) < 0.0);
        }
    }

    #[test]
    fn invalid_inputs_are_errors() {
        assert!(hinge_figures(-1.0, B, C, 1).is_err());
        assert!(hinge_figures(A, B, 0.0, 1).is_err());
        assert!(hinge_figures(A, 100.0, C, 1).is_err()); // no double well
        assert!(hinge_figures(A, B, C, 0).is_err());
    }
}
