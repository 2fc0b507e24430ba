//! `polytube sweep PLAN.toml`: a grid of parameter points × replicas, run locally in
//! parallel or split into tasks for a cluster (`--list-tasks`, `--task I`,
//! `--emit-slurm`), and `polytube sweep collect DIR`. The plan format, the seeds and the
//! folder layout are described in [`polytube_runs::sweep`].

use crate::progress::Terminal;
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use polytube_io::error::InputError;
use polytube_runs::sweep::{self, Plan, Sweep};
use std::path::{Path, PathBuf};

/// Arguments of `polytube sweep`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    /// `collect DIR`: merge the finished tasks of a sweep folder; `status DIR`: show them.
    #[command(subcommand)]
    pub action: Option<SweepAction>,
    /// The plan (TOML; see the docs of the sweep module or examples/sweep-wobble.toml).
    #[arg(required = true)]
    pub plan: Option<PathBuf>,
    /// Output folder (default: sweeps/NAME, NAME from the plan).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Print one line per task: index, parameters, folder (tab-separated).
    #[arg(long, conflicts_with_all = ["task", "array_task", "emit_slurm", "list_array"])]
    pub list_tasks: bool,
    /// Print one line per task of the `--emit-slurm` job array: its index, point,
    /// replicas (first-last), folder (tab-separated).
    #[arg(long, conflicts_with_all = ["task", "array_task", "emit_slurm"])]
    pub list_array: bool,
    /// Run only task (point) I, all its replicas, in this process; resumes a started one,
    /// skips a finished one.
    #[arg(long, value_name = "I", conflicts_with_all = ["emit_slurm", "array_task"])]
    pub task: Option<usize>,
    /// Run only task K of the `--emit-slurm` job array (one lane group of a point; see
    /// --list-array), as --task runs a point.
    #[arg(long, value_name = "K", conflicts_with = "emit_slurm")]
    pub array_task: Option<usize>,
    /// The path of this process's log, recorded with a replica that fails (the Slurm
    /// script passes its task's log).
    #[arg(long, value_name = "PATH", conflicts_with = "emit_slurm")]
    pub log: Option<String>,
    /// Set the output folder up for a cluster and write DIR/slurm.sh, a Slurm job array
    /// of one task per lane group (printed too); prints the estimated time per task.
    #[arg(long)]
    pub emit_slurm: bool,
    /// The job array's Slurm options.
    #[command(flatten)]
    pub slurm: SlurmArgs,
}

/// The options of a Slurm job array (with --emit-slurm).
#[derive(Debug, Args, Default)]
pub struct SlurmArgs {
    /// Slurm partition (with --emit-slurm).
    #[arg(long, requires = "emit_slurm")]
    pub partition: Option<String>,
    /// Slurm account (with --emit-slurm).
    #[arg(long, requires = "emit_slurm")]
    pub account: Option<String>,
    /// Slurm time limit per task, [D-]HH:MM:SS (with --emit-slurm; the estimate printed
    /// helps to choose it).
    #[arg(long, requires = "emit_slurm", value_name = "HH:MM:SS")]
    pub time: Option<String>,
    /// Memory per task, e.g. 2G (with --emit-slurm).
    #[arg(long, requires = "emit_slurm")]
    pub mem: Option<String>,
    /// CPUs per task (with --emit-slurm; default: one per lane group, one per replica
    /// that does not run in lanes).
    #[arg(long, requires = "emit_slurm")]
    pub cpus: Option<usize>,
    /// At most K tasks of the array at once (with --emit-slurm).
    #[arg(long, requires = "emit_slurm", value_name = "K")]
    pub throttle: Option<usize>,
}

impl SlurmArgs {
    /// The library's options, for this program.
    pub fn options(&self) -> Result<sweep::SlurmOptions> {
        Ok(sweep::SlurmOptions {
            partition: self.partition.clone(),
            account: self.account.clone(),
            time: self.time.clone(),
            mem: self.mem.clone(),
            cpus: self.cpus,
            throttle: self.throttle,
            exe: std::env::current_exe().context("cannot find this program's path")?,
        })
    }
}

/// The subcommands of `polytube sweep`.
#[derive(Debug, Subcommand)]
pub enum SweepAction {
    /// Check that every task of a sweep folder finished and merge them into
    /// DIR/collected.json.
    Collect {
        /// The sweep folder.
        dir: PathBuf,
    },
    /// Print every point's status from the files of a sweep folder (a failed one with
    /// its error and log), refreshing DIR/index.json.
    Status {
        /// The sweep folder.
        dir: PathBuf,
    },
}

/// Runs `polytube sweep`.
pub fn run(args: &SweepArgs) -> Result<()> {
    match &args.action {
        Some(SweepAction::Collect { dir }) => return collect(dir),
        Some(SweepAction::Status { dir }) => return status(dir),
        None => {}
    }
    let Some(plan_path) = &args.plan else {
        return Err(InputError::new("sweep: give a plan file, or `collect DIR`").into());
    };
    let threads = polytube_runs::launch::check_threads(args.threads)?;
    let plan = Plan::from_file(plan_path)?;
    let sweep = Sweep::new(plan, args.out.as_deref())?;
    if args.list_tasks {
        for (spec, _) in &sweep.points {
            println!(
                "{}\t{}\t{}",
                spec.index,
                spec.params_text(),
                sweep.point_dir(spec.index).display()
            );
        }
        return Ok(());
    }
    if args.list_array {
        for (k, t) in sweep.array_tasks().iter().enumerate() {
            println!(
                "{k}\t{}\t{}-{}\t{}",
                t.point,
                t.replicas.start,
                t.replicas.end - 1,
                sweep.point_dir(t.point).display()
            );
        }
        return Ok(());
    }
    if args.emit_slurm {
        let emitted = sweep::emit_slurm(&sweep, plan_path, &args.slurm.options()?)?;
        print!("{}", emitted.script);
        for n in &emitted.notes {
            eprintln!("{n}");
        }
        eprintln!(
            "wrote {}: submit it with `bash {}` (the array, then the collect after it)",
            emitted.path.display(),
            emitted.path.display()
        );
        return Ok(());
    }
    let range_of = |n: usize, what: &str, flag: &str, i: usize| -> Result<()> {
        if i >= n {
            return Err(InputError::new(format!(
                "{flag} {i}: the plan has {n} {what}{} (0 … {})",
                if n == 1 { "" } else { "s" },
                n.saturating_sub(1)
            ))
            .into());
        }
        Ok(())
    };
    let parts: Vec<(usize, std::ops::Range<usize>)> = match (args.task, args.array_task) {
        (Some(i), _) => {
            range_of(sweep.points.len(), "task", "--task", i)?;
            vec![(i, 0..sweep.plan.replicas)]
        }
        (None, Some(k)) => {
            let all = sweep.array_tasks();
            range_of(all.len(), "array task", "--array-task", k)?;
            vec![(all[k].point, all[k].replicas.clone())]
        }
        (None, None) => (0..sweep.points.len())
            .map(|i| (i, 0..sweep.plan.replicas))
            .collect(),
    };
    let single = args.task.is_some() || args.array_task.is_some();
    crate::signals::install()?;
    sweep.setup()?;
    eprintln!(
        "polytube sweep `{}`: {} point{} × {} replica{}, {} → {}",
        sweep.plan.name,
        sweep.points.len(),
        if sweep.points.len() == 1 { "" } else { "s" },
        sweep.plan.replicas,
        if sweep.plan.replicas == 1 { "" } else { "s" },
        match (args.task, args.array_task) {
            (Some(i), _) => format!("task {i}"),
            (None, Some(k)) => format!(
                "array task {k} (point {}, replicas {}-{})",
                parts[0].0,
                parts[0].1.start,
                parts[0].1.end - 1
            ),
            (None, None) => "all tasks".to_string(),
        },
        sweep.out.display()
    );
    let report = sweep.run_parts(&parts, threads, &Terminal::default(), args.log.as_deref())?;
    if let Some(signal) = polytube_runs::rundir::stop_flag().requested() {
        return Err(polytube_io::error::Interrupted {
            signal: i32::try_from(signal).unwrap_or(1),
            message: format!(
                "{}: the sweep's runs stopped and saved their state; continue with the same command",
                crate::signals::name(i32::try_from(signal).unwrap_or(1))
            ),
        }
        .into());
    }
    if !report.failed.is_empty() {
        let list: Vec<String> = report
            .failed
            .iter()
            .map(|(i, m)| format!("point {i}: {m}"))
            .collect();
        anyhow::bail!(
            "{} of {} tasks failed ({}); their last checkpoints are kept: run the sweep again to continue",
            report.failed.len(),
            parts.len(),
            list.join("; ")
        );
    }
    if single {
        println!(
            "task {} {} → {}",
            match args.array_task {
                Some(k) => format!("{k} (point {})", parts[0].0),
                None => parts[0].0.to_string(),
            },
            if report.skipped == 1 {
                "was already done"
            } else {
                "done"
            },
            sweep.point_dir(parts[0].0).display()
        );
        return Ok(());
    }
    collect(&sweep.out)
}

fn collect(dir: &Path) -> Result<()> {
    let (path, points) = sweep::collect(dir)?;
    println!(
        "collected {points} point{} → {}",
        if points == 1 { "" } else { "s" },
        path.display()
    );
    Ok(())
}

fn status(dir: &Path) -> Result<()> {
    let sweep = Sweep::new(sweep::folder_plan(dir)?, Some(dir))?;
    sweep.write_index()?;
    let mut counts = std::collections::BTreeMap::new();
    for (spec, _) in &sweep.points {
        let (st, failure) = sweep.status_and_failure(spec.index)?;
        *counts.entry(st.name()).or_insert(0) += 1;
        print!(
            "{}\t{}\t{}\t{}",
            spec.index,
            st.name(),
            spec.params_text(),
            sweep.point_dir(spec.index).display()
        );
        if st == sweep::PointStatus::Partial {
            let target = sweep.points[spec.index].1.dynamics.steps;
            let mut steps = Vec::new();
            for d in sweep::replica_dirs(&sweep.point_dir(spec.index), sweep.plan.replicas) {
                steps.push(match sweep::replica_state(&d, target)? {
                    sweep::ReplicaState::Done => target,
                    sweep::ReplicaState::Resume(s) => s,
                    sweep::ReplicaState::Fresh => 0,
                });
            }
            let (lo, hi) = (steps.iter().min(), steps.iter().max());
            print!(
                "\tat step {} … {} of {target}",
                lo.unwrap_or(&0),
                hi.unwrap_or(&0)
            );
        }
        if let Some(f) = failure {
            print!(
                "\t{}\tlog: {}",
                f.error,
                f.log.as_deref().unwrap_or("(none)")
            );
        }
        println!();
    }
    let summary: Vec<String> = counts.iter().map(|(k, n)| format!("{n} {k}")).collect();
    eprintln!("{}: {}", dir.display(), summary.join(", "));
    Ok(())
}
