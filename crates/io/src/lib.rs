//! What polytube reads and writes, apart from the physics: the versioned TOML
//! configuration and the presets of the paper's experiments ([`config`], [`presets`]), the
//! frame formats ([`xyz`], [`vtk`]), the files of a run directory ([`run_files`]), the
//! checkpoint container of every snapshot ([`checkpoint`]), the one frame a tool reads
//! with its model ([`frames`]), crash-safe writes ([`fsio`]), CSV tables ([`table`]) and
//! the error classes that tell bad input from failures ([`error`]).
//!
//! Nothing here runs a simulation: `polytube-runs` does, over these formats.

pub mod checkpoint;
pub mod config;
pub mod error;
pub mod frames;
pub mod fsio;
pub mod presets;
pub mod run_files;
pub mod table;
pub mod util;
pub mod vtk;
pub mod xyz;
