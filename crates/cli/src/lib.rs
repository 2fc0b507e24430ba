//! The `polytube` program as a library: configuration, run directories, trajectories,
//! plots and the subcommands, so that tests and other programs can drive them.
//!
//! Layers: [`config`], [`presets`] and [`xyz`] read and write what users see; [`fsio`]
//! writes files crash-safely; [`rundir`] is the run loop and its outputs; [`commands`]
//! holds one module per subcommand. The physics is in `polytube-core` and
//! `polytube-analysis`.

pub mod analysis;
pub mod commands;
pub mod config;
pub mod error;
pub mod fsio;
pub mod plot;
pub mod presets;
pub mod render;
pub mod reproduce;
pub mod rundir;
pub mod sweep;
pub mod util;
pub mod vtk;
pub mod xyz;
