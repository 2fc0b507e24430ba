//! The stepping loop of `Simulation.run` and `Ensemble.run`: steps in chunks with the GIL
//! released, Ctrl-C checked between chunks, reporters ([`Reporter`]) and callbacks at
//! multiples of their intervals.
//!
//! A chunk is sized to take about [`CHUNK_SECONDS`] (measured on the previous chunk), so
//! that a pending `KeyboardInterrupt` (or any other signal handler's exception) is raised
//! within a fraction of a second whatever the model's size, while the cost of taking the
//! GIL back stays negligible. Chunking does not change the trajectory: the steps are the
//! same sequence whatever the chunk sizes. On an interrupt or an error the state stays at
//! the last step taken, usable.

use crate::convert::{self, bad};
use pyo3::prelude::*;
use pyo3::pyclass::boolean_struct::False;
use pyo3::types::PyList;
use pyo3::PyClass;
use std::time::Instant;

/// Target wall time of one chunk of steps, in seconds.
pub const CHUNK_SECONDS: f64 = 0.05;

/// Largest chunk, in steps.
const MAX_CHUNK: u64 = 1 << 20;

/// Sizes chunks from the measured cost of a step.
#[derive(Debug, Clone)]
pub struct Pacer {
    chunk: u64,
}

impl Default for Pacer {
    fn default() -> Self {
        Pacer { chunk: 16 }
    }
}

impl Pacer {
    /// The next chunk: at most `left` steps.
    pub fn next(&self, left: u64) -> u64 {
        self.chunk.min(left)
    }

    /// Records that `steps` steps took `seconds`.
    pub fn record(&mut self, steps: u64, seconds: f64) {
        if steps == 0 {
            return;
        }
        let per_step = (seconds / steps as f64).max(1e-9);
        let want = (CHUNK_SECONDS / per_step) as u64;
        // Grow at most fourfold a chunk: a first chunk timed while caches are cold or the
        // machine busy does not overshoot.
        self.chunk = want.clamp(1, (4 * self.chunk).min(MAX_CHUNK));
    }
}

/// A callback of [`drive`]: called with the step reached, `Ok(false)` stops the run.
pub type Callback<'a> = &'a mut dyn FnMut(u64) -> PyResult<bool>;

/// A reporter of a run call (the protocol of `Simulation.run(reporters=…)`): an object
/// with `every` (steps between two reports, 0 for none), `report(sim)`, and optionally
/// `setup(sim, steps)`, `finish(sim)` and `abort(sim)`.
pub struct Reporter<'py> {
    obj: Bound<'py, PyAny>,
    every: u64,
}

impl<'py> Reporter<'py> {
    /// Reads `obj`'s interval; `i` names it in errors (its index in the list).
    fn new(obj: Bound<'py, PyAny>, i: usize) -> PyResult<Reporter<'py>> {
        let what = || {
            format!(
                "reporters[{i}] ({}): expected an object with `every` (steps, an integer ≥ 0) \
                 and `report(sim)`",
                obj.repr().map(|r| r.to_string()).unwrap_or_default()
            )
        };
        if !obj.hasattr("report")? {
            return Err(bad(what()));
        }
        let every = obj
            .getattr("every")
            .and_then(|e| e.extract::<u64>())
            .map_err(|_| bad(what()))?;
        Ok(Reporter { obj, every })
    }

    fn due(&self, step: u64) -> bool {
        self.every > 0 && step.is_multiple_of(self.every)
    }
}

/// Runs `n` steps: `advance(k)` takes k steps (releasing the GIL itself); between chunks
/// signals are checked; after every step that is a multiple of a reporter's `every` (the
/// absolute step count, `step_count()`) it reports (`report(obj)`, in the list's order),
/// and after every multiple of `every` `callback` is called. Returns the steps taken here
/// (steps a callback takes itself are not counted, but shift the multiples).
#[allow(clippy::too_many_arguments)]
pub fn drive(
    py: Python<'_>,
    n: u64,
    step_count: impl Fn() -> PyResult<u64>,
    every: Option<u64>,
    mut advance: impl FnMut(u64) -> PyResult<()>,
    mut callback: Option<Callback<'_>>,
    reporters: &[Reporter<'_>],
    obj: &Bound<'_, PyAny>,
) -> PyResult<u64> {
    if every == Some(0) {
        return Err(bad("every = 0: expected an integer ≥ 1"));
    }
    let mut pacer = Pacer::default();
    let mut done = 0;
    while done < n {
        let now = step_count()?;
        let mut k = pacer.next(n - done);
        if let (Some(e), Some(_)) = (every, &callback) {
            k = k.min(e - now % e);
        }
        for r in reporters.iter().filter(|r| r.every > 0) {
            k = k.min(r.every - now % r.every);
        }
        let t = Instant::now();
        advance(k)?;
        pacer.record(k, t.elapsed().as_secs_f64());
        done += k;
        py.check_signals()?;
        let now = step_count()?;
        for r in reporters.iter().filter(|r| r.due(now)) {
            r.obj.call_method1("report", (obj,))?;
        }
        if let (Some(e), Some(cb)) = (every, callback.as_mut()) {
            if now.is_multiple_of(e) && !cb(now)? {
                break;
            }
        }
    }
    Ok(done)
}

/// Calls a Python callback `f(step, obj)`: whether to go on (anything but `False` does).
pub fn call_back(f: &Bound<'_, PyAny>, step: u64, obj: &Bound<'_, PyAny>) -> PyResult<bool> {
    let r = f.call1((step, obj))?;
    Ok(!r.cast::<pyo3::types::PyBool>().is_ok_and(|b| !b.is_true()))
}

/// What `Simulation.run` and `Ensemble.run` step: the Python class holding the state.
pub trait Stepped: PyClass<Frozen = False> {
    /// The steps taken so far.
    fn steps_done(&self) -> u64;
    /// The configured number of steps in all (`dynamics.steps`).
    fn total_steps(&self) -> u64;
    /// Takes `k` steps with the GIL released.
    fn advance(&mut self, py: Python<'_>, k: u64) -> PyResult<()>;
    /// The object's own reporters (`sim.reporters`), a list.
    fn reporters<'py>(&self, py: Python<'py>) -> Bound<'py, PyList>;
}

/// [`Stepped`] for a class whose field `$field` is a core `Simulation` or `Ensemble`.
macro_rules! stepped {
    ($class:ty, $field:ident) => {
        impl $crate::stepping::Stepped for $class {
            fn steps_done(&self) -> u64 {
                self.$field.steps_done()
            }

            fn total_steps(&self) -> u64 {
                self.$field.dynamics().steps
            }

            fn advance(&mut self, py: ::pyo3::Python<'_>, k: u64) -> ::pyo3::PyResult<()> {
                let core = &mut self.$field;
                py.detach(|| core.run(k)).map_err($crate::convert::dyn_err)
            }

            fn reporters<'py>(
                &self,
                py: ::pyo3::Python<'py>,
            ) -> ::pyo3::Bound<'py, ::pyo3::types::PyList> {
                self.reporters.bind(py).clone()
            }
        }
    };
}
pub(crate) use stepped;

/// `run(n=None, every=None, callback=None, reporters=None)` of a [`Stepped`] class: `n`
/// steps (default: up to the configured steps in all), `callback(step, obj)` after every
/// step that is a multiple of `every` (required with a callback), the object's own
/// `reporters` and then those given reporting ([`Reporter`]). Each reporter's
/// `setup(obj, n)` is called first, then (when the run stands at step 0) `report(obj)` with
/// the state it starts from; `finish(obj)` when the run call ends, or is interrupted
/// (`KeyboardInterrupt`), but not after an error (a blow-up keeps a writer's last good
/// state), which calls `abort(obj)` instead. Returns the number of steps taken.
pub fn run<T: Stepped>(
    slf: &Bound<'_, T>,
    n: Option<i64>,
    every: Option<i64>,
    callback: Option<Bound<'_, PyAny>>,
    reporters: Option<Bound<'_, PyAny>>,
) -> PyResult<u64> {
    let py = slf.py();
    let (start, total, own) = {
        let me = slf.try_borrow()?;
        (me.steps_done(), me.total_steps(), me.reporters(py))
    };
    let n = match n {
        Some(n) => convert::count("n", n)? as u64,
        None => total.saturating_sub(start),
    };
    let every = every
        .map(|e| convert::count("every", e).map(|e| e as u64))
        .transpose()?;
    if callback.is_some() && every.is_none() {
        return Err(bad("callback: give `every` too (call it every k steps)"));
    }
    let mut objs: Vec<Bound<'_, PyAny>> = own.iter().collect();
    if let Some(r) = reporters.filter(|r| !r.is_none()) {
        let items = r
            .try_iter()
            .map_err(|_| bad("reporters: expected a list of reporters"))?;
        for item in items {
            objs.push(item?);
        }
    }
    let obj = slf.as_any();
    for r in &objs {
        if r.hasattr("setup")? {
            r.call_method1("setup", (obj, n))?;
        }
    }
    let reps = objs
        .into_iter()
        .enumerate()
        .map(|(i, o)| Reporter::new(o, i))
        .collect::<PyResult<Vec<_>>>()?;
    if start == 0 {
        for r in reps.iter().filter(|r| r.every > 0) {
            r.obj.call_method1("report", (obj,))?;
        }
    }
    let mut cb = callback.map(|f| move |s: u64| call_back(&f, s, obj));
    let result = drive(
        py,
        n,
        || Ok(slf.try_borrow()?.steps_done()),
        every,
        |k| slf.try_borrow_mut()?.advance(py, k),
        cb.as_mut().map(|c| c as Callback<'_>),
        &reps,
        obj,
    );
    let interrupted = matches!(&result, Err(e)
        if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py));
    if result.is_ok() || interrupted {
        for r in &reps {
            if r.obj.hasattr("finish")? {
                r.obj.call_method1("finish", (obj,))?;
            }
        }
    } else {
        // After an error the state is not one to save: `abort` lets a reporter let go of
        // what it holds (its errors give way to the run's).
        for r in &reps {
            if r.obj.hasattr("abort").unwrap_or(false) {
                let _ = r.obj.call_method1("abort", (obj,));
            }
        }
    }
    result
}

/// `step(n=1)` of a [`Stepped`] class: `n` steps (its `reporters` report).
pub fn step<T: Stepped>(slf: &Bound<'_, T>, n: i64) -> PyResult<()> {
    let n = convert::count("n", n)? as u64;
    run(slf, Some(n as i64), None, None, None).map(|_| ())
}

/// A new list of the reporters in `reporters` (any iterable), for a `reporters` setter.
pub fn reporter_list<'py>(reporters: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(reporters.py());
    for r in reporters
        .try_iter()
        .map_err(|_| bad("reporters: expected a list of reporters"))?
    {
        list.append(r?)?;
    }
    Ok(list)
}
