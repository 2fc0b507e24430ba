//! polytube-analysis: observables of polymorphic tube trajectories and the paper's
//! phenomenological theory ([`theory`]).

pub mod theory;
