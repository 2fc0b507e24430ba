//! polytube-analysis: observables of polymorphic tube trajectories ([`observables`]) and
//! the paper's phenomenological theory ([`theory`]). Pure functions on numbers: no files,
//! no printing.

pub mod observables;
pub mod theory;
