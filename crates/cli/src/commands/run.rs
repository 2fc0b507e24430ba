//! `polytube run`: a Langevin run (or several independent replicas) into a run directory,
//! and `--resume DIR` to continue one from its checkpoint.

use crate::config::RunConfig;
use crate::error::InputError;
use crate::fsio::write_atomic;
use crate::rundir::{names, RunState, Summary};
use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Arguments of `polytube run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Configuration file (TOML); without one, the preset (default: `wobble`).
    pub config: Option<PathBuf>,
    /// Start from this preset (see `polytube presets`).
    #[arg(long)]
    pub preset: Option<String>,
    /// Override a key: `--set dynamics.T=10` (repeatable).
    #[arg(long = "set", value_name = "TABLE.KEY=VALUE")]
    pub set: Vec<String>,
    /// Run directory (default: runs/NAME-TIMESTAMP).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace the files of an existing non-empty run directory.
    #[arg(long)]
    pub force: bool,
    /// Continue the run in DIR from its checkpoint (with --set, only `dynamics.steps` and
    /// the checkpoint and progress settings may change: `--set dynamics.steps=2000000`
    /// extends it).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["config", "preset", "out", "force"])]
    pub resume: Option<PathBuf>,
    /// Independent replicas (own noise streams, run in parallel on all cores), written to
    /// DIR/replica-000, replica-001, ...
    #[arg(long, default_value_t = 1)]
    pub replicas: usize,
    /// Threads for replicas (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// Runs `polytube run`.
pub fn run(args: &RunArgs) -> Result<()> {
    if args.replicas == 0 {
        return Err(InputError::new("--replicas must be at least 1").into());
    }
    if let Some(dir) = &args.resume {
        return resume(dir, &args.set, args.threads);
    }
    let config = RunConfig::resolve(args.config.as_deref(), args.preset.as_deref(), &args.set)
        .map_err(InputError::from)?;
    let out = match &args.out {
        Some(d) => d.clone(),
        None => default_dir(args)?,
    };
    prepare_dir(&out, args.force)?;
    let text = config.to_toml_string().map_err(InputError::from)?;
    write_atomic(&out.join(names::CONFIG), text.as_bytes())?;
    let dirs = replica_dirs(&out, args.replicas)?;
    eprintln!(
        "polytube run: P = {}, N = {}, {} split, T = {}, {} steps of {} ({}), {} → {}",
        config.model.p,
        config.model.n,
        config.model.diagonals.name(),
        config.dynamics.t,
        config.dynamics.steps,
        config.dynamics.dt,
        config.dynamics.integrator.name(),
        if args.replicas == 1 {
            "1 replica".to_string()
        } else {
            format!("{} replicas", args.replicas)
        },
        out.display()
    );
    let jobs: Vec<Job> = dirs
        .into_iter()
        .enumerate()
        .map(|(r, dir)| Job {
            dir,
            replica: r as u64,
            resume: false,
        })
        .collect();
    execute(&config, jobs, args.threads)
}

struct Job {
    dir: PathBuf,
    replica: u64,
    resume: bool,
}

fn replica_dirs(out: &Path, replicas: usize) -> Result<Vec<PathBuf>> {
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

fn default_dir(args: &RunArgs) -> Result<PathBuf> {
    let name = match (&args.config, &args.preset) {
        (Some(c), _) => c
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "run".into()),
        (None, Some(p)) => p.clone(),
        (None, None) => crate::presets::DEFAULT_PRESET.to_string(),
    };
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let stamp = crate::util::utc_stamp(secs);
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

/// Brings the run directory `dir` to `config`'s step count: starts it, resumes it after an
/// interruption, extends it when only `dynamics.steps` grew, or leaves it when done. A
/// directory holding a run of another configuration is replaced. For programs that drive
/// runs (reproductions, sweeps).
pub fn ensure_run(
    dir: &Path,
    config: &RunConfig,
    replicas: usize,
    threads: Option<usize>,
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
        jobs.push(Job {
            dir: d,
            replica: r as u64,
            resume,
        });
    }
    if jobs.is_empty() {
        return Ok(());
    }
    execute(config, jobs, threads)
}

fn resume(dir: &Path, sets: &[String], threads: Option<usize>) -> Result<()> {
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
        jobs.push(Job {
            dir: dir.to_path_buf(),
            replica: 0,
            resume: true,
        });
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
            jobs.push(Job {
                dir: d,
                replica: r as u64,
                resume: has,
            });
        }
    }
    eprintln!("polytube run: resuming {}", dir.display());
    execute(&config, jobs, threads)
}

fn execute(config: &RunConfig, jobs: Vec<Job>, threads: Option<usize>) -> Result<()> {
    let total = config.dynamics.steps * jobs.len() as u64;
    let bar = ProgressReport::new(total, config.output.progress);
    let results: Mutex<Vec<(u64, PathBuf, Result<Summary>)>> = Mutex::new(Vec::new());
    let work = |job: &Job| {
        let r = run_job(config, job, &bar);
        results
            .lock()
            .expect("no panics hold this lock")
            .push((job.replica, job.dir.clone(), r));
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .context("cannot start the thread pool")?;
    // New replicas go through SIMD lanes, one ensemble per thread, when each thread gets
    // enough of them to pay for a group (which computes all its lanes whatever it holds):
    // the same files, bit for bit, as one run per replica. Replicas resumed from
    // checkpoints, which may stand at different steps, run one by one.
    let per = jobs.len().div_ceil(pool.current_num_threads().max(1));
    if crate::rundir::lanes_pay_off(per) && jobs.iter().all(|j| !j.resume) {
        let groups: Vec<&[Job]> = jobs.chunks(per).collect();
        pool.install(|| {
            groups.par_iter().for_each(|group| {
                let list: Vec<(PathBuf, u64, &RunConfig)> = group
                    .iter()
                    .map(|j| (j.dir.clone(), j.replica, config))
                    .collect();
                let progress = |n: u64| bar.inc(n);
                let out = crate::rundir::run_ensemble(&list, &progress);
                let mut res = results.lock().expect("no panics hold this lock");
                match out {
                    Ok(summaries) => {
                        for (j, s) in group.iter().zip(summaries) {
                            res.push((j.replica, j.dir.clone(), Ok(s)));
                        }
                    }
                    Err(e) => {
                        let msg = crate::error::one_line(&e);
                        let input = crate::error::exit_status(&e) == 2;
                        for j in group.iter() {
                            let err = if input {
                                anyhow::Error::new(InputError::new(msg.clone()))
                            } else {
                                anyhow::anyhow!("{msg}")
                            };
                            res.push((j.replica, j.dir.clone(), Err(err)));
                        }
                    }
                }
            })
        });
    } else {
        pool.install(|| jobs.par_iter().for_each(work));
    }
    bar.finish();
    let mut results = results.into_inner().expect("no panics hold this lock");
    results.sort_by_key(|r| r.0);
    let mut first_err = None;
    for (r, dir, res) in results {
        match res {
            Ok(s) => print_summary(r, &dir, &s, jobs.len() > 1),
            Err(e) => {
                if jobs.len() > 1 {
                    eprintln!("polytube: replica {r} ({}): {e:#}", dir.display());
                }
                first_err.get_or_insert(e);
            }
        }
    }
    match first_err {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

fn run_job(config: &RunConfig, job: &Job, bar: &ProgressReport) -> Result<Summary> {
    let progress = |n: u64| bar.inc(n);
    crate::rundir::run_replica(config, &job.dir, job.replica, job.resume, &progress)
}

fn print_summary(replica: u64, dir: &Path, s: &Summary, many: bool) {
    let head = if many {
        format!("replica {replica}: ")
    } else {
        String::new()
    };
    println!(
        "{head}{} steps (t = {:.3} τ) in {:.2} s, {:.0} steps/s → {}",
        s.steps,
        s.time,
        s.wall_seconds,
        s.steps_per_second,
        dir.display()
    );
    println!(
        "{head}E = {:.4} (stretch {:.3}, bend {:.3}, hinge {:.3}, coop {:.3}); ⟨T_kin⟩ = {}; Δφ = {}; rings: {} cylinder, {} partial, {} full",
        s.energy.total,
        s.energy.stretch_b1 + s.energy.stretch_b2 + s.energy.stretch_b3 + s.energy.stretch_b4,
        s.energy.bend_b1 + s.energy.bend_b3 + s.energy.bend_b4,
        s.energy.hinge,
        s.energy.coop,
        s.mean_kinetic_temperature
            .map(|t| format!("{t:.4}"))
            .unwrap_or_else(|| "–".into()),
        s.phi_change
            .map(|t| format!("{t:.4} rad"))
            .unwrap_or_else(|| "–".into()),
        s.rings.cylinder,
        s.rings.partial,
        s.rings.full
    );
}

/// One progress display for all replicas: a bar on a terminal, plain lines otherwise.
pub struct ProgressReport {
    bar: Option<ProgressBar>,
    total: u64,
    done: AtomicU64,
    last_line: Mutex<Instant>,
    start: Instant,
    enabled: bool,
}

impl ProgressReport {
    /// A report for `total` steps; silent when `enabled` is false.
    pub fn new(total: u64, enabled: bool) -> ProgressReport {
        let bar = (enabled && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::new(total);
            b.set_style(
                ProgressStyle::with_template(
                    "{bar:40.cyan/blue} {pos}/{len} steps  {per_sec}  ETA {eta}",
                )
                .expect("valid template"),
            );
            b
        });
        ProgressReport {
            bar,
            total,
            done: AtomicU64::new(0),
            last_line: Mutex::new(Instant::now()),
            start: Instant::now(),
            enabled,
        }
    }

    /// Counts `n` more steps done.
    pub fn inc(&self, n: u64) {
        let done = self.done.fetch_add(n, Ordering::Relaxed) + n;
        if let Some(b) = &self.bar {
            b.inc(n);
            return;
        }
        if !self.enabled {
            return;
        }
        let mut last = self.last_line.lock().expect("no panics hold this lock");
        if last.elapsed().as_secs_f64() >= 10.0 || done == self.total {
            *last = Instant::now();
            let el = self.start.elapsed().as_secs_f64();
            let rate = done as f64 / el.max(1e-9);
            let eta = (self.total - done.min(self.total)) as f64 / rate.max(1e-9);
            eprintln!(
                "progress: {done}/{} steps ({:.1} %), {rate:.0} steps/s, ETA {eta:.0} s",
                self.total,
                100.0 * done as f64 / self.total.max(1) as f64
            );
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
