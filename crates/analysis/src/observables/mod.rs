//! Observables of polymorphic tube frames and time series (SPEC §7).
//!
//! Everything here is a pure function of positions, hinge sines or scalar time series,
//! or a small accumulator that is fed one frame (or one sample) at a time, so that a
//! trajectory never has to be held in memory. The submodules follow the order of SPEC §7:
//!
//! - [`geometry`]: centerline, end point, azimuth and its unwrapping, co-moving frame,
//!   arc curvature, √⟨y²(s)⟩ of the out-of-plane deflection;
//! - [`diffusion`]: mean-square angular displacement and D_φ;
//! - [`barrier`]: the periodic potential V(φ) from the histogram of φ mod 2π/P, ΔE, the
//!   transition-state selector;
//! - [`conformation`]: hinge states, confoplexes, the confostack's twist, zigzag order and
//!   orientation correlation (paper Sec. III A);
//! - [`stats`]: the statistics every estimator shares (means, blocks, jackknife,
//!   least squares).
//!
//! Conventions (SPEC §2): a frame is a slice of (2N+1)·P positions, vertex (k, j) at index
//! `k·P + j`; hinge sines come as `s2[n·P + j]`. Angles are in radians, lengths in d.
//!
//! To add an observable: put it in the submodule of its SPEC §7 item (or a new one listed
//! here), reuse [`stats`] for its error bar, return a `Serialize` result struct, report bad
//! input through [`ObservablesError`] (never panic on data), and test it on synthetic data
//! whose answer is known, with a tolerance taken from the estimator's own error.

pub mod barrier;
pub mod conformation;
pub mod diffusion;
pub mod geometry;
pub mod stats;

#[cfg(test)]
mod test_support;

pub use barrier::{
    barrier_from_series, BarrierAccumulator, BarrierEstimate, BarrierOptions, TRANSITION_HALF_WIDTH,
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
    CurvatureSummary, DeflectionAccumulator, DeflectionProfile, EndPoint, LatticeShape,
    PhaseUnwrapper,
};

/// Errors of the observables: bad shapes, too little data, invalid parameters.
///
/// No function of this module panics on data; every such case lands here.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObservablesError {
    /// The lattice dimensions are out of range (SPEC §2: P ≥ 5, N ≥ 1).
    #[error("invalid lattice: P = {p}, N = {n_sections} (need P >= 5 and N >= 1)")]
    InvalidLattice {
        /// Number of protofilaments given.
        p: usize,
        /// Number of sections given.
        n_sections: usize,
    },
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
