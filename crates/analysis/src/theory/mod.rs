//! The paper's phenomenological theory (Kahraman, Mohrbach, Müller, Kulić, "Confotronic
//! Dynamics of Tubular Lattices"; docs/theory.md), as plain functions of the model's numbers.
//!
//! Units are those of docs/model.md: lengths in d (= 1), energies in kB·T0 (kB = 1), masses in m,
//! time in τ; a temperature T is in units of T0, so kB·T = T.
//!
//! - [`three_circle`]: the three-circle model of one section (Sec. III B 1, Fig. 4):
//!   E(ΔR, ΔX) = μs (2πΔR)²/(2P) + (P/2π) ∮ (A sin⁴α + B sin³α + C sin²α) dϕ, with
//!   sin α = −2(ΔR − ΔX cos ϕ), minimised globally over ΔR, ΔX ≥ 0.
//! - [`kink`]: the confostack kink at the barrier (eq. (barrier), Appendix C):
//!   ΔE = ∫ (Cp/2 φ'² + W/2 (1 + cos Pφ)) ds, its two regimes and its profile.
//! - [`kink_density`]: P = 1 − (1 − P1)^N with P1 = e^(−ΔE/kT)/(1 + e^(−ΔE/kT)) (Sec. IV B 2).
//! - [`rotor`]: the rigid circular-arc rotor D_φ0 = (5/8) kT/(ξ⊥ κ² d⁵) N^(−5) and its
//!   barrier correction D_φ = D_φ0/I0(ΔE/2kT)² (Appendix B, eq. (diffusion)), beside the
//!   exact friction of the bead model.
//! - [`kink_deflection`]: the single short kink model √⟨y²(s)⟩ (Sec. IV B 2, eqs. (Comv)).
//! - [`hinge`]: the derived figures of the hinge double well A s⁴ + B s³ + C s².
//! - [`special`]: complete elliptic integrals K, E (AGM), Jacobi sn, cn, dn (descending
//!   Landen) and the modified Bessel function I0, written here since no one crate has all
//!   of them; [`poly`]: real roots of small polynomials.
//! - [`report`]: the models as `polytube theory …` and `polytube.theory` give them: the
//!   checks of the user's arguments, the JSON object and the readable report.
//!
//! To add a model: a new file with a `//!` header giving its formulas and the paper's
//! equation, functions returning `Result<_, TheoryError>` on invalid input, result
//! structs deriving `Debug, Clone, serde::Serialize`, and tests against values obtained
//! by an independent route (a limit, a table, another numerical method).

pub mod hinge;
pub mod kink;
pub mod kink_deflection;
pub mod kink_density;
pub mod poly;
pub mod report;
pub mod rotor;
pub mod special;
pub mod three_circle;

/// An invalid input to one of the theory functions, or a problem without a solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TheoryError {
    /// A parameter is outside its domain.
    #[error("{name} must be {requirement}, got {value}")]
    InvalidParameter {
        /// The parameter's name, as in the paper (e.g. "Cp", "mu_s").
        name: &'static str,
        /// What it must be (e.g. "positive and finite").
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// The inputs are valid numbers but the model has no such solution.
    #[error("{0}")]
    NoSolution(String),
}

/// Shorthand for results of this module.
pub type Result<T> = std::result::Result<T, TheoryError>;

pub(crate) fn require_positive(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(TheoryError::InvalidParameter {
            name,
            requirement: "positive and finite",
            value,
        })
    }
}

pub(crate) fn require_nonnegative(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(TheoryError::InvalidParameter {
            name,
            requirement: "non-negative and finite",
            value,
        })
    }
}

pub(crate) fn require_finite(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(TheoryError::InvalidParameter {
            name,
            requirement: "finite",
            value,
        })
    }
}

pub(crate) fn require_at_least(
    name: &'static str,
    value: u32,
    min: u32,
    requirement: &'static str,
) -> Result<()> {
    if value >= min {
        Ok(())
    } else {
        Err(TheoryError::InvalidParameter {
            name,
            requirement,
            value: f64::from(value),
        })
    }
}
