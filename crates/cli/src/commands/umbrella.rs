//! `polytube umbrella PLAN.toml`: umbrella sampling along the end's azimuth φ. The plan's
//! windows run as a sweep over `bias.phi0` (locally on all cores; `--setup-only` writes
//! the folder for a cluster, whose `plan.toml` `polytube sweep --emit-slurm` runs), then
//! WHAM joins them into V(φ), ΔE and its extremes: `umbrella.json`, `umbrella.png` and
//! `.svg` (beside the plain histogram's V(φ) of `--plain` runs), `umbrella.csv`; over the
//! whole turn (`range = "turn"`) the figure spans [0, 2π) with the wells and saddles
//! marked, and `umbrella_extremes.csv` lists them. The plan format is described in
//! [`polytube_runs::umbrella`].

use crate::progress::Terminal;
use anyhow::Result;
use clap::Args;
use polytube_analysis::observables::Well;
use polytube_runs::umbrella::{self, UmbrellaPlan};
use std::path::PathBuf;

/// Arguments of `polytube umbrella`.
#[derive(Debug, Args)]
pub struct UmbrellaArgs {
    /// The umbrella plan (TOML; see examples/umbrella/N8.toml).
    pub plan: PathBuf,
    /// Output folder (default: sweeps/NAME, NAME from the plan).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Unbiased run directories whose plain histogram V(φ) goes beside the windows'.
    #[arg(long)]
    pub plain: Vec<PathBuf>,
    /// Only write the folder (plan.toml, umbrella.toml): run the windows elsewhere with
    /// `polytube sweep DIR/plan.toml --out DIR --task I` (or `--emit-slurm`).
    #[arg(long, conflicts_with = "analyze_only")]
    pub setup_only: bool,
    /// Do not run: join the windows already in the folder.
    #[arg(long)]
    pub analyze_only: bool,
}

/// Runs `polytube umbrella`.
pub fn run(args: &UmbrellaArgs) -> Result<()> {
    let threads = polytube_runs::launch::check_threads(args.threads)?;
    let plan = UmbrellaPlan::from_file(&args.plan)?;
    let sweep = umbrella::setup(&plan, args.out.as_deref())?;
    let out = sweep.out.clone();
    if args.setup_only {
        println!(
            "{} windows set up in {}: run them with `polytube sweep {} --out {}`",
            sweep.points.len(),
            out.display(),
            out.join("plan.toml").display(),
            out.display()
        );
        return Ok(());
    }
    if !args.analyze_only {
        eprintln!(
            "polytube umbrella `{}`: {} windows × {} replica{} → {}",
            plan.name,
            sweep.points.len(),
            plan.replicas,
            if plan.replicas == 1 { "" } else { "s" },
            out.display()
        );
        let report = umbrella::run_windows(&sweep, threads, &Terminal::default())?;
        if !report.failed.is_empty() {
            // Windows that share a lane group fail together with one message: say it
            // once, with the windows it belongs to.
            let mut groups: Vec<(Vec<String>, &str)> = Vec::new();
            for (i, m) in &report.failed {
                match groups.iter_mut().find(|g| g.1 == m.as_str()) {
                    Some(g) => g.0.push(i.to_string()),
                    None => groups.push((vec![i.to_string()], m.as_str())),
                }
            }
            let list: Vec<String> = groups
                .iter()
                .map(|(ids, m)| {
                    let s = if ids.len() == 1 { "" } else { "s" };
                    format!("window{s} {}: {m}", ids.join(", "))
                })
                .collect();
            anyhow::bail!(
                "{} of {} windows failed ({}); their last checkpoints are kept: run again to continue",
                report.failed.len(),
                sweep.points.len(),
                list.join("; ")
            );
        }
    }
    let report = umbrella::analyze(&out, &args.plain)?;
    let json = umbrella::write_report(&out, &report)?;
    polytube_viz::umbrella_plots::write_outputs(&report, &out)?;
    let w = &report.wham;
    println!(
        "ΔE = {:.4} ± {:.4} kB·T0 (minimum at {:.4} ± {:.4} rad, maximum at {:.4} ± {:.4} rad from a protofilament), {} windows, {} steps → {}",
        report.delta_e.value,
        report.delta_e.se_or_nan(),
        w.phase_min.value,
        w.phase_min.se_or_nan(),
        w.phase_max.value,
        w.phase_max.se_or_nan(),
        report.windows.len(),
        report.steps_total,
        json.display()
    );
    if !w.wells.is_empty() {
        let list = |ws: &[Well]| {
            ws.iter()
                .map(|e| {
                    format!(
                        "{:.3} ± {:.3} at {:.4} ± {:.4}",
                        e.v.value,
                        e.v.se_or_nan(),
                        e.phase.value,
                        e.phase.se_or_nan()
                    )
                })
                .collect::<Vec<_>>()
                .join("; ")
        };
        println!(
            "wells over the turn (V above the lowest, kB·T0, at φ rad): {}",
            list(&w.wells)
        );
        println!("saddles: {}", list(&w.saddles));
    }
    if let Some(p) = &report.plain {
        match (&p.estimate, &p.unavailable) {
            (Some(e), _) => println!(
                "plain histogram: ΔE = {:.4} ± {:.4} kB·T0 from {} steps (variance ratio plain/umbrella {:.2})",
                e.delta_e.value,
                e.delta_e.se_or_nan(),
                p.steps,
                report.variance_ratio().unwrap_or(f64::NAN)
            ),
            (None, why) => println!(
                "plain histogram: no estimate from {} steps ({})",
                p.steps,
                why.as_deref().unwrap_or("unavailable")
            ),
        }
    }
    Ok(())
}
