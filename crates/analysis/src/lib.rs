//! Observables of polymorphic tube trajectories and the paper's phenomenological theory.

pub mod observables;
