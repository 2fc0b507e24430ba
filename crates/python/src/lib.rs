//! polytube-python: the `polytube._polytube` extension module, Python bindings of
//! [`polytube_core`], `polytube-io`, `polytube-runs` and `polytube-analysis`, built with
//! pyo3 (abi3, CPython ≥ 3.9) and rust-numpy (and `polytube-viz` for the CLI's figures of
//! an analysis).
//!
//! The Python package `polytube` (`python/polytube/`) re-exports everything defined here:
//!
//! - [`model::Model`]: a validated `ModelParams` with its lattice and force field
//!   (energy by term, forces, hinge sines, the index maps of the lattice);
//! - [`simulation::Simulation`]: one replica's Langevin run (`core::Simulation`), stepped
//!   with the GIL released, interruptible by Ctrl-C, with callbacks and checkpoints;
//! - [`ensemble::Ensemble`]: replicas advanced together in SIMD lanes (`core::Ensemble`),
//!   replica r bit-identical to `Simulation(..., replica=r)`;
//! - [`reporters::RunReporter`]: a reporter of `Simulation.run` / `Ensemble.run` (the
//!   protocol in [`stepping`]) writing the CLI's run directory with polytube-runs' writer;
//! - [`config::Config`]: a run configuration resolved the CLI's way (`polytube-io`);
//! - run directories ([`runs`]): new and resumed runs through `polytube-runs`'s launcher,
//!   in a background thread that a Ctrl-C stops resumably, and the readers of their files;
//! - [`analysis`]: `polytube analyze`'s pipeline, its report and its figures' data;
//! - [`theory`]: the `polytube theory` models;
//! - [`tools`]: minimize, ground-state search, sweeps and umbrella sampling, by the
//!   library functions the CLI's subcommands call;
//! - the exceptions `PolytubeError` (a `ValueError`: bad input, with the core's one-line
//!   message) and `BlowUpError` (a `RuntimeError`: the run blew up).
//!
//! Nothing here reimplements physics: every number comes from the core. Arrays handed to
//! Python are fresh copies (float64, C order; a simulation's state read-only); arrays
//! received are converted with `numpy.asarray`, their shapes and values checked
//! ([`convert`]). Checkpoints are bytes of a
//! small format of this module's own ([`checkpoint`]).

use pyo3::prelude::*;

pub mod analysis;
pub mod checkpoint;
pub mod config;
pub mod convert;
pub mod ensemble;
pub mod model;
pub mod reporters;
pub mod runs;
pub mod simulation;
pub mod stepping;
pub mod theory;
pub mod tools;

pyo3::create_exception!(
    _polytube,
    PolytubeError,
    pyo3::exceptions::PyValueError,
    "Bad input to polytube (a parameter out of range, an array of the wrong shape, an \
     unknown name, a corrupt checkpoint): the message is one line naming what and why."
);

pyo3::create_exception!(
    _polytube,
    BlowUpError,
    pyo3::exceptions::PyRuntimeError,
    "A run blew up (a non-finite energy, or an edge stretched past twice its rest length); \
     the simulation stays at the step where it was detected."
);

/// The keys of an energy breakdown, in order: every term's, then `total`.
pub const ENERGY_KEYS: &[&str] = &polytube_core::EnergyTerms::KEYS;

#[pymodule]
fn _polytube(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ENERGY_KEYS", ENERGY_KEYS.to_vec())?;
    m.add("CHECKPOINT_VERSION", checkpoint::VERSION)?;
    m.add("PolytubeError", py.get_type::<PolytubeError>())?;
    m.add("BlowUpError", py.get_type::<BlowUpError>())?;
    m.add_class::<model::Model>()?;
    m.add_class::<simulation::Simulation>()?;
    m.add_class::<ensemble::Ensemble>()?;
    m.add_class::<config::Config>()?;
    m.add_class::<reporters::RunReporter>()?;
    m.add_class::<runs::_Frames>()?;
    m.add_function(wrap_pyfunction!(runs::_run, m)?)?;
    m.add_function(wrap_pyfunction!(runs::_resume, m)?)?;
    m.add_function(wrap_pyfunction!(runs::_read_timeseries, m)?)?;
    m.add_function(wrap_pyfunction!(runs::_run_config, m)?)?;
    m.add_function(wrap_pyfunction!(runs::_stop_requested, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::_analyze, m)?)?;
    m.add_function(wrap_pyfunction!(tools::_minimize, m)?)?;
    m.add_function(wrap_pyfunction!(tools::_ground_state, m)?)?;
    m.add_function(wrap_pyfunction!(tools::_sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(tools::_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(tools::_collect, m)?)?;
    m.add_function(wrap_pyfunction!(tools::_umbrella, m)?)?;
    m.add_function(wrap_pyfunction!(theory::_three_circle, m)?)?;
    m.add_function(wrap_pyfunction!(theory::_kink, m)?)?;
    m.add_function(wrap_pyfunction!(theory::_kink_density, m)?)?;
    m.add_function(wrap_pyfunction!(theory::_rotor, m)?)?;
    m.add_function(wrap_pyfunction!(theory::_kink_deflection, m)?)?;
    m.add_function(wrap_pyfunction!(theory::_hinge, m)?)?;
    Ok(())
}
