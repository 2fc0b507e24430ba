//! The types of `analysis.json` ([`Report`] and its parts), of the figures' data
//! ([`PlotData`]) and the notes (missing values, warnings) gathered while computing.

use super::AnalysisOptions;
use polytube_analysis::observables::stats::se_keys;
use polytube_analysis::observables::{KinkOrientation, Well};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Display;

/// A measured number and its standard error: the observables' type, written as
/// `{"value": …, "se": …}`. When the data give no SE, `se` is null and the reason is in
/// [`Report::unavailable`] (under the value's key with `.se` appended).
pub use polytube_analysis::observables::stats::Measured;

/// Reasons for missing values and warnings, collected while computing.
#[derive(Debug, Default)]
pub(super) struct Notes {
    pub(super) unavailable: BTreeMap<String, String>,
    pub(super) warnings: Vec<String>,
}

impl Notes {
    pub(super) fn miss(&mut self, key: &str, reason: impl Display) {
        self.unavailable
            .entry(key.to_string())
            .or_insert_with(|| reason.to_string());
    }

    /// A [`Measured`] from a value and an optional SE; `None` (with the reason) when the
    /// value is not finite, and an SE that is missing or not finite gets `se_reason`.
    pub(super) fn measured(
        &mut self,
        key: &str,
        value: f64,
        se: Option<f64>,
        se_reason: &str,
    ) -> Option<Measured> {
        self.checked(key, Measured { value, se }, se_reason)
    }

    /// [`Notes::measured`] of an observable's [`Measured`].
    pub(super) fn checked(&mut self, key: &str, m: Measured, se_reason: &str) -> Option<Measured> {
        if !m.value.is_finite() {
            self.miss(key, format!("not finite ({})", m.value));
            return None;
        }
        let se = m.se.filter(|s| s.is_finite() && *s >= 0.0);
        if se.is_none() {
            self.miss(&format!("{key}.se"), se_reason);
        }
        Some(Measured { value: m.value, se })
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
    /// The model (the configuration's names).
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
    /// The single short kink model for the measured κ and N.
    pub model: Option<ModelProfileReport>,
    /// How the SEs are computed.
    pub se_method: &'static str,
}

/// V(φ) over the whole turn [0, 2π), not folded onto one period: the histogram of φ mod
/// 2π in P·`bins` bins, with the P wells and saddles an S-start lattice makes unequal.
#[derive(Debug, Clone, Serialize)]
pub struct TurnBarrierReport {
    /// ΔE/kT = the turn's highest point above its lowest.
    pub delta_e_kt: Option<Measured>,
    /// ΔE, kB·T0.
    pub delta_e: Option<Measured>,
    /// The P wells, well m by the protofilament direction θ_m = 2πm/P: absolute φ (rad, in
    /// [0, 2π)) and V above the lowest well (kB·T0), each with its SE.
    pub wells: Vec<Well>,
    /// The P saddles, saddle m the maximum between wells m and m + 1, as `wells`.
    pub saddles: Vec<Well>,
    /// Bins per period (the turn has P times as many).
    pub bins: usize,
    /// Samples per bootstrap block.
    pub block_len: usize,
    /// Bootstrap replicates used.
    pub bootstrap_used: usize,
    /// Samples in the histogram.
    pub samples: u64,
    /// How the SE is computed.
    pub se_method: &'static str,
    /// Bin centres, rad in [0, 2π).
    pub bin_centres: Vec<f64>,
    /// V/kT per bin (minimum 0).
    pub v_kt: Vec<f64>,
    /// Samples per bin.
    pub counts: Vec<u64>,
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
    /// C(Δn) = ⟨cos(ψ_{n+Δn} − ψ_n)⟩ and its jackknife SE (keys `c` and `se`).
    #[serde(flatten, with = "se_keys::c")]
    pub c: Measured,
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
    /// Kinks per frame at each ring over the transition states (`None` without any).
    pub per_ring_transition: Option<Vec<f64>>,
}

/// The rigid rotor for the measured κ.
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
    /// [`FORMAT`](super::FORMAT).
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
    /// V(φ) over the whole turn with its P wells and saddles, for an S-start lattice
    /// (`model.start` > 0; not written otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub barrier_turn: Option<TurnBarrierReport>,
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
    /// The figures written (file names), filled by [`write_report`](super::write_report).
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
    /// Index of the replica (in the order of [`RunSet::runs`](super::RunSet::runs)).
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
    /// (t, ring, sign) of the counted kinks in the first replica's first
    /// [`KINK_TRACK_FRAMES`](super::KINK_TRACK_FRAMES) frames.
    pub kink_marks: Vec<(f64, usize, i8)>,
    /// The frames those marks come from (at most `KINK_TRACK_FRAMES`).
    pub kink_track_frames: usize,
}

// ---------------------------------------------------------------------------------------
// Reading
