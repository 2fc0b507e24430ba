//! A bias on the azimuth φ of the free end: the umbrella restraint of umbrella sampling.
//!
//! The collective variable is the azimuth of the end point of the centerline,
//!
//! ```text
//! (X, Y, Z) = c_2N = (1/P) Σ_j r(2N, j),   φ = atan2(Y, X),   ρ = √(X² + Y²),
//! ```
//!
//! the mean of the P vertices of the last vertex ring, in the lab frame (origin at c_0 of
//! the reference, Z along the reference axis), computed with the same operations as the
//! time series' `X`, `Y` and `phi` columns, so that the φ the bias acts on is the φ the
//! run records (up to the time series' unwrapping by multiples of 2π).
//!
//! The umbrella restraint is the harmonic
//!
//! ```text
//! E_bias = ½ k (Δ)²,   Δ = wrap(φ − φ₀) ∈ (−π, π],
//! ```
//!
//! with k in kB·T0/rad² and φ₀ in rad; it is periodic in 2π. Its forces act on the P end
//! vertices only: with dφ/dX = −Y/ρ², dφ/dY = X/ρ² and ∂X/∂r(2N, j) = (1/P, 0, 0),
//!
//! ```text
//! F_j = −k Δ ∂φ/∂r_j = (k Δ Y, −k Δ X, 0) / (P ρ²).
//! ```
//!
//! φ is undefined on the axis: when ρ < [`RHO_MIN`] the bias is an error
//! ([`BiasError::OnAxis`]), never a NaN. The energy is continuous everywhere; the force
//! jumps where Δ wraps (φ opposite φ₀), as the minimum-image restraint's force must.
//!
//! The bias is not part of the lattice's [`crate::EnergyTerms`] (whose `total` stays the
//! unbiased lattice energy, bit for bit): a [`crate::Simulation`] and each lane of an
//! [`crate::Ensemble`] keep it beside, as their `bias_energy`.

use crate::lattice::Lattice;
use crate::params::ParamError;
use crate::vec3::V3;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// The smallest distance ρ (in d) of the end point from the axis at which φ, and so the
/// bias, is defined.
pub const RHO_MIN: f64 = 1e-9;

/// The kind of a bias.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum BiasKind {
    /// The harmonic restraint ½ k (wrap(φ − φ₀))².
    #[default]
    Umbrella,
    /// No bias (the same as leaving the `[bias]` table out).
    None,
}

impl BiasKind {
    /// Its name in a configuration file: `umbrella` or `none`.
    pub fn name(self) -> &'static str {
        match self {
            BiasKind::Umbrella => "umbrella",
            BiasKind::None => "none",
        }
    }
}

/// The `[bias]` table of a run configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BiasParams {
    /// The kind of bias; default `umbrella`.
    pub kind: BiasKind,
    /// The restraint's stiffness k, kB·T0/rad²; default 0; k ≥ 0 and finite.
    pub k: f64,
    /// The restraint's centre φ₀, rad; default 0; finite (any branch: only φ − φ₀ mod 2π
    /// enters).
    pub phi0: f64,
}

impl Default for BiasParams {
    fn default() -> Self {
        BiasParams {
            kind: BiasKind::Umbrella,
            k: 0.0,
            phi0: 0.0,
        }
    }
}

impl BiasParams {
    /// An umbrella restraint of stiffness `k` (kB·T0/rad²) about `phi0` (rad).
    pub fn umbrella(k: f64, phi0: f64) -> BiasParams {
        BiasParams {
            kind: BiasKind::Umbrella,
            k,
            phi0,
        }
    }

    /// Checks the ranges: k ≥ 0 and finite, φ₀ finite; the keys are named `bias.k`,
    /// `bias.phi0`.
    pub fn validate(&self) -> Result<(), ParamError> {
        if !(self.k.is_finite() && self.k >= 0.0) {
            return Err(ParamError {
                key: "bias.k".into(),
                value: self.k.to_string(),
                expected: "a finite stiffness ≥ 0 (kB·T0/rad²)".into(),
            });
        }
        if !self.phi0.is_finite() {
            return Err(ParamError {
                key: "bias.phi0".into(),
                value: self.phi0.to_string(),
                expected: "a finite angle (rad)".into(),
            });
        }
        Ok(())
    }

    /// Whether this table turns a bias on (its kind is not `none`).
    pub fn is_on(&self) -> bool {
        self.kind != BiasKind::None
    }
}

/// Why the bias cannot be evaluated.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum BiasError {
    /// The end point is on the tube's axis, where φ is undefined.
    #[error(
        "the end point is on the axis (ρ = {rho:e} d < {RHO_MIN:e} d): its azimuth φ, and the bias on it, is undefined"
    )]
    OnAxis {
        /// The end point's distance from the axis, d.
        rho: f64,
    },
}

/// Wraps an angle into (−π, π] (rad).
pub fn wrap_pi(a: f64) -> f64 {
    let d = a.rem_euclid(TAU);
    if d > PI {
        d - TAU
    } else {
        d
    }
}

/// The end point c_2N of positions `x` whose last ring starts at `start` and has `p`
/// vertices: Σ r / p, summed in vertex order from 0 (the time series' arithmetic).
#[inline]
pub fn end_point(x: &[V3], start: usize, p: usize) -> V3 {
    let mut c = [0.0; 3];
    for v in &x[start..start + p] {
        for i in 0..3 {
            c[i] += v[i];
        }
    }
    c.map(|s| s / p as f64)
}

/// How far a biased run's start shape is bent towards φ₀: the end point is moved
/// `START_BEND`·(2N − k₀) d off the axis (k₀ = the last clamped ring), see
/// [`bend_towards`].
pub const START_BEND: f64 = 0.05;

/// Bends positions `x` of a lattice of `p` columns and `n` sections smoothly towards the
/// azimuth `phi` (rad), so that φ of the end point is defined: every vertex at reference
/// height z ≥ k₀ d (z = k d on ring k of the symmetric lattice, (k + j·S/P) d on the
/// S-start one) is shifted sideways by ρ_end ((z/d − k₀)/(2N − k₀))² along
/// (cos φ, sin φ, 0), with ρ_end = [`START_BEND`]·(2N − k₀) d and
/// k₀ = max(`clamp_rings`, 1) − 1; the vertices below stay. The start shape of a biased run (the initial shapes all keep the end ring on the
/// axis, where the bias is undefined).
pub fn bend_towards(x: &mut [V3], lattice: &Lattice, clamp_rings: usize, phi: f64) {
    let k0 = clamp_rings.max(1) - 1;
    let kmax = lattice.rings() - 1;
    if kmax <= k0 {
        return;
    }
    let span = (kmax - k0) as f64;
    let rho_end = START_BEND * span;
    let (c, s) = (phi.cos(), phi.sin());
    for (v, r) in x.iter_mut().zip(&lattice.reference) {
        // The reference height z = k + j·S/P (ring k itself for S = 0).
        let h = r[2] - k0 as f64;
        if h < 0.0 {
            continue;
        }
        let d = rho_end * (h / span).powi(2);
        v[0] += d * c;
        v[1] += d * s;
    }
}

/// The umbrella restraint on one lattice: ½ k (wrap(φ − φ₀))² of the end point's azimuth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Umbrella {
    /// Stiffness k, kB·T0/rad².
    pub k: f64,
    /// Centre φ₀, rad.
    pub phi0: f64,
    /// Vertices of the end ring, P.
    p: usize,
    /// Index of the first vertex of the end ring (its vertices follow it in order).
    start: usize,
}

/// The value of the collective variable and the bias at one configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BiasEval {
    /// The end point's azimuth φ = atan2(Y, X) ∈ (−π, π], rad.
    pub phi: f64,
    /// The end point's distance from the axis ρ, d.
    pub rho: f64,
    /// The bias energy ½ k Δ², kB·T0.
    pub energy: f64,
    /// The force on each of the P end vertices, kB·T0/d (the same on all).
    pub force: V3,
}

impl Umbrella {
    /// The restraint `params` on `lattice`: `Ok(None)` when the kind is `none`; an error
    /// when a value is out of range.
    pub fn new(params: &BiasParams, lattice: &Lattice) -> Result<Option<Umbrella>, ParamError> {
        params.validate()?;
        if !params.is_on() {
            return Ok(None);
        }
        let end = lattice.end_ring();
        debug_assert!(end.windows(2).all(|w| w[1] == w[0] + 1));
        Ok(Some(Umbrella {
            k: params.k,
            phi0: params.phi0,
            p: end.len(),
            start: end[0] as usize,
        }))
    }

    /// An optional `[bias]` table on `lattice` (`None` = off).
    pub fn from_config(
        params: Option<&BiasParams>,
        lattice: &Lattice,
    ) -> Result<Option<Umbrella>, ParamError> {
        match params {
            None => Ok(None),
            Some(b) => Umbrella::new(b, lattice),
        }
    }

    /// The same restraint about another centre φ₀ (rad).
    pub fn with_phi0(self, phi0: f64) -> Umbrella {
        Umbrella { phi0, ..self }
    }

    /// The restraint's parameters, for configuration files.
    pub fn params(&self) -> BiasParams {
        BiasParams::umbrella(self.k, self.phi0)
    }

    /// The indices of the P end vertices the bias acts on.
    pub fn vertices(&self) -> std::ops::Range<usize> {
        self.start..self.start + self.p
    }

    /// ½ k Δ² and its force from an end point (X, Y, ·).
    pub fn eval_end(&self, end: V3) -> Result<BiasEval, BiasError> {
        let (x, y) = (end[0], end[1]);
        let rho2 = x * x + y * y;
        let rho = rho2.sqrt();
        if rho.is_nan() || rho < RHO_MIN {
            return Err(BiasError::OnAxis { rho });
        }
        let phi = y.atan2(x);
        let d = wrap_pi(phi - self.phi0);
        let g = self.k * d / (self.p as f64 * rho2);
        Ok(BiasEval {
            phi,
            rho,
            energy: 0.5 * self.k * d * d,
            force: [g * y, -g * x, 0.0],
        })
    }

    /// The bias at positions `x` (all vertices of the lattice).
    pub fn eval(&self, x: &[V3]) -> Result<BiasEval, BiasError> {
        self.eval_end(end_point(x, self.start, self.p))
    }

    /// The bias energy at positions `x`, kB·T0.
    pub fn energy(&self, x: &[V3]) -> Result<f64, BiasError> {
        Ok(self.eval(x)?.energy)
    }

    /// Adds the bias forces at positions `x` to `forces` (on the end vertices) and returns
    /// the bias energy, kB·T0.
    pub fn apply(&self, x: &[V3], forces: &mut [V3]) -> Result<f64, BiasError> {
        let b = self.eval(x)?;
        for f in &mut forces[self.vertices()] {
            for c in 0..3 {
                f[c] += b.force[c];
            }
        }
        Ok(b.energy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_lands_in_the_half_open_interval() {
        assert_eq!(wrap_pi(PI), PI);
        assert_eq!(wrap_pi(-PI), PI);
        assert!((wrap_pi(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((wrap_pi(0.1 - 4.0 * TAU) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn validation_names_the_key() {
        let e = BiasParams::umbrella(-1.0, 0.0).validate().unwrap_err();
        assert_eq!(e.key, "bias.k");
        let e = BiasParams::umbrella(1.0, f64::NAN).validate().unwrap_err();
        assert_eq!(e.key, "bias.phi0");
        assert!(BiasParams::umbrella(f64::INFINITY, 0.0).validate().is_err());
        assert!(BiasParams::umbrella(0.0, 7.0).validate().is_ok());
    }

    #[test]
    fn on_the_axis_is_an_error() {
        let lat = Lattice::new(13, 2, crate::Diagonals::Crossed);
        let u = Umbrella::new(&BiasParams::umbrella(10.0, 0.3), &lat)
            .unwrap()
            .unwrap();
        // The reference cylinder's end point sits on the axis (to rounding).
        let e = u.energy(&lat.reference).unwrap_err();
        assert!(matches!(e, BiasError::OnAxis { .. }), "{e}");
        assert!(e.to_string().contains("undefined"));
        let none = BiasParams {
            kind: BiasKind::None,
            ..BiasParams::umbrella(1.0, 0.0)
        };
        assert_eq!(Umbrella::new(&none, &lat).unwrap(), None);
    }
}
