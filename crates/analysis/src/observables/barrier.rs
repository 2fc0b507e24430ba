//! The periodic barrier of the wobbling mode (docs/model.md; paper Sec. IV A 2, Fig. 7): the
//! histogram of φ mod 2π/P gives V(φ)/k_BT = −ln p(φ) + const, and ΔE = max V − min V.
//!
//! Method, stated once:
//! - φ (wrapped or unwrapped, any branch) is reduced to the phase u = φ mod 2π/P, binned
//!   in `bins` equal bins of [0, 2π/P) (default 50); u = 0 is the direction θ_j of a
//!   protofilament. V_i = −ln(count_i) shifted so that min V = 0. V is **not smoothed**;
//! - every phase the estimate gives (the bin centres, in increasing order, and the
//!   extremes) lies in [−π/P, π/P), the one convention of the analysis and its figures;
//! - the extremes are refined: a parabola is fitted (weights = counts, since
//!   var(ln count) ≈ 1/count) to V on the 2w + 1 bins (w = 3 by default) around the raw
//!   extreme bin, and its vertex gives the value and the position of the extreme. This
//!   removes most of the upward bias that the maximum of noisy bins has and gives positions
//!   finer than a bin. A vertex outside the window falls back to the raw bin;
//! - the error is a block bootstrap: the samples are kept as per-block histograms of
//!   `block_len` consecutive samples (blocks never span two series), blocks are drawn with
//!   replacement (seeded, reproducible) and ΔE and the positions recomputed; SE = sd of the
//!   replicates. Blocks longer than the correlation time keep the correlation inside them;
//! - an empty bin makes V infinite: the estimate is then an error asking for fewer bins;
//!   bootstrap replicates with an empty bin are dropped and counted;
//! - **over the whole turn** (`turn`, for an S-start lattice, whose P wells differ): φ mod
//!   2π in P·`bins` bins of [0, 2π), V not folded, bin centres absolute φ; ΔE is the
//!   turn's highest point above its lowest, and the extremes are also located one per
//!   period ([`Well`]): well m is the lowest bin of the period-long interval centred on
//!   θ_m + u0 (u0 ∈ [−π/P, π/P) the phase of the folded profile's minimum), saddle m the
//!   highest bin from well m to well m + 1, each refined by the same parabola, V above
//!   the lowest well. The bootstrap keeps the estimate's intervals, so that each
//!   replicate's well m is the estimate's, and drops replicates with an empty bin on the
//!   turn.
//!
//! Transition states: frames with φ within ±0.05 rad (mod 2π/P) of the maximum.
//! To add another barrier estimator (e.g. from a Fourier fit of V), compute it from the
//! same per-block histograms so that the bootstrap carries over.

use serde::Serialize;

use super::stats::{below, se_keys, wrap_period, Measured, RunningStats, SplitMix64};
use super::{ObservablesError, Result};
use polytube_core::seeding::SeedableRng;
use std::f64::consts::TAU;

/// Half-width (rad) of the transition-state window around the maximum of V (docs/model.md).
pub const TRANSITION_HALF_WIDTH: f64 = 0.05;

/// Options of the barrier estimate.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct BarrierOptions {
    /// Number of protofilaments P; the period is 2π/P.
    pub p: usize,
    /// Thermal energy k_B T (= T in the program's units), to convert ΔE/k_BT into energy.
    pub kt: f64,
    /// Histogram bins per period (default 50).
    pub bins: usize,
    /// Samples per bootstrap block (default 1000); make it longer than the correlation
    /// time of φ, i.e. several well-escape times.
    pub block_len: usize,
    /// Bootstrap replicates (default 400).
    pub bootstrap: usize,
    /// Seed of the bootstrap resampling.
    pub seed: u64,
    /// Half-width w, in bins, of the parabola fitted around each extreme (default 3).
    pub fit_half_width: usize,
    /// V over the whole turn [0, 2π), P·`bins` bins, not folded onto one period, with its
    /// P wells and saddles (default false).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub turn: bool,
}

impl BarrierOptions {
    /// Defaults for P protofilaments at thermal energy `kt`.
    pub fn new(p: usize, kt: f64) -> Self {
        Self {
            p,
            kt,
            bins: 50,
            block_len: 1000,
            bootstrap: 400,
            seed: 0x5eed,
            fit_half_width: 3,
            turn: false,
        }
    }
}

/// One extreme of V over the whole turn.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct Well {
    /// Its position, absolute φ in [0, 2π), rad, with SE.
    pub phase: Measured,
    /// V there, kB·T0, above the lowest point of the turn, with SE.
    pub v: Measured,
}

/// The barrier V(φ) and its extremes.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct BarrierEstimate {
    /// The period 2π/P.
    pub period: f64,
    /// Bin centres, increasing (phase in [−π/P, π/P), 0 = a protofilament direction θ_j;
    /// over the turn, absolute φ in [0, 2π)).
    pub bin_centres: Vec<f64>,
    /// Samples per bin.
    pub counts: Vec<u64>,
    /// V/k_BT per bin, −ln(count) shifted so its minimum is 0 (unsmoothed).
    pub v_kt: Vec<f64>,
    /// ΔE/k_BT = V_max − V_min from the refined extremes (over the turn: its highest and
    /// lowest points), with its block-bootstrap SE
    /// (keys `delta_e_kt`, `delta_e_kt_se`, as the other estimates' here).
    #[serde(flatten, with = "se_keys::delta_e_kt")]
    pub delta_e_kt: Measured,
    /// ΔE in energy units (× k_BT), and its SE.
    #[serde(flatten, with = "se_keys::delta_e")]
    pub delta_e: Measured,
    /// Phase of the minimum of V relative to the nearest θ_j, in [−π/P, π/P), and its
    /// bootstrap SE.
    #[serde(flatten, with = "se_keys::phase_min")]
    pub phase_min: Measured,
    /// Phase of the maximum of V relative to the nearest θ_j, in [−π/P, π/P), and its
    /// bootstrap SE.
    #[serde(flatten, with = "se_keys::phase_max")]
    pub phase_max: Measured,
    /// Number of samples.
    pub samples: u64,
    /// Number of bootstrap blocks.
    pub blocks: usize,
    /// Bootstrap replicates used (those without an empty bin).
    pub bootstrap_used: usize,
    /// Over the turn: the P wells, well m near θ_m + `phase_min` of the folded profile, V in
    /// energy units (× k_BT, as `delta_e`); empty (and not written) otherwise.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub wells: Vec<Well>,
    /// Over the turn: the P saddles, saddle m the maximum between wells m and m + 1;
    /// empty (and not written) otherwise.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub saddles: Vec<Well>,
}

impl BarrierEstimate {
    /// Whether φ lies within `half_width` (rad, mod 2π/P) of the maximum of V; the analysis uses
    /// [`TRANSITION_HALF_WIDTH`].
    pub fn is_transition(&self, phi: f64, half_width: f64) -> bool {
        wrap_period(phi - self.phase_max.value, self.period).abs() <= half_width
    }

    /// Indices of the transition states of a φ series.
    pub fn transition_indices(&self, phi: &[f64], half_width: f64) -> Vec<usize> {
        phi.iter()
            .enumerate()
            .filter(|(_, &p)| self.is_transition(p, half_width))
            .map(|(i, _)| i)
            .collect()
    }
}

/// Streaming histogram of φ mod 2π/P (mod 2π over the turn), kept per block for the
/// bootstrap.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct BarrierAccumulator {
    opts: BarrierOptions,
    period: f64,
    /// What φ is reduced modulo: the period, or 2π over the turn.
    span: f64,
    /// Bins of the span: `bins`, or P·`bins` over the turn.
    nbins: usize,
    /// Closed blocks as sparse (bin, count) lists: resampling short blocks then costs
    /// only their occupied bins.
    blocks: Vec<Vec<(usize, u64)>>,
    current: Vec<u64>,
    current_n: usize,
}

impl BarrierAccumulator {
    /// An empty accumulator; checks the options.
    pub fn new(opts: BarrierOptions) -> Result<Self> {
        let bad = |name, reason: &str| {
            Err(ObservablesError::InvalidParameter {
                name,
                reason: reason.into(),
            })
        };
        if opts.p < 5 {
            return bad("p", "need P >= 5");
        }
        if !(opts.kt > 0.0 && opts.kt.is_finite()) {
            return bad("kt", "must be positive and finite");
        }
        if opts.bins < 2 * opts.fit_half_width + 1 || opts.bins < 3 {
            return bad("bins", "need at least 2·fit_half_width + 1 (and 3) bins");
        }
        if opts.block_len == 0 {
            return bad("block_len", "must be at least 1");
        }
        if opts.bootstrap < 2 {
            return bad("bootstrap", "need at least 2 replicates");
        }
        let period = TAU / opts.p as f64;
        let (span, nbins) = if opts.turn {
            (TAU, opts.p * opts.bins)
        } else {
            (period, opts.bins)
        };
        Ok(Self {
            period,
            span,
            nbins,
            current: vec![0; nbins],
            current_n: 0,
            blocks: Vec::new(),
            opts,
        })
    }

    /// Adds one sample of φ (any branch).
    pub fn push(&mut self, phi: f64) -> Result<()> {
        if !phi.is_finite() {
            return Err(ObservablesError::NonFinite { what: "φ" });
        }
        let u = phi.rem_euclid(self.span);
        let bin = ((u / self.span * self.nbins as f64) as usize).min(self.nbins - 1);
        self.current[bin] += 1;
        self.current_n += 1;
        if self.current_n == self.opts.block_len {
            self.close_block();
        }
        Ok(())
    }

    /// Adds a whole series and closes its last, partial block (so that blocks never span
    /// two series).
    pub fn push_series(&mut self, phi: &[f64]) -> Result<()> {
        for &p in phi {
            self.push(p)?;
        }
        self.end_series();
        Ok(())
    }

    /// Ends the current series: a partial block becomes a (shorter) block of its own.
    pub fn end_series(&mut self) {
        if self.current_n > 0 {
            self.close_block();
        }
    }

    fn close_block(&mut self) {
        let block = sparse(&self.current);
        self.blocks.push(block);
        self.current.iter_mut().for_each(|c| *c = 0);
        self.current_n = 0;
    }

    /// The estimate from every sample pushed so far (a pending partial block included).
    pub fn estimate(&self) -> Result<BarrierEstimate> {
        let pending = sparse(&self.current);
        let mut blocks: Vec<&[(usize, u64)]> = self.blocks.iter().map(|b| b.as_slice()).collect();
        if self.current_n > 0 {
            blocks.push(&pending);
        }
        if blocks.len() < 2 {
            return Err(ObservablesError::TooFew {
                what: "bootstrap blocks",
                needed: 2,
                got: blocks.len(),
            });
        }
        let bins = self.nbins;
        let mut counts = vec![0u64; bins];
        for b in &blocks {
            for &(i, c) in b.iter() {
                counts[i] += c;
            }
        }
        if let Some(bin) = counts.iter().position(|&c| c == 0) {
            return Err(ObservablesError::EmptyBin { bin, bins });
        }
        let h = self.span / bins as f64;
        let w = self.opts.fit_half_width;
        let (v_kt, ext) = extremes(&counts, h, w);
        let turn = self.opts.turn.then(|| {
            let search = TurnSearch::folded(&counts, self.opts.p, h, w);
            let found = search.find(&v_kt, &as_weights(&counts), h, w);
            (search, found)
        });
        let mut turn_spread = turn.as_ref().map(|(_, found)| TurnSpread::new(found));

        let mut rng = SplitMix64::seed_from_u64(self.opts.seed);
        let mut spread = ExtremesSpread::new(&ext, self.period);
        let mut rep = vec![0u64; bins];
        for _ in 0..self.opts.bootstrap {
            rep.iter_mut().for_each(|c| *c = 0);
            for _ in 0..blocks.len() {
                for &(i, c) in blocks[below(&mut rng, blocks.len())] {
                    rep[i] += c;
                }
            }
            if rep.contains(&0) {
                continue;
            }
            let (v_r, e) = extremes(&rep, h, w);
            spread.push(&e);
            if let (Some((search, _)), Some(ts)) = (&turn, &mut turn_spread) {
                ts.push(&search.find(&v_r, &as_weights(&rep), h, w));
            }
        }
        let (delta_e_kt_se, phase_min_se, phase_max_se) = spread.se()?;
        let delta_e_kt = Measured::new(ext.v_max - ext.v_min, delta_e_kt_se);
        let (wells, saddles) = match &turn_spread {
            Some(ts) => ts.wells(self.opts.kt),
            None => (Vec::new(), Vec::new()),
        };
        // The bins in the order of their centres: in [−π/P, π/P), or in [0, 2π) over the
        // turn.
        let centre = |i: usize| {
            let c = (i as f64 + 0.5) * h;
            if self.opts.turn {
                c
            } else {
                wrap_period(c, self.period)
            }
        };
        let mut order: Vec<usize> = (0..bins).collect();
        order.sort_by(|&a, &b| centre(a).total_cmp(&centre(b)));
        Ok(BarrierEstimate {
            period: self.period,
            bin_centres: order.iter().map(|&i| centre(i)).collect(),
            counts: order.iter().map(|&i| counts[i]).collect(),
            v_kt: order.iter().map(|&i| v_kt[i]).collect(),
            delta_e_kt,
            delta_e: delta_e_kt.times(self.opts.kt),
            phase_min: Measured::new(wrap_period(ext.u_min, self.period), phase_min_se),
            phase_max: Measured::new(wrap_period(ext.u_max, self.period), phase_max_se),
            samples: counts.iter().sum(),
            blocks: blocks.len(),
            bootstrap_used: spread.used(),
            wells,
            saddles,
        })
    }
}

/// Barrier of one or more φ series (replicas), each closed as its own set of blocks.
pub fn barrier_from_series<S: AsRef<[f64]>>(
    series: &[S],
    opts: BarrierOptions,
) -> Result<BarrierEstimate> {
    let mut acc = BarrierAccumulator::new(opts)?;
    for s in series {
        acc.push_series(s.as_ref())?;
    }
    acc.estimate()
}

/// The refined minimum and maximum of a profile V: their positions u and values.
pub(crate) struct Extremes {
    pub(crate) v_min: f64,
    pub(crate) u_min: f64,
    pub(crate) v_max: f64,
    pub(crate) u_max: f64,
}

/// V/kT per bin (min 0) and the parabola-refined extremes; every count must be positive.
fn extremes(counts: &[u64], h: f64, w: usize) -> (Vec<f64>, Extremes) {
    let raw: Vec<f64> = counts.iter().map(|&c| -(c as f64).ln()).collect();
    let wt: Vec<f64> = counts.iter().map(|&c| c as f64).collect();
    shifted_extremes(&raw, &wt, h, w)
}

/// A profile given with any offset (`raw`, one value per bin of width `h`), shifted so
/// that its minimum is 0, and its extremes: the lowest and the highest bin (the first of
/// equals), each refined by [`refine`] with weights `wt` over half-width `w`. Shared by
/// the histogram estimate and WHAM.
pub(crate) fn shifted_extremes(raw: &[f64], wt: &[f64], h: f64, w: usize) -> (Vec<f64>, Extremes) {
    let lo = raw.iter().copied().fold(f64::INFINITY, f64::min);
    let v: Vec<f64> = raw.iter().map(|x| x - lo).collect();
    let (mut imin, mut imax) = (0, 0);
    for i in 1..v.len() {
        if v[i] < v[imin] {
            imin = i;
        }
        if v[i] > v[imax] {
            imax = i;
        }
    }
    let (u_min, v_min) = refine(&v, wt, imin, h, w, false);
    let (u_max, v_max) = refine(&v, wt, imax, h, w, true);
    (
        v,
        Extremes {
            v_min,
            u_min,
            v_max,
            u_max,
        },
    )
}

/// The bootstrap spread of a profile's extremes: of ΔE = V_max − V_min and of the
/// positions of the minimum and the maximum, each replicate's relative to the estimate's
/// (periodic, of period `period`). Shared by the histogram estimate and WHAM.
pub(crate) struct ExtremesSpread {
    u_min: f64,
    u_max: f64,
    period: f64,
    delta_e: RunningStats,
    phase_min: RunningStats,
    phase_max: RunningStats,
}

impl ExtremesSpread {
    /// No replicate yet, around the estimate's extremes `estimate`.
    pub(crate) fn new(estimate: &Extremes, period: f64) -> ExtremesSpread {
        ExtremesSpread {
            u_min: estimate.u_min,
            u_max: estimate.u_max,
            period,
            delta_e: RunningStats::new(),
            phase_min: RunningStats::new(),
            phase_max: RunningStats::new(),
        }
    }

    /// Adds the extremes of one bootstrap replicate.
    pub(crate) fn push(&mut self, e: &Extremes) {
        self.delta_e.push(e.v_max - e.v_min);
        self.phase_min
            .push(wrap_period(e.u_min - self.u_min, self.period));
        self.phase_max
            .push(wrap_period(e.u_max - self.u_max, self.period));
    }

    /// The replicates added.
    pub(crate) fn used(&self) -> usize {
        self.delta_e.count()
    }

    /// The SEs of ΔE and of the positions of the minimum and the maximum; an error with
    /// fewer than two replicates.
    pub(crate) fn se(&self) -> Result<(f64, f64, f64)> {
        if self.used() < 2 {
            return Err(ObservablesError::TooFew {
                what: "bootstrap replicates without an empty bin",
                needed: 2,
                got: self.used(),
            });
        }
        Ok((
            self.delta_e.variance().sqrt(),
            self.phase_min.variance().sqrt(),
            self.phase_max.variance().sqrt(),
        ))
    }
}

/// The extreme of V near bin `i` (a maximum when `is_max`), refined by a parabola fitted
/// over bins i − w … i + w (periodic) with weights `wt`: (position, value); the bin centre
/// and its value when the fit is not an extreme of that kind inside the window. Shared by
/// the histogram estimate and WHAM.
pub(crate) fn refine(
    v: &[f64],
    wt: &[f64],
    i: usize,
    h: f64,
    w: usize,
    is_max: bool,
) -> (f64, f64) {
    let n = v.len() as isize;
    let centre = (i as f64 + 0.5) * h;
    let fallback = (centre, v[i]);
    if w == 0 {
        return fallback;
    }
    // Normal equations of Σ c_m (a + b x + q x² − y)², x in units of bins.
    let mut m = [[0.0; 3]; 3];
    let mut r = [0.0; 3];
    for d in -(w as isize)..=(w as isize) {
        let k = (i as isize + d).rem_euclid(n) as usize;
        let (x, y, c) = (d as f64, v[k], wt[k]);
        let basis = [1.0, x, x * x];
        for a in 0..3 {
            for b in 0..3 {
                m[a][b] += c * basis[a] * basis[b];
            }
            r[a] += c * basis[a] * y;
        }
    }
    let Some([a, b, q]) = solve3(m, r) else {
        return fallback;
    };
    if (is_max && q >= 0.0) || (!is_max && q <= 0.0) {
        return fallback;
    }
    let xv = -b / (2.0 * q);
    if !xv.is_finite() || xv.abs() > w as f64 {
        return fallback;
    }
    (centre + xv * h, a + b * xv + q * xv * xv)
}

/// Where the extremes of a profile over the whole turn (P·B bins of width h, bin 0 at
/// φ = 0) are searched: P intervals of B bins, interval m from bin `first + m·B` (mod P·B),
/// centred on the folded profile's minimum u0 ∈ [−π/P, π/P) plus 2πm/P. Fixed by the estimate and kept by
/// every bootstrap replicate, so that replicate's well m is the estimate's. Shared by the
/// histogram estimate and WHAM.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TurnSearch {
    first: usize,
    b: usize,
    p: usize,
}

impl TurnSearch {
    /// The intervals centred on φ = u0 + 2πm/P for P periods of `b` bins of width `h`,
    /// u0 = `u_min` (any branch) reduced to [−π/P, π/P): well m is the one by the
    /// protofilament direction θ_m = 2πm/P.
    pub(crate) fn around(u_min: f64, p: usize, b: usize, h: f64) -> TurnSearch {
        let total = (p * b) as isize;
        let u0 = wrap_period(u_min, TAU / p as f64);
        let first = ((u0 / h - 0.5 * b as f64).round() as isize).rem_euclid(total) as usize;
        TurnSearch { first, b, p }
    }

    /// The intervals around the minimum of the histogram `counts` (P·B bins, all
    /// positive) folded onto one period.
    pub(crate) fn folded(counts: &[u64], p: usize, h: f64, w: usize) -> TurnSearch {
        let b = counts.len() / p;
        let folded: Vec<u64> = (0..b)
            .map(|k| (0..p).map(|m| counts[k + m * b]).sum())
            .collect();
        let (_, e) = extremes(&folded, h, w);
        TurnSearch::around(e.u_min, p, b, h)
    }

    /// The wells and saddles of the profile `v` (P·B bins, any offset), refined by
    /// [`refine`] with weights `wt` over half-width `w`: well m is the lowest bin (the
    /// first of equals) of interval m, saddle m the highest of the bins from well m's to
    /// well m + 1's (cyclically); values relative to the lowest refined well.
    pub(crate) fn find(&self, v: &[f64], wt: &[f64], h: f64, w: usize) -> TurnExtremes {
        let total = self.p * self.b;
        debug_assert_eq!(v.len(), total);
        let lowest_of = |from: usize, len: usize, sign: f64| {
            let mut best = from % total;
            for d in 1..len {
                let k = (from + d) % total;
                if sign * v[k] < sign * v[best] {
                    best = k;
                }
            }
            best
        };
        let raw_wells: Vec<usize> = (0..self.p)
            .map(|m| lowest_of(self.first + m * self.b, self.b, 1.0))
            .collect();
        let raw_saddles: Vec<usize> = (0..self.p)
            .map(|m| {
                let (a, z) = (raw_wells[m], raw_wells[(m + 1) % self.p]);
                let len = (z + total - a) % total + 1;
                lowest_of(a, len, -1.0)
            })
            .collect();
        let at = |i: usize, is_max: bool| {
            let (u, x) = refine(v, wt, i, h, w, is_max);
            (turn_phase(u), x)
        };
        let mut wells: Vec<(f64, f64)> = raw_wells.iter().map(|&i| at(i, false)).collect();
        let mut saddles: Vec<(f64, f64)> = raw_saddles.iter().map(|&i| at(i, true)).collect();
        let lo = wells.iter().map(|w| w.1).fold(f64::INFINITY, f64::min);
        for e in wells.iter_mut().chain(saddles.iter_mut()) {
            e.1 -= lo;
        }
        TurnExtremes { wells, saddles }
    }
}

/// φ reduced to [0, 2π).
fn turn_phase(u: f64) -> f64 {
    let r = u.rem_euclid(TAU);
    if r < TAU {
        r
    } else {
        0.0
    }
}

/// The wells and saddles of one profile over the turn: (φ in [0, 2π), V above the
/// lowest well) each.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TurnExtremes {
    wells: Vec<(f64, f64)>,
    saddles: Vec<(f64, f64)>,
}

/// The bootstrap spread of the wells and saddles around the estimate's: positions
/// relative to the estimate's (periodic in 2π), values. Shared by the histogram estimate
/// and WHAM.
pub(crate) struct TurnSpread {
    estimate: TurnExtremes,
    phase: Vec<RunningStats>,
    v: Vec<RunningStats>,
}

impl TurnSpread {
    /// No replicate yet, around the estimate's extremes.
    pub(crate) fn new(estimate: &TurnExtremes) -> TurnSpread {
        let n = estimate.wells.len() + estimate.saddles.len();
        TurnSpread {
            estimate: estimate.clone(),
            phase: vec![RunningStats::new(); n],
            v: vec![RunningStats::new(); n],
        }
    }

    fn all(e: &TurnExtremes) -> impl Iterator<Item = &(f64, f64)> {
        e.wells.iter().chain(&e.saddles)
    }

    /// Adds the extremes of one bootstrap replicate.
    pub(crate) fn push(&mut self, e: &TurnExtremes) {
        let pairs = Self::all(&self.estimate).zip(Self::all(e));
        for ((est, rep), (sp, sv)) in pairs.zip(self.phase.iter_mut().zip(self.v.iter_mut())) {
            sp.push(wrap_period(rep.0 - est.0, TAU));
            sv.push(rep.1);
        }
    }

    /// The wells and the saddles with their SEs (sd of the replicates; check their
    /// number with [`ExtremesSpread::se`] first), V times `scale`.
    pub(crate) fn wells(&self, scale: f64) -> (Vec<Well>, Vec<Well>) {
        let mut out = Self::all(&self.estimate)
            .zip(self.phase.iter().zip(&self.v))
            .map(|(&(u, x), (sp, sv))| Well {
                phase: Measured::new(u, sp.variance().sqrt()),
                v: Measured::new(x, sv.variance().sqrt()).times(scale),
            });
        let wells = out.by_ref().take(self.estimate.wells.len()).collect();
        (wells, out.collect())
    }
}

/// Counts as the weights of [`refine`].
pub(crate) fn as_weights(counts: &[u64]) -> Vec<f64> {
    counts.iter().map(|&c| c as f64).collect()
}

/// Solves a 3×3 system by Gaussian elimination with partial pivoting.
fn solve3(mut m: [[f64; 3]; 3], mut r: [f64; 3]) -> Option<[f64; 3]> {
    for c in 0..3 {
        let p = (c..3).max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs()))?;
        if m[p][c].abs() < 1e-300 {
            return None;
        }
        m.swap(c, p);
        r.swap(c, p);
        for row in c + 1..3 {
            let f = m[row][c] / m[c][c];
            for col in c..3 {
                m[row][col] -= f * m[c][col];
            }
            r[row] -= f * r[c];
        }
    }
    let mut x = [0.0; 3];
    for c in (0..3).rev() {
        let s: f64 = (c + 1..3).map(|k| m[c][k] * x[k]).sum();
        x[c] = (r[c] - s) / m[c][c];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The non-empty bins of a histogram as (bin, count) pairs.
fn sparse(counts: &[u64]) -> Vec<(usize, u64)> {
    counts
        .iter()
        .enumerate()
        .filter(|(_, &c)| c > 0)
        .map(|(i, &c)| (i, c))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{assert_extremes_match, exact_turn_extremes};
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;
    use std::f64::consts::TAU;

    const P: usize = 13;

    /// V/kT = (ΔE/2) cos(P(φ − φ0)): maximum at φ0, minimum at φ0 + π/P.
    fn v(phi: f64, de: f64, phi0: f64) -> f64 {
        0.5 * de * (P as f64 * (phi - phi0)).cos()
    }

    fn iid_sample(n: usize, de: f64, phi0: f64, seed: u64) -> Vec<f64> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let period = TAU / P as f64;
        let mut out = Vec::with_capacity(n);
        while out.len() < n {
            let u: f64 = rng.gen::<f64>() * period;
            // Accept with exp(−(V − V_min)), V_min = −ΔE/2: exact rejection sampling.
            if rng.gen::<f64>() < (-(v(u, de, phi0) + 0.5 * de)).exp() {
                // Put it on a random branch: the estimator must reduce mod 2π/P.
                let m = rng.gen_range(-40..40) as f64;
                out.push(u + m * period);
            }
        }
        out
    }

    fn metropolis(n: usize, de: f64, phi0: f64, step: f64, seed: u64) -> Vec<f64> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut x = phi0 + 0.5 * TAU / P as f64;
        (0..n)
            .map(|_| {
                let y = x + step * (2.0 * rng.gen::<f64>() - 1.0);
                if rng.gen::<f64>() < (v(x, de, phi0) - v(y, de, phi0)).exp() {
                    x = y;
                }
                x
            })
            .collect()
    }

    #[test]
    fn iid_cosine_barrier_is_recovered() {
        let (de, kt) = (4.0, 1.0);
        let period = TAU / P as f64;
        let phi0 = 0.1 * period;
        let phis = iid_sample(200_000, de, phi0, 11);
        let est =
            barrier_from_series(std::slice::from_ref(&phis), BarrierOptions::new(P, kt)).unwrap();
        eprintln!(
            "iid barrier: ΔE truth {de}, est {:.4} ± {:.4}; max phase truth {phi0:.5} est {:.5} ± {:.5}; min phase truth {:.5} est {:.5} ± {:.5}",
            est.delta_e_kt.value, est.delta_e_kt.se.unwrap(), est.phase_max.value, est.phase_max.se.unwrap(),
            phi0 - 0.5 * period, est.phase_min.value, est.phase_min.se.unwrap()
        );
        assert_eq!(est.samples, 200_000);
        assert_eq!(est.blocks, 200);
        assert!((est.delta_e_kt.value - de).abs() < 4.0 * est.delta_e_kt.se.unwrap());
        assert!(est.delta_e_kt.se.unwrap() < 0.05 * de);
        assert!(
            wrap_period(est.phase_max.value - phi0, period).abs() < 4.0 * est.phase_max.se.unwrap()
        );
        let min_truth = phi0 + 0.5 * period;
        assert!(
            wrap_period(est.phase_min.value - min_truth, period).abs()
                < 4.0 * est.phase_min.se.unwrap()
        );
        // The bins in increasing order of their centres, all in [−π/P, π/P), as the
        // extremes.
        assert!(est.bin_centres.windows(2).all(|w| w[0] < w[1]));
        let half = -0.5 * period..0.5 * period;
        assert!(
            est.bin_centres.iter().all(|u| half.contains(u)),
            "{:?}",
            est.bin_centres
        );
        assert!(half.contains(&est.phase_min.value) && half.contains(&est.phase_max.value));
        // The profile itself follows the cosine within the counting noise of each bin.
        for ((u, vk), c) in est.bin_centres.iter().zip(&est.v_kt).zip(&est.counts) {
            let truth = v(*u, de, phi0) + 0.5 * de;
            // The bin average of p, not of V: the offset is O(h²), far below the noise.
            let shift = est.v_kt.iter().copied().fold(f64::INFINITY, f64::min);
            assert!((vk - shift - truth).abs() < 5.0 / (*c as f64).sqrt() + 0.05);
        }
        // In energy units at kT = 3 everything scales.
        let est3 = barrier_from_series(&[phis], BarrierOptions::new(P, 3.0)).unwrap();
        assert!((est3.delta_e.value - 3.0 * est.delta_e_kt.value).abs() < 1e-12);
        // Transition states: within ±0.05 rad of the maximum, any branch.
        assert!(est.is_transition(phi0 + 3.0 * period + 0.04, TRANSITION_HALF_WIDTH));
        assert!(!est.is_transition(phi0 + 0.5 * period, TRANSITION_HALF_WIDTH));
        let idx = est.transition_indices(&[phi0, phi0 + 0.2, phi0 - period], 0.05);
        assert_eq!(idx, vec![0, 2]);
    }

    #[test]
    fn correlated_walk_block_error_is_not_an_underestimate() {
        // Small steps make the walk slow: a barrier crossing takes ~10⁴ steps.
        let (de, chains, n) = (3.0, 16, 1_000_000);
        let period = TAU / P as f64;
        let phi0 = -0.3 * period;
        let run = |block_len: usize| {
            let mut ests = Vec::new();
            let mut ses = Vec::new();
            for c in 0..chains {
                let x = metropolis(n, de, phi0, 0.02 * period, 500 + c);
                let opts = BarrierOptions {
                    block_len,
                    bootstrap: 100,
                    ..BarrierOptions::new(P, 1.0)
                };
                let e = barrier_from_series(&[x], opts).unwrap();
                ests.push(e.delta_e_kt.value);
                ses.push(e.delta_e_kt.se.unwrap());
            }
            let mean = ests.iter().sum::<f64>() / chains as f64;
            let sd =
                (ests.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (chains - 1) as f64).sqrt();
            let rms_se = (ses.iter().map(|s| s * s).sum::<f64>() / chains as f64).sqrt();
            (ests[0], ses[0], mean, sd, rms_se)
        };
        let (e0, se0, mean, sd, rms_se) = run(20_000);
        eprintln!(
            "Metropolis barrier: ΔE truth {de}, chain 0 {e0:.4} ± {se0:.4}, mean of chains {mean:.4}, scatter {sd:.4}, rms block SE {rms_se:.4}"
        );
        assert!((e0 - de).abs() < 4.0 * se0);
        assert!((mean - de).abs() < 4.0 * sd / (chains as f64).sqrt());
        assert!(
            sd / rms_se < 1.5,
            "block SE underestimates: {sd} vs {rms_se}"
        );
        // The check has teeth: blocks far shorter than the correlation time fail it.
        let (_, _, _, sd1, rms_se1) = run(100);
        eprintln!("  with block_len 100: scatter {sd1:.4}, rms SE {rms_se1:.4}");
        assert!(sd1 / rms_se1 > 1.5);
    }

    /// V/kT = −a cos(Pφ) + b cos(φ − 0.3) over the turn, P = 5: five wells of different
    /// depths when b ≠ 0.
    const PT: usize = 5;

    fn v_turn(phi: f64, a: f64, b: f64) -> f64 {
        -a * (PT as f64 * phi).cos() + b * (phi - 0.3).cos()
    }

    /// `n` independent samples of exp(−v_turn) (rejection sampling), on random branches.
    fn iid_turn(n: usize, a: f64, b: f64, seed: u64) -> Vec<f64> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let floor = -a - b.abs();
        let mut out = Vec::with_capacity(n);
        while out.len() < n {
            let u: f64 = rng.gen::<f64>() * TAU;
            if rng.gen::<f64>() < (-(v_turn(u, a, b) - floor)).exp() {
                out.push(u + TAU * rng.gen_range(-5..5) as f64);
            }
        }
        out
    }

    #[test]
    fn wells_of_different_depths_are_recovered_over_the_turn() {
        let (a, b, kt) = (2.0, 0.5, 2.0);
        let phis = iid_turn(600_000, a, b, 21);
        let opts = BarrierOptions {
            turn: true,
            ..BarrierOptions::new(PT, kt)
        };
        let est = barrier_from_series(std::slice::from_ref(&phis), opts).unwrap();
        let (wells, saddles) = exact_turn_extremes(|x| v_turn(x, a, b), PT, 200_000);
        let h = TAU / (PT * 50) as f64;
        eprintln!("histogram over the turn: wells");
        assert_extremes_match(&est.wells, &wells, kt, h);
        eprintln!("saddles");
        assert_extremes_match(&est.saddles, &saddles, kt, h);
        // The profile over the turn: all P·B bins, absolute φ, increasing.
        assert_eq!(est.bin_centres.len(), PT * 50);
        assert!((est.bin_centres[0] - 0.5 * h).abs() < 1e-15);
        assert!(est.bin_centres.windows(2).all(|w| w[0] < w[1]));
        // ΔE is the turn's highest saddle above its lowest well.
        let top = est.saddles.iter().map(|s| s.v.value).fold(0.0, f64::max);
        assert!((est.delta_e.value - top).abs() < 1e-9 * top);
        // The wells differ by far more than their errors: the check has teeth.
        let (w0, w2) = (est.wells[0].v, est.wells[2].v);
        assert!(
            w0.value - w2.value > 10.0 * (w0.se.unwrap().powi(2) + w2.se.unwrap().powi(2)).sqrt()
        );
        // Without `turn` the estimate is the folded one, with no wells.
        let folded = barrier_from_series(&[phis], BarrierOptions::new(PT, kt)).unwrap();
        assert!(folded.wells.is_empty() && folded.saddles.is_empty());
        assert_eq!(folded.bin_centres.len(), 50);
        let json = serde_json::to_string(&folded).unwrap();
        assert!(!json.contains("wells") && !json.contains("saddles"));
        assert!(serde_json::to_string(&est)
            .unwrap()
            .contains("\"wells\":[{\"phase\":{\"value\""));
    }

    #[test]
    fn symmetric_wells_are_equal_within_their_errors() {
        let phis = iid_turn(400_000, 2.0, 0.0, 22);
        let opts = BarrierOptions {
            turn: true,
            ..BarrierOptions::new(PT, 1.0)
        };
        let est = barrier_from_series(&[phis], opts).unwrap();
        let period = TAU / PT as f64;
        for (m, w) in est.wells.iter().enumerate() {
            let sd =
                |a: &Well, b: &Well| (a.v.se.unwrap().powi(2) + b.v.se.unwrap().powi(2)).sqrt();
            for other in &est.wells {
                assert!(
                    (w.v.value - other.v.value).abs() < 4.0 * sd(w, other),
                    "{:?}",
                    est.wells
                );
            }
            let s = &est.saddles[m];
            assert!(
                wrap_period(w.phase.value - m as f64 * period, TAU).abs()
                    < 4.0 * w.phase.se.unwrap()
            );
            let sp = wrap_period(s.phase.value - (m as f64 + 0.5) * period, TAU);
            assert!(
                sp.abs() < 4.0 * s.phase.se.unwrap(),
                "saddle {m} at {}",
                s.phase.value
            );
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(BarrierAccumulator::new(BarrierOptions::new(4, 1.0)).is_err());
        assert!(BarrierAccumulator::new(BarrierOptions::new(13, 0.0)).is_err());
        let mut acc = BarrierAccumulator::new(BarrierOptions::new(13, 1.0)).unwrap();
        assert!(acc.push(f64::NAN).is_err());
        // All samples in one place: empty bins.
        acc.push_series(&[0.01; 3000]).unwrap();
        assert!(matches!(
            acc.estimate(),
            Err(ObservablesError::EmptyBin { .. })
        ));
        assert!(solve3([[0.0; 3]; 3], [1.0; 3]).is_none());
    }
}
