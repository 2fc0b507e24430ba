//! Run directories from Python: `polytube.run` and `polytube.resume` (what `polytube run`
//! and `polytube run --resume` do, through [`polytube_runs::launch`], so the files are the
//! CLI's byte for byte), and the readers behind `polytube.open_run` (the time series and
//! the XYZ frames, through `polytube_io`).
//!
//! A run goes on in a background thread while the calling thread, GIL released, waits for
//! it in slices of [`POLL`] and checks Python's signals between them: a Ctrl-C
//! (`KeyboardInterrupt`, or any exception a signal handler raises) sets the runs' stop flag
//! ([`polytube_runs::rundir::stop_flag`]); every replica then writes a checkpoint at the
//! step it reached; the thread is joined, the flag cleared and the exception re-raised.
//! The directory resumes (`polytube.resume(dir)` or `polytube run --resume DIR`) to the
//! bytes of an uninterrupted run.

use crate::config::{resolve, to_python, Config};
use crate::convert::{array_out, bad, vectors_out};
use crate::{BlowUpError, PolytubeError};
use numpy::PyArray2;
use polytube_core::DynamicsError;
use polytube_io::error::{interrupted, one_line, InputError};
use polytube_io::xyz::{ExpectedCount, FrameReader};
use polytube_runs::launch;
use polytube_runs::progress::{Lines, ProgressFactory, Silent};
use polytube_runs::rundir::{stop_flag, Summary};
use pyo3::exceptions::{PyOSError, PyRuntimeError};
use pyo3::prelude::*;
use pyo3::types::PyList;
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::sync::{mpsc, Mutex};
use std::time::Duration;

/// How long the calling thread waits for a run between two checks of Python's signals.
pub const POLL: Duration = Duration::from_millis(50);

/// The reason code a Ctrl-C from Python sets the stop flag to (SIGINT's number).
const SIGINT: usize = 2;

/// The command line's flags in a message of the run libraries, named as the Python
/// functions' arguments (`--force` → `force=True`, `--resume` → `polytube.resume`, …).
pub fn pythonic(msg: &str) -> String {
    const WORDS: [(&str, &str); 16] = [
        (
            "choose another --out, resume it with --resume, or pass --force to replace it",
            "choose another out, continue it with polytube.resume(out), or pass force=True to \
             replace it",
        ),
        ("--force keeps it", "force=True keeps it"),
        ("may be changed with --set", "may be changed with set=[...]"),
        ("--resume: only", "resume: only"),
        ("on --resume", "on resume"),
        ("--replicas ", "replicas = "),
        ("--threads ", "threads = "),
        ("--threads", "threads"),
        ("--bins must be", "bins must be"),
        ("--kink-threshold", "kink_threshold"),
        (
            "--t-min and --t-max must satisfy 0 < t-min < t-max",
            "fit_range = (t_min, t_max) must satisfy 0 < t_min < t_max",
        ),
        ("(--t-min, --t-max)", "(fit_range)"),
        ("--skip", "skip"),
        ("--set ", "set "),
        ("--preset", "preset"),
        ("--out", "out"),
    ];
    let mut m = msg.to_string();
    for (cli, py) in WORDS {
        m = m.replace(cli, py);
    }
    m.replace("--resume", "polytube.resume")
        .replace("--force", "force=True")
}

/// An error of the run libraries as a Python exception: bad input `PolytubeError`, a
/// blow-up `BlowUpError`, an operating system failure `OSError`, anything else
/// `RuntimeError`; the message is the error chain on one line.
pub fn run_err(e: &anyhow::Error) -> PyErr {
    let msg = pythonic(&one_line(e));
    if e.chain().any(|c| c.downcast_ref::<InputError>().is_some()) {
        return PolytubeError::new_err(msg);
    }
    if e.chain().any(|c| {
        c.downcast_ref::<DynamicsError>()
            .is_some_and(|d| matches!(d, DynamicsError::BlowUp { .. }))
    }) {
        return BlowUpError::new_err(msg);
    }
    if e.chain()
        .any(|c| c.downcast_ref::<std::io::Error>().is_some())
    {
        return PyOSError::new_err(msg);
    }
    PyRuntimeError::new_err(msg)
}

type Results = Vec<(u64, PathBuf, anyhow::Result<Summary>)>;

/// Runs `work` in a background thread while this one waits with the GIL released and
/// checks signals every [`POLL`]; on a signal's exception, stops the runs, waits for them,
/// clears the stop flag and returns the exception.
pub fn supervise<F, T>(py: Python<'_>, work: F) -> PyResult<anyhow::Result<T>>
where
    F: FnOnce() -> anyhow::Result<T> + Send,
    T: Send,
{
    std::thread::scope(|s| {
        let (tx, rx) = mpsc::channel();
        // A receiver is not `Sync`; the waits below hand it to `detach` by reference.
        let rx = Mutex::new(rx);
        let handle = s.spawn(move || {
            let r = work();
            let _ = tx.send(());
            r
        });
        let join = |h: std::thread::ScopedJoinHandle<'_, anyhow::Result<T>>| {
            h.join()
                .map_err(|_| PyRuntimeError::new_err("the run's thread panicked"))
        };
        loop {
            let done = py.detach(|| {
                match rx
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .recv_timeout(POLL)
                {
                    Ok(()) | Err(mpsc::RecvTimeoutError::Disconnected) => true,
                    Err(mpsc::RecvTimeoutError::Timeout) => false,
                }
            });
            if done {
                return join(handle);
            }
            if let Err(e) = py.check_signals() {
                stop_flag().request(SIGINT);
                let r = py.detach(|| handle.join());
                stop_flag().clear();
                if r.is_err() {
                    return Err(PyRuntimeError::new_err("the run's thread panicked"));
                }
                return Err(e);
            }
        }
    })
}

/// The results of a run: the summaries as dicts, or the first error as an exception.
fn outcome<'py>(py: Python<'py>, results: Results, out: &Path) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for (r, dir, res) in results {
        match res {
            Ok(s) => list.append(to_python(py, &s)?)?,
            Err(e) => {
                if let Some(i) = interrupted(&e) {
                    return Err(PyRuntimeError::new_err(format!(
                        "replica {r} ({}): {i}; continue with polytube.resume({:?})",
                        dir.display(),
                        out.display().to_string()
                    )));
                }
                return Err(run_err(&e));
            }
        }
    }
    Ok(list)
}

/// A number of replicas `n`, checked against the CLI's limits (`launch::check_replicas`).
pub fn replica_count(n: i64) -> PyResult<usize> {
    let u = usize::try_from(n).unwrap_or(0);
    launch::check_replicas(u).map_err(|e| {
        let msg = pythonic(&e.to_string());
        bad(msg.replacen(&format!("replicas = {u}"), &format!("replicas = {n}"), 1))
    })
}

/// The progress of a run from Python: the library's plain lines, or none.
pub fn factory(progress: bool) -> &'static dyn ProgressFactory {
    if progress {
        &Lines
    } else {
        &Silent
    }
}

/// A `threads=` argument, within the CLI's limits (`launch::check_threads`).
pub fn threads_arg(threads: Option<i64>) -> PyResult<Option<usize>> {
    let t = threads
        .map(|t| usize::try_from(t).map_err(|_| bad(format!("threads = {t}: expected ≥ 1"))))
        .transpose()?;
    launch::check_threads(t).map_err(|e| bad(pythonic(&e.to_string())))
}

/// `polytube.run`'s work: a new run of `config` in `out` (the default directory
/// `runs/NAME-TIMESTAMP` when `None`). Returns the directory and the replicas' summaries.
#[pyfunction]
#[pyo3(signature = (config=None, out=None, replicas=1, threads=None, force=false, progress=false, preset=None, set=None))]
#[allow(clippy::too_many_arguments)]
pub fn _run<'py>(
    py: Python<'py>,
    config: Option<Bound<'py, PyAny>>,
    out: Option<PathBuf>,
    replicas: i64,
    threads: Option<i64>,
    force: bool,
    progress: bool,
    preset: Option<&str>,
    set: Option<Bound<'py, PyAny>>,
) -> PyResult<(String, Bound<'py, PyList>)> {
    let set = crate::config::sets_arg(set.as_ref())?;
    let replicas = replica_count(replicas)?;
    let threads = threads_arg(threads)?;
    let (cfg, name) = resolve(config.as_ref(), preset, &set)?;
    let out = match out {
        Some(d) => d,
        None => launch::default_dir(&name).map_err(|e| run_err(&e))?,
    };
    let (planned, lock) = py
        .detach(|| launch::new_run(&out, &cfg, replicas, force))
        .map_err(|e| run_err(&e))?;
    let f = factory(progress);
    let results = supervise(py, || launch::execute(&cfg, planned, threads, f))?;
    drop(lock);
    let results = results.map_err(|e| run_err(&e))?;
    Ok((out.display().to_string(), outcome(py, results, &out)?))
}

/// `polytube.resume`'s work: continues the stopped (or finished, to extend it with
/// `set=["dynamics.steps=…"]`) run in `dir`. Returns the replicas' summaries.
#[pyfunction]
#[pyo3(signature = (dir, threads=None, progress=false, set=None))]
pub fn _resume<'py>(
    py: Python<'py>,
    dir: PathBuf,
    threads: Option<i64>,
    progress: bool,
    set: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyList>> {
    let set = crate::config::sets_arg(set.as_ref())?;
    let threads = threads_arg(threads)?;
    let (cfg, planned, lock) = py
        .detach(|| launch::plan_resume(&dir, &set))
        .map_err(|e| run_err(&e))?;
    let f = factory(progress);
    let results = supervise(py, || launch::execute(&cfg, planned, threads, f))?;
    drop(lock);
    let results = results.map_err(|e| run_err(&e))?;
    outcome(py, results, &dir)
}

/// Reads a `timeseries.csv`: its header's column names and an `(rows, columns)` float64
/// array (Rust's exact parsing of the shortest round-trip numbers written). A last line
/// without its line end (a run killed while writing it) is left out.
#[pyfunction]
pub fn _read_timeseries<'py>(
    py: Python<'py>,
    path: PathBuf,
) -> PyResult<(Vec<String>, Bound<'py, PyArray2<f64>>)> {
    let shown = path.display().to_string();
    let (header, values, cols) = py
        .detach(|| -> Result<_, String> {
            let text = std::fs::read_to_string(&path)
                .map_err(|e| format!("cannot read `{shown}`: {e}"))?;
            let mut lines = text.split_inclusive('\n');
            let header: Vec<String> = match lines.next() {
                Some(h) if h.ends_with('\n') => h.trim_end().split(',').map(String::from).collect(),
                _ => return Err(format!("`{shown}`: no header line")),
            };
            let cols = header.len();
            let mut values = Vec::new();
            for (i, line) in lines.enumerate() {
                if !line.ends_with('\n') {
                    break;
                }
                let line = line.trim_end();
                let before = values.len();
                for field in line.split(',') {
                    let v: f64 = field.trim().parse().map_err(|_| {
                        format!("{shown}:{}: expected a number, found {field:?}", i + 2)
                    })?;
                    values.push(v);
                }
                if values.len() - before != cols {
                    return Err(format!(
                        "{shown}:{}: {} fields, but the header has {cols}",
                        i + 2,
                        values.len() - before
                    ));
                }
            }
            Ok((header, values, cols))
        })
        .map_err(bad)?;
    let rows = values.len().checked_div(cols).unwrap_or(0);
    Ok((header, array_out(py, numpy::Ix2(rows, cols), values)))
}

/// The frames of an XYZ file, one by one: `(step, time, positions, s2)` with positions an
/// `(n_vertices, 3)` float64 array and `s2` the per-vertex hinge sine (`None` when the
/// file has no such column; `step` and `time` `None` when its comment lines lack them).
#[pyclass(module = "polytube._polytube")]
pub struct _Frames {
    reader: Mutex<FrameReader<BufReader<File>>>,
}

#[pymethods]
impl _Frames {
    #[new]
    #[pyo3(signature = (path, vertices=None))]
    fn new(path: PathBuf, vertices: Option<usize>) -> PyResult<_Frames> {
        let expected = vertices.map(|v| ExpectedCount {
            vertices: v,
            context: "the run's model".to_string(),
        });
        let reader = FrameReader::open(&path, expected).map_err(|e| bad(e.to_string()))?;
        Ok(_Frames {
            reader: Mutex::new(reader),
        })
    }

    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    #[allow(clippy::type_complexity)]
    fn __next__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<
        Option<(
            Option<u64>,
            Option<f64>,
            Bound<'py, PyArray2<f64>>,
            Option<Bound<'py, numpy::PyArray1<f64>>>,
        )>,
    > {
        let next = py.detach(|| {
            let mut r = self.reader.lock().unwrap_or_else(|p| p.into_inner());
            r.next()
        });
        match next {
            None => Ok(None),
            Some(Err(e)) => Err(bad(e.to_string())),
            Some(Ok(f)) => {
                let s2 = f.scalar("s2").map(|s| numpy::PyArray1::from_slice(py, s));
                Ok(Some((f.step, f.time, vectors_out(py, &f.positions), s2)))
            }
        }
    }
}

/// Reads the `config.toml` of a run directory (`dir/config.toml`, or the parent's for a
/// replica folder) as a `Config`.
#[pyfunction]
pub fn _run_config(dir: PathBuf) -> PyResult<Config> {
    let names = polytube_io::run_files::names::CONFIG;
    let own = dir.join(names);
    let path = if own.is_file() {
        own
    } else {
        match dir.parent().map(|p| p.join(names)) {
            Some(p) if p.is_file() => p,
            _ => {
                return Err(bad(format!(
                    "`{}` is not a run directory: it has no {names}",
                    dir.display()
                )))
            }
        }
    };
    let config =
        polytube_io::config::RunConfig::from_file(&path).map_err(crate::config::config_err)?;
    Ok(Config {
        config,
        name: "run".to_string(),
    })
}

/// Whether a run's stop flag is set (a Ctrl-C being handled, or a caller's request).
#[pyfunction]
pub fn _stop_requested() -> Option<usize> {
    stop_flag().requested()
}
