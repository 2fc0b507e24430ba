//! The `[model]` tables of the CLI's presets, for `Model.preset`.
//!
//! A copy of the model half of `crates/cli/src/presets.rs` (which builds full run
//! configurations and lives in the CLI): every preset is [`ModelParams::default`] with N,
//! μs, μb1 and μc set. `python/tests/test_cli.py` checks this table against
//! `polytube presets --show NAME` for every name the binary lists, so the two cannot drift
//! apart unnoticed; once the presets move into a library crate, this module goes and
//! `Model.preset` (with the preset's dynamics) reads that crate's table instead.

use crate::convert::bad;
use polytube_core::params::ModelParams;
use pyo3::PyResult;

/// (name, N, μs, μb1, μc), the CLI's default preset first.
const TABLE: [(&str, usize, f64, f64, f64); 6] = [
    ("wobble", 20, 4.0e4, 0.0, 50.0),
    ("ring", 1, 4.0e4, 0.0, 0.0),
    ("zigzag-repulsive", 20, 4.0e4, 300.0, 0.0),
    ("coop-helix-300", 40, 4.0e4, 300.0, 50.0),
    ("coop-helix-200", 40, 4.0e4, 200.0, 50.0),
    ("coop-arc-0", 40, 4.0e4, 0.0, 50.0),
];

/// The preset names, the CLI's default (`wobble`) first.
pub fn names() -> Vec<&'static str> {
    TABLE.iter().map(|t| t.0).collect()
}

/// The model parameters of preset `name`; an error lists the known names.
pub fn model(name: &str) -> PyResult<ModelParams> {
    let &(_, n, mu_s, mu_b1, mu_c) = TABLE.iter().find(|t| t.0 == name).ok_or_else(|| {
        bad(format!(
            "preset: unknown preset `{name}`; known presets: {}",
            names().join(", ")
        ))
    })?;
    Ok(ModelParams {
        n,
        mu_s,
        mu_b1,
        mu_c,
        ..ModelParams::default()
    })
}
