//! `polytube run`: a Langevin run (or several independent replicas) into a run directory,
//! and `--resume DIR` to continue one from its checkpoint.

use crate::progress::Terminal;
use anyhow::Result;
use clap::Args;
use polytube_io::config::RunConfig;
use polytube_io::error::InputError;
use polytube_runs::launch;
use std::path::PathBuf;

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
    launch::check_replicas(args.replicas)?;
    let threads = launch::check_threads(args.threads)?;
    crate::signals::install()?;
    let (config, planned, out, _lock) = match &args.resume {
        Some(dir) => {
            let (config, planned, lock) = launch::plan_resume(dir, &args.set)?;
            eprintln!("polytube run: resuming {}", dir.display());
            (config, planned, dir.clone(), lock)
        }
        None => {
            let (config, preset) =
                RunConfig::resolve_named(args.config.as_deref(), args.preset.as_deref(), &args.set)
                    .map_err(InputError::from)?;
            let out = match &args.out {
                Some(d) => d.clone(),
                None => launch::default_dir(&default_name(args))?,
            };
            let (planned, lock) = launch::new_run(&out, &config, args.replicas, args.force)?;
            let clamp = match config.dynamics.clamp_rings {
                0 => "clamp_rings = 0 (a free tube)".to_string(),
                k => format!("clamp_rings = {k}"),
            };
            eprintln!(
                "polytube run: {}, P = {}, N = {}, {} split, {clamp}, T = {}, {} steps of {} ({}), {} → {}",
                preset.map_or("no preset (the built-in defaults)".to_string(), |p| format!("preset {p}")),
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
            (config, planned, out, lock)
        }
    };
    let results = launch::execute(&config, planned, threads, &Terminal { quiet_items: true })?;
    let many = results.len() > 1;
    let mut stop = None;
    for (r, dir, res) in &results {
        match res {
            Ok(s) => println!("{}", s.text(*r, dir, many)),
            Err(e) => match polytube_io::error::interrupted(e) {
                Some(i) => {
                    stop = Some(i.signal);
                    if many {
                        eprintln!("polytube: replica {r}: {i}");
                    }
                }
                None if many => eprintln!("polytube: replica {r} ({}): {e:#}", dir.display()),
                None => {}
            },
        }
    }
    if let Some(signal) = stop {
        let what = if many {
            "the run's replicas"
        } else {
            "the run"
        };
        return Err(polytube_io::error::Interrupted {
            signal,
            message: format!(
                "{} ({}): {what} stopped and saved their state; continue with `polytube run --resume {}`",
                crate::signals::name(signal),
                results
                    .iter()
                    .find_map(|(_, _, r)| r.as_ref().err().and_then(polytube_io::error::interrupted))
                    .map(|i| i.message.clone())
                    .unwrap_or_default(),
                out.display()
            ),
        }
        .into());
    }
    launch::first_error(results)
}

/// The name of a default run directory: the config file's stem, the preset, or the
/// default preset.
fn default_name(args: &RunArgs) -> String {
    match (&args.config, &args.preset) {
        (Some(c), _) => c
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "run".into()),
        (None, Some(p)) => p.clone(),
        (None, None) => polytube_io::presets::DEFAULT_PRESET.to_string(),
    }
}
