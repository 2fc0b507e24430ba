//! The analysis pipeline behind `polytube analyze`: from one or several run directories to
//! every observable of SPEC §7 with its error, the paper's theory curves beside them
//! (SPEC §8), `analysis.json` and the figures.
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

use anyhow::{Context, Result};
use polytube_analysis::observables::stats::{wrap_angle, BlockedStats, MeanSe};
use polytube_analysis::observables::{
    angular_diffusion, barrier_from_series, centerline, end_point, log_lag_grid, msd_at_lags,
    twist, weighted_orientations, BarrierEstimate, BarrierOptions, ConfoplexKind,
    ConfostackAccumulator, CurvatureAccumulator, DeflectionAccumulator, DeflectionProfile,
    DiffusionEstimate, DiffusionOptions, Handedness, KinkAccumulator, KinkOrientation, KinkSummary,
    LatticeShape, KINK_THRESHOLD, TRANSITION_HALF_WIDTH,
};
use polytube_analysis::theory::{kink_deflection, kink_density, rotor};
use polytube_core::ForceField;
use polytube_io::config::RunConfig;
use polytube_io::error::InputError;
use polytube_io::run_files::names;
use polytube_io::xyz::{ExpectedCount, FrameReader};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Display;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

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
    /// Histogram bins of φ mod 2π/P (at least 7).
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
        if self.bins < 7 {
            return Err(InputError::new(format!(
                "--bins must be at least 7 (the extremes of V are refined on 7 bins), got {}",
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

/// One run directory to read.
#[derive(Debug, Clone, PartialEq)]
pub struct RunDir {
    /// The directory holding `timeseries.csv` (and `trajectory.xyz`).
    pub dir: PathBuf,
    /// The `config.toml` that describes it (its own, or its parent's for a replica).
    pub config_path: PathBuf,
}

/// The run directories to pool, with their shared configuration.
#[derive(Debug, Clone)]
pub struct RunSet {
    /// The paths as given.
    pub given: Vec<PathBuf>,
    /// The run directories found, in order.
    pub runs: Vec<RunDir>,
    /// The configuration of the first run (the others match it; see [`discover`]).
    pub config: RunConfig,
}

fn input_err(msg: impl Into<String>) -> anyhow::Error {
    InputError::new(msg).into()
}

fn is_replica_name(p: &Path) -> bool {
    p.file_name()
        .is_some_and(|n| n.to_string_lossy().starts_with("replica-"))
}

/// Finds the run directories under the given paths and checks that they can be pooled.
///
/// A path is a run directory when it holds `timeseries.csv`; otherwise its `replica-*`
/// subdirectories that hold one are taken, in name order. A run directory's configuration
/// is its `config.toml`, or, for a `replica-*` directory without one, its parent's. Every
/// run must have the same model, the same dynamics apart from `seed` and `steps`, and the
/// same `timeseries_every` and `trajectory_every`. Every failure is an [`InputError`].
pub fn discover(paths: &[PathBuf]) -> Result<RunSet> {
    if paths.is_empty() {
        return Err(input_err("no run directory given"));
    }
    let mut runs = Vec::new();
    for p in paths {
        let shown = p.display();
        if !p.exists() {
            return Err(input_err(format!("`{shown}`: no such directory")));
        }
        if !p.is_dir() {
            return Err(input_err(format!("`{shown}` is not a directory")));
        }
        if p.join(names::TIMESERIES).is_file() {
            runs.push(run_dir(p)?);
            continue;
        }
        let mut reps: Vec<PathBuf> = std::fs::read_dir(p)
            .map_err(|e| input_err(format!("cannot read `{shown}`: {e}")))?
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|d| d.is_dir() && is_replica_name(d) && d.join(names::TIMESERIES).is_file())
            .collect();
        if reps.is_empty() {
            return Err(input_err(format!(
                "`{shown}` is not a run directory: it has no {} and no replica-* directories with one",
                names::TIMESERIES
            )));
        }
        reps.sort();
        for r in reps {
            runs.push(run_dir(&r)?);
        }
    }
    let mut seen: Vec<PathBuf> = Vec::new();
    for r in &runs {
        let canon = r.dir.canonicalize().unwrap_or_else(|_| r.dir.clone());
        if seen.contains(&canon) {
            return Err(input_err(format!(
                "`{}` is given twice: a run pooled with itself is not a replica",
                r.dir.display()
            )));
        }
        seen.push(canon);
    }
    let mut configs = Vec::new();
    for r in &runs {
        let c = RunConfig::from_file(&r.config_path).map_err(InputError::from)?;
        configs.push(c);
    }
    let first = &configs[0];
    for (r, c) in runs.iter().zip(&configs).skip(1) {
        if let Some(what) = config_difference(first, c) {
            return Err(input_err(format!(
                "`{}` cannot be pooled with `{}`: {what}",
                r.dir.display(),
                runs[0].dir.display()
            )));
        }
    }
    Ok(RunSet {
        given: paths.to_vec(),
        runs,
        config: configs.swap_remove(0),
    })
}

fn run_dir(dir: &Path) -> Result<RunDir> {
    let own = dir.join(names::CONFIG);
    if own.is_file() {
        return Ok(RunDir {
            dir: dir.to_path_buf(),
            config_path: own,
        });
    }
    if is_replica_name(dir) {
        if let Some(parent) = dir.parent() {
            let shared = parent.join(names::CONFIG);
            if shared.is_file() {
                return Ok(RunDir {
                    dir: dir.to_path_buf(),
                    config_path: shared,
                });
            }
        }
    }
    Err(input_err(format!(
        "`{}` has no {} (nor its parent, for a replica)",
        dir.display(),
        names::CONFIG
    )))
}

/// The first difference that forbids pooling two runs, named by its TOML key.
fn config_difference(a: &RunConfig, b: &RunConfig) -> Option<String> {
    let differ = |table: &str, x: serde_json::Value, y: serde_json::Value, skip: &[&str]| {
        let (serde_json::Value::Object(x), serde_json::Value::Object(y)) = (&x, &y) else {
            return (x != y).then(|| format!("[{table}] differs"));
        };
        for (k, vx) in x {
            if skip.contains(&k.as_str()) {
                continue;
            }
            let vy = y.get(k).cloned().unwrap_or(serde_json::Value::Null);
            if *vx != vy {
                return Some(format!("{table}.{k} differs ({vy} vs {vx})"));
            }
        }
        None
    };
    let js = |v: &dyn erased::Ser| v.to_json();
    differ("model", js(&a.model), js(&b.model), &[])
        .or_else(|| {
            differ(
                "dynamics",
                js(&a.dynamics),
                js(&b.dynamics),
                &["seed", "steps"],
            )
        })
        .or_else(|| {
            let pick = |c: &RunConfig| {
                serde_json::json!({
                    "timeseries_every": c.output.timeseries_every,
                    "trajectory_every": c.output.trajectory_every,
                })
            };
            differ("output", pick(a), pick(b), &[])
        })
}

/// Serialisation to a JSON value behind a trait object (the tables have different types).
mod erased {
    pub trait Ser {
        fn to_json(&self) -> serde_json::Value;
    }
    impl<T: serde::Serialize> Ser for T {
        fn to_json(&self) -> serde_json::Value {
            serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
        }
    }
}

// ---------------------------------------------------------------------------------------
// The report

/// A measured number and its standard error (`None` when the data do not give one; the
/// reason is then in [`Report::unavailable`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Measured {
    /// The estimate.
    pub value: f64,
    /// Its standard error.
    pub se: Option<f64>,
}

/// Reasons for missing values and warnings, collected while computing.
#[derive(Debug, Default)]
struct Notes {
    unavailable: BTreeMap<String, String>,
    warnings: Vec<String>,
}

impl Notes {
    fn miss(&mut self, key: &str, reason: impl Display) {
        self.unavailable
            .entry(key.to_string())
            .or_insert_with(|| reason.to_string());
    }

    /// A [`Measured`] from a value and an optional SE; `None` (with the reason) when the
    /// value is not finite, and an SE that is missing or not finite gets `se_reason`.
    fn measured(
        &mut self,
        key: &str,
        value: f64,
        se: Option<f64>,
        se_reason: &str,
    ) -> Option<Measured> {
        if !value.is_finite() {
            self.miss(key, format!("not finite ({value})"));
            return None;
        }
        let se = se.filter(|s| s.is_finite() && *s >= 0.0);
        if se.is_none() {
            self.miss(&format!("{key}.se"), se_reason);
        }
        Some(Measured { value, se })
    }
}

/// One replica's share of the data.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplicaReport {
    /// The run directory.
    pub dir: String,
    /// Steps discarded at its start.
    pub skip_steps: u64,
    /// Time-series rows read (all) and used (after the skip).
    pub rows_total: usize,
    /// Rows used.
    pub rows_used: usize,
    /// First and last step of the rows used.
    pub first_step: Option<u64>,
    /// Last step used.
    pub last_step: Option<u64>,
    /// Trajectory frames used (after the skip).
    pub frames_used: usize,
    /// Net change of the unwrapped φ over the rows used, rad.
    pub phi_change: Option<f64>,
}

/// What went in.
#[derive(Debug, Clone, Serialize)]
pub struct Inputs {
    /// The paths given on the command line.
    pub given: Vec<String>,
    /// Every replica pooled.
    pub replicas: Vec<ReplicaReport>,
    /// The model (SPEC §5 names).
    pub model: polytube_core::ModelParams,
    /// The dynamics of the first replica (all replicas share them but for seed and steps).
    pub dynamics: polytube_core::DynamicsParams,
    /// Steps between time-series rows.
    pub timeseries_every: u64,
    /// Steps between trajectory frames.
    pub trajectory_every: u64,
    /// Time between rows, τ.
    pub sample_dt: f64,
    /// Time between frames, τ (`None` without a trajectory).
    pub frame_dt: Option<f64>,
    /// The options of the analysis.
    pub options: AnalysisOptions,
    /// The curved hinge minimum s* used to classify hinges (`None` if the hinge has none).
    pub s_curved: Option<f64>,
}

/// How much data was used.
#[derive(Debug, Clone, Serialize)]
pub struct Samples {
    /// Time-series rows (φ samples) used, all replicas.
    pub timeseries: usize,
    /// Trajectory frames used, all replicas.
    pub frames: usize,
    /// Rows per block of the row averages.
    pub row_block_len: usize,
    /// Frames per block of the frame averages (κ, √⟨y²⟩, conformation).
    pub frame_block_len: usize,
    /// Transition frames per block of √⟨y²⟩ over the transition states.
    pub transition_block_len: usize,
}

/// The end point c_2N of the centerline, averaged over the rows used.
#[derive(Debug, Clone, Serialize)]
pub struct EndPointReport {
    /// ⟨ρ⟩ = ⟨√(X² + Y²)⟩, d.
    pub rho: Option<Measured>,
    /// ⟨Z⟩, d.
    pub z: Option<Measured>,
    /// Samples (ρ, φ) used.
    pub samples: usize,
}

/// One point of the MSD curve.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct MsdRow {
    /// Lag, τ.
    pub t: f64,
    /// MSD, rad².
    pub msd: f64,
    /// (origin, replica) pairs averaged.
    pub pairs: u64,
}

/// D_φ from the MSD.
#[derive(Debug, Clone, Serialize)]
pub struct DiffusionReport {
    /// D_φ, rad²/τ.
    pub d_phi: Option<Measured>,
    /// D_φ/kT, rad²/(τ kB·T0).
    pub mobility: Option<Measured>,
    /// Intercept b of MSD = 2 D t + b, rad².
    pub intercept: f64,
    /// Smallest fitted lag, τ.
    pub fit_t_min: f64,
    /// Largest fitted lag, τ.
    pub fit_t_max: f64,
    /// Whether the fit range is the library's default or was given.
    pub fit_range_source: &'static str,
    /// Number of fitted lags.
    pub fit_lags: usize,
    /// Blocks behind the SE (replicas × blocks per replica).
    pub blocks: usize,
    /// How the SE is computed.
    pub se_method: &'static str,
    /// The MSD on a log-spaced lag grid.
    pub curve: Vec<MsdRow>,
}

/// V(φ) and ΔE.
#[derive(Debug, Clone, Serialize)]
pub struct BarrierReport {
    /// ΔE/kT.
    pub delta_e_kt: Option<Measured>,
    /// ΔE, kB·T0.
    pub delta_e: Option<Measured>,
    /// Phase of the minimum of V relative to the nearest protofilament direction θ_j,
    /// rad, in [−π/P, π/P).
    pub phase_min: Option<Measured>,
    /// Phase of the maximum, rad.
    pub phase_max: Option<Measured>,
    /// `phase_min` in units of the period 2π/P (0: on a protofilament, ±0.5: between two).
    pub phase_min_periods: Option<Measured>,
    /// `phase_max` in units of the period.
    pub phase_max_periods: Option<Measured>,
    /// The period 2π/P, rad.
    pub period: f64,
    /// Bins per period.
    pub bins: usize,
    /// Samples per bootstrap block.
    pub block_len: usize,
    /// Bootstrap blocks.
    pub blocks: usize,
    /// Bootstrap replicates used.
    pub bootstrap_used: usize,
    /// Samples in the histogram.
    pub samples: u64,
    /// How the SE is computed.
    pub se_method: &'static str,
    /// Bin centres, rad in [0, 2π/P).
    pub bin_centres: Vec<f64>,
    /// V/kT per bin (minimum 0).
    pub v_kt: Vec<f64>,
    /// Samples per bin.
    pub counts: Vec<u64>,
}

/// The transition states.
#[derive(Debug, Clone, Serialize)]
pub struct TransitionReport {
    /// Half-width of the window around the maxima of V, rad.
    pub half_width: f64,
    /// Trajectory frames in the window.
    pub frames: usize,
    /// Their fraction of the frames used.
    pub frame_fraction: Option<f64>,
    /// Time-series rows in the window.
    pub timeseries_rows: usize,
    /// Their fraction of the rows used.
    pub row_fraction: Option<f64>,
    /// Where a frame's φ comes from.
    pub phi_source: &'static str,
}

/// κ of the arc.
#[derive(Debug, Clone, Serialize)]
pub struct CurvatureReport {
    /// Mean over frames of the circular-arc fit x(s) = (1 − cos κs)/κ, 1/d.
    pub kappa: Option<Measured>,
    /// Mean of the paper's fit x(s) ≈ ½κs² (linear in x, so also the fit of the mean
    /// arc), 1/d.
    pub kappa_quadratic: Option<Measured>,
    /// Frames.
    pub frames: usize,
    /// How the SE is computed.
    pub se_method: &'static str,
}

/// One √⟨y²(s)⟩ profile.
#[derive(Debug, Clone, Serialize)]
pub struct ProfileReport {
    /// √⟨y²(s_k)⟩, d, k = 0 … 2N.
    pub rms: Vec<f64>,
    /// Its SE per point (`None` with fewer than two blocks).
    pub se: Option<Vec<f64>>,
    /// The largest value and its SE.
    pub max: Option<Measured>,
    /// Where it is, d.
    pub s_at_max: f64,
    /// Frames averaged.
    pub frames: usize,
}

/// The single-kink model curve.
#[derive(Debug, Clone, Serialize)]
pub struct ModelProfileReport {
    /// √⟨y²(s_k)⟩_model, d.
    pub rms: Vec<f64>,
    /// Its maximum, d, with the SE that the SE of κ implies.
    pub max: Option<Measured>,
    /// Where it is, d.
    pub s_at_max: f64,
    /// The κ used (the measured one), 1/d.
    pub kappa: f64,
}

/// √⟨y²(s)⟩ in the co-moving frame.
#[derive(Debug, Clone, Serialize)]
pub struct DeflectionReport {
    /// Arc lengths s_k = k d.
    pub s: Vec<f64>,
    /// Over all frames.
    pub all: ProfileReport,
    /// Over the transition states.
    pub transition: Option<ProfileReport>,
    /// The single short kink model for the measured κ and N (SPEC §8).
    pub model: Option<ModelProfileReport>,
    /// How the SEs are computed.
    pub se_method: &'static str,
}

/// Kink density and the barrier it implies.
#[derive(Debug, Clone, Serialize)]
pub struct KinkDensityReport {
    /// P = max √⟨y²⟩_all / max √⟨y²⟩_model.
    pub p: Option<Measured>,
    /// P₁ = 1 − (1 − P)^(1/N).
    pub p1: Option<Measured>,
    /// ΔE = kT ln((1 − P₁)/P₁), kB·T0.
    pub delta_e: Option<Measured>,
    /// ΔE/kT.
    pub delta_e_kt: Option<Measured>,
    /// N P₁, the mean number of kinks.
    pub mean_kinks: Option<Measured>,
}

/// Fractions of ring kinds.
#[derive(Debug, Clone, Serialize)]
pub struct KindFractions {
    /// No curved hinge.
    pub cylinder: Option<Measured>,
    /// Some curved hinges.
    pub partial: Option<Measured>,
    /// All hinges curved.
    pub full: Option<Measured>,
}

/// Fractions of frames by handedness of their stack.
#[derive(Debug, Clone, Serialize)]
pub struct HandednessFractions {
    /// ψ increases with n.
    pub right: f64,
    /// ψ decreases with n.
    pub left: f64,
    /// No significant slope.
    pub untwisted: f64,
}

/// The confostack's twist.
#[derive(Debug, Clone, Serialize)]
pub struct TwistReport {
    /// Mean dψ/dn over frames with two partial rings, rad per ring (signed).
    pub mean_slope: Option<Measured>,
    /// Mean |dψ/dn|, rad per ring.
    pub mean_abs_slope: Option<Measured>,
    /// 2π/⟨|dψ/dn|⟩, rings per turn.
    pub pitch_rings: Option<Measured>,
    /// `right`, `left` (|mean slope| > 2 SE) or `untwisted`.
    pub handedness: Option<&'static str>,
    /// Frames with a twist (two rings or more with an orientation).
    pub frames_with_twist: usize,
    /// Per-frame handedness, over the frames with a twist.
    pub handedness_fractions: Option<HandednessFractions>,
}

/// One point of the ring-orientation correlation.
#[derive(Debug, Clone, Serialize)]
pub struct CorrelationRow {
    /// Ring separation Δn.
    pub dn: usize,
    /// C(Δn) = ⟨cos(ψ_{n+Δn} − ψ_n)⟩.
    pub c: f64,
    /// Jackknife SE.
    pub se: Option<f64>,
    /// Pairs.
    pub pairs: u64,
}

/// The conformational state over the frames.
#[derive(Debug, Clone, Serialize)]
pub struct ConformationReport {
    /// The curved minimum s* that hinges are classified against.
    pub s_curved: f64,
    /// Frames.
    pub frames: usize,
    /// Fractions of rings that are cylinder, partial or full confoplex.
    pub fractions: KindFractions,
    /// Curved hinges per ring.
    pub curved_per_ring: Option<Measured>,
    /// Zigzag order ⟨cos(ψ_{n+1} − ψ_n)⟩ (−1 antiferro, +1 aligned).
    pub zigzag: Option<Measured>,
    /// Twist, handedness and pitch.
    pub twist: TwistReport,
    /// Coherence length of the ring orientations, rings.
    pub coherence_length: Option<Measured>,
    /// Last Δn of its fit.
    pub coherence_fit_max_dn: Option<usize>,
    /// C(Δn) where it has pairs.
    pub correlation: Vec<CorrelationRow>,
    /// How the SEs are computed.
    pub se_method: &'static str,
}

/// Kink numbers of a set of frames.
#[derive(Debug, Clone, Serialize)]
pub struct KinkCounts {
    /// Frames.
    pub frames: usize,
    /// Mean number of kinks on the tube ⟨K⟩.
    pub mean_kinks: Option<Measured>,
    /// P = Prob(K ≥ 1).
    pub p: Option<Measured>,
    /// P₁ = ⟨K/S⟩, the probability that a step between oriented rings carries a kink.
    pub p1: Option<Measured>,
    /// Mean |net sum of the kinks' signs|.
    pub mean_abs_net: Option<Measured>,
}

/// Confostack-kinks counted on the lattice (`polytube_analysis::observables::kinks`),
/// beside the paper's kink density inferred from the deflection.
#[derive(Debug, Clone, Serialize)]
pub struct KinkReport {
    /// The shift from its level, in protofilament spacings, that makes a kink.
    pub threshold: f64,
    /// Where the ring orientations come from: `classified` or `weighted`.
    pub orientation: KinkOrientation,
    /// Over all frames.
    pub all: KinkCounts,
    /// Over the transition states.
    pub transition: Option<KinkCounts>,
    /// ⟨K⟩ at the transition states over ⟨K⟩ of all frames (the paper: about 3).
    pub transition_to_all: Option<Measured>,
    /// ΔE = kT ln((1 − P₁)/P₁) from the counted P₁ of all frames (the paper's two-state
    /// formula).
    pub delta_e: Option<Measured>,
    /// ΔE/kT.
    pub delta_e_kt: Option<Measured>,
    /// Kinks per frame at each ring (the upper ring of their step), all frames.
    pub per_ring: Vec<f64>,
}

/// The rigid rotor for the measured κ (SPEC §8).
#[derive(Debug, Clone, Serialize)]
pub struct RotorReport {
    /// κ used, 1/d.
    pub kappa: f64,
    /// ξ⊥ = P m γ/d.
    pub xi_perp: f64,
    /// D_φ0 = (5/8) kT/(ξ⊥ κ² d⁵) N^(−5), rad²/τ.
    pub d_phi0: Option<Measured>,
    /// D_φ0/kT, the rotor's mobility.
    pub d_tilde0: Option<Measured>,
    /// D_φ0/I0(ΔE/2kT)² with the measured ΔE, rad²/τ.
    pub d_phi_with_barrier: Option<Measured>,
}

/// The paper's scaled mobility of the measured D_φ.
#[derive(Debug, Clone, Serialize)]
pub struct ScaledMobilityReport {
    /// D̃ = D_φ/kT · I0(ΔE/2kT)².
    pub d_tilde: Option<Measured>,
    /// D̃ / (D_φ0/kT): 1 for an ideal rotor over a cosine barrier.
    pub ratio_to_rotor: Option<Measured>,
}

/// Everything `analysis.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// [`FORMAT`].
    pub format: &'static str,
    /// What went in.
    pub inputs: Inputs,
    /// How much data was used.
    pub samples: Samples,
    /// The end point.
    pub end_point: Option<EndPointReport>,
    /// D_φ and the mobility.
    pub diffusion: Option<DiffusionReport>,
    /// V(φ) and ΔE.
    pub barrier: Option<BarrierReport>,
    /// The transition states.
    pub transitions: Option<TransitionReport>,
    /// κ.
    pub curvature: Option<CurvatureReport>,
    /// √⟨y²(s)⟩.
    pub deflection: Option<DeflectionReport>,
    /// The kink density.
    pub kink_density: Option<KinkDensityReport>,
    /// Confostack-kinks counted on the lattice.
    pub kinks: Option<KinkReport>,
    /// The conformational state.
    pub conformation: Option<ConformationReport>,
    /// The rigid rotor.
    pub rotor: Option<RotorReport>,
    /// D̃.
    pub scaled_mobility: Option<ScaledMobilityReport>,
    /// The figures written (file names), filled by [`write_report`].
    pub plots: Vec<String>,
    /// Why each missing (`null`) value is missing, keyed by its dotted path.
    pub unavailable: BTreeMap<String, String>,
    /// Things the reader should know (a cut last frame, an unclamped tube, …).
    pub warnings: Vec<String>,
}

/// The report and the thinned data behind the figures.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// What `analysis.json` holds.
    pub report: Report,
    /// What the figures need beyond the report.
    pub plots: PlotData,
}

/// A transition state, for the figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransitionPoint {
    /// Index of the replica (in the order of [`RunSet::runs`]).
    pub replica: usize,
    /// Time, τ.
    pub t: f64,
    /// Unwrapped φ, rad.
    pub phi: f64,
    /// End point X, d.
    pub x: f64,
    /// End point Y, d.
    pub y: f64,
}

/// The per-hinge sine binned in time (rows n·P + j, columns time bins).
#[derive(Debug, Clone, PartialEq)]
pub struct Kymograph {
    /// Rows, N·P.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Row-major means, `values[row * cols + col]`.
    pub values: Vec<f64>,
    /// Time of the first frame and the end of the last bin, τ.
    pub t_extent: (f64, f64),
    /// Frames per column.
    pub frames_per_column: usize,
}

/// Thinned data for the figures.
#[derive(Debug, Clone, Default)]
pub struct PlotData {
    /// Per replica: (t, φ) of the rows, thinned.
    pub phi_t: Vec<Vec<(f64, f64)>>,
    /// Per replica: (X, Y) of the end point, thinned.
    pub endpoint: Vec<Vec<(f64, f64)>>,
    /// Transition states (thinned to at most a few thousand).
    pub transitions: Vec<TransitionPoint>,
    /// Histogram counts of φ mod 2π/P (for the V(φ) figure even without an estimate).
    pub histogram: Vec<u64>,
    /// The MSD curve when D_φ could not be fitted (else it is in the report).
    pub msd_without_fit: Vec<MsdRow>,
    /// The kymograph of the first replica.
    pub kymograph: Option<Kymograph>,
    /// (t, ring, sign) of the counted kinks in the first replica's first 400 frames.
    pub kink_marks: Vec<(f64, usize, i8)>,
}

// ---------------------------------------------------------------------------------------
// Reading

/// Keeps every `stride`-th point, doubling the stride whenever it holds 2·cap points.
#[derive(Debug, Clone)]
struct Thinner<T> {
    cap: usize,
    stride: usize,
    seen: usize,
    points: Vec<T>,
}

impl<T: Copy> Thinner<T> {
    fn new(cap: usize) -> Self {
        Thinner {
            cap: cap.max(1),
            stride: 1,
            seen: 0,
            points: Vec::new(),
        }
    }

    fn push(&mut self, x: T) {
        if self.seen.is_multiple_of(self.stride) {
            self.points.push(x);
            if self.points.len() >= 2 * self.cap {
                self.points = self.points.iter().step_by(2).copied().collect();
                self.stride *= 2;
            }
        }
        self.seen += 1;
    }
}

/// One replica's time series after the skip.
struct Timeseries {
    first_step: Option<u64>,
    last_step: Option<u64>,
    rows_total: usize,
    phi: Vec<f64>,
    plot_phi: Thinner<(f64, f64)>,
    plot_xy: Thinner<(f64, f64)>,
}

/// The step of the last complete row of a time series (read from the file's tail).
fn last_recorded_step(path: &Path) -> Result<Option<u64>> {
    let mut f = std::fs::File::open(path)
        .map_err(|e| input_err(format!("cannot open `{}`: {e}", path.display())))?;
    let len = f.metadata().map(|m| m.len()).unwrap_or(0);
    let start = len.saturating_sub(65_536);
    f.seek(SeekFrom::Start(start))
        .with_context(|| format!("cannot read `{}`", path.display()))?;
    let mut tail = Vec::new();
    f.read_to_end(&mut tail)
        .with_context(|| format!("cannot read `{}`", path.display()))?;
    let text = String::from_utf8_lossy(&tail);
    Ok(text
        .split('\n')
        .rev()
        .skip(1) // the part after the last newline: empty, or a row cut short
        .find_map(|l| l.split(',').next()?.trim().parse::<u64>().ok()))
}

/// Column indices of the fields the analysis reads.
struct Columns {
    count: usize,
    step: usize,
    x: usize,
    y: usize,
    z: usize,
    phi: usize,
}

fn columns(header: &str, path: &Path) -> Result<Columns> {
    let names: Vec<&str> = header.split(',').map(|s| s.trim()).collect();
    let find = |n: &str| {
        names.iter().position(|c| *c == n).ok_or_else(|| {
            input_err(format!(
                "`{}`: the header has no column `{n}` (is it a polytube time series?)",
                path.display()
            ))
        })
    };
    Ok(Columns {
        count: names.len(),
        step: find("step")?,
        x: find("X")?,
        y: find("Y")?,
        z: find("Z")?,
        phi: find("phi")?,
    })
}

fn read_timeseries(
    path: &Path,
    every: u64,
    dt: f64,
    skip: u64,
    rho: &mut BlockedStats,
    z: &mut BlockedStats,
    notes: &mut Notes,
) -> Result<Timeseries> {
    let shown = path.display().to_string();
    let file =
        std::fs::File::open(path).map_err(|e| input_err(format!("cannot open `{shown}`: {e}")))?;
    let mut reader = BufReader::new(file);
    let mut line = String::new();
    let mut read_line = |line: &mut String| -> Result<usize> {
        line.clear();
        reader
            .read_line(line)
            .map_err(|e| input_err(format!("cannot read `{shown}`: {e}")))
    };
    if read_line(&mut line)? == 0 {
        return Err(input_err(format!("`{shown}` is empty (no header)")));
    }
    let cols = columns(line.trim_end(), path)?;
    let mut ts = Timeseries {
        first_step: None,
        last_step: None,
        rows_total: 0,
        phi: Vec::new(),
        plot_phi: Thinner::new(PLOT_POINTS),
        plot_xy: Thinner::new(PLOT_POINTS),
    };
    let mut prev: Option<u64> = None;
    let mut lineno = 1usize;
    loop {
        let n = read_line(&mut line)?;
        if n == 0 {
            break;
        }
        lineno += 1;
        let complete = line.ends_with('\n');
        let text = line.trim_end();
        if text.is_empty() {
            continue;
        }
        let fields: Vec<&str> = text.split(',').collect();
        let parsed = (fields.len() == cols.count)
            .then(|| {
                let f = |i: usize| {
                    fields[i]
                        .trim()
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                };
                Some((
                    fields[cols.step].trim().parse::<u64>().ok()?,
                    [f(cols.x)?, f(cols.y)?, f(cols.z)?],
                    f(cols.phi)?,
                ))
            })
            .flatten();
        let Some((step, [x, y, zz], phi)) = parsed else {
            if !complete {
                notes.warnings.push(format!(
                    "{shown}:{lineno}: the last row is cut short (a run stopped while writing it); ignored"
                ));
                break;
            }
            return Err(input_err(format!(
                "{shown}:{lineno}: expected {} comma-separated numbers (finite step, X, Y, Z, phi)",
                cols.count
            )));
        };
        if let Some(p) = prev {
            if p.checked_add(every) != Some(step) {
                return Err(input_err(format!(
                    "{shown}:{lineno}: step {step} follows step {p}, but rows must come every \
                     output.timeseries_every = {every} steps"
                )));
            }
        }
        prev = Some(step);
        ts.rows_total += 1;
        if step < skip {
            continue;
        }
        ts.first_step.get_or_insert(step);
        ts.last_step = Some(step);
        ts.phi.push(phi);
        rho.push(x.hypot(y));
        z.push(zz);
        let t = step as f64 * dt;
        ts.plot_phi.push((t, phi));
        ts.plot_xy.push((x, y));
    }
    Ok(ts)
}

/// The kymograph accumulator: columns of `per_col` frames, merged pairwise whenever
/// there are more than [`KYMOGRAPH_COLUMNS`].
struct KymoAcc {
    rows: usize,
    per_col: usize,
    sums: Vec<Vec<f64>>,
    counts: Vec<usize>,
    t_first: Option<f64>,
    frames: usize,
}

impl KymoAcc {
    fn new(rows: usize) -> Self {
        KymoAcc {
            rows,
            per_col: 1,
            sums: Vec::new(),
            counts: Vec::new(),
            t_first: None,
            frames: 0,
        }
    }

    fn push(&mut self, t: f64, values: &[f64]) {
        self.t_first.get_or_insert(t);
        self.frames += 1;
        if self.counts.last().is_none_or(|&c| c >= self.per_col) {
            self.sums.push(vec![0.0; self.rows]);
            self.counts.push(0);
        }
        let last = self.sums.len() - 1;
        for (a, v) in self.sums[last].iter_mut().zip(values) {
            *a += v;
        }
        self.counts[last] += 1;
        if self.sums.len() > KYMOGRAPH_COLUMNS {
            let mut sums = Vec::with_capacity(self.sums.len() / 2 + 1);
            let mut counts = Vec::with_capacity(sums.capacity());
            for (pair, cs) in self.sums.chunks(2).zip(self.counts.chunks(2)) {
                let mut s = pair[0].clone();
                if let Some(b) = pair.get(1) {
                    for (a, v) in s.iter_mut().zip(b) {
                        *a += v;
                    }
                }
                sums.push(s);
                counts.push(cs.iter().sum());
            }
            self.sums = sums;
            self.counts = counts;
            self.per_col *= 2;
        }
    }

    fn finish(self, frame_dt: f64) -> Option<Kymograph> {
        let t0 = self.t_first?;
        let cols = self.sums.len();
        let mut values = vec![f64::NAN; self.rows * cols];
        for (c, (s, &n)) in self.sums.iter().zip(&self.counts).enumerate() {
            for r in 0..self.rows {
                values[r * cols + c] = s[r] / n.max(1) as f64;
            }
        }
        Some(Kymograph {
            rows: self.rows,
            cols,
            values,
            t_extent: (t0, t0 + self.frames as f64 * frame_dt),
            frames_per_column: self.per_col,
        })
    }
}

/// Everything the frame pass accumulates.
struct FramePass {
    shape: LatticeShape,
    ff: ForceField,
    curvature: CurvatureAccumulator,
    deflection_all: DeflectionAccumulator,
    deflection_ts: DeflectionAccumulator,
    stack: Option<ConfostackAccumulator>,
    /// Confostack-kinks counted in every frame and in the transition states.
    kinks_all: Option<KinkAccumulator>,
    kinks_ts: Option<KinkAccumulator>,
    /// Where the kinks' ring orientations come from, and the curved minimum for the
    /// weighted ones.
    kink_orientation: KinkOrientation,
    s_curved: Option<f64>,
    /// (t, ring, sign) of the first replica's kinks in its first [`KINK_TRACK_FRAMES`]
    /// frames, for the figure.
    kink_marks: Vec<(f64, usize, i8)>,
    /// Frames of the first replica seen.
    first_replica_frames: usize,
    kinds: [BlockedStats; 3],
    curved_per_ring: BlockedStats,
    handedness: [usize; 3],
    frames: usize,
    transitions: Vec<TransitionPoint>,
    kymo: Option<KymoAcc>,
}

impl FramePass {
    /// Feeds one frame; `phi_ref` is the time-series φ at or before its step (for the
    /// unwrapping), `barrier` the estimate that says what a transition state is.
    fn push(
        &mut self,
        replica: usize,
        positions: &[[f64; 3]],
        t: f64,
        phi_ref: Option<f64>,
        barrier: Option<&BarrierEstimate>,
        origin: &str,
    ) -> Result<()> {
        let c =
            centerline(positions, &self.shape).map_err(|e| input_err(format!("{origin}: {e}")))?;
        let e = end_point(&c).map_err(|e| input_err(format!("{origin}: {e}")))?;
        let phi = match phi_ref {
            Some(r) => r + wrap_angle(e.phi - r),
            None => e.phi,
        };
        self.curvature
            .push(&c)
            .map_err(|e| input_err(format!("{origin}: {e}")))?;
        self.deflection_all
            .push(&c)
            .map_err(|e| input_err(format!("{origin}: {e}")))?;
        let is_transition = barrier.is_some_and(|b| b.is_transition(phi, TRANSITION_HALF_WIDTH));
        if is_transition {
            self.deflection_ts
                .push(&c)
                .map_err(|e| input_err(format!("{origin}: {e}")))?;
            self.transitions.push(TransitionPoint {
                replica,
                t,
                phi,
                x: e.x,
                y: e.y,
            });
        }
        let s2 = self.ff.hinge_sines(positions);
        if let Some(stack) = &mut self.stack {
            let rings = stack
                .push(&s2)
                .map_err(|e| input_err(format!("{origin}: hinge sines: {e}")))?;
            let weighted;
            let kink_rings = match (self.kink_orientation, self.s_curved) {
                (KinkOrientation::Weighted, Some(sc)) => {
                    weighted = weighted_orientations(&rings, &s2, &self.shape, sc)
                        .map_err(|e| input_err(format!("{origin}: kinks: {e}")))?;
                    &weighted
                }
                _ => &rings,
            };
            let kink_accs = [
                Some(&mut self.kinks_all),
                is_transition.then_some(&mut self.kinks_ts),
            ];
            for (i, acc) in kink_accs.into_iter().enumerate() {
                let Some(acc) = acc.and_then(Option::as_mut) else {
                    continue;
                };
                let k = acc
                    .push(kink_rings)
                    .map_err(|e| input_err(format!("{origin}: kinks: {e}")))?;
                if i == 0 && replica == 0 && self.first_replica_frames < KINK_TRACK_FRAMES {
                    self.kink_marks
                        .extend(k.kinks.iter().map(|kink| (t, kink.ring, kink.sign)));
                }
            }
            let n = rings.len().max(1) as f64;
            let mut k = [0usize; 3];
            let mut curved = 0usize;
            for r in &rings {
                k[match r.kind {
                    ConfoplexKind::None => 0,
                    ConfoplexKind::Partial => 1,
                    ConfoplexKind::Full => 2,
                }] += 1;
                curved += r.n_curved;
            }
            for i in 0..3 {
                self.kinds[i].push(k[i] as f64 / n);
            }
            self.curved_per_ring.push(curved as f64 / n);
            if let Ok(tw) = twist(&rings) {
                self.handedness[match tw.handedness {
                    Handedness::Right => 0,
                    Handedness::Left => 1,
                    Handedness::Untwisted => 2,
                }] += 1;
            }
        }
        if let Some(k) = &mut self.kymo {
            k.push(t, &s2);
        }
        if replica == 0 {
            self.first_replica_frames += 1;
        }
        self.frames += 1;
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// The analysis

const DIFFUSION_SE: &str = "blocks: every replica cut into 10 consecutive blocks, D fitted \
                            in each on the same lags, SE = sd/sqrt(blocks)";
const BARRIER_SE: &str = "block bootstrap of per-block histograms (blocks never span two \
                          replicas), SE = sd of the replicates";
const FRAME_SE: &str = "batch means over blocks of consecutive frames (about 10 blocks per \
                        replica)";
const DEFLECTION_SE: &str = "SE(<y^2>)/(2 sqrt<y^2>), SE(<y^2>) from batch means over blocks \
                             of consecutive frames (all frames) and of consecutive transition \
                             frames (transition states), about 10 blocks per replica each";
const CONFORMATION_SE: &str = "fractions and curved hinges per ring: batch means over blocks \
                               of frames; zigzag, twist and coherence length: delete-one-block \
                               jackknife over the same blocks";

/// Reads the run directories of `set` and computes every observable (module doc).
///
/// Bad input (a malformed time series or trajectory) is an [`InputError`]; an estimate
/// the data do not support is `null` in the report with its reason.
pub fn analyze(set: &RunSet, opts: &AnalysisOptions) -> Result<Analysis> {
    opts.validate()?;
    let cfg = &set.config;
    let model = &cfg.model;
    let dynamics = &cfg.dynamics;
    let ts_every = cfg.output.timeseries_every;
    let traj_every = cfg.output.trajectory_every;
    let mut notes = Notes::default();
    if ts_every == 0 {
        return Err(input_err(format!(
            "`{}`: output.timeseries_every = 0, so the run has no time series to analyse",
            set.runs[0].config_path.display()
        )));
    }
    let sample_dt = ts_every as f64 * dynamics.dt;
    let frame_dt = (traj_every > 0).then_some(traj_every as f64 * dynamics.dt);
    if frame_dt.is_none() {
        notes.miss(
            "inputs.frame_dt",
            "output.trajectory_every = 0: no trajectory",
        );
    }
    let kt = dynamics.t;
    let shape = LatticeShape::new(model.p, model.n).map_err(|e| input_err(e.to_string()))?;
    let s_curved = polytube_core::ground_state::curved_minimum(model.a, model.b, model.c);
    if opts.skip.is_none() {
        notes.miss(
            "inputs.options.skip",
            "not given: 10 % of the last step each time series records (see inputs.replicas)",
        );
    }
    if opts.fit_range.is_none() {
        notes.miss(
            "inputs.options.fit_range",
            "not given: the library's default (see diffusion.fit_t_min, fit_t_max)",
        );
    }
    if s_curved.is_none() {
        notes.miss(
            "inputs.s_curved",
            "the hinge potential has no curved minimum",
        );
    }
    if dynamics.clamp_rings == 0 {
        notes.warnings.push(
            "the tube is not clamped (dynamics.clamp_rings = 0): the arc fit and the co-moving \
             frame assume a tube clamped along Z at s = 0"
                .into(),
        );
    }

    // Time series: the last steps first (from the files' tails), for the default skip
    // and the block length of the row averages, then one pass over each file.
    let mut skips = Vec::new();
    let mut rows_est = usize::MAX;
    for r in &set.runs {
        let last = last_recorded_step(&r.dir.join(names::TIMESERIES))?.unwrap_or(0);
        let skip = opts
            .skip
            .unwrap_or_else(|| (DEFAULT_SKIP_FRACTION * last as f64).round() as u64);
        if last >= skip {
            rows_est = rows_est.min(((last - skip) / ts_every).saturating_add(1) as usize);
        }
        skips.push(skip);
    }
    let row_block = (rows_est / BLOCKS_PER_REPLICA).max(1);
    let mut rho = BlockedStats::new(row_block).map_err(|e| input_err(e.to_string()))?;
    let mut z = BlockedStats::new(row_block).map_err(|e| input_err(e.to_string()))?;
    let mut series = Vec::new();
    let mut replicas = Vec::new();
    for (r, &skip) in set.runs.iter().zip(&skips) {
        let path = r.dir.join(names::TIMESERIES);
        let ts = read_timeseries(
            &path,
            ts_every,
            dynamics.dt,
            skip,
            &mut rho,
            &mut z,
            &mut notes,
        )?;
        replicas.push(ReplicaReport {
            dir: r.dir.display().to_string(),
            skip_steps: skip,
            rows_total: ts.rows_total,
            rows_used: ts.phi.len(),
            first_step: ts.first_step,
            last_step: ts.last_step,
            frames_used: 0,
            phi_change: match (ts.phi.first(), ts.phi.last()) {
                (Some(a), Some(b)) => Some(b - a),
                _ => None,
            },
        });
        series.push(ts);
    }
    let rows_total: usize = series.iter().map(|s| s.phi.len()).sum();
    if rows_total == 0 {
        return Err(input_err(format!(
            "no time-series rows left after skipping the equilibration ({} steps in `{}`): \
             pass a smaller --skip",
            replicas[0].skip_steps, replicas[0].dir
        )));
    }
    for r in replicas.iter().filter(|r| r.rows_used == 0) {
        let why = format!(
            "`{}` has no row after its {} skipped steps: it adds nothing",
            r.dir, r.skip_steps
        );
        for k in ["first_step", "last_step", "phi_change"] {
            notes.miss(&format!("inputs.replicas.{k}"), &why);
        }
        notes.warnings.push(why);
    }
    let rows_min = series
        .iter()
        .map(|s| s.phi.len())
        .filter(|&n| n > 0)
        .min()
        .unwrap_or(0);
    let row_se = "fewer than two complete blocks of rows";
    if rho.plain_mean() < 1e-6 {
        notes.warnings.push(format!(
            "the end point stays on the axis (<rho> = {:.3e} d): its azimuth phi is rounding \
             noise, and so are D_phi and V(phi)",
            rho.plain_mean()
        ));
    }
    let end_point_report = Some(EndPointReport {
        rho: notes.measured(
            "end_point.rho",
            rho.plain_mean(),
            rho.mean_se().ok().map(|m| m.se),
            row_se,
        ),
        z: notes.measured(
            "end_point.z",
            z.plain_mean(),
            z.mean_se().ok().map(|m| m.se),
            row_se,
        ),
        samples: rows_total,
    });
    // Replicas left without rows add nothing (and must not shorten the MSD's blocks).
    let phis: Vec<&[f64]> = series
        .iter()
        .map(|s| s.phi.as_slice())
        .filter(|p| !p.is_empty())
        .collect();

    let mut plots = PlotData {
        phi_t: series.iter().map(|s| s.plot_phi.points.clone()).collect(),
        endpoint: series.iter().map(|s| s.plot_xy.points.clone()).collect(),
        ..PlotData::default()
    };

    // Diffusion.
    let diffusion_opts = DiffusionOptions {
        dt: sample_dt,
        fit_range: opts.fit_range,
        ..DiffusionOptions::default()
    };
    let diffusion: Option<DiffusionEstimate> = match angular_diffusion(&phis, &diffusion_opts) {
        Ok(d) => Some(d),
        Err(e) => {
            notes.miss("diffusion", e);
            let max_lag = (rows_min / 3).max(1);
            let grid = log_lag_grid(max_lag, 10);
            plots.msd_without_fit = msd_at_lags(&phis, &grid, sample_dt)
                .into_iter()
                .filter(|p| p.msd.is_finite())
                .map(|p| MsdRow {
                    t: p.t,
                    msd: p.msd,
                    pairs: p.pairs,
                })
                .collect();
            None
        }
    };
    let diffusion_report = diffusion.as_ref().map(|d| {
        let d_phi = notes.measured("diffusion.d_phi", d.d, Some(d.se), "fewer than two blocks");
        let mobility = if kt > 0.0 {
            notes.measured(
                "diffusion.mobility",
                d.d / kt,
                Some(d.se / kt),
                "fewer than two blocks",
            )
        } else {
            notes.miss("diffusion.mobility", "T = 0: D_phi/kT is undefined");
            None
        };
        DiffusionReport {
            d_phi,
            mobility,
            intercept: d.intercept,
            fit_t_min: d.fit_t_min,
            fit_t_max: d.fit_t_max,
            fit_range_source: if opts.fit_range.is_some() {
                "given (--t-min, --t-max)"
            } else {
                "default: 1 % to 10 % of the block length"
            },
            fit_lags: d.fit_lags.len(),
            blocks: d.block_d.len(),
            se_method: DIFFUSION_SE,
            curve: d
                .curve
                .iter()
                .filter(|p| p.msd.is_finite())
                .map(|p| MsdRow {
                    t: p.t,
                    msd: p.msd,
                    pairs: p.pairs,
                })
                .collect(),
        }
    });

    // Barrier.
    let period = shape.period();
    plots.histogram = vec![0; opts.bins];
    for s in &phis {
        for &p in s.iter() {
            let u = p.rem_euclid(period);
            let b = ((u / period * opts.bins as f64) as usize).min(opts.bins - 1);
            plots.histogram[b] += 1;
        }
    }
    let barrier_block = (rows_min / BLOCKS_PER_REPLICA).clamp(1, 1000);
    let barrier: Option<BarrierEstimate> = if kt > 0.0 {
        let bopts = BarrierOptions {
            bins: opts.bins,
            block_len: barrier_block,
            ..BarrierOptions::new(model.p, kt)
        };
        match barrier_from_series(&phis, bopts) {
            Ok(b) => Some(b),
            Err(e) => {
                notes.miss("barrier", e);
                None
            }
        }
    } else {
        notes.miss(
            "barrier",
            "T = 0: the run is deterministic, V(phi)/kT is undefined",
        );
        None
    };
    let barrier_report = barrier.as_ref().map(|b| {
        let se = "fewer than two bootstrap replicates";
        BarrierReport {
            delta_e_kt: notes.measured(
                "barrier.delta_e_kt",
                b.delta_e_kt,
                Some(b.delta_e_kt_se),
                se,
            ),
            delta_e: notes.measured("barrier.delta_e", b.delta_e, Some(b.delta_e_se), se),
            phase_min: notes.measured("barrier.phase_min", b.phase_min, Some(b.phase_min_se), se),
            phase_max: notes.measured("barrier.phase_max", b.phase_max, Some(b.phase_max_se), se),
            phase_min_periods: notes.measured(
                "barrier.phase_min_periods",
                b.phase_min / b.period,
                Some(b.phase_min_se / b.period),
                se,
            ),
            phase_max_periods: notes.measured(
                "barrier.phase_max_periods",
                b.phase_max / b.period,
                Some(b.phase_max_se / b.period),
                se,
            ),
            period: b.period,
            bins: opts.bins,
            block_len: barrier_block,
            blocks: b.blocks,
            bootstrap_used: b.bootstrap_used,
            samples: b.samples,
            se_method: BARRIER_SE,
            bin_centres: b.bin_centres.clone(),
            v_kt: b.v_kt.clone(),
            counts: b.counts.clone(),
        }
    });
    let ts_transition_rows: usize = barrier
        .as_ref()
        .map(|b| {
            phis.iter()
                .map(|s| b.transition_indices(s, TRANSITION_HALF_WIDTH).len())
                .sum()
        })
        .unwrap_or(0);

    // Frames.
    let frames_est = series
        .iter()
        .zip(&replicas)
        .map(|(s, r)| match (s.last_step, traj_every) {
            (Some(last), e) if e > 0 => {
                (last.saturating_sub(r.skip_steps) / e).saturating_add(1) as usize
            }
            _ => 0,
        })
        .min()
        .unwrap_or(0);
    let frame_block = (frames_est / BLOCKS_PER_REPLICA).max(1);
    // Transition frames come in bursts (one crossing spans several frames): batch them
    // too, about 10 blocks per replica, the expected count following the rows' fraction.
    let ts_fraction = ts_transition_rows as f64 / rows_total as f64;
    let transition_block =
        ((frames_est as f64 * ts_fraction / BLOCKS_PER_REPLICA as f64).round() as usize).max(1);
    let block_err = |e: polytube_analysis::observables::ObservablesError| input_err(e.to_string());
    let mut pass = FramePass {
        shape,
        ff: ForceField::new(model).map_err(|e| input_err(e.to_string()))?,
        curvature: CurvatureAccumulator::new(shape, frame_block).map_err(block_err)?,
        deflection_all: DeflectionAccumulator::new(shape, frame_block).map_err(block_err)?,
        deflection_ts: DeflectionAccumulator::new(shape, transition_block).map_err(block_err)?,
        stack: match s_curved {
            Some(sc) => {
                Some(ConfostackAccumulator::new(shape, sc, frame_block).map_err(block_err)?)
            }
            None => None,
        },
        kinks_all: match s_curved {
            Some(_) => Some(
                KinkAccumulator::new(model.p, model.n, opts.kink_threshold, frame_block)
                    .map_err(block_err)?,
            ),
            None => None,
        },
        kinks_ts: match s_curved {
            Some(_) => Some(
                KinkAccumulator::new(model.p, model.n, opts.kink_threshold, transition_block)
                    .map_err(block_err)?,
            ),
            None => None,
        },
        kink_orientation: opts.kink_orientation,
        s_curved,
        kink_marks: Vec::new(),
        first_replica_frames: 0,
        kinds: std::array::from_fn(|_| BlockedStats::new(frame_block).expect("block ≥ 1")),
        curved_per_ring: BlockedStats::new(frame_block).map_err(block_err)?,
        handedness: [0; 3],
        frames: 0,
        transitions: Vec::new(),
        kymo: None,
    };
    let expected = ExpectedCount::for_model(model);
    for (i, (r, ts)) in set.runs.iter().zip(&series).enumerate() {
        let path = r.dir.join(names::TRAJECTORY);
        if traj_every == 0 {
            break;
        }
        if !path.is_file() {
            notes.warnings.push(format!(
                "`{}` is missing: this replica adds no frames",
                path.display()
            ));
            continue;
        }
        if i == 0 {
            pass.kymo = Some(KymoAcc::new(shape.hinges()));
        } else if let Some(k) = pass.kymo.take() {
            // The kymograph shows the first replica only.
            plots.kymograph = k.finish(frame_dt.unwrap_or(1.0));
        }
        let reader = FrameReader::open(&path, Some(expected.clone())).map_err(InputError::from)?;
        let before = pass.frames;
        let skip = replicas[i].skip_steps;
        for (k, frame) in reader.enumerate() {
            let frame = match frame {
                Ok(f) => f,
                Err(e) if k > 0 && is_cut_tail(&e, &path, expected.vertices) => {
                    notes.warnings.push(format!(
                        "{e}: the last frame is incomplete (a run stopped while writing it); ignored"
                    ));
                    break;
                }
                Err(e) => return Err(InputError::from(e).into()),
            };
            let step = frame.step.unwrap_or((k as u64).saturating_mul(traj_every));
            if step < skip {
                continue;
            }
            if frame.positions.iter().flatten().any(|v| !v.is_finite()) {
                return Err(input_err(format!(
                    "`{}`: frame {k} (step {step}) has a non-finite position",
                    path.display()
                )));
            }
            let t = frame.time.unwrap_or(step as f64 * dynamics.dt);
            let phi_ref = ts.first_step.and_then(|first| {
                let idx = (step.saturating_sub(first) / ts_every) as usize;
                ts.phi.get(idx.min(ts.phi.len().saturating_sub(1))).copied()
            });
            let origin = format!("`{}` frame {k} (step {step})", path.display());
            pass.push(i, &frame.positions, t, phi_ref, barrier.as_ref(), &origin)?;
        }
        replicas[i].frames_used = pass.frames - before;
    }
    if let Some(k) = pass.kymo.take() {
        plots.kymograph = k.finish(frame_dt.unwrap_or(1.0));
    }
    let frames = pass.frames;
    if traj_every == 0 {
        notes.miss(
            "frames",
            "output.trajectory_every = 0: the run wrote no trajectory",
        );
    } else if frames == 0 {
        notes.miss(
            "frames",
            "no trajectory frame after the skipped equilibration",
        );
    }
    let frames_reason = "no trajectory frames (see unavailable.frames)";
    let se_blocks = "fewer than two complete blocks of frames";

    let transitions_report = match &barrier {
        None => {
            notes.miss(
                "transitions",
                "needs the barrier V(phi) (see unavailable.barrier)",
            );
            None
        }
        Some(_) => Some(TransitionReport {
            half_width: TRANSITION_HALF_WIDTH,
            frames: pass.transitions.len(),
            frame_fraction: (frames > 0).then(|| pass.transitions.len() as f64 / frames as f64),
            timeseries_rows: ts_transition_rows,
            row_fraction: Some(ts_transition_rows as f64 / rows_total as f64),
            phi_source: "each frame's own end point, unwrapped against the time-series row at \
                         or before its step",
        }),
    };
    if transitions_report
        .as_ref()
        .is_some_and(|t| t.frame_fraction.is_none())
    {
        notes.miss("transitions.frame_fraction", frames_reason);
    }

    // Curvature.
    let kappa_summary = if frames > 0 {
        pass.curvature.summary().ok()
    } else {
        None
    };
    let curvature_report = match &kappa_summary {
        None => {
            notes.miss("curvature", frames_reason);
            None
        }
        Some(k) => Some(CurvatureReport {
            kappa: notes.measured("curvature.kappa", k.kappa, k.kappa_se, se_blocks),
            kappa_quadratic: notes.measured(
                "curvature.kappa_quadratic",
                k.kappa_quadratic,
                k.kappa_quadratic_se,
                se_blocks,
            ),
            frames: k.frames,
            se_method: FRAME_SE,
        }),
    };
    let kappa = curvature_report.as_ref().and_then(|c| c.kappa);

    // Deflection and the single-kink model.
    let n_u32 = u32::try_from(model.n).unwrap_or(u32::MAX);
    let p_u32 = u32::try_from(model.p).unwrap_or(u32::MAX);
    let model_max = |k: f64| -> Option<f64> {
        kink_deflection::kink_deflection(k, n_u32, p_u32, 1)
            .ok()
            .map(|m| m.max)
            .filter(|m| m.is_finite())
    };
    let profile = |notes: &mut Notes, key: &str, p: &DeflectionProfile, se_reason: &str| {
        let (imax, &max) =
            p.rms
                .iter()
                .enumerate()
                .fold((0, &0.0), |b, (i, v)| if *v > *b.1 { (i, v) } else { b });
        let max_se = p.rms_se.as_ref().map(|s| s[imax]);
        if p.rms_se.is_none() {
            notes.miss(&format!("{key}.se"), se_reason);
        }
        ProfileReport {
            rms: p.rms.clone(),
            se: p.rms_se.clone(),
            max: notes.measured(&format!("{key}.max"), max, max_se, se_reason),
            s_at_max: p.s[imax],
            frames: p.frames,
        }
    };
    let deflection_report = if frames == 0 {
        notes.miss("deflection", frames_reason);
        None
    } else {
        match pass.deflection_all.profile() {
            Err(e) => {
                notes.miss("deflection", e);
                None
            }
            Ok(all) => {
                let all_r = profile(&mut notes, "deflection.all", &all, se_blocks);
                let transition = if barrier.is_none() {
                    notes.miss(
                        "deflection.transition",
                        "needs the barrier (see unavailable.barrier)",
                    );
                    None
                } else if pass.deflection_ts.frames() == 0 {
                    notes.miss(
                        "deflection.transition",
                        "no trajectory frame lies within 0.05 rad of a maximum of V",
                    );
                    None
                } else {
                    pass.deflection_ts.profile().ok().map(|p| {
                        profile(
                            &mut notes,
                            "deflection.transition",
                            &p,
                            "fewer than two complete blocks of transition frames",
                        )
                    })
                };
                let model_r = match kappa {
                    None => {
                        notes.miss(
                            "deflection.model",
                            "needs kappa (see unavailable.curvature)",
                        );
                        None
                    }
                    Some(k) if k.value <= 0.0 => {
                        notes.miss(
                            "deflection.model",
                            format!("the measured kappa = {} is not positive", k.value),
                        );
                        None
                    }
                    Some(k) => match kink_deflection::kink_deflection(k.value, n_u32, p_u32, 1) {
                        Err(e) => {
                            notes.miss("deflection.model", e);
                            None
                        }
                        Ok(m) => {
                            let se = k.se.and_then(|s| {
                                let hi = model_max(k.value + s)?;
                                let lo = model_max((k.value - s).max(0.0))?;
                                let width = (k.value + s) - (k.value - s).max(0.0);
                                (width > 0.0).then(|| (hi - lo).abs() / width * s)
                            });
                            Some(ModelProfileReport {
                                max: notes.measured(
                                    "deflection.model.max",
                                    m.max,
                                    se,
                                    "kappa has no SE",
                                ),
                                rms: m.rms_y,
                                s_at_max: m.s_at_max,
                                kappa: k.value,
                            })
                        }
                    },
                };
                Some(DeflectionReport {
                    s: all.s.clone(),
                    all: all_r,
                    transition,
                    model: model_r,
                    se_method: DEFLECTION_SE,
                })
            }
        }
    };

    // Kink density.
    let kink_report = kink_density_report(&deflection_report, model.n, kt, &mut notes);

    // Kinks counted on the lattice.
    let counted_kinks = counted_kinks_report(&pass, kt, opts, &mut notes);

    // Conformation.
    // The stack accumulator exists exactly when the hinge has a curved minimum.
    let conformation_report = match (s_curved, &pass.stack) {
        (Some(sc), Some(stack)) if frames > 0 => match stack.summary() {
            Err(e) => {
                notes.miss("conformation", e);
                None
            }
            Ok(s) => Some(conformation_report(sc, &s, &pass, &mut notes)),
        },
        (Some(_), _) => {
            notes.miss("conformation", frames_reason);
            None
        }
        (None, _) => {
            notes.miss(
                "conformation",
                "the hinge potential has no curved minimum: no hinge can be curved",
            );
            None
        }
    };

    // Rotor and scaled mobility.
    let barrier_de = barrier_report.as_ref().and_then(|b| b.delta_e);
    let rotor_report = rotor_report(model, dynamics, kappa, barrier_de, &mut notes);
    let scaled = scaled_report(
        diffusion_report.as_ref().and_then(|d| d.d_phi),
        barrier_de,
        kt,
        rotor_report.as_ref().and_then(|r| r.d_tilde0),
        &mut notes,
    );

    plots.transitions = thin_vec(&pass.transitions, PLOT_CIRCLES);
    plots.kink_marks = std::mem::take(&mut pass.kink_marks);

    let report = Report {
        format: FORMAT,
        inputs: Inputs {
            given: set.given.iter().map(|p| p.display().to_string()).collect(),
            replicas,
            model: model.clone(),
            dynamics: dynamics.clone(),
            timeseries_every: ts_every,
            trajectory_every: traj_every,
            sample_dt,
            frame_dt,
            options: opts.clone(),
            s_curved,
        },
        samples: Samples {
            timeseries: rows_total,
            frames,
            row_block_len: row_block,
            frame_block_len: frame_block,
            transition_block_len: transition_block,
        },
        end_point: end_point_report,
        diffusion: diffusion_report,
        barrier: barrier_report,
        transitions: transitions_report,
        curvature: curvature_report,
        deflection: deflection_report,
        kink_density: kink_report,
        kinks: counted_kinks,
        conformation: conformation_report,
        rotor: rotor_report,
        scaled_mobility: scaled,
        plots: Vec::new(),
        unavailable: notes.unavailable,
        warnings: notes.warnings,
    };
    Ok(Analysis { report, plots })
}

/// Whether a read error lies in the last frame's worth of lines of the file (a frame
/// that a crash cut short), rather than in the middle of the trajectory.
fn is_cut_tail(e: &polytube_io::xyz::XyzError, path: &Path, vertices: usize) -> bool {
    let polytube_io::xyz::XyzError::Parse { line, .. } = e else {
        return false;
    };
    let Ok(f) = std::fs::File::open(path) else {
        return false;
    };
    let mut lines = 0usize;
    let mut r = BufReader::new(f);
    let mut buf = Vec::new();
    while let Ok(n) = r.read_until(b'\n', &mut buf) {
        if n == 0 {
            break;
        }
        lines += 1;
        buf.clear();
    }
    line + vertices + 2 > lines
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

fn kink_density_report(
    deflection: &Option<DeflectionReport>,
    n: usize,
    kt: f64,
    notes: &mut Notes,
) -> Option<KinkDensityReport> {
    let Some(d) = deflection else {
        notes.miss(
            "kink_density",
            "needs the deflection (see unavailable.deflection)",
        );
        return None;
    };
    let (Some(all), Some(m)) = (d.all.max, d.model.as_ref().and_then(|m| m.max)) else {
        notes.miss(
            "kink_density",
            "needs max sqrt<y^2> of all frames and of the model (see unavailable.deflection)",
        );
        return None;
    };
    if m.value <= 0.0 {
        notes.miss("kink_density", "the model curve is zero");
        return None;
    }
    if kt <= 0.0 {
        notes.miss(
            "kink_density",
            "T = 0: the two-state kink probability is undefined",
        );
        return None;
    }
    let p = all.value / m.value;
    let p_se = match (all.se, m.se) {
        (Some(a), Some(b)) if all.value > 0.0 => {
            Some(p * ((a / all.value).powi(2) + (b / m.value).powi(2)).sqrt())
        }
        _ => None,
    };
    let p_meas = notes.measured(
        "kink_density.p",
        p,
        p_se,
        "max sqrt<y^2> or the model's maximum has no SE",
    );
    let sections = u32::try_from(n).unwrap_or(u32::MAX);
    if !(p > 0.0 && p < 1.0) {
        let reason = format!(
            "P = {p:.4} is not in (0, 1): the measured deflection is not below the single-kink \
             model's, so P1 and Delta E do not follow"
        );
        notes.miss("kink_density.p1", &reason);
        notes.miss("kink_density.delta_e", &reason);
        notes.miss("kink_density.delta_e_kt", &reason);
        notes.miss("kink_density.mean_kinks", &reason);
        return Some(KinkDensityReport {
            p: p_meas,
            p1: None,
            delta_e: None,
            delta_e_kt: None,
            mean_kinks: None,
        });
    }
    let at = |x: f64| kink_density::from_probability(x, sections, kt).ok();
    let Some(k) = at(p) else {
        notes.miss("kink_density.p1", "kink density inversion failed");
        return None;
    };
    let se_of = |f: &dyn Fn(&kink_density::KinkDensity) -> f64| {
        p_se.and_then(|s| propagate(|x| at(x).map(|k| f(&k)), p, s))
    };
    let reason = "P has no SE";
    Some(KinkDensityReport {
        p: p_meas,
        p1: notes.measured("kink_density.p1", k.p1, se_of(&|k| k.p1), reason),
        delta_e: notes.measured(
            "kink_density.delta_e",
            k.barrier,
            se_of(&|k| k.barrier),
            reason,
        ),
        delta_e_kt: notes.measured(
            "kink_density.delta_e_kt",
            k.barrier / kt,
            se_of(&|k| k.barrier / kt),
            reason,
        ),
        mean_kinks: notes.measured(
            "kink_density.mean_kinks",
            k.mean_kinks,
            se_of(&|k| k.mean_kinks),
            reason,
        ),
    })
}

/// The counts of `acc` under `key`; when there are none, the reason goes to `missing`
/// (the key of what is then null).
fn kink_counts(
    acc: &KinkAccumulator,
    key: &str,
    missing: &str,
    notes: &mut Notes,
) -> Option<(KinkCounts, KinkSummary)> {
    let s = match acc.summary() {
        Ok(s) => s,
        Err(e) => {
            notes.miss(missing, e);
            return None;
        }
    };
    let why = "fewer than two complete blocks of frames";
    let mut m =
        |name: &str, v: &MeanSe| notes.measured(&format!("{key}.{name}"), v.mean, Some(v.se), why);
    let counts = KinkCounts {
        frames: s.frames,
        mean_kinks: m("mean_kinks", &s.mean_kinks),
        p: m("p", &s.probability_any),
        p1: s.p1.as_ref().and_then(|v| m("p1", v)),
        mean_abs_net: m("mean_abs_net", &s.mean_abs_net),
    };
    if s.p1.is_none() {
        notes.miss(&format!("{key}.p1"), "no frame has two oriented rings");
    }
    Some((counts, s))
}

fn counted_kinks_report(
    pass: &FramePass,
    kt: f64,
    opts: &AnalysisOptions,
    notes: &mut Notes,
) -> Option<KinkReport> {
    let Some(acc) = &pass.kinks_all else {
        notes.miss(
            "kinks",
            "the hinge potential has no curved minimum: no hinge can be curved",
        );
        return None;
    };
    let (all, s) = kink_counts(acc, "kinks.all", "kinks", notes)?;
    let transition = match &pass.kinks_ts {
        Some(ts) if ts.frames() > 0 => {
            kink_counts(ts, "kinks.transition", "kinks.transition", notes)
        }
        _ => {
            notes.miss("kinks.transition", "no transition state among the frames");
            None
        }
    };
    let ratio = match (&transition, &all.mean_kinks) {
        (Some((t, _)), Some(a)) if a.value > 0.0 => t.mean_kinks.and_then(|tk| {
            let r = tk.value / a.value;
            let se = match (tk.se, a.se) {
                (Some(x), Some(y)) if tk.value > 0.0 => {
                    Some(r * ((x / tk.value).powi(2) + (y / a.value).powi(2)).sqrt())
                }
                _ => None,
            };
            notes.measured("kinks.transition_to_all", r, se, "a mean has no SE")
        }),
        _ => {
            notes.miss(
                "kinks.transition_to_all",
                "needs kinks at the transition states and in all frames",
            );
            None
        }
    };
    let (delta_e, delta_e_kt) = match all.p1 {
        Some(p1) if kt > 0.0 && p1.value > 0.0 && p1.value < 0.5 => {
            let de = kt * ((1.0 - p1.value) / p1.value).ln();
            let se = p1.se.map(|e| kt * e / (p1.value * (1.0 - p1.value)));
            (
                notes.measured("kinks.delta_e", de, se, "P1 has no SE"),
                notes.measured(
                    "kinks.delta_e_kt",
                    de / kt,
                    se.map(|e| e / kt),
                    "P1 has no SE",
                ),
            )
        }
        _ => {
            let reason = if kt <= 0.0 {
                "T = 0: the two-state kink probability is undefined".to_string()
            } else {
                format!(
                    "P1 = {} is not in (0, 1/2): no positive barrier follows",
                    all.p1.map_or("none".into(), |p| format!("{:.4}", p.value))
                )
            };
            notes.miss("kinks.delta_e", &reason);
            notes.miss("kinks.delta_e_kt", &reason);
            (None, None)
        }
    };
    let frames = s.frames.max(1) as f64;
    Some(KinkReport {
        threshold: opts.kink_threshold,
        orientation: opts.kink_orientation,
        all,
        transition: transition.map(|t| t.0),
        transition_to_all: ratio,
        delta_e,
        delta_e_kt,
        per_ring: s.positions.iter().map(|&c| c as f64 / frames).collect(),
    })
}

fn conformation_report(
    s_curved: f64,
    s: &polytube_analysis::observables::ConfostackSummary,
    pass: &FramePass,
    notes: &mut Notes,
) -> ConformationReport {
    let blocks = "fewer than two complete blocks of frames";
    let frac = |notes: &mut Notes, key: &str, b: &BlockedStats| {
        notes.measured(key, b.plain_mean(), b.mean_se().ok().map(|m| m.se), blocks)
    };
    let fractions = KindFractions {
        cylinder: frac(notes, "conformation.fractions.cylinder", &pass.kinds[0]),
        partial: frac(notes, "conformation.fractions.partial", &pass.kinds[1]),
        full: frac(notes, "conformation.fractions.full", &pass.kinds[2]),
    };
    let curved_per_ring = frac(notes, "conformation.curved_per_ring", &pass.curved_per_ring);
    let no_pair = "no two neighbouring rings with a partial confoplex in any frame";
    let zigzag = match s.zigzag {
        Some(z) => notes.measured("conformation.zigzag", z, s.zigzag_se, blocks),
        None => {
            notes.miss("conformation.zigzag", no_pair);
            None
        }
    };
    let twist_frames: usize = pass.handedness.iter().sum();
    let no_twist = "no frame has two rings with a partial confoplex";
    let mean_slope = match s.mean_slope {
        Some(v) => notes.measured("conformation.twist.mean_slope", v, s.mean_slope_se, blocks),
        None => {
            notes.miss("conformation.twist.mean_slope", no_twist);
            None
        }
    };
    let mean_abs_slope = match s.mean_abs_slope {
        Some(v) => notes.measured(
            "conformation.twist.mean_abs_slope",
            v,
            s.mean_abs_slope_se,
            blocks,
        ),
        None => {
            notes.miss("conformation.twist.mean_abs_slope", no_twist);
            None
        }
    };
    let pitch_rings = match mean_abs_slope {
        Some(m) if m.value > 1e-9 => {
            let tau = std::f64::consts::TAU;
            notes.measured(
                "conformation.twist.pitch_rings",
                tau / m.value,
                m.se.map(|se| tau * se / (m.value * m.value)),
                "the mean |slope| has no SE",
            )
        }
        Some(_) => {
            notes.miss(
                "conformation.twist.pitch_rings",
                "the stack is not twisted (|slope| = 0)",
            );
            None
        }
        None => {
            notes.miss("conformation.twist.pitch_rings", no_twist);
            None
        }
    };
    let handedness = match mean_slope {
        Some(Measured {
            value,
            se: Some(se),
        }) => Some(if value.abs() > 2.0 * se {
            if value > 0.0 {
                "right"
            } else {
                "left"
            }
        } else {
            "untwisted"
        }),
        Some(_) => {
            notes.miss(
                "conformation.twist.handedness",
                "the mean slope has no SE to judge its sign",
            );
            None
        }
        None => {
            notes.miss("conformation.twist.handedness", no_twist);
            None
        }
    };
    let handedness_fractions = if twist_frames > 0 {
        let f = |i: usize| pass.handedness[i] as f64 / twist_frames as f64;
        Some(HandednessFractions {
            right: f(0),
            left: f(1),
            untwisted: f(2),
        })
    } else {
        notes.miss("conformation.twist.handedness_fractions", no_twist);
        None
    };
    let coherence_length = match s.coherence_length {
        Some(l) => notes.measured(
            "conformation.coherence_length",
            l,
            s.coherence_length_se,
            "the jackknife needs two blocks with a defined coherence length",
        ),
        None => {
            notes.miss(
                "conformation.coherence_length",
                "C(dn) is not above 0.2 at dn = 1, or not positive and decaying on the fit range",
            );
            None
        }
    };
    if s.coherence_fit_max_dn.is_none() {
        notes.miss(
            "conformation.coherence_fit_max_dn",
            "no fit range: C(1) is not above 0.2 (or N = 1)",
        );
    }
    ConformationReport {
        s_curved,
        frames: s.frames as usize,
        fractions,
        curved_per_ring,
        zigzag,
        twist: TwistReport {
            mean_slope,
            mean_abs_slope,
            pitch_rings,
            handedness,
            frames_with_twist: twist_frames,
            handedness_fractions,
        },
        coherence_length,
        coherence_fit_max_dn: s.coherence_fit_max_dn,
        correlation: s
            .correlation
            .iter()
            .filter(|c| c.pairs > 0 && c.c.is_finite())
            .map(|c| CorrelationRow {
                dn: c.dn,
                c: c.c,
                se: c.se.filter(|v| v.is_finite()),
                pairs: c.pairs,
            })
            .collect(),
        se_method: CONFORMATION_SE,
    }
}

fn rotor_report(
    model: &polytube_core::ModelParams,
    dynamics: &polytube_core::DynamicsParams,
    kappa: Option<Measured>,
    barrier: Option<Measured>,
    notes: &mut Notes,
) -> Option<RotorReport> {
    let Some(k) = kappa else {
        notes.miss("rotor", "needs kappa (see unavailable.curvature)");
        return None;
    };
    let params = |kappa: f64, de: f64| rotor::RotorParams {
        kappa,
        sections: u32::try_from(model.n).unwrap_or(u32::MAX),
        temperature: dynamics.t,
        barrier: de.max(0.0),
        p: u32::try_from(model.p).unwrap_or(u32::MAX),
        gamma: dynamics.gamma,
        mass: dynamics.m,
    };
    let r = match rotor::rotor_diffusion(&params(k.value, 0.0)) {
        Ok(r) => r,
        Err(e) => {
            notes.miss("rotor", e);
            return None;
        }
    };
    let kt = dynamics.t;
    // D_φ0 ∝ κ⁻²: SE = 2 D σκ/κ.
    let d0_se = k.se.map(|s| 2.0 * r.d_phi0 * s / k.value);
    let kreason = "kappa has no SE";
    let d_phi0 = notes.measured("rotor.d_phi0", r.d_phi0, d0_se, kreason);
    let d_tilde0 = notes.measured(
        "rotor.d_tilde0",
        r.d_phi0 / kt,
        d0_se.map(|s| s / kt),
        kreason,
    );
    let d_phi_with_barrier = match barrier {
        None => {
            notes.miss(
                "rotor.d_phi_with_barrier",
                "needs Delta E (see unavailable.barrier)",
            );
            None
        }
        Some(de) => match rotor::rotor_diffusion(&params(k.value, de.value)) {
            Err(e) => {
                notes.miss("rotor.d_phi_with_barrier", e);
                None
            }
            Ok(rb) => {
                let f_k = |x: f64| {
                    rotor::rotor_diffusion(&params(x, de.value))
                        .ok()
                        .map(|r| r.d_phi)
                };
                let f_e = |x: f64| {
                    rotor::rotor_diffusion(&params(k.value, x))
                        .ok()
                        .map(|r| r.d_phi)
                };
                let se = match (k.se, de.se) {
                    (Some(sk), Some(se)) => {
                        let a = propagate(f_k, k.value, sk);
                        let b = propagate(f_e, de.value, se);
                        a.zip(b).map(|(a, b)| (a * a + b * b).sqrt())
                    }
                    _ => None,
                };
                notes.measured(
                    "rotor.d_phi_with_barrier",
                    rb.d_phi,
                    se,
                    "kappa or Delta E has no SE",
                )
            }
        },
    };
    Some(RotorReport {
        kappa: k.value,
        xi_perp: r.xi_perp,
        d_phi0,
        d_tilde0,
        d_phi_with_barrier,
    })
}

fn scaled_report(
    d_phi: Option<Measured>,
    barrier: Option<Measured>,
    kt: f64,
    d_tilde0: Option<Measured>,
    notes: &mut Notes,
) -> Option<ScaledMobilityReport> {
    let (Some(d), Some(de)) = (d_phi, barrier) else {
        notes.miss(
            "scaled_mobility",
            "needs D_phi and Delta E (see unavailable.diffusion, unavailable.barrier)",
        );
        return None;
    };
    let f = |dv: f64, ev: f64| rotor::scaled_mobility(dv, ev.max(0.0), kt).ok();
    let Some(value) = f(d.value, de.value) else {
        notes.miss(
            "scaled_mobility",
            "D_tilde is undefined for these values (T = 0?)",
        );
        return None;
    };
    let se = match (d.se, de.se) {
        (Some(sd), Some(se)) => {
            let a = propagate(|x| f(x, de.value), d.value, sd);
            let b = propagate(|x| f(d.value, x), de.value, se);
            a.zip(b).map(|(a, b)| (a * a + b * b).sqrt())
        }
        _ => None,
    };
    let d_tilde = notes.measured(
        "scaled_mobility.d_tilde",
        value,
        se,
        "D_phi or Delta E has no SE",
    );
    let ratio_to_rotor = match (d_tilde, d_tilde0) {
        (Some(a), Some(b)) if b.value > 0.0 => {
            let r = a.value / b.value;
            let se = match (a.se, b.se) {
                (Some(sa), Some(sb)) => {
                    Some(r.abs() * ((sa / a.value).powi(2) + (sb / b.value).powi(2)).sqrt())
                }
                _ => None,
            };
            notes.measured(
                "scaled_mobility.ratio_to_rotor",
                r,
                se,
                "D_tilde or the rotor's D_phi0 has no SE",
            )
        }
        _ => {
            notes.miss(
                "scaled_mobility.ratio_to_rotor",
                "needs the rotor's D_phi0 (see unavailable.rotor)",
            );
            None
        }
    };
    Some(ScaledMobilityReport {
        d_tilde,
        ratio_to_rotor,
    })
}

// ---------------------------------------------------------------------------------------
// Output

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

/// `x` with `digits` significant digits: fixed notation between 10⁻³ and 10⁵, else
/// scientific.
fn significant(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let e = x.abs().log10().floor() as i32;
    if (-3..5).contains(&e) {
        let decimals = (digits as i32 - 1 - e).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.*e}", digits.saturating_sub(1))
    }
}

/// A short human summary of the report (what `polytube analyze` prints without `--json`).
pub fn summary_text(r: &Report) -> String {
    use std::fmt::Write as _;
    let m = |v: &Option<Measured>| match v {
        Some(Measured {
            value,
            se: Some(se),
        }) => format!("{} ± {}", significant(*value, 4), significant(*se, 2)),
        Some(Measured { value, se: None }) => format!("{} (no SE)", significant(*value, 4)),
        None => "n/a".into(),
    };
    let why = |key: &str| {
        r.unavailable
            .get(key)
            .map(|s| format!(" ({s})"))
            .unwrap_or_default()
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} run(s): P = {}, N = {}, T = {}; {} time-series samples (every {} tau), {} frames; skipped {} steps",
        r.inputs.replicas.len(),
        r.inputs.model.p,
        r.inputs.model.n,
        r.inputs.dynamics.t,
        r.samples.timeseries,
        r.inputs.sample_dt,
        r.samples.frames,
        r.inputs
            .replicas
            .iter()
            .map(|x| x.skip_steps.to_string())
            .collect::<Vec<_>>()
            .join("/")
    );
    match &r.diffusion {
        Some(d) => {
            let _ = writeln!(
                s,
                "D_phi = {} rad^2/tau (fit {:.4}..{:.4} tau); D_phi/kT = {}",
                m(&d.d_phi),
                d.fit_t_min,
                d.fit_t_max,
                m(&d.mobility)
            );
        }
        None => {
            let _ = writeln!(s, "D_phi: n/a{}", why("diffusion"));
        }
    }
    match &r.barrier {
        Some(b) => {
            let _ = writeln!(
                s,
                "barrier: Delta E = {} ({} kT); min at {} periods, max at {} periods from a protofilament",
                m(&b.delta_e),
                m(&b.delta_e_kt),
                m(&b.phase_min_periods),
                m(&b.phase_max_periods)
            );
        }
        None => {
            let _ = writeln!(s, "barrier: n/a{}", why("barrier"));
        }
    }
    if let Some(t) = &r.transitions {
        let _ = writeln!(
            s,
            "transition states: {} frames, {} time-series rows",
            t.frames, t.timeseries_rows
        );
    }
    match &r.curvature {
        Some(c) => {
            let _ = writeln!(
                s,
                "kappa = {} 1/d (quadratic fit {})",
                m(&c.kappa),
                m(&c.kappa_quadratic)
            );
        }
        None => {
            let _ = writeln!(s, "kappa: n/a{}", why("curvature"));
        }
    }
    if let Some(d) = &r.deflection {
        let _ = writeln!(
            s,
            "max sqrt<y^2>: all {}, transition {}, model {}",
            m(&d.all.max),
            m(&d.transition.as_ref().and_then(|t| t.max)),
            m(&d.model.as_ref().and_then(|t| t.max))
        );
    }
    match &r.kink_density {
        Some(k) => {
            let _ = writeln!(
                s,
                "kink density: P = {}, P1 = {}, Delta E = {}{}",
                m(&k.p),
                m(&k.p1),
                m(&k.delta_e),
                if k.p1.is_none() {
                    why("kink_density.p1")
                } else {
                    String::new()
                }
            );
        }
        None => {
            let _ = writeln!(s, "kink density: n/a{}", why("kink_density"));
        }
    }
    match &r.kinks {
        Some(k) => {
            let _ = writeln!(
                s,
                "kinks counted: <K> = {}, P = {}, P1 = {}, Delta E(P1) = {}; at transitions <K> = {} \
                 ({} x all)",
                m(&k.all.mean_kinks),
                m(&k.all.p),
                m(&k.all.p1),
                m(&k.delta_e),
                m(&k.transition.as_ref().and_then(|t| t.mean_kinks)),
                m(&k.transition_to_all)
            );
        }
        None => {
            let _ = writeln!(s, "kinks counted: n/a{}", why("kinks"));
        }
    }
    if let Some(c) = &r.conformation {
        let _ = writeln!(
            s,
            "rings: cylinder {}, partial {}, full {}; curved hinges/ring {}; zigzag {}; \
             twist {} rad/ring ({}), coherence length {} rings",
            m(&c.fractions.cylinder),
            m(&c.fractions.partial),
            m(&c.fractions.full),
            m(&c.curved_per_ring),
            m(&c.zigzag),
            m(&c.twist.mean_slope),
            c.twist.handedness.unwrap_or("n/a"),
            m(&c.coherence_length)
        );
    }
    match (&r.rotor, &r.scaled_mobility) {
        (Some(ro), sm) => {
            let _ = writeln!(
                s,
                "rigid rotor: D_phi0 = {}, D_phi0/kT = {}; measured D_tilde = {} (ratio {})",
                m(&ro.d_phi0),
                m(&ro.d_tilde0),
                m(&sm.as_ref().and_then(|x| x.d_tilde)),
                m(&sm.as_ref().and_then(|x| x.ratio_to_rotor))
            );
        }
        (None, _) => {
            let _ = writeln!(s, "rigid rotor: n/a{}", why("rotor"));
        }
    }
    for w in &r.warnings {
        let _ = writeln!(s, "warning: {w}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinner_keeps_a_regular_subsample_of_bounded_size() {
        let mut t = Thinner::new(10);
        for i in 0..1000usize {
            t.push(i);
        }
        assert!(
            t.points.len() < 20 && t.points.len() >= 10,
            "{}",
            t.points.len()
        );
        let stride = t.stride;
        assert!(t.points.iter().enumerate().all(|(k, &v)| v == k * stride));
    }

    #[test]
    fn kymograph_bins_frames_into_at_most_the_column_limit() {
        let rows = 3;
        let mut k = KymoAcc::new(rows);
        let n = 2 * KYMOGRAPH_COLUMNS + 7;
        for f in 0..n {
            k.push(f as f64, &[f as f64, 1.0, -(f as f64)]);
        }
        let m = k.finish(1.0).unwrap();
        assert!(m.cols <= KYMOGRAPH_COLUMNS && m.cols > KYMOGRAPH_COLUMNS / 2);
        assert_eq!(m.frames_per_column, 4);
        // Column c holds frames 4c … 4c + 3: its mean of f is 4c + 1.5.
        for c in 0..m.cols - 1 {
            assert!((m.values[c] - (4.0 * c as f64 + 1.5)).abs() < 1e-12);
            assert!((m.values[m.cols + c] - 1.0).abs() < 1e-12);
            assert!((m.values[2 * m.cols + c] + m.values[c]).abs() < 1e-12);
        }
        assert_eq!(m.t_extent, (0.0, n as f64));
        assert!(KymoAcc::new(2).finish(1.0).is_none());
    }

    #[test]
    fn last_step_comes_from_the_last_complete_row() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("ts.csv");
        std::fs::write(&p, "step,phi\n0,0.1\n10,0.2\n20,0.").unwrap();
        assert_eq!(last_recorded_step(&p).unwrap(), Some(10));
        std::fs::write(&p, "step,phi\n").unwrap();
        assert_eq!(last_recorded_step(&p).unwrap(), None);
    }

    #[test]
    fn significant_digits() {
        assert_eq!(significant(0.012345, 2), "0.012");
        assert_eq!(significant(123.456, 4), "123.5");
        assert_eq!(significant(1.5e-7, 2), "1.5e-7");
        assert_eq!(significant(0.0, 3), "0");
    }
}
