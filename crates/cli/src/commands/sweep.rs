//! `polytube sweep PLAN.toml`: a grid of parameter points × replicas, run locally in
//! parallel or split into tasks for a cluster (`--list-tasks`, `--task I`,
//! `--emit-slurm`), and `polytube sweep collect DIR`. The plan format, the seeds and the
//! folder layout are described in [`polytube_runs::sweep`].

use crate::progress::Terminal;
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use polytube_io::error::InputError;
use polytube_runs::sweep::{self, files, Plan, Sweep};
use std::path::{Path, PathBuf};

/// Arguments of `polytube sweep`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    /// `collect DIR`: merge the finished tasks of a sweep folder.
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
    #[arg(long, conflicts_with_all = ["task", "emit_slurm"])]
    pub list_tasks: bool,
    /// Run only task (point) I, all its replicas, in this process; resumes a started one,
    /// skips a finished one.
    #[arg(long, value_name = "I", conflicts_with = "emit_slurm")]
    pub task: Option<usize>,
    /// Print an sbatch job-array script that runs every task, one per array index.
    #[arg(long)]
    pub emit_slurm: bool,
    /// Slurm partition (with --emit-slurm).
    #[arg(long, requires = "emit_slurm")]
    pub partition: Option<String>,
    /// Slurm time limit per task, [D-]HH:MM:SS (with --emit-slurm).
    #[arg(long, requires = "emit_slurm", value_name = "HH:MM:SS")]
    pub time: Option<String>,
    /// CPUs per task (with --emit-slurm; default: the plan's replicas).
    #[arg(long, requires = "emit_slurm")]
    pub cpus: Option<usize>,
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
}

/// Runs `polytube sweep`.
pub fn run(args: &SweepArgs) -> Result<()> {
    if let Some(SweepAction::Collect { dir }) = &args.action {
        return collect(dir);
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
    if args.emit_slurm {
        // Writes nothing: the tasks set the sweep folder up themselves, and the script
        // says to create the log folder before submitting.
        let script = slurm_script(&sweep, plan_path, args)?;
        print!("{script}");
        return Ok(());
    }
    let tasks: Vec<usize> = match args.task {
        Some(i) => {
            if i >= sweep.points.len() {
                return Err(InputError::new(format!(
                    "--task {i}: the plan has {} task{} (0 … {})",
                    sweep.points.len(),
                    if sweep.points.len() == 1 { "" } else { "s" },
                    sweep.points.len() - 1
                ))
                .into());
            }
            vec![i]
        }
        None => (0..sweep.points.len()).collect(),
    };
    crate::signals::install()?;
    sweep.setup()?;
    eprintln!(
        "polytube sweep `{}`: {} point{} × {} replica{}, {} → {}",
        sweep.plan.name,
        sweep.points.len(),
        if sweep.points.len() == 1 { "" } else { "s" },
        sweep.plan.replicas,
        if sweep.plan.replicas == 1 { "" } else { "s" },
        match args.task {
            Some(i) => format!("task {i}"),
            None => "all tasks".to_string(),
        },
        sweep.out.display()
    );
    let report = sweep.run_tasks(&tasks, threads, &Terminal::default())?;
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
            tasks.len(),
            list.join("; ")
        );
    }
    if args.task.is_some() {
        println!(
            "task {} {} → {}",
            tasks[0],
            if report.skipped == 1 {
                "was already done"
            } else {
                "done"
            },
            sweep.point_dir(tasks[0]).display()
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

/// Quotes a word for the shell (single quotes).
fn sh_quote(s: &str) -> String {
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

/// Checks a Slurm time limit: `[D-]HH:MM:SS` (also `MM:SS` is refused, to be explicit).
fn check_time(t: &str) -> Result<(), InputError> {
    let bad = || {
        InputError::new(format!(
            "--time {t}: expected [D-]HH:MM:SS, e.g. 02:00:00 or 1-12:00:00"
        ))
    };
    let (days, hms) = match t.split_once('-') {
        Some((d, rest)) => (Some(d), rest),
        None => (None, t),
    };
    if let Some(d) = days {
        if d.is_empty() || !d.chars().all(|c| c.is_ascii_digit()) {
            return Err(bad());
        }
    }
    let parts: Vec<&str> = hms.split(':').collect();
    if parts.len() != 3
        || parts
            .iter()
            .any(|p| p.is_empty() || !p.chars().all(|c| c.is_ascii_digit()))
        || parts[1].len() > 2
        || parts[2].len() > 2
    {
        return Err(bad());
    }
    let (m, s) = (
        parts[1].parse::<u32>().map_err(|_| bad())?,
        parts[2].parse::<u32>().map_err(|_| bad())?,
    );
    if m >= 60 || s >= 60 {
        return Err(bad());
    }
    Ok(())
}

/// The sbatch script of a sweep: one array index per task.
fn slurm_script(sweep: &Sweep, plan_path: &Path, args: &SweepArgs) -> Result<String> {
    if let Some(t) = &args.time {
        check_time(t)?;
    }
    if let Some(p) = &args.partition {
        if p.is_empty()
            || !p
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | ','))
        {
            return Err(InputError::new(format!(
                "--partition {p}: expected letters, digits, `_`, `-`, `.` or `,`"
            ))
            .into());
        }
    }
    let cpus = args.cpus.unwrap_or(sweep.plan.replicas);
    if cpus == 0 {
        return Err(InputError::new("--cpus must be at least 1").into());
    }
    let exe = std::env::current_exe().context("cannot find this program's path")?;
    let plan = absolute(plan_path)?;
    let out = absolute(&sweep.out)?;
    let n = sweep.points.len();
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "# polytube sweep `{}`: {n} task{} ({} replica{} each), one per array index.\n",
        sweep.plan.name,
        if n == 1 { "" } else { "s" },
        sweep.plan.replicas,
        if sweep.plan.replicas == 1 { "" } else { "s" }
    ));
    s.push_str(&format!(
        "# Submit with `mkdir -p {} && sbatch SCRIPT` (Slurm writes the tasks' logs there\n",
        sh_quote(&out.join(files::SLURM).display().to_string())
    ));
    s.push_str(
        "# and does not create the folder); when every task has finished, merge them with\n",
    );
    s.push_str(&format!(
        "#   {} sweep collect {}\n",
        sh_quote(&exe.display().to_string()),
        sh_quote(&out.display().to_string())
    ));
    s.push_str("# A task that hit its time limit continues from its checkpoint when resubmitted\n");
    s.push_str(&format!(
        "# (e.g. `sbatch --array=I SCRIPT`); `{} sweep PLAN --list-tasks` maps indices to points.\n",
        exe.file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_else(|| "polytube".into())
    ));
    s.push_str(&format!("#SBATCH --job-name={}\n", sweep.plan.name));
    s.push_str(&format!("#SBATCH --array=0-{}\n", n - 1));
    s.push_str("#SBATCH --ntasks=1\n");
    s.push_str(&format!("#SBATCH --cpus-per-task={cpus}\n"));
    if let Some(t) = &args.time {
        s.push_str(&format!("#SBATCH --time={t}\n"));
    }
    if let Some(p) = &args.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    s.push_str(&format!(
        "#SBATCH --output={}/%A_%a.out\n",
        out.join(files::SLURM).display()
    ));
    s.push_str("set -euo pipefail\n");
    s.push_str(&format!(
        "exec {} sweep {} --task \"$SLURM_ARRAY_TASK_ID\" --out {} --threads \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\"\n",
        sh_quote(&exe.display().to_string()),
        sh_quote(&plan.display().to_string()),
        sh_quote(&out.display().to_string())
    ));
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_limits() {
        for ok in ["02:00:00", "1-12:30:00", "100:00:00"] {
            assert!(check_time(ok).is_ok(), "{ok}");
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
    }

    #[test]
    fn quoting() {
        assert_eq!(sh_quote("a b"), "'a b'");
        assert_eq!(sh_quote("it's"), r"'it'\''s'");
    }
}
