//! Starting, resuming and completing runs in run directories: what `polytube run` does,
//! for any program.
//!
//! [`new_run`] prepares a fresh directory (and its replica folders) and writes the
//! resolved configuration; [`plan_resume`] reads a stopped run back; [`ensure_run`] brings
//! a directory to a configuration's step count whatever state it is in (for
//! reproductions and scripts); [`execute`] runs the jobs through the one scheduler
//! ([`crate::schedule`]).

use crate::progress::ProgressFactory;
use crate::rundir::Summary;
use crate::schedule::{run_jobs, Job};
use anyhow::{Context, Result};
use polytube_io::config::RunConfig;
use polytube_io::error::InputError;
use polytube_io::fsio::{claim_dir, is_tmp_of, write_atomic, DirLock, LOCK_FILE};
use polytube_io::run_files::{names, RunState};
use std::path::{Path, PathBuf};

/// The most threads a run or sweep takes: this many times the cores the system has.
pub const THREADS_PER_CORE: usize = 4;

/// Checks a `--threads` value: at least 1 and at most [`THREADS_PER_CORE`] × the cores
/// available (more only cost time to start and switch between).
pub fn check_threads(threads: Option<usize>) -> Result<Option<usize>, InputError> {
    let Some(t) = threads else {
        return Ok(None);
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let limit = THREADS_PER_CORE * cores;
    if t == 0 {
        return Err(InputError::new("--threads must be at least 1"));
    }
    if t > limit {
        return Err(InputError::new(format!(
            "--threads {t}: at most {limit} ({THREADS_PER_CORE} × the {cores} cores of this machine)"
        )));
    }
    Ok(Some(t))
}

/// Checks a `--replicas` value: from 1 to [`crate::sweep::MAX_REPLICAS`] (each replica is
/// a folder, checked before any is made).
pub fn check_replicas(replicas: usize) -> Result<usize, InputError> {
    let max = crate::sweep::MAX_REPLICAS;
    if replicas == 0 || replicas > max {
        return Err(InputError::new(format!(
            "--replicas {replicas}: expected an integer from 1 to {max}"
        )));
    }
    Ok(replicas)
}

/// A replica of a planned run: its directory, index, and whether it resumes.
pub type Planned = (PathBuf, u64, bool);

/// The replica directories of a run in `out`: `out` itself for one replica, else
/// `out/replica-000`, `replica-001`, … (created).
pub fn replica_dirs(out: &Path, replicas: usize) -> Result<Vec<PathBuf>> {
    if replicas == 1 {
        return Ok(vec![out.to_path_buf()]);
    }
    (0..replicas)
        .map(|r| {
            let d = out.join(format!("replica-{r:03}"));
            std::fs::create_dir_all(&d)
                .with_context(|| format!("cannot create `{}`", d.display()))?;
            Ok(d)
        })
        .collect()
}

/// Claims a fresh default run directory, `runs/NAME-YYYYmmdd-HHMMSS[-k]`: creates it with
/// `create_dir` (which only one process can do for a name) and tries the next suffix when
/// another process got there first, so runs started together never share a directory.
pub fn default_dir(name: &str) -> Result<PathBuf> {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let stamp = polytube_io::util::utc_stamp(secs);
    let base = PathBuf::from("runs");
    for k in 0..10_000 {
        let d = if k == 0 {
            base.join(format!("{name}-{stamp}"))
        } else {
            base.join(format!("{name}-{stamp}-{k}"))
        };
        if claim_dir(&d)? {
            return Ok(d);
        }
    }
    anyhow::bail!("cannot find a free run directory name under runs/")
}

/// The files polytube writes in a run directory, by name.
const RUN_FILES: [&str; 6] = [
    names::CONFIG,
    names::TRAJECTORY,
    names::TIMESERIES,
    names::CHECKPOINT,
    names::FINAL,
    names::SUMMARY,
];

/// Whether `name` is a file polytube writes in a run directory: a run file, a temporary
/// of one, or the lock file.
fn is_own_file(name: &str) -> bool {
    RUN_FILES.contains(&name) || name == LOCK_FILE || RUN_FILES.iter().any(|f| is_tmp_of(name, f))
}

/// Whether `name` is a replica folder's name, `replica-NNN`.
fn is_replica_name(name: &str) -> bool {
    name.strip_prefix("replica-")
        .is_some_and(|d| d.len() >= 3 && d.bytes().all(|b| b.is_ascii_digit()))
}

/// Whether `path` (a `config.toml`) is one polytube wrote: the fully resolved form that
/// reading and writing it back gives, byte for byte.
fn is_own_config(path: &Path) -> bool {
    let Ok(text) = std::fs::read_to_string(path) else {
        return false;
    };
    RunConfig::from_file(path)
        .ok()
        .and_then(|c| c.to_toml_string().ok())
        .is_some_and(|t| t == text)
}

/// The first `limit` bytes of `path` (fewer if it is shorter), empty if it cannot be read.
fn head(path: &Path, limit: u64) -> Vec<u8> {
    use std::io::Read;
    let mut buf = Vec::new();
    let _ = std::fs::File::open(path).and_then(|f| f.take(limit).read_to_end(&mut buf));
    buf
}

/// Whether the run file `name` at `path` (a regular file) holds what polytube writes there:
/// a `config.toml` in the resolved form, the checkpoint's magic, the time series' header,
/// XYZ frames of a run, a run's summary; trajectories and time series may be empty (a run
/// stopped at once), and temporaries are polytube's by their names.
fn is_own_content(path: &Path, name: &str) -> bool {
    let first_lines = |text: &[u8], n: usize| -> Vec<String> {
        String::from_utf8_lossy(text)
            .lines()
            .take(n)
            .map(str::to_string)
            .collect()
    };
    match name {
        names::CONFIG => is_own_config(path),
        names::CHECKPOINT => head(path, 8).starts_with(b"PTUBECK"),
        names::TIMESERIES => {
            let h = head(path, 4096);
            let first = first_lines(&h, 1);
            h.is_empty()
                || first
                    .first()
                    .is_some_and(|l| polytube_io::run_files::is_timeseries_header(l))
        }
        names::TRAJECTORY | names::FINAL => {
            let h = head(path, 4096);
            let lines = first_lines(&h, 2);
            (h.is_empty() && name == names::TRAJECTORY)
                || (lines.len() == 2
                    && lines[0].trim().parse::<u64>().is_ok()
                    && lines[1].contains("Properties=species:S:1:pos:R:3")
                    && lines[1].contains("Step="))
        }
        names::SUMMARY => serde_json::from_slice::<serde_json::Value>(&head(path, 1 << 20))
            .ok()
            .is_some_and(|v| {
                ["steps", "energy", "rings"]
                    .iter()
                    .all(|k| v.get(k).is_some())
            }),
        _ => RUN_FILES.iter().any(|f| is_tmp_of(name, f)),
    }
}

/// Removes polytube's files from the folder `dir` (a run or replica folder) for
/// `--force`, by name, and nothing else; replica folders inside are emptied the same way
/// and removed when nothing else was in them. A run file that polytube did not write (its
/// content is not what polytube writes there, [`is_own_content`]) or a symbolic link in
/// a run file's place is refused, not removed, before anything is removed.
fn remove_own_files(dir: &Path, top: bool) -> Result<()> {
    refuse_foreign_files(dir, top)?;
    remove_checked_files(dir, top)
}

/// The entries of the folder `dir`: name, path and type (of the entry itself, a symbolic
/// link not followed).
fn entries(dir: &Path) -> Result<Vec<(String, PathBuf, std::fs::FileType)>> {
    let cannot = || format!("cannot read `{}`", dir.display());
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).with_context(cannot)? {
        let e = e.with_context(cannot)?;
        let path = e.path();
        let kind = e
            .file_type()
            .with_context(|| format!("cannot read `{}`", path.display()))?;
        out.push((e.file_name().to_string_lossy().into_owned(), path, kind));
    }
    Ok(out)
}

/// The refusal of `--force` in `dir` (and its replica folders when `top`): the first run
/// file that polytube did not write, or a symbolic link in the place of one.
fn refuse_foreign_files(dir: &Path, top: bool) -> Result<()> {
    for (name, path, kind) in entries(dir)? {
        if !is_own_file(&name) {
            if top && kind.is_dir() && is_replica_name(&name) {
                refuse_foreign_files(&path, false)?;
            }
            continue;
        }
        let why = if kind.is_symlink() {
            "is a symbolic link, which polytube never writes through"
        } else if kind.is_file() && (name == LOCK_FILE || is_own_content(&path, &name)) {
            continue;
        } else {
            "was not written by polytube"
        };
        return Err(InputError::new(format!(
            "`{}` {why}: --force keeps it; move it away or choose another --out",
            path.display()
        ))
        .into());
    }
    Ok(())
}

/// [`remove_own_files`] once [`refuse_foreign_files`] found nothing to refuse.
fn remove_checked_files(dir: &Path, top: bool) -> Result<()> {
    for (name, path, kind) in entries(dir)? {
        if kind.is_file() && is_own_file(&name) && name != LOCK_FILE {
            std::fs::remove_file(&path)
                .with_context(|| format!("cannot remove `{}`", path.display()))?;
        } else if top && kind.is_dir() && is_replica_name(&name) {
            remove_checked_files(&path, false)?;
            let rest = std::fs::read_dir(&path)
                .with_context(|| format!("cannot read `{}`", path.display()))?
                .filter_map(|e| e.ok())
                .any(|e| e.file_name() != LOCK_FILE);
            if !rest {
                let lock = path.join(LOCK_FILE);
                if lock.exists() {
                    // A lock file that another process holds means a live run: keep it.
                    let held = std::fs::File::open(&lock)
                        .map(|f| f.try_lock().is_err())
                        .unwrap_or(false);
                    if held {
                        continue;
                    }
                    let _ = std::fs::remove_file(&lock);
                }
                std::fs::remove_dir(&path)
                    .with_context(|| format!("cannot remove `{}`", path.display()))?;
            }
        }
    }
    Ok(())
}

/// Creates `dir`, or checks that it is empty (but for a lock file); with `force`, removes
/// the files polytube writes (run files, their temporaries, replica folders of nothing
/// else) and nothing else. Returns the lock of the directory, held while the guard lives:
/// another process preparing or running in it gets an error naming this one's pid.
pub fn prepare_dir(dir: &Path, force: bool) -> Result<DirLock> {
    if dir.exists() && !dir.is_dir() {
        return Err(
            InputError::new(format!("`{}` exists and is not a directory", dir.display())).into(),
        );
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create `{}`", dir.display()))?;
    let lock = DirLock::acquire(dir)?;
    let occupied = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read `{}`", dir.display()))?
        .filter_map(|e| e.ok())
        .any(|e| e.file_name() != LOCK_FILE);
    if occupied {
        if !force {
            return Err(InputError::new(format!(
                "run directory `{}` is not empty: choose another --out, resume it with --resume, or pass --force to replace it",
                dir.display()
            ))
            .into());
        }
        remove_own_files(dir, true)?;
    }
    Ok(lock)
}

/// Prepares `out` for a new run of `config` with `replicas` replicas (see
/// [`prepare_dir`] for `force`), makes its replica folders, writes its `config.toml` and
/// returns the replicas to run and the directory's lock (keep it while they run).
pub fn new_run(
    out: &Path,
    config: &RunConfig,
    replicas: usize,
    force: bool,
) -> Result<(Vec<Planned>, DirLock)> {
    let lock = prepare_dir(out, force)?;
    let text = config.to_toml_string().map_err(InputError::from)?;
    // The replica folders first: a config.toml means they exist.
    let dirs = replica_dirs(out, replicas)?;
    write_atomic(&out.join(names::CONFIG), text.as_bytes())?;
    let planned = dirs
        .into_iter()
        .enumerate()
        .map(|(r, d)| (d, r as u64, false))
        .collect();
    Ok((planned, lock))
}

/// Counts the newlines in the first `len` bytes of `path`.
fn count_lines(path: &Path, len: u64) -> Result<u64> {
    use std::io::{BufRead, Read};
    let f =
        std::fs::File::open(path).with_context(|| format!("cannot open `{}`", path.display()))?;
    let mut r = std::io::BufReader::with_capacity(1 << 16, f).take(len);
    let mut n = 0u64;
    loop {
        let buf = r
            .fill_buf()
            .with_context(|| format!("cannot read `{}`", path.display()))?;
        if buf.is_empty() {
            return Ok(n);
        }
        n += buf.iter().filter(|&&b| b == b'\n').count() as u64;
        let k = buf.len();
        r.consume(k);
    }
}

/// Checks that the files of the stopped run in `dir` hold what `config`'s output intervals
/// give up to the checkpoint's step (a row every `timeseries_every` steps, a frame every
/// `trajectory_every`), so that the intervals are those the run was made with.
fn check_intervals(dir: &Path, config: &RunConfig, state: &RunState) -> Result<()> {
    let step = state.sim.step;
    let expect = |every: u64| step.checked_div(every).map_or(0, |k| k + 1);
    let cfg = dir.join(names::CONFIG);
    let ts = dir.join(names::TIMESERIES);
    let rows = count_lines(&ts, state.timeseries_len)?.saturating_sub(1);
    let every = config.output.timeseries_every;
    if rows != expect(every) {
        return Err(InputError::new(format!(
            "`{}` gives output.timeseries_every = {every}, but `{}` holds {rows} rows at step {step} (that interval gives {}): the run was made with another interval, which cannot change on --resume",
            cfg.display(),
            ts.display(),
            expect(every)
        ))
        .into());
    }
    let tr = dir.join(names::TRAJECTORY);
    let per_frame = state.sim.x.len() as u64 + 2;
    let frames = count_lines(&tr, state.trajectory_len)? / per_frame;
    let every = config.output.trajectory_every;
    if frames != expect(every) {
        return Err(InputError::new(format!(
            "`{}` gives output.trajectory_every = {every}, but `{}` holds {frames} frames at step {step} (that interval gives {}): the run was made with another interval, which cannot change on --resume",
            cfg.display(),
            tr.display(),
            expect(every)
        ))
        .into());
    }
    Ok(())
}

/// Reads the stopped run in `dir` back, with `sets` applied (only `dynamics.steps`
/// (upward) and the checkpoint and progress settings may change), checks its
/// `config.toml` against every checkpoint (each model and dynamics value, the output
/// intervals against the files, the steps against those done), rewrites `config.toml` if
/// the sets changed it, and returns the configuration, the replicas to continue (a replica
/// stopped before its first checkpoint starts afresh) and the directory's lock.
pub fn plan_resume(dir: &Path, sets: &[String]) -> Result<(RunConfig, Vec<Planned>, DirLock)> {
    let cfg_path = dir.join(names::CONFIG);
    if !cfg_path.is_file() {
        return Err(InputError::new(format!(
            "`{}` is not a run directory: it has no {}",
            dir.display(),
            names::CONFIG
        ))
        .into());
    }
    let lock = DirLock::acquire(dir)?;
    let base =
        RunConfig::resolve(Some(&cfg_path), None, &[] as &[&str]).map_err(InputError::from)?;
    let config = RunConfig::resolve(Some(&cfg_path), None, sets).map_err(InputError::from)?;
    // The sampling intervals stay: rows and frames already written follow them.
    let mut frozen = config.clone();
    frozen.dynamics.steps = base.dynamics.steps;
    frozen.output.checkpoint_every = base.output.checkpoint_every;
    frozen.output.checkpoint_seconds = base.output.checkpoint_seconds;
    frozen.output.progress = base.output.progress;
    if frozen != base {
        return Err(InputError::new(
            "--resume: only dynamics.steps, output.checkpoint_every, output.checkpoint_seconds and output.progress may be changed with --set",
        )
        .into());
    }
    let mut jobs = Vec::new();
    let mut reps: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read `{}`", dir.display()))?
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir() && is_replica_name(&e.file_name().to_string_lossy()))
        .map(|e| e.path())
        .collect();
    reps.sort();
    if dir.join(names::CHECKPOINT).exists() || reps.is_empty() {
        reps = vec![dir.to_path_buf()];
    }
    for (r, d) in reps.into_iter().enumerate() {
        let cp = d.join(names::CHECKPOINT);
        let has = cp.exists();
        if has {
            let state = RunState::read(&cp).map_err(|e| InputError::new(format!("{e:#}")))?;
            crate::rundir::check_checkpoint(&config, &state, r as u64, &cp)?;
            check_intervals(&d, &config, &state)?;
        }
        jobs.push((d, r as u64, has));
    }
    if config != base {
        let text = config.to_toml_string().map_err(InputError::from)?;
        write_atomic(&cfg_path, text.as_bytes())?;
    }
    Ok((config, jobs, lock))
}

/// Runs the planned replicas of `config` through the scheduler, reporting to a progress
/// of `progress` (each finished replica as an item, with [`Summary::text`]). Returns
/// (replica, directory, result) in replica order.
pub fn execute(
    config: &RunConfig,
    planned: Vec<Planned>,
    threads: Option<usize>,
    progress: &dyn ProgressFactory,
) -> Result<Vec<(u64, PathBuf, Result<Summary>)>> {
    let jobs: Vec<Job> = planned
        .iter()
        .map(|(dir, replica, resume)| Job {
            dir: dir.clone(),
            replica: *replica,
            config,
            resume: *resume,
        })
        .collect();
    let total = config.dynamics.steps * jobs.len() as u64;
    let report = progress.start(total, jobs.len(), config.output.progress);
    let many = jobs.len() > 1;
    let done = |i: usize, r: &Result<Summary>| {
        let j = &jobs[i];
        report.item_done(&match r {
            Ok(s) => s.text(j.replica, &j.dir, many),
            Err(e) => format!("replica {} ({}): {e:#}", j.replica, j.dir.display()),
        });
    };
    let results = run_jobs(&jobs, threads, report.as_ref(), &done)?;
    report.finish();
    let mut out: Vec<(u64, PathBuf, Result<Summary>)> = planned
        .into_iter()
        .zip(results)
        .map(|((dir, r, _), res)| (r, dir, res))
        .collect();
    out.sort_by_key(|r| r.0);
    Ok(out)
}

/// The first error of [`execute`]'s results, if any.
pub fn first_error(results: Vec<(u64, PathBuf, Result<Summary>)>) -> Result<()> {
    match results.into_iter().find_map(|(_, _, r)| r.err()) {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Brings the run directory `dir` to `config`'s step count: starts it, resumes it after an
/// interruption, extends it when only `dynamics.steps` grew, or leaves it when done. A
/// directory holding a run of another configuration is replaced. For programs that drive
/// runs (reproductions, sweeps).
pub fn ensure_run(
    dir: &Path,
    config: &RunConfig,
    replicas: usize,
    threads: Option<usize>,
    progress: &dyn ProgressFactory,
) -> Result<()> {
    let (_lock, jobs) = plan_ensured(dir, config, replicas)?;
    if jobs.is_empty() {
        return Ok(());
    }
    first_error(execute(config, jobs, threads, progress)?)
}

/// [`ensure_run`] of many run directories at once, one replica each with its own
/// configuration (seeds or parameters that differ): their jobs run together, scheduled as
/// a sweep's are (those whose configurations differ only in the seed share SIMD lanes
/// where lanes pay off).
pub fn ensure_runs(
    runs: &[(PathBuf, RunConfig)],
    threads: Option<usize>,
    progress: &dyn ProgressFactory,
) -> Result<()> {
    let mut locks = Vec::new();
    let mut jobs = Vec::new();
    for (dir, config) in runs {
        let (lock, planned) = plan_ensured(dir, config, 1)?;
        locks.push(lock);
        jobs.extend(planned.into_iter().map(|(dir, replica, resume)| Job {
            dir,
            replica,
            config,
            resume,
        }));
    }
    if jobs.is_empty() {
        return Ok(());
    }
    let total: u64 = jobs.iter().map(|j| j.config.dynamics.steps).sum();
    let report = progress.start(total, jobs.len(), false);
    let results = run_jobs(&jobs, threads, report.as_ref(), &|_, _| {})?;
    report.finish();
    results.into_iter().try_for_each(|r| r.map(drop))
}

/// What [`ensure_run`] does before it runs: `dir` set up for `config` (replaced when it
/// holds another configuration), and the replicas still to run, with the directory's
/// lock.
fn plan_ensured(
    dir: &Path,
    config: &RunConfig,
    replicas: usize,
) -> Result<(DirLock, Vec<Planned>)> {
    let cfg_path = dir.join(names::CONFIG);
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create `{}`", dir.display()))?;
    let lock = DirLock::acquire(dir)?;
    let same = RunConfig::from_file(&cfg_path).ok().is_some_and(|old| {
        let mut a = old.clone();
        a.dynamics.steps = config.dynamics.steps;
        a == *config && old.dynamics.steps <= config.dynamics.steps
    });
    if !same {
        prepare_dir(dir, true)?;
        let text = config.to_toml_string().map_err(InputError::from)?;
        write_atomic(&cfg_path, text.as_bytes())?;
    } else if RunConfig::from_file(&cfg_path).ok().as_ref() != Some(config) {
        let text = config.to_toml_string().map_err(InputError::from)?;
        write_atomic(&cfg_path, text.as_bytes())?;
    }
    let mut jobs = Vec::new();
    for (r, d) in replica_dirs(dir, replicas)?.into_iter().enumerate() {
        let cp = d.join(names::CHECKPOINT);
        let resume = cp.exists();
        if resume {
            let state = RunState::read(&cp)?;
            if state.sim.step >= config.dynamics.steps && d.join(names::SUMMARY).exists() {
                continue;
            }
        }
        jobs.push((d, r as u64, resume));
    }
    Ok((lock, jobs))
}
