//! The run configuration: a versioned TOML file, resolved into one [`RunConfig`].
//!
//! A file has up to three tables, every key optional (docs/configuration.md gives the
//! defaults):
//!
//! ```toml
//! version = 1          # optional, default 1; any other value is refused
//! preset = "wobble"    # optional: start from a named preset (see `presets`)
//! [model]              # P, N, start, diagonals, mu_s, mu_s4, mu_b1, mu_b3, mu_b4, A, B, C,
//!                      # mu_c, mu_l
//! [dynamics]           # T, gamma, m, dt, integrator, seed, clamp_rings, steps
//! [output]             # trajectory_every, timeseries_every, checkpoint_every,
//!                      # checkpoint_seconds, progress
//! ```
//!
//! Resolution, each layer overriding the one before: the built-in defaults → the preset
//! (`--preset NAME` on the command line, else the file's `preset` key; with neither a file
//! nor a preset, the default preset [`presets::DEFAULT_PRESET`](crate::presets::DEFAULT_PRESET)) → the keys the file
//! sets → each `--set table.key=value`, in order. Only then is the whole validated, so
//! that `--set model.N=40 --set dynamics.clamp_rings=60` works in either order.
//!
//! Every error is one line naming where it comes from (`file:line:col`, `--set …`,
//! `--preset`), the key and what was expected. To add a key: add it to the parameter
//! struct (here for `[output]`, in `polytube_core::params` otherwise), to the key list
//! below ([`MODEL_KEYS`], …) and, if it is an enum, to [`choices`]; the tests check that
//! the lists and the structs agree.
//!
//! The modules: `keys` (the tables, their keys and what each value must be), `parse`
//! (TOML text and `--set` assignments into checked entries, errors located at
//! `file:line:col`) and `resolve` (the layers applied, validated and written back).

mod keys;
mod parse;
mod resolve;
#[cfg(test)]
mod tests;

pub use keys::choices;

use polytube_core::bias::BiasParams;
use polytube_core::params::{DynamicsParams, ModelParams};
use serde::{Deserialize, Serialize};

/// The only configuration format version this program reads and writes.
pub const CONFIG_VERSION: u32 = 1;

/// The keys of `[model]`, in the order of docs/configuration.md ([`ModelParams::keys`]).
pub static MODEL_KEYS: std::sync::LazyLock<Vec<&'static str>> =
    std::sync::LazyLock::new(|| ModelParams::keys().collect());

/// The keys of `[dynamics]`.
pub const DYNAMICS_KEYS: [&str; 10] = [
    "T",
    "gamma",
    "m",
    "dt",
    "integrator",
    "seed",
    "clamp_rings",
    "steps",
    "initial",
    "precision",
];

/// The keys of `[output]`.
pub const OUTPUT_KEYS: [&str; 5] = [
    "trajectory_every",
    "timeseries_every",
    "checkpoint_every",
    "checkpoint_seconds",
    "progress",
];

/// The keys of the optional `[bias]` table (`polytube_core::bias::BiasParams`).
pub const BIAS_KEYS: [&str; 3] = ["kind", "k", "phi0"];

/// The tables of a configuration file (besides the optional `[bias]`).
pub const TABLES: [&str; 3] = ["model", "dynamics", "output"];

/// TOML integers are signed 64-bit: an unsigned value above this cannot be written back.
const TOML_INT_MAX: u64 = i64::MAX as u64;

/// What a run writes, and how often: the `[output]` table.
///
/// Intervals count integration steps; an interval of 0 turns that output off. A checkpoint
/// is written whenever either of its two intervals (`checkpoint_every` steps or
/// `checkpoint_seconds` of wall-clock time) has passed since the last one, and always at
/// the end of a run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputParams {
    /// Steps between two frames of the trajectory file (extended XYZ). Unit: steps;
    /// default 1000; 0 = no trajectory (the final frame is still written).
    pub trajectory_every: u64,
    /// Steps between two rows of the time series (energies, temperature, end point).
    /// Unit: steps; default 100; 0 = no time series.
    pub timeseries_every: u64,
    /// Steps between two checkpoints. Unit: steps; default 0 (off: checkpoints then
    /// follow `checkpoint_seconds` alone).
    pub checkpoint_every: u64,
    /// Wall-clock time between two checkpoints. Unit: seconds; default 300; 0 = off.
    pub checkpoint_seconds: u64,
    /// Whether to show a progress bar on the terminal. Default true.
    pub progress: bool,
}

impl Default for OutputParams {
    fn default() -> Self {
        OutputParams {
            trajectory_every: 1000,
            timeseries_every: 100,
            checkpoint_every: 0,
            checkpoint_seconds: 300,
            progress: true,
        }
    }
}

/// A fully resolved run configuration: every value known, nothing left to a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// The configuration format version; always [`CONFIG_VERSION`] once loaded.
    pub version: u32,
    /// The lattice and its energy (`[model]`; docs/model.md).
    pub model: ModelParams,
    /// The Langevin dynamics (`[dynamics]`; docs/model.md, *Dynamics*).
    pub dynamics: DynamicsParams,
    /// Output intervals (`[output]`).
    pub output: OutputParams,
    /// The bias on the end's azimuth φ (`[bias]`, umbrella sampling); `None` (no table,
    /// or `kind = "none"`) = off, and then the table is not written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias: Option<BiasParams>,
}

impl Default for RunConfig {
    /// The built-in defaults (docs/configuration.md), with no preset applied.
    fn default() -> Self {
        RunConfig {
            version: CONFIG_VERSION,
            model: ModelParams::default(),
            dynamics: DynamicsParams::default(),
            output: OutputParams::default(),
            bias: None,
        }
    }
}

/// Why a configuration could not be read: every variant displays as one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config `{path}`: {reason}")]
    Read {
        /// The path as given.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// The text is not valid TOML, or has a shape no configuration has.
    #[error("{origin}: {message}")]
    Syntax {
        /// Where: `file:line:col`.
        origin: String,
        /// What is wrong, on one line.
        message: String,
    },
    /// A table (or top-level key) that no configuration has.
    #[error("{origin}: unknown {what} `{name}`; expected one of {expected}")]
    UnknownTable {
        /// Where: `file:line:col` or `--set …`.
        origin: String,
        /// "table" or "top-level key".
        what: String,
        /// The name found.
        name: String,
        /// The names allowed there.
        expected: String,
    },
    /// A key that its table does not have.
    #[error("{origin}: unknown key `{key}` in [{table}]; expected one of {expected}")]
    UnknownKey {
        /// Where: `file:line:col` or `--set …`.
        origin: String,
        /// The table the key was found in.
        table: String,
        /// The key found.
        key: String,
        /// The keys of that table.
        expected: String,
    },
    /// A known key with a value of the wrong type or out of range.
    #[error("{origin}: {key} = {value}: expected {expected}")]
    Invalid {
        /// Where: `file:line:col`, `--set …`, `preset `x``, or the file when the value
        /// came from a preset or a default.
        origin: String,
        /// The full key, `table.key` (or `version`).
        key: String,
        /// The value found, as TOML.
        value: String,
        /// What the value must be.
        expected: String,
    },
    /// A preset name that does not exist.
    #[error("{origin}: unknown preset `{name}`; known presets: {known}")]
    UnknownPreset {
        /// Where the name was given.
        origin: String,
        /// The name given.
        name: String,
        /// The names of every preset.
        known: String,
    },
    /// A `--set` argument that is not of the form `table.key=value`.
    #[error("--set {assignment}: expected table.key=value ({reason})")]
    BadAssignment {
        /// The argument as given.
        assignment: String,
        /// What is missing.
        reason: String,
    },
    /// A configuration that cannot be written as TOML (an integer above 2⁶³−1).
    #[error("cannot write the configuration as TOML: {0}")]
    Write(String),
}

/// Joins the non-empty lines of a message with "; " (TOML's errors span several lines).
pub fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// The most vertices a lattice may have, P·(2N+1): refused before anything is allocated.
pub const MAX_VERTICES: u64 = 2_000_000;

/// Memory a run needs per vertex, about (the state, the lattice's index tables, the force
/// scratch; measured: 10.6 MB for N = 160, 6.7 MB for N = 20, P = 13).
pub const BYTES_PER_VERTEX: u64 = 1_100;

/// The operating system's reason, without Rust's " (os error N)" suffix.
fn io_reason(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.find(" (os error") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}
