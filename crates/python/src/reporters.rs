//! `polytube.RunReporter`: a reporter that makes a `Simulation` (or an `Ensemble`) write the
//! run directory `polytube run` writes, byte for byte, through polytube-runs' own writer
//! ([`Outputs`]): `config.toml`, `timeseries.csv`, `trajectory.xyz`, `checkpoint.bin`,
//! `final.xyz` and `summary.json` (an ensemble's replica r in `out/replica-NNN`, as
//! `polytube run --replicas`).
//!
//! It follows the reporter protocol of `Simulation.run` ([`crate::stepping`]): `setup(sim,
//! steps)` when a run call begins, `report(sim)` at every multiple of `every` (the
//! greatest common divisor of the output intervals), `finish(sim)` when it ends or is
//! interrupted. What it writes, and when, is what the CLI's writer does (the rows and
//! frames at their multiples, step 0 included; a checkpoint at step 0, when
//! `checkpoint_every` or `checkpoint_seconds` is due, and at the end); a run call that
//! ends before `dynamics.steps` leaves a checkpoint that `polytube run --resume` (or
//! `polytube.resume`) continues, one that reaches it writes `final.xyz` and `summary.json`.

use crate::config::{resolve, to_python};
use crate::convert::bad;
use crate::ensemble::Ensemble;
use crate::runs::run_err;
use crate::simulation::Simulation;
use polytube_core::observe::Frame;
use polytube_io::config::{OutputParams, RunConfig, CONFIG_VERSION};
use polytube_io::fsio::{write_atomic, DirLock};
use polytube_io::run_files::names;
use polytube_runs::launch;
use polytube_runs::rundir::{ring_counts, Outputs, Summary};
use pyo3::prelude::*;
use pyo3::types::PyList;
use std::path::PathBuf;
use std::time::Instant;

/// The run being written.
struct Open {
    config: RunConfig,
    outputs: Vec<Outputs>,
    lock: Option<DirLock>,
    /// The last step recorded (a step is never recorded twice).
    last: Option<u64>,
    /// When and at which step this process's part of the run began (the summary's speed).
    start: Instant,
    first: u64,
    summaries: Vec<Summary>,
}

/// Writes the run directory `out` of the simulation it reports on, as `polytube run`.
///
/// `RunReporter(out, *, config=None, trajectory_every=None, timeseries_every=None,
/// checkpoint_every=None, checkpoint_seconds=None, progress=None, force=False)`: the
/// `[output]` table is `config`'s (any configuration form; its model, dynamics and bias
/// must then be the simulation's) or `[output]`'s defaults, with the keywords laid over
/// it. The directory is created (or must be empty; `force=True` replaces polytube's
/// files) when the first run call begins, at step 0.
#[pyclass(module = "polytube._polytube")]
pub struct RunReporter {
    out: PathBuf,
    output: OutputParams,
    expected: Option<RunConfig>,
    force: bool,
    open: Option<Open>,
}

/// What a reporter reports on: a simulation or an ensemble, borrowed.
enum Subject<'py> {
    Sim(PyRef<'py, Simulation>),
    Ens(PyRef<'py, Ensemble>),
}

impl<'py> Subject<'py> {
    fn of(obj: &Bound<'py, PyAny>) -> PyResult<Subject<'py>> {
        if let Ok(s) = obj.cast::<Simulation>() {
            return Ok(Subject::Sim(s.try_borrow()?));
        }
        if let Ok(e) = obj.cast::<Ensemble>() {
            return Ok(Subject::Ens(e.try_borrow()?));
        }
        Err(bad(format!(
            "RunReporter: reports on a Simulation or an Ensemble, not {}",
            obj.get_type().name()?
        )))
    }

    fn frames(&self) -> Vec<Frame<'_>> {
        match self {
            Subject::Sim(s) => vec![s.core().frame()],
            Subject::Ens(e) => (0..e.core().len()).map(|r| e.core().frame(r)).collect(),
        }
    }

    fn step(&self) -> u64 {
        match self {
            Subject::Sim(s) => s.core().steps_done(),
            Subject::Ens(e) => e.core().steps_done(),
        }
    }

    /// The configuration of the CLI's run of this subject, with `output`: the model, the
    /// dynamics, the bias; an ensemble must be what `--replicas R` runs (streams 0…R−1,
    /// the same dynamics and bias for every replica), a simulation replica 0.
    fn config(&self, output: &OutputParams) -> PyResult<RunConfig> {
        let (model, dynamics, bias) = match self {
            Subject::Sim(s) => {
                let c = s.core();
                if c.replica() != 0 {
                    return Err(bad(format!(
                        "RunReporter: this simulation runs noise stream replica={}, and a run \
                         directory of one replica is stream 0 (an Ensemble of replicas 0…R−1 \
                         writes one directory per replica)",
                        c.replica()
                    )));
                }
                (
                    c.force_field().params().clone(),
                    c.dynamics().clone(),
                    c.bias().map(|b| b.params()),
                )
            }
            Subject::Ens(e) => {
                let c = e.core();
                let streams: Vec<u64> = (0..c.len() as u64).collect();
                if c.replicas() != streams.as_slice() {
                    return Err(bad(format!(
                        "RunReporter: this ensemble runs the noise streams {:?}, and a run \
                         directory's replicas are 0…R−1 (replicas={})",
                        c.replicas(),
                        c.len()
                    )));
                }
                let d = c.dynamics_of(0);
                let b = c.bias(0).map(|b| b.params());
                for r in 1..c.len() {
                    if c.dynamics_of(r) != d || c.bias(r).map(|b| b.params()) != b {
                        return Err(bad(format!(
                            "RunReporter: replica {r} of this ensemble has other dynamics (T, \
                             seed) or bias than replica 0, which one config.toml cannot hold"
                        )));
                    }
                }
                (c.force_field().params().clone(), d.clone(), b)
            }
        };
        Ok(RunConfig {
            version: CONFIG_VERSION,
            model,
            dynamics,
            output: output.clone(),
            bias,
        })
    }
}

/// The first table in which two configurations differ (steps aside), `None` if in none.
fn differing(a: &RunConfig, b: &RunConfig) -> Option<&'static str> {
    let mut b = b.clone();
    b.dynamics.steps = a.dynamics.steps;
    if a.model != b.model {
        Some("model")
    } else if a.dynamics != b.dynamics {
        Some("dynamics")
    } else if a.bias != b.bias {
        Some("bias")
    } else {
        None
    }
}

fn interval(key: &str, v: Option<i64>) -> PyResult<Option<u64>> {
    v.map(|v| u64::try_from(v).map_err(|_| bad(format!("{key} = {v}: expected an integer ≥ 0"))))
        .transpose()
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

impl Open {
    fn target(&self) -> u64 {
        self.config.dynamics.steps
    }

    /// Records what is due at the current step (once per step), and a checkpoint when due.
    fn record(&mut self, subject: &Subject<'_>) -> PyResult<()> {
        let step = subject.step();
        if self.last == Some(step) {
            return Ok(());
        }
        let target = self.target();
        for (out, frame) in self.outputs.iter_mut().zip(subject.frames()) {
            out.record(&frame).map_err(|e| run_err(&e))?;
            if out.checkpoint_due(step) && step < target {
                out.checkpoint(&frame).map_err(|e| run_err(&e))?;
            }
        }
        self.last = Some(step);
        Ok(())
    }
}

#[pymethods]
impl RunReporter {
    #[new]
    #[pyo3(signature = (out, *, config=None, trajectory_every=None, timeseries_every=None,
        checkpoint_every=None, checkpoint_seconds=None, progress=None, force=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        out: PathBuf,
        config: Option<Bound<'_, PyAny>>,
        trajectory_every: Option<i64>,
        timeseries_every: Option<i64>,
        checkpoint_every: Option<i64>,
        checkpoint_seconds: Option<i64>,
        progress: Option<bool>,
        force: bool,
    ) -> PyResult<RunReporter> {
        let expected = config
            .filter(|c| !c.is_none())
            .map(|c| resolve(Some(&c), None, &[]).map(|r| r.0))
            .transpose()?;
        let mut output = expected
            .as_ref()
            .map_or_else(OutputParams::default, |c| c.output.clone());
        if let Some(v) = interval("trajectory_every", trajectory_every)? {
            output.trajectory_every = v;
        }
        if let Some(v) = interval("timeseries_every", timeseries_every)? {
            output.timeseries_every = v;
        }
        if let Some(v) = interval("checkpoint_every", checkpoint_every)? {
            output.checkpoint_every = v;
        }
        if let Some(v) = interval("checkpoint_seconds", checkpoint_seconds)? {
            output.checkpoint_seconds = v;
        }
        if let Some(v) = progress {
            output.progress = v;
        }
        Ok(RunReporter {
            out,
            output,
            expected,
            force,
            open: None,
        })
    }

    /// The run directory.
    #[getter]
    fn out(&self) -> String {
        self.out.display().to_string()
    }

    /// The `[output]` table it writes with, as a dict.
    #[getter]
    fn output<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.output)
    }

    /// Steps between two reports: the greatest common divisor of the output intervals
    /// that are on (0 when none is: only the start and the end are written).
    #[getter]
    fn every(&self) -> u64 {
        let o = &self.output;
        [o.trajectory_every, o.timeseries_every, o.checkpoint_every]
            .into_iter()
            .fold(0, gcd)
    }

    /// The summaries (`summary.json`, as dicts) of the run's replicas once it reached
    /// `dynamics.steps`, else an empty list.
    #[getter]
    fn summaries<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        if let Some(o) = &self.open {
            for s in &o.summaries {
                list.append(to_python(py, s)?)?;
            }
        }
        Ok(list)
    }

    /// Begins a run call: creates the directory at the first (the simulation at step 0),
    /// records step 0 and checkpoints it; later, checks that the simulation still has the
    /// directory's model and dynamics and takes the directory's lock again.
    #[pyo3(signature = (sim, steps=None))]
    fn setup(
        &mut self,
        py: Python<'_>,
        sim: &Bound<'_, PyAny>,
        steps: Option<u64>,
    ) -> PyResult<()> {
        let _ = steps;
        let subject = Subject::of(sim)?;
        let config = subject.config(&self.output)?;
        let step = subject.step();
        let shown = self.out.display().to_string();
        if let Some(open) = &mut self.open {
            if let Some(t) = differing(&open.config, &config) {
                return Err(bad(format!(
                    "RunReporter(`{shown}`): the simulation's [{t}] changed since the run \
                     directory was begun; its config.toml would not describe the run"
                )));
            }
            if open.lock.is_none() {
                open.lock = Some(DirLock::acquire(&self.out).map_err(|e| run_err(&e))?);
            }
            open.start = Instant::now();
            open.first = step;
            return Ok(());
        }
        if let Some(e) = &self.expected {
            if let Some(t) = differing(&config, e) {
                return Err(bad(format!(
                    "RunReporter(`{shown}`): config's [{t}] is not the simulation's"
                )));
            }
            if e.dynamics.steps != config.dynamics.steps {
                return Err(bad(format!(
                    "RunReporter(`{shown}`): config's dynamics.steps = {} is not the \
                     simulation's steps = {}",
                    e.dynamics.steps, config.dynamics.steps
                )));
            }
        }
        if step != 0 {
            return Err(bad(format!(
                "RunReporter(`{shown}`): a run directory begins at step 0, and the simulation \
                 is at step {step}: attach the reporter before the first step"
            )));
        }
        let replicas = subject.frames().len();
        let (out, force) = (self.out.clone(), self.force);
        let (planned, lock) = py
            .detach(|| launch::new_run(&out, &config, replicas, force))
            .map_err(|e| run_err(&e))?;
        let outputs = planned
            .iter()
            .map(|(d, _, _)| Outputs::create(d, &config))
            .collect::<anyhow::Result<Vec<_>>>()
            .map_err(|e| run_err(&e))?;
        let mut open = Open {
            config,
            outputs,
            lock: Some(lock),
            last: None,
            start: Instant::now(),
            first: 0,
            summaries: Vec::new(),
        };
        open.record(&subject)?;
        if open.target() > 0 {
            for (o, f) in open.outputs.iter_mut().zip(subject.frames()) {
                o.checkpoint(&f).map_err(|e| run_err(&e))?;
            }
        }
        self.open = Some(open);
        Ok(())
    }

    /// Writes what is due at the current step.
    fn report(&mut self, sim: &Bound<'_, PyAny>) -> PyResult<()> {
        let subject = Subject::of(sim)?;
        let Some(open) = &mut self.open else {
            return Err(bad(
                "RunReporter: report() before setup(): pass it to Simulation.run(reporters=…)",
            ));
        };
        if let Some(t) = differing(&open.config, &subject.config(&self.output)?) {
            return Err(bad(format!(
                "RunReporter(`{}`): the simulation's [{t}] changed during the run; its \
                 config.toml would not describe the run",
                self.out.display()
            )));
        }
        open.record(&subject)
    }

    /// Ends a run call: at or past `dynamics.steps` the final checkpoint, `final.xyz` and
    /// `summary.json` (past it, `config.toml` takes the steps done), else a checkpoint that
    /// `polytube.resume` or `polytube run --resume` continue; the lock is released.
    fn finish(&mut self, sim: &Bound<'_, PyAny>) -> PyResult<()> {
        let subject = Subject::of(sim)?;
        let Some(open) = &mut self.open else {
            return Ok(());
        };
        let step = subject.step();
        if step >= open.target() {
            if step > open.target() {
                open.config.dynamics.steps = step;
                let text = open
                    .config
                    .to_toml_string()
                    .map_err(crate::config::config_err)?;
                write_atomic(&self.out.join(names::CONFIG), text.as_bytes())
                    .map_err(|e| run_err(&e))?;
            }
            let wall = open.start.elapsed().as_secs_f64();
            let mut summaries = Vec::new();
            for (o, f) in open.outputs.iter_mut().zip(subject.frames()) {
                let s = Summary {
                    steps: f.step(),
                    time: f.time(),
                    wall_seconds: wall,
                    steps_per_second: (f.step() - open.first) as f64 / wall.max(1e-9),
                    energy: f.energy(),
                    mean_kinetic_temperature: o.mean_tkin(),
                    phi_change: o.phi_change(),
                    rings: ring_counts(&f),
                };
                o.finish(&f, &s).map_err(|e| run_err(&e))?;
                summaries.push(s);
            }
            open.summaries = summaries;
        } else {
            for (o, f) in open.outputs.iter_mut().zip(subject.frames()) {
                o.checkpoint(&f).map_err(|e| run_err(&e))?;
            }
        }
        open.lock = None;
        Ok(())
    }

    /// After an error (a blow-up): keeps the last good checkpoint and releases the lock.
    fn abort(&mut self, sim: &Bound<'_, PyAny>) {
        let _ = sim;
        if let Some(open) = &mut self.open {
            open.lock = None;
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "RunReporter({:?}, every={})",
            self.out.display().to_string(),
            self.every()
        )
    }
}
