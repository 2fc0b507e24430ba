//! The stepping loop of `Simulation.run` and `Ensemble.run`: steps in chunks with the GIL
//! released, Ctrl-C checked between chunks, callbacks at multiples of `every`.
//!
//! A chunk is sized to take about [`CHUNK_SECONDS`] (measured on the previous chunk), so
//! that a pending `KeyboardInterrupt` (or any other signal handler's exception) is raised
//! within a fraction of a second whatever the model's size, while the cost of taking the
//! GIL back stays negligible. Chunking does not change the trajectory: the steps are the
//! same sequence whatever the chunk sizes. On an interrupt or an error the state stays at
//! the last step taken, usable.

use pyo3::prelude::*;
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
        return Err(crate::convert::bad("every = 0: expected an integer ≥ 1"));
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
