//! `polytube reproduce FIG... [--quick | --standard | --full] [--out DIR]`.

use crate::commands::sweep::SlurmArgs;
use crate::progress::Terminal;
use anyhow::Result;
use clap::Args;
use polytube_core::Precision;
use polytube_reproduce::{figures, reproduce, Fidelity, Settings};
use std::path::PathBuf;

/// Arguments of `polytube reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Figures to compute (`fig1` … `fig10`, or `all`).
    pub figures: Vec<String>,
    /// Every figure in a few minutes in all (checks the pipeline).
    #[arg(long, conflicts_with_all = ["standard", "full"])]
    pub quick: bool,
    /// About an hour on 2 cores (the default).
    #[arg(long, conflicts_with = "full")]
    pub standard: bool,
    /// The paper's statistics.
    #[arg(long)]
    pub full: bool,
    /// Output folder (one sub-folder per figure). A figure there whose summary.json
    /// records another fidelity (the committed standard results under `reproduction/`)
    /// is refused unless --overwrite.
    #[arg(long, default_value = "reproduction")]
    pub out: PathBuf,
    /// Replace the results of a figure computed at another fidelity.
    #[arg(long, alias = "force")]
    pub overwrite: bool,
    /// Threads for parallel runs (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// The precision of every run a figure makes (`dynamics.precision`): f64 or mixed
    /// (validated by the mixed-precision figure; its runs live apart, in runs/FIDELITY-mixed).
    #[arg(long, default_value = "f64", value_parser = ["f64", "mixed"])]
    pub precision: String,
    /// Write the figures' sweeps as Slurm job arrays (FOLDER/slurm.sh, one task per lane
    /// group) instead of running them; run the same command without it to draw the
    /// figures once the arrays have finished.
    #[arg(long)]
    pub emit_slurm: bool,
    /// The job arrays' Slurm options.
    #[command(flatten)]
    pub slurm: SlurmArgs,
    /// List the figures and exit.
    #[arg(long)]
    pub list: bool,
}

/// Runs `polytube reproduce`.
pub fn run(args: &ReproduceArgs) -> Result<()> {
    if args.list {
        for f in figures() {
            println!("{:<8} {:<10} {}", f.id, f.paper, f.what);
        }
        return Ok(());
    }
    let fidelity = if args.quick {
        Fidelity::Quick
    } else if args.full {
        Fidelity::Full
    } else {
        Fidelity::Standard
    };
    let ids = if args.figures.is_empty() {
        vec!["all".to_string()]
    } else {
        args.figures.clone()
    };
    let settings = Settings {
        fidelity,
        precision: if args.precision == "mixed" {
            Precision::Mixed
        } else {
            Precision::F64
        },
        threads: polytube_runs::launch::check_threads(args.threads)?,
        overwrite: args.overwrite,
        cluster: if args.emit_slurm {
            Some(args.slurm.options()?)
        } else {
            None
        },
    };
    reproduce(&ids, &settings, &args.out, &Terminal::default())
}
