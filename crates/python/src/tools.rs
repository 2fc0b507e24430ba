//! The CLI's tools from Python, by the library functions its subcommands call: `polytube
//! minimize` (FIRE, [`polytube_core::minimize`]), `polytube ground-state`
//! ([`polytube_core::ground_state::search`]), `polytube sweep` (plan, run, collect:
//! [`polytube_runs::sweep`]) and `polytube umbrella` (plan → windows → WHAM, `umbrella.json`:
//! [`polytube_runs::umbrella`]). Long work runs as `polytube.run` does, in a background
//! thread that a Ctrl-C stops resumably ([`crate::runs`]).

use crate::config::{resolve, sets_arg};
use crate::convert::{bad, vectors_out};
use crate::runs::{factory, run_err, supervise, threads_arg};
use numpy::PyArray2;
use polytube_core::ground_state::{search, SearchOptions};
use polytube_core::minimize::{minimize_observed, MinimizeOptions};
use polytube_core::ForceField;
use polytube_runs::statics;
use polytube_runs::sweep::{self, Plan, Sweep};
use polytube_runs::umbrella::{self, UmbrellaPlan};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

/// The minimiser's options, `ftol` checked as the CLI checks `--ftol`.
fn minimize_options(ftol: f64, max_steps: usize) -> PyResult<MinimizeOptions> {
    if !(ftol.is_finite() && ftol > 0.0) {
        return Err(bad(format!("ftol = {ftol}: expected a number > 0")));
    }
    Ok(MinimizeOptions {
        ftol,
        max_steps,
        ..MinimizeOptions::default()
    })
}

/// `polytube.minimize`'s work: FIRE from `positions` (default: the reference lattice) of
/// the configuration's model with its clamped rings fixed, as `polytube minimize`. Returns
/// the CLI's JSON report (as text) and the positions reached.
#[pyfunction]
#[pyo3(signature = (config=None, positions=None, preset=None, set=None, ftol=1e-6, max_steps=50_000))]
pub fn _minimize<'py>(
    py: Python<'py>,
    config: Option<Bound<'py, PyAny>>,
    positions: Option<Bound<'py, PyAny>>,
    preset: Option<&str>,
    set: Option<Bound<'py, PyAny>>,
    ftol: f64,
    max_steps: usize,
) -> PyResult<(String, Bound<'py, PyArray2<f64>>)> {
    let (cfg, _) = resolve(config.as_ref(), preset, &sets_arg(set.as_ref())?)?;
    let opts = minimize_options(ftol, max_steps)?;
    let ff = ForceField::new(&cfg.model).map_err(crate::convert::param_err)?;
    let mut x = match positions.filter(|p| !p.is_none()) {
        Some(p) => crate::convert::vectors_in(&p, "positions", ff.lattice().vertex_count())?,
        None => ff.lattice().reference.clone(),
    };
    let fixed = ff.lattice().clamped(cfg.dynamics.clamp_rings);
    let json = py.detach(|| {
        let rep = minimize_observed(&ff, &mut x, fixed, &opts, &mut |_, _| {});
        statics::minimize_json(&cfg, &ff, &rep, &x).to_string()
    });
    Ok((json, vectors_out(py, &x)))
}

/// `polytube.ground_state`'s work: the search from the systematic and `random_starts`
/// random start shapes, as `polytube ground-state`. Returns the CLI's JSON (`--json`), its
/// table and the best candidate's positions.
#[pyfunction]
#[pyo3(signature = (config=None, preset=None, set=None, random_starts=4, seed=1, ftol=1e-6))]
pub fn _ground_state<'py>(
    py: Python<'py>,
    config: Option<Bound<'py, PyAny>>,
    preset: Option<&str>,
    set: Option<Bound<'py, PyAny>>,
    random_starts: usize,
    seed: u64,
    ftol: f64,
) -> PyResult<(String, String, Bound<'py, PyArray2<f64>>)> {
    let (cfg, _) = resolve(config.as_ref(), preset, &sets_arg(set.as_ref())?)?;
    let opts = SearchOptions {
        random_starts,
        seed,
        clamp_rings: cfg.dynamics.clamp_rings,
        minimize: minimize_options(ftol, MinimizeOptions::default().max_steps)?,
    };
    let gs = py
        .detach(|| search(&cfg.model, &opts))
        .map_err(crate::convert::param_err)?;
    let json = serde_json::to_string(&gs).map_err(|e| bad(e.to_string()))?;
    let table = statics::ground_state_table(&cfg, &gs);
    Ok((json, table, vectors_out(py, &gs.best().positions)))
}

/// A plan given as a path to its file or as its text (a string with a line break or `=`
/// that names no file); `read_file` and `read_text` are the plan kind's readers.
fn plan_of<T>(
    spec: &str,
    read_file: impl Fn(&Path) -> Result<T, polytube_io::error::InputError>,
    read_text: impl Fn(&str, &str, &Path, &str) -> Result<T, polytube_io::error::InputError>,
) -> PyResult<T> {
    let path = Path::new(spec);
    let r = if path.is_file() || !(spec.contains('\n') || spec.contains('=')) {
        read_file(path)
    } else {
        read_text(spec, "plan text", Path::new("."), "plan")
    };
    r.map_err(|e| bad(crate::runs::pythonic(&e.to_string())))
}

/// A point of a plan: index, parameters (JSON text), `config.toml` text.
type PlannedPoint = (usize, String, String);

/// `polytube.sweep_plan`'s work: the points of a sweep plan, `(index, parameters as JSON
/// text, config.toml text)` each, and its folder (`sweeps/NAME` unless `out`).
#[pyfunction]
#[pyo3(signature = (plan, out=None))]
pub fn _sweep_plan(plan: &str, out: Option<PathBuf>) -> PyResult<(String, Vec<PlannedPoint>)> {
    let plan = plan_of(plan, Plan::from_file, Plan::from_text)?;
    let sweep =
        Sweep::new(plan, out.as_deref()).map_err(|e| bad(crate::runs::pythonic(&e.to_string())))?;
    let points = sweep
        .points
        .iter()
        .map(|(spec, cfg)| {
            let toml = cfg.to_toml_string().map_err(crate::config::config_err)?;
            Ok((spec.index, spec.params_json().to_string(), toml))
        })
        .collect::<PyResult<Vec<_>>>()?;
    Ok((sweep.out.display().to_string(), points))
}

/// The error of a run of tasks some of which failed: which, and why.
fn failed(report: &sweep::RunReport, what: &str, total: usize) -> PyResult<()> {
    if report.failed.is_empty() {
        return Ok(());
    }
    let list: Vec<String> = report
        .failed
        .iter()
        .map(|(i, m)| format!("{what} {i}: {m}"))
        .collect();
    Err(pyo3::exceptions::PyRuntimeError::new_err(format!(
        "{} of {total} {what}s failed ({}); their last checkpoints are kept: run again to continue",
        report.failed.len(),
        list.join("; ")
    )))
}

/// `polytube.sweep`'s work: sets the sweep's folder up, runs every point (finished ones
/// skipped, started ones continued) and collects them (`collected.json`), as `polytube
/// sweep PLAN`. Returns the folder and `collected.json`'s path.
#[pyfunction]
#[pyo3(signature = (plan, out=None, threads=None, progress=false))]
pub fn _sweep(
    py: Python<'_>,
    plan: &str,
    out: Option<PathBuf>,
    threads: Option<i64>,
    progress: bool,
) -> PyResult<(String, String)> {
    let threads = threads_arg(threads)?;
    let plan = plan_of(plan, Plan::from_file, Plan::from_text)?;
    let sweep =
        Sweep::new(plan, out.as_deref()).map_err(|e| bad(crate::runs::pythonic(&e.to_string())))?;
    py.detach(|| sweep.setup()).map_err(|e| run_err(&e))?;
    let tasks: Vec<usize> = (0..sweep.points.len()).collect();
    let f = factory(progress);
    let report = supervise(py, || sweep.run_tasks(&tasks, threads, f))?.map_err(|e| run_err(&e))?;
    failed(&report, "point", tasks.len())?;
    let (path, _) = py
        .detach(|| sweep::collect(&sweep.out))
        .map_err(|e| run_err(&e))?;
    Ok((sweep.out.display().to_string(), path.display().to_string()))
}

/// `polytube.collect`'s work: collects a sweep folder (`polytube sweep collect DIR`).
#[pyfunction]
pub fn _collect(py: Python<'_>, dir: PathBuf) -> PyResult<String> {
    let (path, _) = py
        .detach(|| sweep::collect(&dir))
        .map_err(|e| run_err(&e))?;
    Ok(path.display().to_string())
}

/// `polytube.umbrella`'s work: the windows of an umbrella plan set up (`setup_only`: only
/// that), run (unless `analyze_only`) and joined by WHAM into `umbrella.json`, as
/// `polytube umbrella PLAN`, with `plain` run directories' histogram beside it, and its
/// figure and tables as the command draws them. Returns the folder and the report
/// (`umbrella.json`) as JSON text.
#[pyfunction]
#[pyo3(signature = (plan, out=None, threads=None, plain=Vec::new(), setup_only=false, analyze_only=false, progress=false))]
#[allow(clippy::too_many_arguments)]
pub fn _umbrella(
    py: Python<'_>,
    plan: &str,
    out: Option<PathBuf>,
    threads: Option<i64>,
    plain: Vec<PathBuf>,
    setup_only: bool,
    analyze_only: bool,
    progress: bool,
) -> PyResult<(String, Option<String>)> {
    if setup_only && analyze_only {
        return Err(bad("setup_only and analyze_only: give one of them"));
    }
    let threads = threads_arg(threads)?;
    let plan = plan_of(plan, UmbrellaPlan::from_file, UmbrellaPlan::from_text)?;
    let sweep = py
        .detach(|| umbrella::setup(&plan, out.as_deref()))
        .map_err(|e| run_err(&e))?;
    let dir = sweep.out.display().to_string();
    if setup_only {
        return Ok((dir, None));
    }
    if !analyze_only {
        let f = factory(progress);
        let report = supervise(py, || umbrella::run_windows(&sweep, threads, f))?
            .map_err(|e| run_err(&e))?;
        failed(&report, "window", sweep.points.len())?;
    }
    let json = py
        .detach(|| -> anyhow::Result<String> {
            let report = umbrella::analyze(&sweep.out, &plain)?;
            umbrella::write_report(&sweep.out, &report)?;
            polytube_viz::umbrella_plots::write_outputs(&report, &sweep.out)?;
            Ok(serde_json::to_string(&report)?)
        })
        .map_err(|e| run_err(&e))?;
    Ok((dir, Some(json)))
}
