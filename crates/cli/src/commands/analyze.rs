//! `polytube analyze RUN_DIR [RUN_DIR...]`: every observable from one or several
//! run directories (replicas pooled), with errors, the theory beside it,
//! `analysis.json` and the figures. The work is done by [`polytube_runs::analysis`]; this file
//! only reads the flags and prints.

use anyhow::Result;
use clap::Args;
use polytube_analysis::observables::KinkOrientation;
use polytube_runs::analysis::{self, AnalysisOptions};
use std::path::PathBuf;

/// Arguments of `polytube analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// Run directories to pool: each one written by `polytube run`, or a directory holding
    /// `replica-*` run directories (`polytube run --replicas R`).
    #[arg(required = true, value_name = "RUN_DIR")]
    pub run_dirs: Vec<PathBuf>,
    /// Output directory for analysis.json and the figures (default: RUN_DIR/analysis of the
    /// first RUN_DIR).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Start of the fit range of D_phi, in tau (with --t-max; default: 1 % of a block).
    #[arg(long, value_name = "T", requires = "t_max")]
    pub t_min: Option<f64>,
    /// End of the fit range of D_phi, in tau (with --t-min; default: 10 % of a block).
    #[arg(long, value_name = "T", requires = "t_min")]
    pub t_max: Option<f64>,
    /// Histogram bins of phi mod 2 pi/P for V(phi).
    #[arg(long, default_value_t = 50)]
    pub bins: usize,
    /// Steps of equilibration to discard at the start of every replica (default: 10 % of
    /// the steps its time series records).
    #[arg(long, value_name = "STEPS")]
    pub skip: Option<u64>,
    /// How far the confostack must move, in protofilament spacings (more than 0.5, at
    /// most 1), for a counted confostack-kink.
    #[arg(long, value_name = "SPACINGS", default_value_t = polytube_analysis::observables::KINK_THRESHOLD)]
    pub kink_threshold: f64,
    /// Where the ring orientations of the counted kinks come from: `classified` (the
    /// hinges classified curved) or `weighted` (every hinge by how far it is bent).
    #[arg(long, value_enum, default_value_t = Orientation::Classified)]
    pub kink_orientation: Orientation,
    /// Print analysis.json instead of the human summary.
    #[arg(long)]
    pub json: bool,
}

/// `--kink-orientation`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Orientation {
    /// The circular mean of the columns of the hinges classified curved.
    Classified,
    /// Every column's direction weighted by clamp(s/s*, 0, 1).
    Weighted,
}

/// Runs `polytube analyze`.
pub fn analyze(args: &AnalyzeArgs) -> Result<()> {
    let opts = AnalysisOptions {
        skip: args.skip,
        fit_range: args.t_min.zip(args.t_max),
        bins: args.bins,
        kink_threshold: args.kink_threshold,
        kink_orientation: match args.kink_orientation {
            Orientation::Classified => KinkOrientation::Classified,
            Orientation::Weighted => KinkOrientation::Weighted,
        },
    };
    opts.validate()?;
    let set = analysis::discover(&args.run_dirs)?;
    let out = match &args.out {
        Some(d) => d.clone(),
        None => args.run_dirs[0].join("analysis"),
    };
    let mut result = analysis::analyze(&set, &opts)?;
    polytube_viz::analysis_plots::write_outputs(&mut result, &out)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&result.report)?);
    } else {
        print!("{}", analysis::summary_text(&result.report));
        println!(
            "wrote analysis.json and {} figure files to {}",
            result.report.plots.len(),
            out.display()
        );
    }
    Ok(())
}
