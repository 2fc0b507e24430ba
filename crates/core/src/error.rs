//! The errors of a run ([`DynamicsError`]), shared by the dynamics, the ensembles, the
//! checkpoints and the run loop.

use crate::bias::BiasError;
use crate::params::ParamError;

/// Errors of a run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// A parameter out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The initial positions do not fit the lattice.
    #[error("initial positions: expected {expected} vertices, got {got}")]
    Shape {
        /// Vertices the lattice has.
        expected: usize,
        /// Vertices given.
        got: usize,
    },
    /// The run blew up (non-finite energy, or an edge stretched past twice its rest length).
    #[error("the run blew up at step {step}: {reason}")]
    BlowUp {
        /// The step at which it was detected.
        step: u64,
        /// What was seen.
        reason: String,
    },
    /// A checkpoint whose fields do not make a state of its model (see
    /// [`Checkpoint::validate`](crate::Checkpoint::validate)).
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// The bias on φ cannot be evaluated (the end point on the axis).
    #[error("step {step}: {source}")]
    Bias {
        /// The step at which it happened.
        step: u64,
        /// Why.
        source: BiasError,
    },
    /// A checkpoint of another format version.
    #[error("checkpoint format {found}: this build reads format {expected}")]
    Format {
        /// The format found.
        found: u32,
        /// The format this build reads.
        expected: u32,
    },
}
