//! polytube-core: the polymorphic tube model of Kahraman, Mohrbach, Müller and Kulić,
//! "Confotronic Dynamics of Tubular Lattices".
//!
//! Layers, bottom up: [`params`] (the numbers), [`lattice`] (topology and reference
//! geometry, built once), [`energy`] (every energy term and its exact forces in one
//! pass). Nothing here reads files or prints.

pub mod energy;
pub mod lattice;
pub mod params;
pub mod vec3;

pub use energy::{EnergyTerms, ForceField, Term};
pub use lattice::Lattice;
pub use params::{Diagonals, DynamicsParams, IntegratorKind, ModelParams, ParamError};
