//! A sweep as a Slurm job array: one array task per lane group of a point, the script
//! that submits it with the collect after it, and the estimate of each task's time.
//!
//! # Tasks of the array
//!
//! A point's replicas are cut into groups of [`lanes_for`] their precision (8 in double
//! precision, 16 in mixed), in replica order; array task `K` is the `K`-th such group,
//! points in order ([`Sweep::array_tasks`]). A full group runs in the SIMD lanes of one
//! thread, so a task asks for one CPU. A point whose replicas are too few for lanes to pay
//! off ([`lanes_pay_off`]) runs them one by one, and its task asks for a CPU per replica.
//!
//! # The script
//!
//! [`emit_slurm`] sets the sweep folder up (as the tasks would: the plan copy and
//! `index.json`), creates its log folder `DIR/slurm/` (Slurm opens a task's `--output`
//! before the task runs, and does not create folders) and writes `DIR/slurm.sh`:
//!
//! - `sbatch DIR/slurm.sh` submits the array; task `K` runs `polytube sweep PLAN --out DIR
//!   --array-task K --log DIR/slurm/A_K.out`, which resumes a started replica from its
//!   checkpoint and skips a finished one;
//! - `bash DIR/slurm.sh [SBATCH OPTIONS]` (outside Slurm) submits the array with the
//!   options (e.g. `--array=3` to resubmit task 3) and then `polytube sweep collect DIR`
//!   as a job that depends on it (`--dependency=afterok:ARRAY`), and prints both job ids.
//!
//! The logs are opened in append mode, so that a requeued task adds to its log. A task
//! that fails exits non-zero (Slurm's `FAILED`, its exit code in `scontrol show job`), and
//! its replicas' `failure.json` name the error and the log, which `index.json`,
//! `polytube sweep status DIR` and `collect` show.

use super::files;
use super::folder::Sweep;
use crate::rundir::lanes_pay_off;
use anyhow::{Context, Result};
use polytube_core::ensemble::lanes_for;
use polytube_core::{Ensemble, Simulation};
use polytube_io::config::RunConfig;
use polytube_io::error::InputError;
use polytube_io::fsio::write_atomic;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// One task of the job array: replicas `replicas` of point `point`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ArrayTask {
    /// The point's index.
    pub point: usize,
    /// Its replicas run by this task.
    pub replicas: Range<usize>,
}

impl ArrayTask {
    /// Whether its replicas run in SIMD lanes (else one by one, a thread each).
    pub fn in_lanes(&self, config: &RunConfig) -> bool {
        lanes_pay_off(self.replicas.len(), config.dynamics.precision)
    }
}

impl Sweep {
    /// The tasks of the job array, in order: each point's replicas in groups of
    /// [`lanes_for`] its precision.
    pub fn array_tasks(&self) -> Vec<ArrayTask> {
        let mut tasks = Vec::new();
        for (spec, config) in &self.points {
            let lanes = lanes_for(config.dynamics.precision);
            let r = self.plan.replicas;
            for start in (0..r).step_by(lanes) {
                tasks.push(ArrayTask {
                    point: spec.index,
                    replicas: start..(start + lanes).min(r),
                });
            }
        }
        tasks
    }
}

/// What a cluster user chooses for the job array.
#[derive(Debug, Clone, Default)]
pub struct SlurmOptions {
    /// `--partition`.
    pub partition: Option<String>,
    /// `--account`.
    pub account: Option<String>,
    /// `--time` per task, `[D-]HH:MM:SS`.
    pub time: Option<String>,
    /// `--mem` per task, e.g. `2G` or `500M`.
    pub mem: Option<String>,
    /// `--cpus-per-task` (default: one per lane group, a thread per replica not in lanes).
    pub cpus: Option<usize>,
    /// At most this many tasks at once (`--array=0-N%K`).
    pub throttle: Option<usize>,
    /// The `polytube` program the tasks run.
    pub exe: PathBuf,
}

/// What [`emit_slurm`] wrote.
#[derive(Debug, Clone)]
pub struct Emitted {
    /// The script, `DIR/slurm.sh`.
    pub path: PathBuf,
    /// Its text.
    pub script: String,
    /// Lines for the user: the estimate of each task's time, and warnings.
    pub notes: Vec<String>,
}

/// Quotes a word for the shell (single quotes).
pub fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// An absolute form of `p` (without resolving links, so that it also names a file that
/// does not exist yet).
fn absolute(p: &Path) -> Result<PathBuf> {
    if p.is_absolute() {
        return Ok(p.to_path_buf());
    }
    Ok(std::env::current_dir()
        .context("cannot read the current folder")?
        .join(p))
}

/// Checks a Slurm time limit, `[D-]HH:MM:SS`, and returns it in seconds.
pub fn check_time(t: &str) -> Result<u64, InputError> {
    let bad = || {
        InputError::new(format!(
            "--time {t}: expected [D-]HH:MM:SS, e.g. 02:00:00 or 1-12:00:00"
        ))
    };
    let digits = |p: &str| !p.is_empty() && p.chars().all(|c| c.is_ascii_digit());
    let (days, hms) = match t.split_once('-') {
        Some((d, rest)) => (Some(d), rest),
        None => (None, t),
    };
    let days = match days {
        Some(d) if !digits(d) => return Err(bad()),
        Some(d) => d.parse::<u64>().map_err(|_| bad())?,
        None => 0,
    };
    let parts: Vec<&str> = hms.split(':').collect();
    if parts.len() != 3
        || !parts.iter().all(|p| digits(p))
        || parts[1].len() > 2
        || parts[2].len() > 2
    {
        return Err(bad());
    }
    let n = |p: &str| p.parse::<u64>().map_err(|_| bad());
    let (h, m, s) = (n(parts[0])?, n(parts[1])?, n(parts[2])?);
    if m >= 60 || s >= 60 {
        return Err(bad());
    }
    Ok(((days * 24 + h) * 60 + m) * 60 + s)
}

/// A duration as Slurm writes a time limit: `[D-]HH:MM:SS`.
pub fn slurm_time(seconds: f64) -> String {
    let s = seconds.max(0.0).ceil() as u64;
    let (d, h, m, s) = (s / 86_400, s / 3600 % 24, s / 60 % 60, s % 60);
    if d > 0 {
        format!("{d}-{h:02}:{m:02}:{s:02}")
    } else {
        format!("{h:02}:{m:02}:{s:02}")
    }
}

/// Checks a name Slurm takes (partition, account): letters, digits, `_ - . ,`.
fn check_name(flag: &str, v: &str) -> Result<(), InputError> {
    if v.is_empty()
        || !v
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | ','))
    {
        return Err(InputError::new(format!(
            "--{flag} {v}: expected letters, digits, `_`, `-`, `.` or `,`"
        )));
    }
    Ok(())
}

/// Checks a memory size as `--mem` takes it: a number with an optional K, M, G or T.
fn check_mem(v: &str) -> Result<(), InputError> {
    let num = v.trim_end_matches(['K', 'M', 'G', 'T']);
    if num.is_empty() || !num.chars().all(|c| c.is_ascii_digit()) || v.len() - num.len() > 1 {
        return Err(InputError::new(format!(
            "--mem {v}: expected a size such as 500M or 2G"
        )));
    }
    Ok(())
}

/// The measured seconds of one step of `config` for `replicas` replicas in lanes (one
/// group), or one replica alone: steps are timed on this machine for about a quarter of a
/// second.
fn step_seconds(config: &RunConfig, replicas: usize, lanes: bool) -> Result<f64> {
    let budget = Duration::from_millis(250);
    let (model, dynamics) = (&config.model, &config.dynamics);
    let time = |step: &mut dyn FnMut() -> Result<()>| -> Result<f64> {
        step()?; // the first step allocates
        let t = Instant::now();
        let mut n = 0u32;
        while n < 20 || (t.elapsed() < budget && n < 100_000) {
            step()?;
            n += 1;
        }
        Ok(t.elapsed().as_secs_f64() / f64::from(n))
    };
    if lanes {
        let ids: Vec<u64> = (0..replicas as u64).collect();
        let mut e = Ensemble::new(model, dynamics, &ids, None)?;
        time(&mut || Ok(e.step()?))
    } else {
        let mut s = Simulation::new(model, dynamics, 0, None)?;
        time(&mut || Ok(s.step()?))
    }
}

/// Each task's estimated seconds on this machine (or why it could not be measured), and
/// the measured cost per lane-step of each distinct model, as lines.
fn estimate(sweep: &Sweep, tasks: &[ArrayTask], cpus: usize) -> (Vec<Option<f64>>, Vec<String>) {
    // Tasks that run the same model the same way cost the same per step.
    let mut measured: BTreeMap<String, Result<f64, String>> = BTreeMap::new();
    let mut lines = Vec::new();
    let mut out = Vec::new();
    for t in tasks {
        let config = &sweep.points[t.point].1;
        let lanes = t.in_lanes(config);
        let n = t.replicas.len();
        let mut d = config.dynamics.clone();
        (d.t, d.seed, d.steps) = (0.0, 0, 0);
        let key = format!("{:?}{:?}{lanes}{n}", config.model, d);
        let cost = measured.entry(key).or_insert_with(|| {
            let r = step_seconds(config, n, lanes).map_err(|e| polytube_io::error::one_line(&e));
            let what = format!(
                "N = {}, {}, {}",
                config.model.n,
                config.dynamics.precision.name(),
                if lanes {
                    format!("{n} replicas in lanes")
                } else {
                    "one replica".to_string()
                }
            );
            lines.push(match &r {
                Ok(s) => format!(
                    "{what}: {:.3} ms per step, {:.0} ns per lane-step",
                    s * 1e3,
                    s * 1e9
                        / if lanes {
                            lanes_for(config.dynamics.precision)
                        } else {
                            1
                        } as f64
                ),
                Err(e) => format!("{what}: cannot time a step ({e})"),
            });
            r
        });
        out.push(cost.as_ref().ok().map(|s| {
            // Replicas not in lanes run one by one on the task's CPUs.
            let rounds = if lanes { 1 } else { n.div_ceil(cpus) };
            s * config.dynamics.steps as f64 * rounds as f64
        }));
    }
    (out, lines)
}

/// Sets the sweep folder up for a cluster: the folder and its log folder `DIR/slurm/`,
/// and the job-array script `DIR/slurm.sh` (see the module's documentation), which runs
/// the plan at `plan_path` (as the tasks will read it) with the program `opts.exe`.
/// Times each distinct model's step on this machine for the estimate of each task's time.
pub fn emit_slurm(sweep: &Sweep, plan_path: &Path, opts: &SlurmOptions) -> Result<Emitted> {
    let limit = opts.time.as_deref().map(check_time).transpose()?;
    if let Some(p) = &opts.partition {
        check_name("partition", p)?;
    }
    if let Some(a) = &opts.account {
        check_name("account", a)?;
    }
    if let Some(m) = &opts.mem {
        check_mem(m)?;
    }
    if opts.cpus == Some(0) {
        return Err(InputError::new("--cpus must be at least 1").into());
    }
    if opts.throttle == Some(0) {
        return Err(InputError::new("--throttle must be at least 1").into());
    }
    let tasks = sweep.array_tasks();
    let mut notes = Vec::new();
    let default_cpus = tasks
        .iter()
        .map(|t| {
            if t.in_lanes(&sweep.points[t.point].1) {
                1
            } else {
                t.replicas.len()
            }
        })
        .max()
        .unwrap_or(1);
    let cpus = opts.cpus.unwrap_or(default_cpus);
    if let Some((spec, config)) = sweep.points.first() {
        let lanes = lanes_for(config.dynamics.precision);
        let r = sweep.plan.replicas;
        if !r.is_multiple_of(lanes) {
            notes.push(format!(
                "note: replicas = {r} leave {} of the {lanes} lanes of a {} group empty (point {}'s last task); a multiple of {lanes} fills them",
                lanes - r % lanes,
                config.dynamics.precision.name(),
                spec.index
            ));
        }
    }
    sweep.setup()?;
    let out = absolute(&sweep.out)?;
    let logs = out.join(files::SLURM);
    std::fs::create_dir_all(&logs)
        .with_context(|| format!("cannot create `{}`", logs.display()))?;
    let (secs, cost_lines) = estimate(sweep, &tasks, cpus);
    notes.push("measured on this machine:".to_string());
    notes.extend(cost_lines.iter().map(|l| format!("  {l}")));
    let longest = secs
        .iter()
        .enumerate()
        .filter_map(|(k, s)| s.map(|s| (k, s)))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    let estimate_line = match longest {
        Some((k, s)) => {
            let shortest = secs.iter().flatten().copied().fold(f64::INFINITY, f64::min);
            notes.push(format!(
                "estimated time per task: {} … {} (the longest: task {k}); with a margin, e.g. --time {}",
                slurm_time(shortest),
                slurm_time(s),
                slurm_time(1.5 * s + 60.0)
            ));
            if let Some(l) = limit {
                if (l as f64) < s {
                    notes.push(format!(
                        "warning: --time {} is shorter than task {k}'s estimate ({}): such tasks stop at the limit and continue from their checkpoints when resubmitted",
                        opts.time.as_deref().unwrap_or(""),
                        slurm_time(s)
                    ));
                }
            }
            format!(
                "# Estimated time per task on the machine that wrote this script: {} … {}.\n",
                slurm_time(shortest),
                slurm_time(s)
            )
        }
        None => String::new(),
    };
    let exe = sh_quote(&opts.exe.display().to_string());
    let plan = sh_quote(&absolute(plan_path)?.display().to_string());
    let out_q = sh_quote(&out.display().to_string());
    let logs_q = sh_quote(&logs.display().to_string());
    let script_path = out.join(files::SLURM_SCRIPT);
    let n = tasks.len();
    let name = &sweep.plan.name;
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "# polytube sweep `{name}`: {} point{} × {} replica{} as {n} array task{}, one lane\n# group each ({} replicas in the SIMD lanes of a thread; `--list-array` maps tasks to points).\n",
        sweep.points.len(),
        plural(sweep.points.len()),
        sweep.plan.replicas,
        plural(sweep.plan.replicas),
        plural(n),
        sweep
            .points
            .first()
            .map_or(8, |(_, c)| lanes_for(c.dynamics.precision)),
    ));
    s.push_str(&estimate_line);
    s.push_str(&format!(
        "# Submit the array, then the collect as a job after it: bash {}\n",
        sh_quote(&script_path.display().to_string())
    ));
    s.push_str(&format!(
        "# (or the array alone: sbatch SCRIPT, and when it has finished: {exe} sweep collect {out_q}).\n"
    ));
    s.push_str(
        "# A task cancelled or out of time continues from its checkpoint when resubmitted:\n\
         # bash SCRIPT --array=I (that task, and a collect after it).\n",
    );
    s.push_str(&format!("#SBATCH --job-name={name}\n"));
    s.push_str(&format!(
        "#SBATCH --array=0-{}{}\n",
        n.saturating_sub(1),
        opts.throttle.map(|k| format!("%{k}")).unwrap_or_default()
    ));
    let mut common = format!("#SBATCH --ntasks=1\n#SBATCH --cpus-per-task={cpus}\n");
    for (flag, v) in [
        ("time", &opts.time),
        ("mem", &opts.mem),
        ("partition", &opts.partition),
        ("account", &opts.account),
    ] {
        if let Some(v) = v {
            common.push_str(&format!("#SBATCH --{flag}={v}\n"));
        }
    }
    s.push_str(&common);
    s.push_str(&format!(
        "#SBATCH --output={}/%A_%a.out\n#SBATCH --open-mode=append\n",
        logs.display()
    ));
    s.push_str("set -euo pipefail\n");
    s.push_str("if [ -z \"${SLURM_JOB_ID:-}\" ]; then\n");
    s.push_str(&format!("  mkdir -p {logs_q}\n"));
    s.push_str("  array=$(sbatch --parsable \"$@\" \"$0\")\n  array=${array%%;*}\n");
    let collect_opts: Vec<String> = common
        .lines()
        .filter_map(|l| l.strip_prefix("#SBATCH "))
        .filter(|o| !o.starts_with("--cpus-per-task"))
        .map(str::to_string)
        .collect();
    s.push_str(&format!(
        "  collect=$(sbatch --parsable --dependency=afterok:\"$array\" --job-name={name}-collect {} --output={} --wrap={})\n",
        collect_opts.join(" "),
        sh_quote(&format!("{}/collect_%j.out", logs.display())),
        sh_quote(&format!("exec {exe} sweep collect {out_q}"))
    ));
    s.push_str(
        "  echo \"submitted array job $array and collect job $collect (it runs when every task of $array has succeeded)\"\n  exit 0\nfi\n",
    );
    s.push_str(&format!(
        "exec {exe} sweep {plan} --out {out_q} --array-task \"$SLURM_ARRAY_TASK_ID\" --threads \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\" --log {logs_q}/\"${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}.out\"\n"
    ));
    write_atomic(&script_path, s.as_bytes())?;
    Ok(Emitted {
        path: script_path,
        script: s,
        notes,
    })
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_limits() {
        for (ok, secs) in [
            ("02:00:00", 7200),
            ("1-12:30:00", 131_400),
            ("100:00:00", 360_000),
        ] {
            assert_eq!(check_time(ok).unwrap(), secs, "{ok}");
            assert_eq!(check_time(&slurm_time(secs as f64)).unwrap(), secs, "{ok}");
        }
        for bad in [
            "2h",
            "1:00",
            "00:61:00",
            "-01:00:00",
            "a-01:00:00",
            "01:00:00:00",
        ] {
            assert!(check_time(bad).is_err(), "{bad}");
        }
        assert_eq!(slurm_time(59.2), "00:01:00");
        assert_eq!(slurm_time(90_061.0), "1-01:01:01");
    }

    #[test]
    fn sizes_and_names() {
        for ok in ["500M", "2G", "1024", "1T"] {
            assert!(check_mem(ok).is_ok(), "{ok}");
        }
        for bad in ["", "2 G", "G", "2GB", "-1M"] {
            assert!(check_mem(bad).is_err(), "{bad}");
        }
        assert!(check_name("account", "lab-01_x").is_ok());
        assert!(check_name("account", "a b").is_err());
    }

    #[test]
    fn quoting() {
        assert_eq!(sh_quote("a b"), "'a b'");
        assert_eq!(sh_quote("it's"), r"'it'\''s'");
    }
}
