//! Runs of polytube: a run directory filled by the run loop ([`rundir`]), starting,
//! resuming and completing runs ([`launch`]) through the one scheduler of replicas
//! ([`schedule`]), parameter sweeps ([`sweep`]), umbrella sampling along φ ([`umbrella`]),
//! the analysis of run directories ([`analysis`]), the VTK export of trajectories
//! ([`export_vtk`]), the zero-temperature tools' results ([`statics`]) and how all of them
//! report progress ([`progress`]).
//!
//! The physics is in `polytube-core` and `polytube-analysis`; the file formats in
//! `polytube-io`; nothing here draws (that is `polytube-viz`) or parses arguments.

pub mod analysis;
pub mod export_vtk;
pub mod launch;
pub mod progress;
pub mod rundir;
pub mod schedule;
pub mod statics;
pub mod sweep;
pub mod umbrella;
