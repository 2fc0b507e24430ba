//! polytube-core: the polymorphic tube model of Kahraman, Mohrbach, Müller and Kulić,
//! "Confotronic Dynamics of Tubular Lattices".
//!
//! Layers, bottom up: [`params`] (the numbers), [`lattice`] (topology and reference
//! geometry, built once), [`energy`] (every energy term and its exact forces in one
//! pass), [`dynamics`] (Langevin integrators and the run state), [`minimize`] and
//! [`ground_state`] (zero temperature). Nothing here reads files or prints.

pub mod params;

pub use params::{Diagonals, DynamicsParams, IntegratorKind, ModelParams, ParamError};
