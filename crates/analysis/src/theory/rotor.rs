//! The clamped tube as a rigid rotor (paper Appendix B, eqs. (diffusion) and
//! (eq:diffusion); docs/theory.md).
//!
//! A rigid circular arc of curvature κ (1/d) and length L = 2N d, clamped at s = 0 along
//! Z, turning about Z at angular velocity ω, dissipates (ξ⊥/2) ∫ ρ(s)² ω² ds with the
//! friction per length ξ⊥ and the distance from the axis ρ(s) ≈ κ s²/2 (small κ). So
//!
//!   ξ_φ0 = ξ⊥ κ² L⁵/20,   D_φ0 = kT/ξ_φ0 = (5/8) kT/(ξ⊥ κ² d⁵) N^(−5),
//!
//! and for the bead model (P beads of mass m and damping γ per ring, rings d apart)
//! ξ⊥ = P m γ/d. With an internal barrier V(φ) = (ΔE/2) cos(Pφ), Lifson–Jackson/Risken
//! give D_φ = D_φ0/[⟨e^(V/kT)⟩⟨e^(−V/kT)⟩] = D_φ0/I0(ΔE/2kT)², and the paper's scaled
//! mobility D̃ = D_φ/kT · I0(ΔE/2kT)² (which equals D_φ0/kT for the ideal rotor).
//! Units: D in rad²/τ, ξ in m·d²/τ (kB·T0·τ), kT = T in kB·T0.
//!
//! The bead model's own friction for the same rigid rotation is exact:
//! ξ_φ = Σ_beads m γ ρ_i² with ρ_i the bead's distance from Z ([`bead_rotor_friction`]).
//! [`arc_bead_positions`] builds the beads of a tube bent into a circular arc
//! (ring k at arc length s_k = k d, k = 0 … 2N, centre ((1 − cos κs)/κ, 0, sin κs/κ),
//! its P beads on a circle of radius R = d/(2 sin(π/P)) normal to the tangent), and
//! [`arc_friction`] sets that beside the continuum: the ring centres alone give
//! P m γ Σ_k ρ_c(s_k)², a Riemann sum of ξ⊥ ∫ ρ² ds; the beads add the ring's own
//! spread, P m γ (R²/2)(1 + cos²κs) per ring, which the continuum leaves out.

use super::special::bessel_i0e;
use super::{require_at_least, require_finite, require_nonnegative, require_positive};
use super::{Result, TheoryError};
use polytube_core::{Diagonals, Lattice};
use serde::Serialize;
use std::f64::consts::PI;

/// Inputs of the rigid-rotor model. Lengths in d (= 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RotorParams {
    /// Arc curvature κ, 1/d (> 0).
    pub kappa: f64,
    /// Sections N (≥ 1); L = 2N d.
    pub sections: u32,
    /// Temperature T, T0 (> 0); kB·T = T.
    pub temperature: f64,
    /// Barrier ΔE of V(φ) = (ΔE/2) cos(Pφ), kB·T0 (≥ 0; 0 for the free rotor).
    pub barrier: f64,
    /// Protofilaments P (≥ 1).
    pub p: u32,
    /// Bead damping γ, 1/τ (> 0).
    pub gamma: f64,
    /// Bead mass m (> 0).
    pub mass: f64,
}

impl RotorParams {
    /// Checks the domain of every field.
    pub fn validate(&self) -> Result<()> {
        require_positive("kappa", self.kappa)?;
        require_at_least("sections", self.sections, 1, "at least 1")?;
        require_positive("temperature", self.temperature)?;
        require_nonnegative("barrier", self.barrier)?;
        require_at_least("P", self.p, 1, "at least 1")?;
        require_positive("gamma", self.gamma)?;
        require_positive("mass", self.mass)
    }
}

/// The rotor's friction and diffusion coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RotorDiffusion {
    /// ξ⊥ = P m γ/d, friction per length.
    pub xi_perp: f64,
    /// ξ_φ0 = ξ⊥ κ² L⁵/20, rotational friction.
    pub xi_phi0: f64,
    /// D_φ0 = (5/8) kT/(ξ⊥ κ² d⁵) N^(−5), rad²/τ.
    pub d_phi0: f64,
    /// x = ΔE/(2kT).
    pub bessel_argument: f64,
    /// I0(ΔE/2kT) (∞ past x ≈ 713).
    pub i0: f64,
    /// D_φ = D_φ0/I0(ΔE/2kT)², rad²/τ.
    pub d_phi: f64,
    /// D̃ = D_φ/kT · I0(ΔE/2kT)² (= D_φ0/kT), rad²/(τ kB·T0).
    pub d_tilde: f64,
}

/// D_φ0, D_φ and D̃ of the rigid rotor (module doc).
pub fn rotor_diffusion(params: &RotorParams) -> Result<RotorDiffusion> {
    params.validate()?;
    let d = 1.0;
    let n = f64::from(params.sections);
    let xi_perp = f64::from(params.p) * params.mass * params.gamma / d;
    let length = 2.0 * n * d;
    let xi_phi0 = xi_perp * params.kappa.powi(2) * length.powi(5) / 20.0;
    let kt = params.temperature;
    let d_phi0 = 5.0 / 8.0 * kt / (xi_perp * params.kappa.powi(2) * d.powi(5)) * n.powi(-5);
    let x = params.barrier / (2.0 * kt);
    // 1/I0(x)² = e^(−2x)/I0e(x)²: finite (possibly 0) for every x.
    let i0e = bessel_i0e(x);
    let d_phi = d_phi0 * (-2.0 * x).exp() / (i0e * i0e);
    Ok(RotorDiffusion {
        xi_perp,
        xi_phi0,
        d_phi0,
        bessel_argument: x,
        i0: i0e * x.exp(),
        d_phi,
        d_tilde: d_phi0 / kt,
    })
}

/// The paper's scaled mobility D̃ = D_φ/kT · I0(ΔE/2kT)² of a measured D_φ (rad²/τ), for
/// barrier ΔE ≥ 0 and temperature T > 0.
pub fn scaled_mobility(d_phi: f64, barrier: f64, temperature: f64) -> Result<f64> {
    require_finite("D_phi", d_phi)?;
    require_nonnegative("barrier", barrier)?;
    require_positive("temperature", temperature)?;
    let x = barrier / (2.0 * temperature);
    let i0e = bessel_i0e(x);
    Ok(d_phi / temperature * i0e * i0e * (2.0 * x).exp())
}

/// Bead positions of a tube bent into a circular arc of curvature κ ≥ 0 (1/d): the
/// vertices of `lattice` (P ≥ 3 beads a ring on a circle of radius R = d/(2 sin(π/P))), in
/// its vertex order. Vertex (k, j) at height z on the reference cylinder (k, or k + j·S/P
/// on an S-start lattice) is put on the circle normal to the arc's tangent at arc length
/// s = z d, at angle θ_j = 2πj/P from the arc's normal (the direction of curvature); so
/// ring k's circle is centred on the arc at s = k d for S = 0. The arc starts at the
/// origin along Z and bends towards +X. Positions in d.
pub fn arc_bead_positions(kappa: f64, lattice: &Lattice, d: f64) -> Result<Vec<[f64; 3]>> {
    require_nonnegative("kappa", kappa)?;
    require_positive("d", d)?;
    let p = lattice.p;
    let radius = d / (2.0 * (PI / p as f64).sin());
    let mut out = vec![[0.0; 3]; lattice.vertex_count()];
    for j in 0..p {
        let theta = 2.0 * PI * j as f64 / p as f64;
        let (st, ct) = theta.sin_cos();
        for &v in lattice.column(j) {
            let s = lattice.reference[v as usize][2] * d;
            let (sin, cos) = (kappa * s).sin_cos();
            let centre = if kappa == 0.0 {
                [0.0, 0.0, s]
            } else {
                [(1.0 - cos) / kappa, 0.0, sin / kappa]
            };
            // Unit normal in the bending plane; the tangent is (sin, 0, cos), the binormal Y.
            let normal = [cos, 0.0, -sin];
            out[v as usize] = [
                centre[0] + radius * ct * normal[0],
                radius * st,
                centre[2] + radius * ct * normal[2],
            ];
        }
    }
    Ok(out)
}

/// Exact rotational friction of beads about the Z axis, ξ_φ = Σ m γ (x_i² + y_i²), over
/// the vertices of `lattice` but those of its first `skip_rings` rings (positions in
/// vertex order, as [`arc_bead_positions`]): pass the number of clamped rings to leave
/// them out, 0 to count every bead.
pub fn bead_rotor_friction(
    positions: &[[f64; 3]],
    lattice: &Lattice,
    skip_rings: usize,
    mass: f64,
    gamma: f64,
) -> Result<f64> {
    require_positive("mass", mass)?;
    require_positive("gamma", gamma)?;
    if positions.len() != lattice.vertex_count() {
        return Err(TheoryError::NoSolution(format!(
            "{} positions for the lattice's {} vertices",
            positions.len(),
            lattice.vertex_count()
        )));
    }
    let skip = lattice.clamped(skip_rings);
    Ok(mass
        * gamma
        * positions[skip..]
            .iter()
            .map(|r| r[0] * r[0] + r[1] * r[1])
            .sum::<f64>())
}

/// The bead model's rotational friction of a rigid arc beside the continuum's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ArcFriction {
    /// Rings left out (clamped), from ring 0 up.
    pub clamp_rings: u32,
    /// Σ_beads m γ ρ_i²: the exact bead-model friction.
    pub xi_beads: f64,
    /// P m γ Σ_rings ρ_c(s_k)², every ring's beads put on its centre.
    pub xi_centerline: f64,
    /// ξ⊥ κ² L⁵/20, the paper's continuum (ρ = κ s²/2).
    pub xi_continuum: f64,
    /// kT/ξ_beads, rad²/τ.
    pub d_beads: f64,
    /// kT/ξ_centerline, rad²/τ.
    pub d_centerline: f64,
    /// kT/ξ_continuum = D_φ0, rad²/τ.
    pub d_continuum: f64,
}

/// Builds the arc of the symmetric lattice of P and N ([`arc_bead_positions`], d = 1) and
/// compares its exact bead friction, leaving out `clamp_rings` rings, with the continuum
/// ξ⊥κ²L⁵/20; D = kT/ξ for each.
pub fn arc_friction(params: &RotorParams, clamp_rings: u32) -> Result<ArcFriction> {
    params.validate()?;
    require_at_least("P", params.p, 3, "at least 3 (beads on a ring)")?;
    let lattice = Lattice::new(
        params.p as usize,
        params.sections as usize,
        Diagonals::Uniform,
    );
    let pos = arc_bead_positions(params.kappa, &lattice, 1.0)?;
    let rings = 2 * params.sections + 1;
    if clamp_rings >= rings {
        return Err(TheoryError::InvalidParameter {
            name: "clamp_rings",
            requirement: "fewer than the 2N + 1 rings",
            value: f64::from(clamp_rings),
        });
    }
    let mg = params.mass * params.gamma;
    let xi_beads = bead_rotor_friction(
        &pos,
        &lattice,
        clamp_rings as usize,
        params.mass,
        params.gamma,
    )?;
    let xi_centerline = (clamp_rings..rings)
        .map(|k| {
            let s = f64::from(k);
            let rho = if params.kappa == 0.0 {
                0.0
            } else {
                (1.0 - (params.kappa * s).cos()) / params.kappa
            };
            f64::from(params.p) * mg * rho * rho
        })
        .sum::<f64>();
    let rotor = rotor_diffusion(params)?;
    let kt = params.temperature;
    Ok(ArcFriction {
        clamp_rings,
        xi_beads,
        xi_centerline,
        xi_continuum: rotor.xi_phi0,
        d_beads: kt / xi_beads,
        d_centerline: kt / xi_centerline,
        d_continuum: rotor.d_phi0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> RotorParams {
        RotorParams {
            kappa: 0.01,
            sections: 20,
            temperature: 3.0,
            barrier: 0.0,
            p: 13,
            gamma: 1.0,
            mass: 1.0,
        }
    }

    #[test]
    fn free_rotor_is_kt_over_the_continuum_friction() {
        let r = rotor_diffusion(&params()).unwrap();
        // ξ = 13 · 0.01² · 40⁵ / 20 = 6656 by hand.
        assert!((r.xi_phi0 - 6656.0).abs() < 1e-9);
        assert!((r.d_phi0 - 3.0 / 6656.0).abs() < 1e-15);
        assert_eq!((r.d_phi, r.i0), (r.d_phi0, 1.0));
        // N^(−5) and κ^(−2) scaling.
        let r2 = rotor_diffusion(&RotorParams {
            sections: 40,
            kappa: 0.02,
            ..params()
        })
        .unwrap();
        assert!((r2.d_phi0 * 32.0 * 4.0 / r.d_phi0 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn barrier_factor_is_the_lifson_jackson_average() {
        // D/D0 = 1/(⟨e^{V/kT}⟩⟨e^{−V/kT}⟩) over one period of V = (ΔE/2) cos(Pφ), by the
        // trapezoid rule (exact to rounding for this periodic integrand): independent of I0.
        for (de, t) in [(12.5, 3.0), (12.5, 10.0), (1.0, 1.0), (40.0, 2.0)] {
            let r = rotor_diffusion(&RotorParams {
                barrier: de,
                temperature: t,
                ..params()
            })
            .unwrap();
            let n = 400;
            let period = 2.0 * PI / 13.0;
            let (mut plus, mut minus) = (0.0, 0.0);
            for i in 0..n {
                let v = 0.5 * de * (13.0 * period * i as f64 / n as f64).cos();
                plus += (v / t).exp() / n as f64;
                minus += (-v / t).exp() / n as f64;
            }
            let want = r.d_phi0 / (plus * minus);
            assert!((r.d_phi - want).abs() < 1e-12 * want, "ΔE = {de}, T = {t}");
            assert!((r.d_tilde - r.d_phi / t * r.i0 * r.i0).abs() < 1e-12 * r.d_tilde);
            let s = scaled_mobility(r.d_phi, de, t).unwrap();
            assert!((s - r.d_phi0 / t).abs() < 1e-12 * s);
        }
        // A huge barrier underflows to 0 rather than NaN.
        let r = rotor_diffusion(&RotorParams {
            barrier: 1e5,
            temperature: 1.0,
            ..params()
        })
        .unwrap();
        assert_eq!(r.d_phi, 0.0);
    }

    #[test]
    fn arc_geometry_is_right() {
        let kappa = 0.05;
        let lattice = Lattice::new(13, 5, Diagonals::Zigzag);
        let pos = arc_bead_positions(kappa, &lattice, 1.0).unwrap();
        assert_eq!(pos.len(), 11 * 13);
        let r = 1.0 / (2.0 * (PI / 13.0).sin());
        for k in 0..11 {
            let ring: Vec<[f64; 3]> = lattice.ring(k).iter().map(|&v| pos[v as usize]).collect();
            // Chords of length d, centroid on the arc.
            for j in 0..13 {
                let (a, b) = (ring[j], ring[(j + 1) % 13]);
                let chord =
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                assert!((chord - 1.0).abs() < 1e-12);
            }
            let s = k as f64;
            let c: Vec<f64> = (0..3)
                .map(|i| ring.iter().map(|p| p[i]).sum::<f64>() / 13.0)
                .collect();
            assert!((c[0] - (1.0 - (kappa * s).cos()) / kappa).abs() < 1e-12);
            assert!((c[2] - (kappa * s).sin() / kappa).abs() < 1e-12 && c[1].abs() < 1e-12);
            // Every bead at distance R from the centre, in the plane normal to the tangent.
            let t = [(kappa * s).sin(), 0.0, (kappa * s).cos()];
            for p in &ring {
                let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
                assert!(((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() - r).abs() < 1e-12);
                assert!((d[0] * t[0] + d[2] * t[2]).abs() < 1e-12);
            }
        }
        // Straight tube: the reference cylinder.
        let short = Lattice::new(13, 1, Diagonals::Zigzag);
        let straight = arc_bead_positions(0.0, &short, 1.0).unwrap();
        let th = 2.0 * PI * 3.0 / 13.0;
        let b = straight[short.vertex(2, 3)];
        assert!(
            (b[0] - r * th.cos()).abs() < 1e-12
                && (b[1] - r * th.sin()).abs() < 1e-12
                && b[2] == 2.0
        );
        assert_eq!(straight, short.reference);
        // An S-start lattice: straight, its reference; bent, every vertex at distance R
        // from the arc at its own height.
        let helical = Lattice::with_start(13, 2, 3, Diagonals::Zigzag);
        assert_eq!(
            arc_bead_positions(0.0, &helical, 1.0).unwrap(),
            helical.reference
        );
        let bent = arc_bead_positions(kappa, &helical, 1.0).unwrap();
        assert_eq!(bent.len(), 5 * 13 + 3);
        for (p, q) in bent.iter().zip(&helical.reference) {
            let s = q[2];
            let c = [
                (1.0 - (kappa * s).cos()) / kappa,
                0.0,
                (kappa * s).sin() / kappa,
            ];
            let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
            assert!(((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() - r).abs() < 1e-12);
        }
    }

    #[test]
    fn bead_friction_matches_ring_sums_and_the_continuum() {
        let n = 20u32;
        let kappa = 1e-4;
        let p = RotorParams {
            kappa,
            sections: n,
            ..params()
        };
        let f = arc_friction(&p, 0).unwrap();
        // Centre line, small κ: P m γ (κ²/4) Σ_{k=0}^{M} k⁴ with Faulhaber's
        // Σ k⁴ = M(M+1)(2M+1)(3M²+3M−1)/30, M = 2N.
        let m = f64::from(2 * n);
        let s4 = m * (m + 1.0) * (2.0 * m + 1.0) * (3.0 * m * m + 3.0 * m - 1.0) / 30.0;
        let want = 13.0 * kappa * kappa / 4.0 * s4;
        assert!(
            (f.xi_centerline / want - 1.0).abs() < 1e-5,
            "{} vs {want}",
            f.xi_centerline
        );
        // The continuum is the integral of the same sum: ratio 5 S4(M)/M⁵ → 1 + 5/(2M).
        assert!((f.xi_centerline / f.xi_continuum - 5.0 * s4 / m.powi(5)).abs() < 1e-5);
        // Beads: each ring adds P (R²/2)(1 + cos² κs) to the centre's P ρ_c².
        let r2 = (1.0 / (2.0 * (PI / 13.0).sin())).powi(2);
        for clamp in [0u32, 2] {
            let f = arc_friction(&RotorParams { kappa: 0.03, ..p }, clamp).unwrap();
            let spread: f64 = (clamp..=2 * n)
                .map(|k| 13.0 * r2 / 2.0 * (1.0 + (0.03 * f64::from(k)).cos().powi(2)))
                .sum();
            assert!(
                (f.xi_beads - f.xi_centerline - spread).abs() < 1e-9 * f.xi_beads,
                "clamp {clamp}"
            );
            assert!((f.d_beads * f.xi_beads - 3.0).abs() < 1e-12);
        }
        // Clamped rings are left out.
        let lattice = Lattice::new(13, n as usize, Diagonals::Zigzag);
        let pos = arc_bead_positions(0.03, &lattice, 1.0).unwrap();
        let all = bead_rotor_friction(&pos, &lattice, 0, 1.0, 1.0).unwrap();
        let first_two: f64 = (0..2)
            .flat_map(|k| lattice.ring(k))
            .map(|&v| pos[v as usize])
            .map(|r| r[0] * r[0] + r[1] * r[1])
            .sum();
        let clamped = bead_rotor_friction(&pos, &lattice, 2, 1.0, 1.0).unwrap();
        assert!((all - clamped - first_two).abs() < 1e-9 * all);
    }

    #[test]
    fn invalid_inputs_are_errors() {
        assert!(rotor_diffusion(&RotorParams {
            kappa: 0.0,
            ..params()
        })
        .is_err());
        assert!(rotor_diffusion(&RotorParams {
            sections: 0,
            ..params()
        })
        .is_err());
        assert!(rotor_diffusion(&RotorParams {
            temperature: -1.0,
            ..params()
        })
        .is_err());
        assert!(rotor_diffusion(&RotorParams {
            barrier: -1.0,
            ..params()
        })
        .is_err());
        assert!(rotor_diffusion(&RotorParams {
            gamma: 0.0,
            ..params()
        })
        .is_err());
        assert!(arc_friction(&RotorParams { p: 2, ..params() }, 0).is_err());
        let lattice = Lattice::new(13, 1, Diagonals::Zigzag);
        assert!(arc_bead_positions(-0.1, &lattice, 1.0).is_err());
        assert!(bead_rotor_friction(&[[0.0; 3]; 5], &lattice, 0, 1.0, 1.0).is_err());
        assert!(arc_friction(&params(), 41).is_err());
    }
}
