//! The analysis pipeline behind `polytube analyze`: from one or several run directories to
//! every observable of the tube (D_φ, V(φ), κ, deflection, ring states, counted kinks) with
//! its error, the paper's theory curves beside them, `analysis.json` and the figures.
//!
//! Data flow, in the order [`analyze`] does it:
//! 1. [`discover`] turns the paths given into run directories (a directory with a
//!    `timeseries.csv`, or one holding `replica-*` run directories) and checks that they
//!    share the model, the dynamics (all but seed and length) and the sampling intervals;
//! 2. each time series is read once, after discarding the equilibration (`skip` steps,
//!    default 10 % of the steps it records): the unwrapped φ of every row is kept (8 bytes a
//!    row: the MSD needs it whole), the rest is streamed into accumulators and thinned
//!    copies for the plots;
//! 3. D_φ (MSD over origins and replicas, block SE, from
//!    [`polytube_analysis::observables::angular_diffusion`]) and V(φ), ΔE (block bootstrap)
//!    come from the pooled φ series;
//! 4. each trajectory is streamed frame by frame ([`polytube_io::xyz::FrameReader`]): centerline,
//!    end point, arc fit, √⟨y²(s)⟩ over all frames and over transition states (frames whose
//!    own φ, unwrapped against the time series, lies within ±0.05 rad of a maximum of V),
//!    the per-hinge sines recomputed from the positions, the conformational state, the
//!    confostack-kinks counted on the lattice (all frames and transition states) and the
//!    kymograph, which is binned in time so that its size stays bounded;
//! 5. the theory: the single-kink model curve for the measured κ and N, the kink density
//!    and the ΔE it implies, the ΔE of the counted kink density P₁ by the same two-state
//!    formula, the rigid-rotor D_φ0 and the scaled mobility D̃.
//!
//! Error bars, all batch means unless said otherwise, with about 10 blocks per replica so
//! that short runs still get one: ρ and Z over blocks of rows; D_φ from per-block fits
//! (the library's 10 blocks per series); ΔE and the positions of the extremes from a block
//! bootstrap with blocks of min(rows/10, 1000) rows; κ, √⟨y²⟩, the ring fractions over
//! blocks of consecutive frames, and √⟨y²⟩ of the transition states over blocks of
//! consecutive transition frames; zigzag, twist and coherence length by the delete-one-block
//! jackknife of the library; the counted kinks over blocks of consecutive frames (of
//! transition frames for the transition states); derived numbers (P, P₁, ΔE from P or
//! from the counted P₁, D_φ0, D̃) by linear propagation. Every block length used is in the report.
//!
//! Memory is O(time-series rows) for φ and O(frames) only for the transition states'
//! small records; nothing holds a trajectory. Whatever cannot be computed from the data
//! (too short a run, no transition, T = 0) is `null` in the report with its reason in
//! [`Report::unavailable`], keyed by the dotted path of the missing value; no number is
//! ever made up, and no input makes this module panic.
//!
//! To add an observable: compute it in [`analyze`] from the accumulators (or add one to the
//! frame pass in `FramePass`), add a field to [`Report`] as an `Option` with its reason
//! recorded through `Notes::miss`, and, if it has a figure, draw it in `polytube_viz::analysis_plots::write_outputs`.
//!
//! The module's files, in the order of the data flow: `discover` (run directories, their
//! configurations and whether they pool), `timeseries` (the pass over `timeseries.csv`),
//! `frames` (the frame pass and the kymograph), `pipeline` ([`analyze`], one function per
//! step), `subreports` (kink density, counted kinks, conformation, rotor, scaled mobility),
//! `checks` (warnings about numbers the data cannot support), `report` (the types of
//! `analysis.json` and of the figures' data) and `summary` (the printed summary).

mod checks;
mod discover;
mod frames;
mod pipeline;
mod report;
mod subreports;
mod summary;
mod timeseries;

pub use discover::{discover, RunDir, RunSet};
pub use pipeline::analyze;
pub use report::*;
pub use summary::summary_text;

use anyhow::{Context, Result};
use polytube_analysis::observables::{KinkOrientation, KINK_THRESHOLD};
use polytube_io::error::InputError;
use serde::Serialize;
use std::path::Path;

/// Version tag written into `analysis.json` as `format`.
pub const FORMAT: &str = "polytube-analysis/1";

/// Fraction of the recorded steps discarded as equilibration when no `skip` is given.
pub const DEFAULT_SKIP_FRACTION: f64 = 0.1;

/// Blocks per replica used for every block error of the frame and row averages.
const BLOCKS_PER_REPLICA: usize = 10;

/// Largest number of points per replica kept for the φ(t) and end-point plots.
const PLOT_POINTS: usize = 5000;

/// Largest number of transition states circled on the plots.
const PLOT_CIRCLES: usize = 3000;

/// Frames of the first replica whose kinks the kink-track figure shows (every one of
/// them, so that a kink that lives several frames draws a track).
pub const KINK_TRACK_FRAMES: usize = 400;

/// Largest number of time columns of the kymograph.
const KYMOGRAPH_COLUMNS: usize = 600;

/// The most histogram bins of V(φ) ([`AnalysisOptions::bins`]).
pub const MAX_BINS: usize = 100_000;

/// Options of the analysis (the flags of `polytube analyze`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnalysisOptions {
    /// Steps of equilibration discarded at the start of every replica (rows and frames
    /// with a smaller step are ignored); `None` for [`DEFAULT_SKIP_FRACTION`] of the last
    /// step each time series records.
    pub skip: Option<u64>,
    /// Fit range [t_min, t_max] of D_φ in τ; `None` for the library's default (1 % … 10 %
    /// of the block length, see [`polytube_analysis::observables::diffusion`]).
    pub fit_range: Option<(f64, f64)>,
    /// Histogram bins of φ mod 2π/P (from 7 to [`MAX_BINS`]).
    pub bins: usize,
    /// How far the confostack must move, in protofilament spacings, to make a counted
    /// kink (in (1/2, 1]; `polytube_analysis::observables::kinks`).
    pub kink_threshold: f64,
    /// Where the ring orientations of the counted kinks come from.
    pub kink_orientation: KinkOrientation,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            skip: None,
            fit_range: None,
            bins: 50,
            kink_threshold: KINK_THRESHOLD,
            kink_orientation: KinkOrientation::Classified,
        }
    }
}

impl AnalysisOptions {
    /// Checks the option values; a bad one is an [`InputError`] naming the flag.
    pub fn validate(&self) -> Result<()> {
        if !(7..=MAX_BINS).contains(&self.bins) {
            return Err(InputError::new(format!(
                "--bins must be an integer from 7 to {MAX_BINS} (the extremes of V are refined on 7 bins), got {}",
                self.bins
            ))
            .into());
        }
        if let Err(e) = polytube_analysis::observables::check_threshold(self.kink_threshold) {
            return Err(InputError::new(format!("--kink-threshold: {e}")).into());
        }
        if let Some((a, b)) = self.fit_range {
            if !(a.is_finite() && b.is_finite() && a > 0.0 && b > a) {
                return Err(InputError::new(format!(
                    "--t-min and --t-max must satisfy 0 < t-min < t-max, got {a} and {b}"
                ))
                .into());
            }
        }
        Ok(())
    }
}
fn input_err(msg: impl Into<String>) -> anyhow::Error {
    InputError::new(msg).into()
}
fn thin_vec<T: Copy>(v: &[T], cap: usize) -> Vec<T> {
    let stride = v.len().div_ceil(cap.max(1)).max(1);
    v.iter().step_by(stride).copied().collect()
}

/// |f'(x)|·σ by a central difference, `None` if f fails near x.
fn propagate(f: impl Fn(f64) -> Option<f64>, x: f64, sigma: f64) -> Option<f64> {
    if sigma == 0.0 {
        return Some(0.0);
    }
    let h = 1e-6 * x.abs().max(1e-9);
    let d = (f(x + h)? - f(x - h)?) / (2.0 * h);
    Some(d.abs() * sigma).filter(|v| v.is_finite())
}
/// Writes `analysis.json` into `out` (created if needed), after recording in the
/// report the figures written (`plots`, file names) and those left out with their reason
/// (`unavailable`, under `plots.NAME`). Drawing the figures is `polytube-viz`'s part.
pub fn write_report(
    analysis: &mut Analysis,
    out: &Path,
    plots: Vec<String>,
    missing: Vec<(String, String)>,
) -> Result<()> {
    prepare_out(out)?;
    let report = &mut analysis.report;
    for (stem, why) in missing {
        report.unavailable.insert(format!("plots.{stem}"), why);
    }
    report.plots = plots;
    let json = serde_json::to_string_pretty(&*report)?;
    polytube_io::fsio::write_atomic(&out.join("analysis.json"), json.as_bytes())?;
    Ok(())
}

/// Creates the output folder `out` of an analysis, refusing a path that is not a folder.
pub fn prepare_out(out: &Path) -> Result<()> {
    if out.exists() && !out.is_dir() {
        return Err(input_err(format!(
            "--out `{}` exists and is not a directory",
            out.display()
        )));
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create `{}`", out.display()))
}
