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
use polytube_io::fsio::write_atomic;
use polytube_io::run_files::{names, RunState};
use std::path::{Path, PathBuf};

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

/// A fresh default run directory name, `runs/NAME-YYYYmmdd-HHMMSS[-k]`.
pub fn default_dir(name: &str) -> Result<PathBuf> {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let stamp = polytube_io::util::utc_stamp(secs);
    let base = PathBuf::from("runs");
    for k in 0..1000 {
        let d = if k == 0 {
            base.join(format!("{name}-{stamp}"))
        } else {
            base.join(format!("{name}-{stamp}-{k}"))
        };
        if !d.exists() {
            return Ok(d);
        }
    }
    anyhow::bail!("cannot find a free run directory name under runs/")
}

/// Creates `dir`, or checks that it is empty; with `force`, removes the run files (and
/// replica folders) of a previous run in it, and nothing else.
pub fn prepare_dir(dir: &Path, force: bool) -> Result<()> {
    if dir.exists() {
        if !dir.is_dir() {
            return Err(InputError::new(format!(
                "`{}` exists and is not a directory",
                dir.display()
            ))
            .into());
        }
        let mut entries = std::fs::read_dir(dir)
            .with_context(|| format!("cannot read `{}`", dir.display()))?
            .peekable();
        if entries.peek().is_some() {
            if !force {
                return Err(InputError::new(format!(
                    "run directory `{}` is not empty: choose another --out, resume it with --resume, or pass --force to replace it",
                    dir.display()
                ))
                .into());
            }
            for e in std::fs::read_dir(dir)? {
                let e = e?;
                let name = e.file_name().to_string_lossy().into_owned();
                let run_file = [
                    names::CONFIG,
                    names::TRAJECTORY,
                    names::TIMESERIES,
                    names::CHECKPOINT,
                    names::FINAL,
                    names::SUMMARY,
                ]
                .contains(&name.as_str())
                    || name.ends_with(".tmp");
                if run_file {
                    std::fs::remove_file(e.path())?;
                } else if name.starts_with("replica-") && e.path().is_dir() {
                    std::fs::remove_dir_all(e.path())?;
                }
            }
        }
    } else {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create `{}`", dir.display()))?;
    }
    Ok(())
}

/// Prepares `out` for a new run of `config` with `replicas` replicas (see
/// [`prepare_dir`] for `force`), writes its `config.toml` and returns the replicas to run.
pub fn new_run(
    out: &Path,
    config: &RunConfig,
    replicas: usize,
    force: bool,
) -> Result<Vec<Planned>> {
    prepare_dir(out, force)?;
    let text = config.to_toml_string().map_err(InputError::from)?;
    write_atomic(&out.join(names::CONFIG), text.as_bytes())?;
    Ok(replica_dirs(out, replicas)?
        .into_iter()
        .enumerate()
        .map(|(r, d)| (d, r as u64, false))
        .collect())
}

/// Reads the stopped run in `dir` back, with `sets` applied (only `dynamics.steps` and the
/// checkpoint and progress settings may change), rewrites its `config.toml` if they
/// changed it, and returns the configuration and the replicas to continue.
pub fn plan_resume(dir: &Path, sets: &[String]) -> Result<(RunConfig, Vec<Planned>)> {
    let cfg_path = dir.join(names::CONFIG);
    if !cfg_path.exists() {
        return Err(InputError::new(format!(
            "`{}` is not a run directory: it has no {}",
            dir.display(),
            names::CONFIG
        ))
        .into());
    }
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
    if config != base {
        let text = config.to_toml_string().map_err(InputError::from)?;
        write_atomic(&cfg_path, text.as_bytes())?;
    }
    let mut jobs = Vec::new();
    if dir.join(names::CHECKPOINT).exists() {
        jobs.push((dir.to_path_buf(), 0, true));
    } else {
        let mut reps: Vec<PathBuf> = std::fs::read_dir(dir)?
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|p| {
                p.is_dir()
                    && p.file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with("replica-"))
            })
            .collect();
        reps.sort();
        if reps.is_empty() {
            return Err(InputError::new(format!(
                "`{}` has no {} to resume from",
                dir.display(),
                names::CHECKPOINT
            ))
            .into());
        }
        for (r, d) in reps.into_iter().enumerate() {
            let has = d.join(names::CHECKPOINT).exists();
            jobs.push((d, r as u64, has));
        }
    }
    Ok((config, jobs))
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
    let cfg_path = dir.join(names::CONFIG);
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
    if jobs.is_empty() {
        return Ok(());
    }
    first_error(execute(config, jobs, threads, progress)?)
}
