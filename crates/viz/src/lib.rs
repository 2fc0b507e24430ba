//! Pictures of polytube: figures with an embedded font ([`plot`]), 3D renders and
//! movies of the lattice ([`render`]); the figures of an analysis ([`analysis_plots`]) and
//! of an umbrella join over the whole turn ([`umbrella_plots`]).
//!
//! A library user who needs no pictures depends on `polytube-runs` alone and never
//! builds plotters.

pub mod analysis_plots;
pub mod pictures;
pub mod plot;
pub mod render;
pub mod umbrella_plots;
