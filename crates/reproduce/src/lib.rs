//! `polytube reproduce`: every figure of the paper, computed.
//!
//! A figure is a [`FigureDef`]: an id (`fig1` … `fig10`), what the paper shows, and a
//! function that computes it into its own folder at a chosen [`Fidelity`], writing PNG and
//! SVG plots, the CSV data behind every curve and returning the numbers that go into the
//! figure's `summary.json` (with their errors). A figure whose `summary.json` exists at the
//! same fidelity is not recomputed; long simulations inside a figure are run directories
//! that resume from their checkpoints, so an interrupted reproduction continues where it
//! stopped. To add a figure: write its function in one of the `figs_*` modules and list it
//! in [`figures`].

mod clamped;
pub mod figs_barrier_scan;
mod figs_conformation;
mod figs_cooperativity;
mod figs_diffusion;
mod figs_nscan;
mod figs_precision;
mod figs_regime;
mod figs_seam;
mod figs_static;
mod figs_wobble;
mod measured;

use anyhow::{Context, Result};
use polytube_core::Precision;
use polytube_io::config::RunConfig;
use polytube_io::error::InputError;
use polytube_io::fsio::write_atomic;
pub use polytube_io::table::{num, write_csv};
use polytube_runs::progress::ProgressFactory;
use polytube_runs::sweep::{emit_slurm, PointStatus, SlurmOptions, Sweep};
use serde::Serialize;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How much statistics a reproduction gathers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Fidelity {
    /// Every figure in a few minutes in all: checks that the pipeline works (CI).
    Quick,
    /// About an hour on 2 cores.
    Standard,
    /// The paper's statistics (days on a workstation; use `polytube sweep` on a cluster).
    Full,
}

impl Fidelity {
    /// The name written in summaries.
    pub fn name(self) -> &'static str {
        match self {
            Fidelity::Quick => "quick",
            Fidelity::Standard => "standard",
            Fidelity::Full => "full",
        }
    }

    /// Picks the value for this fidelity.
    pub fn pick<T>(self, quick: T, standard: T, full: T) -> T {
        match self {
            Fidelity::Quick => quick,
            Fidelity::Standard => standard,
            Fidelity::Full => full,
        }
    }
}

/// How a figure treats a long study's runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Runs {
    /// Runs (or resumes) them to their end.
    ToTheEnd,
    /// Analyses them as they stand in the figure's run folder, without running them (a
    /// study of hours, extended across sessions with `polytube umbrella` or `sweep`), and
    /// leaves out what is not there.
    AsTheyStand,
}

/// What a figure function gets.
pub struct Ctx<'a> {
    /// The folder of this figure.
    pub dir: PathBuf,
    /// The folder of the simulations shared between figures, one per fidelity so that a
    /// quick reproduction never replaces the runs of a longer one (not meant to be
    /// committed: trajectories are large).
    pub runs: PathBuf,
    /// The fidelity.
    pub fidelity: Fidelity,
    /// Threads for parallel runs (None: all cores).
    pub threads: Option<usize>,
    /// How runs and sweeps report their progress.
    pub progress: &'a dyn ProgressFactory,
    /// The precision of every run a figure makes (`dynamics.precision`; the
    /// mixed-precision figure, which compares both, excepted).
    pub precision: Precision,
    /// On a cluster: a figure's sweeps are written as Slurm job arrays
    /// ([`polytube_runs::sweep::emit_slurm`]) instead of run here.
    pub cluster: Option<&'a SlurmOptions>,
}

/// The error a figure stops with when its sweep was written as a job array for a cluster
/// ([`Ctx::run_sweep`]): what to submit.
#[derive(Debug)]
pub struct Emitted(pub String);

impl std::fmt::Display for Emitted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Emitted {}

impl Ctx<'_> {
    /// A sweep plan's text in the reproduction's precision: `"dynamics.precision"` added
    /// to its `[set]` table (unchanged in double precision, the default).
    pub fn plan_text(&self, text: &str) -> String {
        match self.precision {
            Precision::F64 => text.to_string(),
            p => text.replacen(
                "[set]\n",
                &format!("[set]\n\"dynamics.precision\" = \"{}\"\n", p.name()),
                1,
            ),
        }
    }

    /// A run's configuration in the reproduction's precision.
    pub fn config(&self, cfg: &RunConfig) -> RunConfig {
        let mut c = cfg.clone();
        c.dynamics.precision = self.precision;
        c
    }

    /// Runs every task of `sweep` (its plan at `plan_path`) here, or, on a cluster, writes
    /// its job array and stops the figure with [`Emitted`] unless every task is done.
    pub fn run_sweep(&self, sweep: &Sweep, plan_path: &Path) -> Result<()> {
        let tasks: Vec<usize> = (0..sweep.points.len()).collect();
        if let Some(opts) = self.cluster {
            let mut undone = 0;
            for &i in &tasks {
                if sweep.status(i)? != PointStatus::Done {
                    undone += 1;
                }
            }
            if undone > 0 {
                let e = emit_slurm(sweep, plan_path, opts)?;
                for n in &e.notes {
                    eprintln!("{n}");
                }
                return Err(Emitted(format!(
                    "{undone} of {} points of `{}` to run: submit them with `bash {}`, then run this command again without --emit-slurm",
                    tasks.len(),
                    sweep.plan.name,
                    e.path.display()
                ))
                .into());
            }
            return Ok(());
        }
        sweep.setup()?;
        sweep.run_tasks(&tasks, self.threads, self.progress)?;
        Ok(())
    }
}

/// What a `--quick` figure's title says first: it checks the pipeline, and its numbers
/// (from runs far too short) mean nothing.
pub const QUICK_NOTE: &str = "pipeline check (--quick), not a result";

impl Ctx<'_> {
    /// `title` as a figure of this fidelity carries it: after [`QUICK_NOTE`] at `--quick`.
    pub fn title(&self, title: &str) -> String {
        match self.fidelity {
            Fidelity::Quick if title.is_empty() => QUICK_NOTE.to_string(),
            Fidelity::Quick => format!("{QUICK_NOTE}: {title}"),
            Fidelity::Standard | Fidelity::Full => title.to_string(),
        }
    }

    /// Writes `fig` as `STEM.png` and `STEM.svg` into the figure's folder, its title as
    /// [`Ctx::title`] gives it.
    pub fn save(&self, fig: &polytube_viz::plot::Figure, stem: &str) -> Result<()> {
        let mut fig = fig.clone();
        fig.title = self.title(&fig.title);
        fig.save(&self.dir, stem)?;
        Ok(())
    }
}

/// One figure of the paper.
pub struct FigureDef {
    /// Its id, e.g. `fig2`.
    pub id: &'static str,
    /// The paper's figure.
    pub paper: &'static str,
    /// What the code produces.
    pub what: &'static str,
    /// Computes the figure into `ctx.dir`; returns the numbers for `summary.json`.
    pub run: fn(&Ctx) -> Result<Value>,
}

/// Every figure, in the paper's order, then what goes beyond it.
pub fn figures() -> Vec<FigureDef> {
    vec![
        FigureDef {
            id: "fig1",
            paper: "Fig. 1",
            what: "the model: a short tube with its four bond types, and the hinge double well E2(s) with ΔG and δG",
            run: figs_static::fig1,
        },
        FigureDef {
            id: "fig2",
            paper: "Fig. 2",
            what: "single-ring ground states at μs = 1e5, 4e4, 2e4, and a μs scan locating the transitions",
            run: figs_static::fig2,
        },
        FigureDef {
            id: "fig3a",
            paper: "Fig. 3a",
            what: "repulsive partial confoplexes (μb1 = 300, μc = 0, T = 3): zigzag order along the tube",
            run: figs_conformation::fig3a,
        },
        FigureDef {
            id: "fig3bcd",
            paper: "Fig. 3b–d",
            what: "μc = 50, N = 40, T = 3, μb1 = 300, 200, 0: helices, superhelix, arc; handedness, pitch, coherence length",
            run: figs_conformation::fig3bcd,
        },
        FigureDef {
            id: "fig4",
            paper: "Fig. 4",
            what: "three-circle model energies against μs and its three regimes",
            run: figs_static::fig4,
        },
        FigureDef {
            id: "fig6",
            paper: "Fig. 6",
            what: "the clamped arc rotating: snapshots, the end point at T = 3 and T = 10, φ(t) with transition states",
            run: figs_wobble::fig6,
        },
        FigureDef {
            id: "fig7",
            paper: "Fig. 7",
            what: "V(φ) at T = 3, N = 20, and ΔE with its error, at the wobble preset (a barrier of about 1 kB·T0; the paper's 12.5 is carried by wobble-barrier: see regime and nscan)",
            run: figs_wobble::fig7,
        },
        FigureDef {
            id: "fig8",
            paper: "Fig. 8",
            what: "D_φ/kT against N for several T, with error bars and fitted exponents",
            run: figs_diffusion::fig8,
        },
        FigureDef {
            id: "fig9",
            paper: "Fig. 9",
            what: "a transition state in the co-moving frame; √⟨y²(s)⟩ all, transition, single-kink model; kink density",
            run: figs_wobble::fig9,
        },
        FigureDef {
            id: "fig10",
            paper: "Fig. 10",
            what: "the scaled D̃ = D_φ/kT · I0(ΔE/2kT)² against N for every T, beside the rigid rotor",
            run: figs_diffusion::fig10,
        },
        FigureDef {
            id: "kinks",
            paper: "beyond",
            what: "confostack-kinks counted on the lattice over the Fig. 8 sweep: P₁ against N and T, and at the transition states against all frames, beside the paper's inferred P₁ = 0.018 and 3×",
            run: figs_diffusion::kinks,
        },
        FigureDef {
            id: "cooperativity",
            paper: "beyond",
            what: "the clamped tube at μc = 50, 400, 800 (N = 20, T = 3): counted kinks, kinks at the transition, ΔE by V(φ) and by the deflection, the mobility over the rotor's, against the paper's P₁ = 0.018, 3× and 12.5",
            run: figs_cooperativity::cooperativity,
        },
        FigureDef {
            id: "regime",
            paper: "beyond",
            what: "the search for the paper's confotronic regime: a box of μc × μs × μb1 × clamping (N = 12, T = 3) and its candidate at N = 20, T = 3, 6, 10, mapped by ΔE of V(φ), of the deflection and of the counted P₁, the kinks at the transition and the mobility over the rotor's, against the paper's 12.5, 0.018 and 3×",
            run: figs_regime::regime,
        },
        FigureDef {
            id: "mixed-precision",
            paper: "beyond",
            what: "the wobble preset in double and in mixed precision (16 replicas × 5·10⁶ steps each): D_φ, ΔE of V(φ) and of the deflection, the counted P₁ and kinks, κ, compared in units of their joint SE",
            run: figs_precision::mixed_precision,
        },
        FigureDef {
            id: "barrier-scan",
            paper: "beyond",
            what: "the barrier ΔE of V(φ) at the wobble preset by umbrella sampling along φ joined by WHAM, against T (1, 2, 3, 6) and N (8 … 30), with the cost of each point; V(φ) beside the plain histogram of a run of the same steps",
            run: figs_barrier_scan::barrier_scan,
        },
        FigureDef {
            id: "nscan",
            paper: "beyond",
            what: "the barrier against N where the barrier is (wobble-barrier, N = 8 … 40, umbrella windows) with the kink theory fitted (W, Cp, the crossover N*, the plateau), the mobility against N with ΔE(N) (Figs. 8 and 10 there), the transition states' deflection over all frames', and a screen of other points at N = 8 and 16 against the paper's regime",
            run: figs_nscan::nscan,
        },
        FigureDef {
            id: "seam",
            paper: "beyond",
            what: "the seam of the 13_3 lattice against 13_0: ground states and the cost of one curved hinge by column, the first fold of the straight cylinder at T = 3, D_φ and V(φ) over the whole turn at wobble-barrier (N = 8), and the superhelix handedness of Fig. 3b–d's tubes",
            run: figs_seam::seam,
        },
    ]
}

/// A sweep plan's line as `--quick` shrinks it, if it does: N = 4, two replicas of 4 000
/// steps, frames every 100 steps and time-series rows every 10.
pub(crate) fn quick_plan_line(line: &str) -> Option<&'static str> {
    [
        ("\"model.N\"", "\"model.N\" = 4"),
        ("\"dynamics.steps\"", "\"dynamics.steps\" = 4000"),
        ("replicas", "replicas = 2"),
        (
            "\"output.trajectory_every\"",
            "\"output.trajectory_every\" = 100",
        ),
        (
            "\"output.timeseries_every\"",
            "\"output.timeseries_every\" = 10",
        ),
    ]
    .into_iter()
    .find(|(key, _)| line.starts_with(key))
    .map(|(_, quick)| quick)
}

/// How a reproduction runs: the fidelity, the precision of its runs, and where.
#[derive(Debug, Clone)]
pub struct Settings {
    /// How much statistics.
    pub fidelity: Fidelity,
    /// `dynamics.precision` of every run (mixed: the committed mixed-precision study,
    /// `reproduction/mixed-precision`, found its observables equal to double precision's
    /// within their errors). Its runs live apart from double precision's
    /// (`runs/FIDELITY-mixed`) and a figure's summary records it.
    pub precision: Precision,
    /// Threads for parallel runs (None: all cores).
    pub threads: Option<usize>,
    /// Replace results of another fidelity or precision.
    pub overwrite: bool,
    /// Write the figures' sweeps as Slurm job arrays instead of running them.
    pub cluster: Option<SlurmOptions>,
}

/// Runs the figures `ids` (or every one for `all`) into `out`.
///
/// A figure whose `summary.json` in `out` records another fidelity (for example the
/// committed standard results under `reproduction/`) is not overwritten unless
/// `overwrite`: the call then fails, before computing anything, with an [`InputError`]
/// naming the figures and what to do.
pub fn reproduce(
    ids: &[String],
    settings: &Settings,
    out: &Path,
    progress: &dyn ProgressFactory,
) -> Result<()> {
    let (fidelity, threads, overwrite) = (settings.fidelity, settings.threads, settings.overwrite);
    let precision = settings.precision;
    // A summary without a precision is of double precision.
    let same_run = |prev: &Value| {
        prev.get("fidelity").and_then(Value::as_str) == Some(fidelity.name())
            && prev
                .get("precision")
                .and_then(Value::as_str)
                .unwrap_or("f64")
                == precision.name()
    };
    let all = figures();
    let chosen: Vec<&FigureDef> = if ids.iter().any(|i| i == "all") || ids.is_empty() {
        all.iter().collect()
    } else {
        let mut v = Vec::new();
        for id in ids {
            match all.iter().find(|f| f.id == id) {
                Some(f) => v.push(f),
                None => {
                    let known: Vec<&str> = all.iter().map(|f| f.id).collect();
                    return Err(InputError::new(format!(
                        "unknown figure `{id}`; expected one of {} or all",
                        known.join(", ")
                    ))
                    .into());
                }
            }
        }
        v
    };
    if !overwrite {
        let clash: Vec<String> = chosen
            .iter()
            .filter_map(|f| {
                let path = out.join(f.id).join("summary.json");
                let prev = read_summary(&path)?;
                let had = prev.get("fidelity").and_then(Value::as_str)?.to_string();
                let p = prev
                    .get("precision")
                    .and_then(Value::as_str)
                    .unwrap_or("f64");
                (!same_run(&prev)).then(|| format!("`{}` ({had}, {p})", path.display()))
            })
            .collect();
        if !clash.is_empty() {
            return Err(InputError::new(format!(
                "--{} --precision {} would overwrite results of another fidelity or precision: {}; pass another --out \
                 (e.g. --out runs/reproduction-{}) or --overwrite to replace them",
                fidelity.name(),
                precision.name(),
                clash.join(", "),
                fidelity.name()
            ))
            .into());
        }
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create `{}`", out.display()))?;
    let total = Instant::now();
    for (k, f) in chosen.iter().enumerate() {
        let dir = out.join(f.id);
        let summary_path = dir.join("summary.json");
        if let Some(prev) = read_summary(&summary_path) {
            if same_run(&prev) {
                eprintln!(
                    "[{}/{}] {}: done already ({})",
                    k + 1,
                    chosen.len(),
                    f.id,
                    summary_path.display()
                );
                continue;
            }
        }
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create `{}`", dir.display()))?;
        eprintln!(
            "[{}/{}] {} ({}): {}",
            k + 1,
            chosen.len(),
            f.id,
            f.paper,
            f.what
        );
        let t = Instant::now();
        let ctx = Ctx {
            dir: dir.clone(),
            runs: out.join("runs").join(match precision {
                Precision::F64 => fidelity.name().to_string(),
                p => format!("{}-{}", fidelity.name(), p.name()),
            }),
            fidelity,
            threads,
            progress,
            precision,
            cluster: settings.cluster.as_ref(),
        };
        let result = match (f.run)(&ctx) {
            Ok(r) => r,
            Err(e) => {
                if let Some(Emitted(what)) = e.downcast_ref::<Emitted>() {
                    eprintln!("[{}/{}] {}: {what}", k + 1, chosen.len(), f.id);
                    continue;
                }
                return Err(e.context(format!("{} failed", f.id)));
            }
        };
        let secs = t.elapsed().as_secs_f64();
        let summary = json!({
            "figure": f.id,
            "paper": f.paper,
            "what": f.what,
            "fidelity": fidelity.name(),
            "precision": precision.name(),
            "seconds": secs,
            "command": format!(
                "polytube reproduce {} --{}{} --out {}",
                f.id,
                fidelity.name(),
                match precision {
                    Precision::F64 => String::new(),
                    p => format!(" --precision {}", p.name()),
                },
                out.display()
            ),
            "results": result,
        });
        write_atomic(
            &summary_path,
            serde_json::to_string_pretty(&summary)?.as_bytes(),
        )?;
        eprintln!(
            "[{}/{}] {} finished in {:.1} s",
            k + 1,
            chosen.len(),
            f.id,
            secs
        );
    }
    eprintln!(
        "reproduce: {} figure(s) in {:.1} s → {}",
        chosen.len(),
        total.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}

fn read_summary(path: &Path) -> Option<Value> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}
