//! polytube-core: the polymorphic tube model of Kahraman, Mohrbach, Müller and Kulić,
//! "Confotronic Dynamics of Tubular Lattices".
//!
//! Layers, bottom up: [`params`] (the numbers), [`lattice`] (topology and reference
//! geometry, built once), [`terms`] (the table of energy terms) and [`laws`] (their scalar
//! laws), [`energy`] (every energy term and its exact forces in one
//! pass; the fast kernel is generic over [`lanes`], so one source serves a replica and
//! SIMD lanes of replicas, and [`mod@reference`] keeps the straightforward version it is
//! checked against), [`dynamics`] (Langevin integrators and the run state of one
//! replica), [`noise`] (the streams and normal numbers, for one replica and for lanes),
//! [`ensemble`] (several replicas in SIMD lanes, each bit-identical to its
//! [`Simulation`], on the widest instruction set the CPU has), [`mixed`] (the kernel in
//! single precision, an option of the dynamics), [`minimize`] and
//! [`ground_state`] (zero temperature), [`thermo`] (temperature estimators), [`flops`]
//! (the step's arithmetic, counted), [`observe`]
//! (the run loop, and the hook through which anything watches a run), [`seeding`]
//! (SplitMix64, from which every seed is derived), [`bias`] (the umbrella restraint on
//! the free end's azimuth φ, applied by [`Simulation`] and by each [`Ensemble`] lane). Nothing here
//! reads files or prints.

mod bend;
pub mod bias;
pub mod checkpoint;
pub mod dynamics;
pub mod energy;
pub mod ensemble;
pub mod error;
pub mod flops;
pub mod ground_state;
mod integrate;
mod kernel;
pub mod lanes;
pub mod lattice;
pub mod laws;
pub mod minimize;
pub mod mixed;
pub mod noise;
pub mod observe;
pub mod params;
pub mod reference;
pub mod seeding;
pub mod terms;
pub mod thermo;
pub mod vec3;

pub use bias::{BiasParams, Umbrella};
pub use dynamics::{Checkpoint, DynamicsError, Simulation};
pub use energy::{EnergyTerms, ForceField, Term, TermInfo, TERMS};
pub use ensemble::{Ensemble, Simd};
pub use lattice::Lattice;
pub use observe::{Flow, Frame, Observer, RunEnd};
pub use params::{
    Diagonals, DynamicsParams, InitialShape, IntegratorKind, ModelParams, ParamError, Precision,
};
