//! Observables of polymorphic tube frames and time series (docs/model.md, *Observables*).
//!
//! Everything here is a pure function of positions, hinge sines or scalar time series,
//! or a small accumulator that is fed one frame (or one sample) at a time, so that a
//! trajectory never has to be held in memory. The submodules follow docs/model.md's list:
//!
//! - [`geometry`]: centerline, end point, azimuth and its unwrapping, co-moving frame,
//!   arc curvature, √⟨y²(s)⟩ of the out-of-plane deflection;
//! - [`diffusion`]: mean-square angular displacement and D_φ;
//! - [`barrier`]: the periodic potential V(φ) from the histogram of φ mod 2π/P (or over
//!   the whole turn, with its P wells and saddles), ΔE, the transition-state selector;
//! - [`conformation`]: hinge states, confoplexes, the confostack's twist, zigzag order and
//!   orientation correlation (paper Sec. III A);
//! - [`kinks`]: confostack-kinks counted on the lattice, their density P₁ and positions
//!   (paper Sec. IV A 4, IV B 2);
//! - [`wham`]: V(φ) from umbrella windows joined by WHAM, with a block bootstrap;
//! - [`stats`]: the statistics every estimator shares (means, blocks, jackknife,
//!   least squares) and [`stats::Measured`], the one value with its standard error.
//!
//! Conventions (docs/model.md): a frame is a slice of a lattice's vertex positions, in
//! vertex order ([`polytube_core::Lattice::vertex_count`] of them); hinge sines `s2` are
//! one per hinge, by hinge index, as the force field gives them. Which vertices form
//! vertex ring k and which hinges form hinge ring n is the lattice's to say
//! ([`Lattice::ring`](polytube_core::Lattice::ring),
//! [`Lattice::hinge_ring`](polytube_core::Lattice::hinge_ring)): every observable that
//! needs it takes the [`polytube_core::Lattice`]. Angles are in radians, lengths in d.
//!
//! # Example: one pass over a trajectory, then the time-series estimates
//!
//! ```
//! use polytube_analysis::observables::*;
//! use polytube_core::{Lattice, ModelParams};
//!
//! # fn main() -> Result<()> {
//! let lattice = Lattice::of_model(&ModelParams { n: 4, ..ModelParams::default() });
//! let mut unwrap = PhaseUnwrapper::new();
//! let mut phi = Vec::new(); // one f64 per frame: cheap to keep
//! let mut curvature = CurvatureAccumulator::new(&lattice, 100)?;
//! let mut deflection = DeflectionAccumulator::new(&lattice, 100)?;
//! let mut stack = ConfostackAccumulator::new(&lattice, 100)?;
//! # let frames: Vec<(Vec<[f64; 3]>, Vec<f64>)> = (0..3000)
//! #     .map(|t| {
//! #         let a = 0.01 * t as f64;
//! #         let mut frame = lattice.reference.clone();
//! #         for (k, ring) in lattice.rings_iter().enumerate() {
//! #             for &v in ring {
//! #                 let x = 0.01 * (k * k) as f64;
//! #                 let r = &mut frame[v as usize];
//! #                 r[0] += x * a.cos();
//! #                 r[1] += x * a.sin();
//! #             }
//! #         }
//! #         let mut s2 = vec![0.0; lattice.hinge_count()];
//! #         s2[lattice.hinge_ring(t % 4)[t % 13] as usize] = -0.6;
//! #         (frame, s2)
//! #     })
//! #     .collect();
//! for (frame, s2) in &frames {
//!     // frame: &[[f64; 3]], the lattice's vertices; s2: its hinge sines.
//!     let c = centerline(frame, &lattice)?;
//!     phi.push(unwrap.push(end_point(&c)?.phi));
//!     curvature.push(&c)?;
//!     deflection.push(&c)?;
//!     stack.push(&classify_rings(s2, &lattice, -0.589)?)?;
//! }
//! let kappa = curvature.summary()?; // mean κ ± block SE
//! let diffusion = angular_diffusion(&[&phi[..]], &DiffusionOptions { dt: 0.1, ..Default::default() })?;
//! let mobility = diffusion.mobility(3.0)?; // D_φ/kT ± SE
//! let barrier = barrier_from_series(&[&phi[..]], BarrierOptions::new(13, 3.0))?;
//! // A second pass (or a stored index list) selects the transition states:
//! let transitions = barrier.transition_indices(&phi, TRANSITION_HALF_WIDTH);
//! let states = stack.summary()?;
//! # let _ = (kappa, mobility, transitions, states, deflection.profile()?);
//! # Ok(())
//! # }
//! ```
//!
//! To add an observable: put it in the submodule of its kind (or a new one listed
//! here), reuse [`stats`] for its error bar and give the estimate as a
//! [`stats::Measured`], return a `Serialize` result struct, report bad input through
//! [`ObservablesError`] (never panic on data), and test it on synthetic data whose answer
//! is known, with a tolerance taken from the estimator's own error.

pub mod barrier;
pub mod conformation;
pub mod diffusion;
pub mod geometry;
pub mod kinks;
pub mod stats;
pub mod wham;

#[cfg(test)]
mod test_support;

pub use barrier::{
    barrier_from_series, BarrierAccumulator, BarrierEstimate, BarrierOptions, Well,
    TRANSITION_HALF_WIDTH,
};
pub use conformation::{
    classify_hinge, classify_rings, twist, zigzag_order, ConfoplexKind, ConfostackAccumulator,
    ConfostackSummary, CorrelationPoint, Handedness, HingeState, RingState, Twist,
};
pub use diffusion::{
    angular_diffusion, log_lag_grid, msd_at_lags, DiffusionEstimate, DiffusionOptions, MsdPoint,
};
pub use geometry::{
    arc_curvature, centerline, comoving, end_point, unwrap_phase, ArcFit, CurvatureAccumulator,
    CurvatureSummary, DeflectionAccumulator, DeflectionProfile, EndPoint, PhaseUnwrapper,
};
pub use kinks::{
    check_threshold, confostack_kinks, weighted_orientations, FrameKinks, Kink, KinkAccumulator,
    KinkOrientation, KinkSummary, KINK_THRESHOLD,
};

/// Errors of the observables: wrong lengths, too little data, invalid parameters.
///
/// No function of this module panics on data; every such case lands here.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObservablesError {
    /// A slice has the wrong length for the lattice.
    #[error("{what} has {got} entries, expected {expected}")]
    WrongLength {
        /// Which input.
        what: &'static str,
        /// Length required by the lattice.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// Not enough samples, frames, blocks or points for the estimate.
    #[error("too few {what}: need at least {needed}, got {got}")]
    TooFew {
        /// What is counted.
        what: &'static str,
        /// Minimum number required.
        needed: usize,
        /// Number available.
        got: usize,
    },
    /// A parameter is out of its valid range.
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A NaN or infinite value was found in the input.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// A histogram bin of φ mod 2π/P is empty, so V(φ) is infinite there.
    #[error("histogram bin {bin} of {bins} is empty: use fewer bins or more samples")]
    EmptyBin {
        /// Index of the first empty bin.
        bin: usize,
        /// Number of bins.
        bins: usize,
    },
    /// The estimate is undefined for these data (e.g. a correlation that is never positive).
    #[error("undefined estimate: {0}")]
    Undefined(String),
}

/// Result alias of this module.
pub type Result<T> = std::result::Result<T, ObservablesError>;
