//! Pictures of polytube: figures with an embedded font ([`plot`]), 3D renders and
//! movies of the lattice ([`render`]).
//!
//! A library user who needs no pictures depends on `polytube-runs` alone and never
//! builds plotters.

pub mod analysis_plots;
pub mod pictures;
pub mod plot;
pub mod render;
