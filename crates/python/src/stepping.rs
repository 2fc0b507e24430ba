//! The stepping loop of `Simulation.run` and `Ensemble.run`: steps in chunks with the GIL
//! released, Ctrl-C checked between chunks, callbacks at multiples of `every`.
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

/// Runs `n` steps: `advance(k)` takes k steps (releasing the GIL itself); between chunks
/// signals are checked, and after every step that is a multiple of `every` (the absolute
/// step count, `step_count()`) `callback` is called. Returns the steps taken here (steps
/// a callback takes itself are not counted, but shift the multiples).
pub fn drive(
    py: Python<'_>,
    n: u64,
    step_count: impl Fn() -> PyResult<u64>,
    every: Option<u64>,
    mut advance: impl FnMut(u64) -> PyResult<()>,
    mut callback: Option<Callback<'_>>,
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
        let t = Instant::now();
        advance(k)?;
        pacer.record(k, t.elapsed().as_secs_f64());
        done += k;
        py.check_signals()?;
        let now = step_count()?;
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
        }
    };
}
pub(crate) use stepped;

/// `run(n=None, every=None, callback=None)` of a [`Stepped`] class: `n` steps (default: up
/// to the configured steps in all), `callback(step, obj)` after every step that is a
/// multiple of `every` (required with a callback). Returns the number of steps taken.
pub fn run<T: Stepped>(
    slf: &Bound<'_, T>,
    n: Option<i64>,
    every: Option<i64>,
    callback: Option<Bound<'_, PyAny>>,
) -> PyResult<u64> {
    let py = slf.py();
    let (start, total) = {
        let me = slf.try_borrow()?;
        (me.steps_done(), me.total_steps())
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
    let obj = slf.as_any();
    let mut cb = callback.map(|f| move |s: u64| call_back(&f, s, obj));
    drive(
        py,
        n,
        || Ok(slf.try_borrow()?.steps_done()),
        every,
        |k| slf.try_borrow_mut()?.advance(py, k),
        cb.as_mut().map(|c| c as Callback<'_>),
    )
}

/// `step(n=1)` of a [`Stepped`] class: `n` steps.
pub fn step<T: Stepped>(slf: &Bound<'_, T>, n: i64) -> PyResult<()> {
    let n = convert::count("n", n)? as u64;
    run(slf, Some(n as i64), None, None).map(|_| ())
}
