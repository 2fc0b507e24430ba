//! polytube-analysis: observables of polymorphic tube trajectories ([`observables`]) and
//! the paper's phenomenological theory ([`theory`]). Pure functions on numbers: no files,
//! no printing. The ideas the model itself defines come from `polytube-core` and are not
//! written again here: the hinge's law and its curved minimum (`energy::laws::Hinge`), the
//! rule that a hinge is curved and a ring's state (`ground_state`), the seeding of
//! streams. The `testing` feature adds the module `testing`: the exact answers the
//! estimators' tests compare with.

pub mod observables;
#[cfg(any(test, feature = "testing"))]
pub mod testing;
pub mod theory;
