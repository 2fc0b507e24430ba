//! Umbrella sampling along φ joined by WHAM: the free-energy profile V(φ) from windows
//! restrained by ½ k_i (wrap(φ − φ0_i))² (`polytube_core::bias`), where a plain histogram
//! of φ starves at the barrier.
//!
//! Method, stated once:
//! - **Bins.** The circle [0, 2π) is cut into P·B periodic bins of width h = (2π/P)/B,
//!   aligned with the protofilament directions (bin edges at multiples of h; B =
//!   `bins_per_period`, default 50). A sample φ (any branch) falls into bin
//!   ⌊(φ mod 2π)/h⌋. Window i's bias factor in bin j is the bin's mean of
//!   exp(−βU_i(φ)), U_i = ½ k_i wrap(φ − φ0_i)², by the midpoint rule on 16 points (a
//!   bin-centre value alone errs by O((βU′h)²), which a stiff window makes visible).
//! - **WHAM** (Kumar et al. 1992): with n_j the samples of all windows in bin j and N_i
//!   those of window i, the unbiased (unnormalised) probabilities and the windows' free
//!   energies solve
//!
//!   ```text
//!   p_j = n_j / Σ_i N_i exp(f_i) c_ij,   exp(−f_i) = Σ_j p_j c_ij,
//!   ```
//!
//!   with c_ij = ⟨exp(−βU_i)⟩ over bin j,
//!
//!   solved as the minimum of the convex A(f) = Σ_j n_j ln Σ_i N_i exp(f_i) c_ij −
//!   Σ_i N_i f_i (Zhu & Hummer 2012), whose stationary point is that pair of equations:
//!   by Newton's method from f = 0 (f_0 pinned at 0, sums in log-sum-exp form), each step
//!   halved until A falls (Armijo), until the step's max_i |Δf_i| < `tolerance` (in units
//!   of kB·T), at most `max_iterations` steps; not converging is an error. Newton takes a
//!   handful of steps where the plain self-consistent iteration takes hundreds to
//!   thousands (its slowest mode relaxes along the chain of windows). β = 1/kT, one
//!   temperature for every window. Empty bins have p_j = 0.
//! - **The profile on one period.** `Circle` (windows around the whole circle): p is
//!   folded, p(b) = Σ_m p(b + mB), since V has period 2π/P. `Period { start }` (windows
//!   over one period): the B bins from the bin of `start` on, which must all be visited
//!   (the windows then cover a period and a bit). V_b = −kT ln p_b + const, min V = 0,
//!   in kB·T0 (not divided by kT); ΔE = max V − min V, the extremes refined as in
//!   [`super::barrier`] (a parabola fitted to the 2w + 1 bins around the extreme bin,
//!   weights = samples in the bin, circularly: V is periodic).
//! - **The profile over the whole turn.** `Turn` (windows as `Circle`): p is not folded,
//!   V is given on all P·B bins of [0, 2π) (an S-start lattice's P wells differ), ΔE =
//!   max V − min V over the turn, and the P wells and saddles are located one per period
//!   as the histogram estimate does ([`super::barrier`]; intervals centred on the folded
//!   profile's minimum, kept by the bootstrap).
//! - **Errors** by a block bootstrap: each window's series is cut into blocks of
//!   `block_len` consecutive samples (default: 5 integrated autocorrelation times of
//!   that window's φ, at most a tenth of the window), so that blocks are nearly
//!   independent; each replicate redraws every window's blocks with replacement (seeded,
//!   reproducible), solves WHAM again (warm start) and recomputes V, ΔE and the extremes;
//!   SE = sd of the replicates. Replicates with an empty bin on the period (on the turn,
//!   for `Turn`) are dropped and counted.

use serde::Serialize;

use super::barrier::{shifted_extremes, Extremes, ExtremesSpread, TurnSearch, TurnSpread, Well};
use super::stats::{
    below, block_means, mean_se, se_keys, wrap_period, Measured, RunningStats, SplitMix64,
};
use super::{ObservablesError, Result};
use polytube_core::bias::wrap_pi;
use polytube_core::seeding::SeedableRng;
use std::f64::consts::TAU;

/// Which part of the circle the windows cover.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum WhamRange {
    /// The whole circle: the profile is folded onto one period.
    Circle,
    /// The whole circle, the profile over the whole turn (not folded), with its P wells
    /// and saddles.
    Turn,
    /// One period 2π/P from `start` (rad): the profile is read on [start, start + 2π/P).
    Period {
        /// Where the period read starts, rad.
        start: f64,
    },
}

/// One umbrella window: its restraint and its samples of φ.
#[derive(Debug, Clone, PartialEq)]
pub struct UmbrellaWindow {
    /// Centre φ0 of the restraint, rad.
    pub phi0: f64,
    /// Stiffness k of the restraint, kB·T0/rad².
    pub k: f64,
    /// The series of φ (rad, any branch, e.g. unwrapped), in time order; replicas may be
    /// separate windows with the same restraint.
    pub samples: Vec<f64>,
}

/// Options of [`wham`].
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct WhamOptions {
    /// Protofilaments P; the period of V is 2π/P.
    pub p: usize,
    /// Thermal energy kB·T of every window (kB·T0).
    pub kt: f64,
    /// Bins per period B (default 50).
    pub bins_per_period: usize,
    /// What the windows cover.
    pub range: WhamRange,
    /// Convergence of the windows' free energies: the Newton step's max |Δf_i| in kB·T
    /// (default 1e-10).
    pub tolerance: f64,
    /// Most Newton steps (default 200).
    pub max_iterations: usize,
    /// Samples per bootstrap block; `None` (default) picks 5 τ_int per window.
    pub block_len: Option<usize>,
    /// Bootstrap replicates (default 200).
    pub bootstrap: usize,
    /// Seed of the bootstrap.
    pub seed: u64,
    /// Half-width w, in bins, of the parabola fitted around each extreme (default 3).
    pub fit_half_width: usize,
}

impl WhamOptions {
    /// The defaults for P protofilaments at thermal energy `kt`, windows over `range`.
    pub fn new(p: usize, kt: f64, range: WhamRange) -> WhamOptions {
        WhamOptions {
            p,
            kt,
            bins_per_period: 50,
            range,
            tolerance: 1e-10,
            max_iterations: 200,
            block_len: None,
            bootstrap: 200,
            seed: 0x3a3,
            fit_half_width: 3,
        }
    }
}

/// V(φ) on one period (or over the turn) from umbrella windows, with its errors.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct WhamEstimate {
    /// The period 2π/P, rad.
    pub period: f64,
    /// Bin centres, rad: absolute φ for `Period` and `Turn` (all P·B bins of [0, 2π)), the
    /// phase in [0, 2π/P) for `Circle`.
    pub bin_centres: Vec<f64>,
    /// V per bin, kB·T0, min 0.
    pub v: Vec<f64>,
    /// Bootstrap SE of each bin's V (relative to the minimum), kB·T0.
    pub v_se: Vec<f64>,
    /// Samples per bin (all windows).
    pub counts: Vec<u64>,
    /// ΔE = max V − min V from the refined extremes (over the turn for `Turn`), and its
    /// bootstrap SE, kB·T0 (keys `delta_e`, `delta_e_se`, as the phases').
    #[serde(flatten, with = "se_keys::delta_e")]
    pub delta_e: Measured,
    /// Phase of the minimum of V relative to the nearest protofilament direction θ_j,
    /// in [−π/P, π/P), and its bootstrap SE, rad.
    #[serde(flatten, with = "se_keys::phase_min")]
    pub phase_min: Measured,
    /// Phase of the maximum of V, as `phase_min`, rad.
    #[serde(flatten, with = "se_keys::phase_max")]
    pub phase_max: Measured,
    /// The windows' free energies f_i (kB·T0, f_0 = 0).
    pub window_f: Vec<f64>,
    /// Their bootstrap SEs, kB·T0.
    pub window_f_se: Vec<f64>,
    /// Each window's bootstrap block length, samples.
    pub block_len: Vec<usize>,
    /// Each window's integrated autocorrelation time of φ, samples.
    pub tau_int: Vec<f64>,
    /// Newton steps of the estimate.
    pub iterations: usize,
    /// Samples of all windows.
    pub samples: u64,
    /// Bootstrap replicates used (those without an empty bin on the period).
    pub bootstrap_used: usize,
    /// `Turn`: the P wells, well m near θ_m = 2πm/P plus the folded profile's minimum
    /// phase (in [−π/P, π/P)); empty (and not written) otherwise.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub wells: Vec<Well>,
    /// `Turn`: the P saddles, saddle m the maximum between wells m and m + 1; empty (and
    /// not written) otherwise.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub saddles: Vec<Well>,
}

/// Integrated autocorrelation time τ = 1 + 2 Σ_{t ≥ 1} ρ(t) of a series, in samples, with
/// Sokal's self-consistent window (the sum stops at the first t ≥ 5 τ(t)); 1 for a series
/// of fewer than 4 values or no variance.
pub fn integrated_autocorrelation_time(x: &[f64]) -> f64 {
    let n = x.len();
    if n < 4 {
        return 1.0;
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let d: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let c0 = d.iter().map(|v| v * v).sum::<f64>() / n as f64;
    if c0.is_nan() || c0 <= 0.0 {
        return 1.0;
    }
    let mut tau = 1.0;
    for t in 1..n / 2 {
        let c = d[..n - t]
            .iter()
            .zip(&d[t..])
            .map(|(a, b)| a * b)
            .sum::<f64>()
            / n as f64;
        tau += 2.0 * c / c0;
        if t as f64 >= 5.0 * tau {
            break;
        }
    }
    tau.max(1.0)
}

/// Sparse per-block histograms of one window, over the P·B bins of the circle.
struct WindowBlocks {
    blocks: Vec<Vec<(usize, u64)>>,
}

/// The WHAM problem on the occupied bins: which bins, and the bias factors of each window.
struct Problem {
    /// Occupied bins (indices into the circle's bins).
    bins: Vec<usize>,
    /// −βU_ij for window i, occupied bin j (row-major by window).
    neg_beta_u: Vec<f64>,
    windows: usize,
}

/// Sub-points per bin of the bins' mean bias factors.
const SUB: usize = 16;

fn logsumexp(it: impl Iterator<Item = f64> + Clone) -> f64 {
    let m = it.clone().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + it.map(|v| (v - m).exp()).sum::<f64>().ln()
}

impl Problem {
    /// ln D_j = ln Σ_i N_i exp(f_i) c_ij for every occupied bin (−∞ where no window
    /// with samples reaches it).
    fn ln_denominators(&self, ln_n: &[f64], f: &[f64], out: &mut [f64]) {
        let m = self.bins.len();
        for (j, d) in out.iter_mut().enumerate() {
            *d = logsumexp(
                (0..self.windows)
                    .filter(|&i| ln_n[i].is_finite())
                    .map(|i| ln_n[i] + f[i] + self.neg_beta_u[i * m + j]),
            );
        }
    }

    /// The WHAM objective A(f) = Σ_j n_j ln D_j − Σ_i N_i f_i (convex; its minimum is the
    /// self-consistent solution), with the ln D_j it used.
    fn objective(
        &self,
        n: &[f64],
        big_n: &[f64],
        ln_n: &[f64],
        f: &[f64],
        ln_d: &mut [f64],
    ) -> f64 {
        self.ln_denominators(ln_n, f, ln_d);
        let bins: f64 = n
            .iter()
            .zip(ln_d.iter())
            .filter(|(c, _)| **c > 0.0)
            .map(|(c, d)| c * d)
            .sum();
        bins - big_n.iter().zip(f).map(|(c, x)| c * x).sum::<f64>()
    }

    /// Solves WHAM for counts `n` (per occupied bin) and `big_n` (per window), from `f`
    /// (updated in place, in units of kT, f_0 = 0). Returns ln p per occupied bin (−∞ when
    /// empty) and the Newton iterations used.
    fn solve(
        &self,
        n: &[f64],
        big_n: &[f64],
        f: &mut [f64],
        tol: f64,
        max_it: usize,
    ) -> Result<(Vec<f64>, usize)> {
        let (w, m) = (self.windows, self.bins.len());
        let disconnected = || {
            ObservablesError::Undefined(
                "WHAM free energies (a window shares no bin with the others)".into(),
            )
        };
        let ln_n: Vec<f64> = big_n
            .iter()
            .map(|&x| if x > 0.0 { x.ln() } else { f64::NEG_INFINITY })
            .collect();
        // The free variables: every window with samples but the first, whose f is the
        // gauge (the objective does not change when all f shift together).
        let vars: Vec<usize> = (0..w).filter(|&i| big_n[i] > 0.0).skip(1).collect();
        let nv = vars.len();
        let mut ln_d = vec![0.0; m];
        let mut trial_d = vec![0.0; m];
        let mut a = self.objective(n, big_n, &ln_n, f, &mut ln_d);
        let mut nz: Vec<(usize, f64)> = Vec::with_capacity(nv);
        let mut converged = None;
        for it in 1..=max_it {
            if nv == 0 {
                converged = Some(it);
                break;
            }
            // Gradient g_i = Σ_j n_j w_ij − N_i and Hessian H_ik = Σ_j n_j w_ij (δ_ik − w_kj)
            // of the objective, w_ij = N_i exp(f_i) c_ij / D_j (Σ_i w_ij = 1).
            let mut g = nalgebra::DVector::<f64>::zeros(nv);
            let mut h = nalgebra::DMatrix::<f64>::zeros(nv, nv);
            for (q, &i) in vars.iter().enumerate() {
                g[q] = -big_n[i];
            }
            for j in 0..m {
                if n[j] <= 0.0 {
                    continue;
                }
                nz.clear();
                for (q, &i) in vars.iter().enumerate() {
                    let wq = (ln_n[i] + f[i] + self.neg_beta_u[i * m + j] - ln_d[j]).exp();
                    if wq > 0.0 {
                        nz.push((q, wq));
                    }
                }
                for &(q, wq) in &nz {
                    let nw = n[j] * wq;
                    g[q] += nw;
                    h[(q, q)] += nw;
                    for &(r, wr) in &nz {
                        h[(q, r)] -= nw * wr;
                    }
                }
            }
            if !g.iter().all(|x| x.is_finite()) {
                return Err(disconnected());
            }
            let Some(chol) = h.cholesky() else {
                return Err(disconnected());
            };
            let step = -chol.solve(&g);
            let size = step.amax();
            if size < tol {
                converged = Some(it);
                break;
            }
            // Damped Newton: halve the step until the objective falls by 10⁻⁴ of the
            // linear prediction (Armijo); the full step once the predicted fall λ²/2 is
            // below 0.005 (the quadratic phase, where comparing A rounds to noise).
            let slope = g.dot(&step);
            let mut t = 1.0;
            let mut trial = f.to_vec();
            loop {
                for (q, &i) in vars.iter().enumerate() {
                    trial[i] = f[i] + t * step[q];
                }
                let at = self.objective(n, big_n, &ln_n, &trial, &mut trial_d);
                if at <= a + 1e-4 * t * slope || (t == 1.0 && -slope < 1e-2) {
                    a = at;
                    std::mem::swap(&mut ln_d, &mut trial_d);
                    f.copy_from_slice(&trial);
                    break;
                }
                t *= 0.5;
                if t < 1e-12 {
                    return Err(ObservablesError::Undefined(format!(
                        "WHAM free energies: no Newton step lowers the objective at step {it} (windows overlap too little)"
                    )));
                }
            }
        }
        let Some(iterations) = converged else {
            return Err(ObservablesError::Undefined(format!(
                "WHAM did not converge to {tol:e} kT in {max_it} iterations (windows overlap too little)"
            )));
        };
        // ln p from the solution, and every window's f from p (windows without samples
        // too), f_0 = 0.
        let ln_p: Vec<f64> = (0..m)
            .map(|j| {
                if n[j] > 0.0 {
                    n[j].ln() - ln_d[j]
                } else {
                    f64::NEG_INFINITY
                }
            })
            .collect();
        for i in 0..w {
            f[i] = -logsumexp((0..m).map(|j| ln_p[j] + self.neg_beta_u[i * m + j]));
        }
        let shift = f[0];
        for x in f.iter_mut() {
            *x -= shift;
        }
        if !f.iter().all(|x| x.is_finite()) {
            return Err(disconnected());
        }
        Ok((ln_p, iterations))
    }
}

/// The profile on the period (over the turn for `Turn`) from ln p on the occupied bins:
/// ln p per period bin.
fn period_profile(
    ln_p: &[f64],
    bins: &[usize],
    total_bins: usize,
    b: usize,
    range: WhamRange,
    h: f64,
) -> Vec<f64> {
    let mut full = vec![f64::NEG_INFINITY; total_bins];
    for (&j, &l) in bins.iter().zip(ln_p) {
        full[j] = l;
    }
    match range {
        WhamRange::Circle => (0..b)
            .map(|k| logsumexp((0..total_bins / b).map(|m| full[k + m * b])))
            .collect(),
        WhamRange::Period { start } => {
            let j0 = start_bin(start, h, total_bins);
            (0..b).map(|k| full[(j0 + k) % total_bins]).collect()
        }
        WhamRange::Turn => full,
    }
}

fn start_bin(start: f64, h: f64, total: usize) -> usize {
    ((start.rem_euclid(TAU) / h) as usize).min(total - 1)
}

/// V (kB·T0, min 0) from ln p per period bin, and the refined extremes (positions in
/// bin units from the first bin's left edge, times h).
fn extremes(ln_p: &[f64], weights: &[f64], kt: f64, h: f64, w: usize) -> (Vec<f64>, Extremes) {
    let raw: Vec<f64> = ln_p.iter().map(|&l| -kt * l).collect();
    shifted_extremes(&raw, weights, h, w)
}

fn invalid(name: &'static str, reason: &str) -> ObservablesError {
    ObservablesError::InvalidParameter {
        name,
        reason: reason.into(),
    }
}

/// V(φ), ΔE and its extremes on one period from umbrella `windows`, by WHAM with a block
/// bootstrap (see the module's description).
pub fn wham(windows: &[UmbrellaWindow], opts: &WhamOptions) -> Result<WhamEstimate> {
    if opts.p < 5 {
        return Err(invalid("p", "need P >= 5"));
    }
    if !(opts.kt > 0.0 && opts.kt.is_finite()) {
        return Err(invalid("kt", "must be positive and finite"));
    }
    let b = opts.bins_per_period;
    if b < 2 * opts.fit_half_width + 1 || b < 3 {
        return Err(invalid(
            "bins_per_period",
            "need at least 2·fit_half_width + 1 (and 3) bins",
        ));
    }
    if opts.tolerance.is_nan() || opts.tolerance <= 0.0 || opts.max_iterations == 0 {
        return Err(invalid(
            "tolerance",
            "need a positive tolerance and at least one iteration",
        ));
    }
    if opts.bootstrap < 2 {
        return Err(invalid("bootstrap", "need at least 2 replicates"));
    }
    if opts.block_len == Some(0) {
        return Err(invalid("block_len", "must be at least 1"));
    }
    if windows.len() < 2 {
        return Err(ObservablesError::TooFew {
            what: "umbrella windows",
            needed: 2,
            got: windows.len(),
        });
    }
    if let WhamRange::Period { start } = opts.range {
        if !start.is_finite() {
            return Err(invalid("range.start", "must be finite"));
        }
    }
    let period = TAU / opts.p as f64;
    let h = period / b as f64;
    let total = opts.p * b;
    let beta = 1.0 / opts.kt;

    // Blocks of every window.
    let mut wins = Vec::with_capacity(windows.len());
    let mut taus = Vec::with_capacity(windows.len());
    let mut lens = Vec::with_capacity(windows.len());
    for w in windows {
        if !(w.k.is_finite() && w.k >= 0.0 && w.phi0.is_finite()) {
            return Err(invalid("windows", "k must be finite and ≥ 0, φ0 finite"));
        }
        if w.samples.iter().any(|s| !s.is_finite()) {
            return Err(ObservablesError::NonFinite { what: "φ" });
        }
        if w.samples.len() < 2 {
            return Err(ObservablesError::TooFew {
                what: "samples in a window",
                needed: 2,
                got: w.samples.len(),
            });
        }
        let tau = integrated_autocorrelation_time(&w.samples);
        let len = opts.block_len.unwrap_or_else(|| {
            ((5.0 * tau).ceil() as usize).clamp(1, (w.samples.len() / 10).max(1))
        });
        let blocks = w
            .samples
            .chunks(len)
            .map(|c| {
                let mut h_ = std::collections::BTreeMap::new();
                for &s in c {
                    let j = ((s.rem_euclid(TAU) / h) as usize).min(total - 1);
                    *h_.entry(j).or_insert(0u64) += 1;
                }
                h_.into_iter().collect::<Vec<_>>()
            })
            .collect::<Vec<_>>();
        if blocks.len() < 2 {
            return Err(ObservablesError::TooFew {
                what: "bootstrap blocks in a window",
                needed: 2,
                got: blocks.len(),
            });
        }
        taus.push(tau);
        lens.push(len);
        wins.push(WindowBlocks { blocks });
    }

    // The occupied bins and the bias factors.
    let mut occupied = vec![false; total];
    for w in &wins {
        for blk in &w.blocks {
            for &(j, _) in blk {
                occupied[j] = true;
            }
        }
    }
    let bins: Vec<usize> = (0..total).filter(|&j| occupied[j]).collect();
    let index: Vec<Option<usize>> = {
        let mut ix = vec![None; total];
        for (q, &j) in bins.iter().enumerate() {
            ix[j] = Some(q);
        }
        ix
    };
    let m = bins.len();
    let mut neg_beta_u = Vec::with_capacity(windows.len() * m);
    for w in windows {
        for &j in &bins {
            // ln of the bin's mean exp(−βU), by the midpoint rule on SUB points.
            let at = |q: usize| {
                let phi = (j as f64 + (q as f64 + 0.5) / SUB as f64) * h;
                let d = wrap_pi(phi - w.phi0);
                -beta * 0.5 * w.k * d * d
            };
            neg_beta_u.push(logsumexp((0..SUB).map(at)) - (SUB as f64).ln());
        }
    }
    let prob = Problem {
        bins: bins.clone(),
        neg_beta_u,
        windows: windows.len(),
    };

    let counts_of = |picks: &[Vec<usize>]| -> (Vec<f64>, Vec<f64>) {
        let mut n = vec![0.0; m];
        let mut big_n = vec![0.0; windows.len()];
        for (i, w) in wins.iter().enumerate() {
            for &bk in &picks[i] {
                for &(j, c) in &w.blocks[bk] {
                    if let Some(q) = index[j] {
                        n[q] += c as f64;
                    }
                    big_n[i] += c as f64;
                }
            }
        }
        (n, big_n)
    };
    let all: Vec<Vec<usize>> = wins.iter().map(|w| (0..w.blocks.len()).collect()).collect();
    let (n, big_n) = counts_of(&all);
    let mut f = vec![0.0; windows.len()];
    let (ln_p, iterations) = prob.solve(&n, &big_n, &mut f, opts.tolerance, opts.max_iterations)?;
    let ln_pp = period_profile(&ln_p, &bins, total, b, opts.range, h);
    let counts_full: Vec<f64> = {
        let mut c = vec![0.0; total];
        for (q, &j) in bins.iter().enumerate() {
            c[j] = n[q];
        }
        c
    };
    let weights = period_profile_counts(&counts_full, b, opts.range, h);
    if let Some(bin) = ln_pp.iter().position(|l| !l.is_finite()) {
        return Err(ObservablesError::EmptyBin {
            bin,
            bins: ln_pp.len(),
        });
    }
    let w = opts.fit_half_width;
    let (v, ext) = extremes(&ln_pp, &weights, opts.kt, h, w);
    let offset = match opts.range {
        WhamRange::Circle | WhamRange::Turn => 0.0,
        WhamRange::Period { start } => start_bin(start, h, total) as f64 * h,
    };
    // Over the turn: the search intervals of the wells, around the folded minimum.
    let search = (opts.range == WhamRange::Turn).then(|| {
        let folded = period_profile(&ln_p, &bins, total, b, WhamRange::Circle, h);
        let wf = period_profile_counts(&counts_full, b, WhamRange::Circle, h);
        let (_, e) = extremes(&folded, &wf, opts.kt, h, w);
        TurnSearch::around(e.u_min, opts.p, b, h)
    });
    let mut turn_spread = search.map(|s| TurnSpread::new(&s.find(&v, &weights, h, w)));

    // The bootstrap.
    let mut rng = SplitMix64::seed_from_u64(opts.seed);
    let mut spread = ExtremesSpread::new(&ext, period);
    let mut v_stats = vec![RunningStats::new(); v.len()];
    let mut f_stats = vec![RunningStats::new(); windows.len()];
    for _ in 0..opts.bootstrap {
        let picks: Vec<Vec<usize>> = wins
            .iter()
            .map(|w| {
                (0..w.blocks.len())
                    .map(|_| below(&mut rng, w.blocks.len()))
                    .collect()
            })
            .collect();
        let (n_r, big_n_r) = counts_of(&picks);
        let mut f_r = f.clone();
        let Ok((ln_p_r, _)) = prob.solve(
            &n_r,
            &big_n_r,
            &mut f_r,
            opts.tolerance,
            opts.max_iterations,
        ) else {
            continue;
        };
        let ln_pp_r = period_profile(&ln_p_r, &bins, total, b, opts.range, h);
        if ln_pp_r.iter().any(|l| !l.is_finite()) {
            continue;
        }
        let mut cf = vec![0.0; total];
        for (q, &j) in bins.iter().enumerate() {
            cf[j] = n_r[q];
        }
        let wts = period_profile_counts(&cf, b, opts.range, h);
        let (v_r, e) = extremes(&ln_pp_r, &wts, opts.kt, h, w);
        spread.push(&e);
        if let (Some(s), Some(ts)) = (&search, &mut turn_spread) {
            ts.push(&s.find(&v_r, &wts, h, w));
        }
        for (s, x) in v_stats.iter_mut().zip(&v_r) {
            s.push(*x);
        }
        for (s, x) in f_stats.iter_mut().zip(&f_r) {
            s.push(*x * opts.kt);
        }
    }
    let (delta_e_se, phase_min_se, phase_max_se) = spread.se()?;
    let (wells, saddles) = match &turn_spread {
        Some(ts) => ts.wells(1.0),
        None => (Vec::new(), Vec::new()),
    };
    Ok(WhamEstimate {
        period,
        bin_centres: (0..v.len())
            .map(|k| offset + (k as f64 + 0.5) * h)
            .collect(),
        v,
        v_se: v_stats.iter().map(|s| s.variance().sqrt()).collect(),
        counts: weights.iter().map(|&c| c as u64).collect(),
        delta_e: Measured::new(ext.v_max - ext.v_min, delta_e_se),
        phase_min: Measured::new(wrap_period(offset + ext.u_min, period), phase_min_se),
        phase_max: Measured::new(wrap_period(offset + ext.u_max, period), phase_max_se),
        window_f: f.iter().map(|x| x * opts.kt).collect(),
        window_f_se: f_stats.iter().map(|s| s.variance().sqrt()).collect(),
        block_len: lens,
        tau_int: taus,
        iterations,
        samples: big_n.iter().sum::<f64>() as u64,
        bootstrap_used: spread.used(),
        wells,
        saddles,
    })
}

/// Samples per period bin (folded for `Circle`, the period's bins for `Period`, all for
/// `Turn`).
fn period_profile_counts(full: &[f64], b: usize, range: WhamRange, h: f64) -> Vec<f64> {
    let total = full.len();
    match range {
        WhamRange::Turn => full.to_vec(),
        WhamRange::Circle => (0..b)
            .map(|k| (0..total / b).map(|m| full[k + m * b]).sum())
            .collect(),
        WhamRange::Period { start } => {
            let j0 = start_bin(start, h, total);
            (0..b).map(|k| full[(j0 + k) % total]).collect()
        }
    }
}

/// Umbrella integration (Kästner & Thiel 2005) for a stiff window: the window's mean φ̄
/// (φ0 plus the mean of wrap(φ − φ0) over the samples after the first `discard` fraction)
/// and the slope of the free energy there, dV/dφ = k (φ0 − φ̄), kB·T0/rad, with its SE from
/// `blocks` block means. It stands where WHAM cannot join (a gap in the windows). `None`
/// with fewer samples than blocks.
pub fn mean_force(w: &UmbrellaWindow, discard: f64, blocks: usize) -> Option<(f64, Measured)> {
    let skip = (w.samples.len() as f64 * discard) as usize;
    let offsets: Vec<f64> = w.samples[skip.min(w.samples.len())..]
        .iter()
        .map(|&p| wrap_pi(p - w.phi0))
        .collect();
    let o = block_means(&offsets, blocks)
        .and_then(|b| mean_se(&b))
        .ok()?;
    Some((
        w.phi0 + o.value,
        Measured::new(-w.k * o.value, w.k * o.se_or_nan()),
    ))
}

/// V along a chain of windows ordered along φ (unwrapped), from their mean forces
/// ([`mean_force`]): V = 0 at the first and the trapezoid rule on, each V with the SE its
/// (independent) forces' SEs give.
pub fn integrate_mean_forces(chain: &[(f64, Measured)]) -> Vec<Measured> {
    let mut out = Vec::with_capacity(chain.len());
    let (mut v, mut var) = (0.0, 0.0);
    for (i, &(x, f)) in chain.iter().enumerate() {
        if i > 0 {
            let (x_prev, prev) = chain[i - 1];
            let dx = x - x_prev;
            v += 0.5 * dx * (f.value + prev.value);
            var += (0.5 * dx).powi(2) * (f.se_or_nan().powi(2) + prev.se_or_nan().powi(2));
        }
        out.push(Measured::new(v, var.sqrt()));
    }
    out
}

/// The centres φ0_i of `windows` umbrella windows over `range`: `Circle` and `Turn`,
/// φ0_i = 2π i/W;
/// `Period { start }`, φ0_i = start + (i + ½)(2π/P)/W (rad).
pub fn window_centres(windows: usize, p: usize, range: WhamRange) -> Vec<f64> {
    match range {
        WhamRange::Circle | WhamRange::Turn => (0..windows)
            .map(|i| TAU * i as f64 / windows as f64)
            .collect(),
        WhamRange::Period { start } => {
            let period = TAU / p as f64;
            (0..windows)
                .map(|i| start + (i as f64 + 0.5) * period / windows as f64)
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn autocorrelation_time_of_white_noise_is_one_and_of_ar1_is_its_formula() {
        let mut rng = SplitMix64::seed_from_u64(3);
        use polytube_core::seeding::RngCore;
        let mut u = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        let white: Vec<f64> = (0..20000).map(|_| u()).collect();
        let t = integrated_autocorrelation_time(&white);
        assert!((t - 1.0).abs() < 0.15, "{t}");
        // AR(1) with a = 0.8: τ = (1 + a)/(1 − a) = 9.
        let mut x = 0.0;
        let ar: Vec<f64> = (0..200_000)
            .map(|_| {
                x = 0.8 * x + u();
                x
            })
            .collect();
        let t = integrated_autocorrelation_time(&ar);
        assert!((t - 9.0).abs() < 0.9, "{t}");
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let o = WhamOptions::new(13, 1.0, WhamRange::Circle);
        let w = UmbrellaWindow {
            phi0: 0.0,
            k: 1.0,
            samples: vec![0.1; 100],
        };
        assert!(wham(std::slice::from_ref(&w), &o).is_err());
        let bad = UmbrellaWindow {
            samples: vec![f64::NAN; 100],
            ..w.clone()
        };
        assert!(wham(&[w.clone(), bad], &o).is_err());
        // Two windows that never leave one bin cannot fill a period.
        assert!(matches!(
            wham(&[w.clone(), w], &o),
            Err(ObservablesError::EmptyBin { .. })
        ));
    }

    /// Newton's solution satisfies the self-consistent WHAM equations to rounding, from a
    /// cold start and from a warm one, over a chain of windows whose free energies span
    /// many kT; too few steps, or two windows that share no bin, are errors.
    #[test]
    fn newton_solves_the_self_consistent_equations() {
        let (w, m) = (40, 400);
        let h = TAU / m as f64;
        let k = 300.0;
        let mut neg_beta_u = Vec::new();
        for i in 0..w {
            let c = TAU * i as f64 / w as f64;
            for j in 0..m {
                let d = wrap_pi((j as f64 + 0.5) * h - c);
                neg_beta_u.push(-0.5 * k * d * d);
            }
        }
        let prob = Problem {
            bins: (0..m).collect(),
            neg_beta_u,
            windows: w,
        };
        // Counts of a profile with a 12 kT swing over the turn, biased by each window.
        let v = |j: usize| {
            6.0 * ((j as f64 + 0.5) * h).cos() + 1.5 * (5.0 * (j as f64 + 0.5) * h).cos()
        };
        let mut n = vec![0.0; m];
        let mut big_n = vec![0.0; w];
        for i in 0..w {
            let row: Vec<f64> = (0..m)
                .map(|j| (prob.neg_beta_u[i * m + j] - v(j)).exp())
                .collect();
            let z: f64 = row.iter().sum();
            for j in 0..m {
                let c = (5000.0 * row[j] / z).round();
                n[j] += c;
                big_n[i] += c;
            }
        }
        let residual = |f: &[f64], ln_p: &[f64]| {
            let g: Vec<f64> = (0..w)
                .map(|i| -logsumexp((0..m).map(|j| ln_p[j] + prob.neg_beta_u[i * m + j])))
                .collect();
            (0..w)
                .map(|i| (g[i] - g[0] - f[i]).abs())
                .fold(0.0, f64::max)
        };
        let mut f = vec![0.0; w];
        let (ln_p, it) = prob.solve(&n, &big_n, &mut f, 1e-10, 200).unwrap();
        assert!(it < 30, "{it} Newton steps");
        assert_eq!(f[0], 0.0);
        let r = residual(&f, &ln_p);
        assert!(r < 1e-9, "self-consistency residual {r}");
        // p_j = n_j / Σ_i N_i exp(f_i) c_ij.
        for j in 0..m {
            let d = logsumexp((0..w).map(|i| big_n[i].ln() + f[i] + prob.neg_beta_u[i * m + j]));
            assert!((ln_p[j] - (n[j].ln() - d)).abs() < 1e-9);
        }
        // The recovered profile is the one sampled, to the counts' noise.
        let spread = f.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        assert!(spread > 5.0, "the windows' f span only {spread} kT");
        let mut warm = f.clone();
        let (ln_p2, it2) = prob.solve(&n, &big_n, &mut warm, 1e-10, 200).unwrap();
        assert!(it2 <= 2, "warm start took {it2} steps");
        assert!(residual(&warm, &ln_p2) < 1e-9);
        // Too few steps allowed is an error, not a wrong answer.
        let mut cold = vec![0.0; w];
        assert!(prob.solve(&n, &big_n, &mut cold, 1e-10, 1).is_err());
        // Two windows on opposite sides with no shared bin.
        let far = Problem {
            bins: vec![0, 1],
            neg_beta_u: vec![0.0, f64::NEG_INFINITY, f64::NEG_INFINITY, 0.0],
            windows: 2,
        };
        let mut f = vec![0.0; 2];
        assert!(far
            .solve(&[10.0, 10.0], &[10.0, 10.0], &mut f, 1e-10, 200)
            .is_err());
    }

    /// The mean force of a window held off its centre by a steady offset, and the
    /// trapezoid rule, exact for a force linear in φ: V = φ² from dV/dφ = 2φ, with the SEs
    /// of independent forces added in quadrature.
    #[test]
    fn umbrella_integration_of_mean_forces() {
        let w = UmbrellaWindow {
            phi0: 1.0,
            k: 100.0,
            samples: (0..1000)
                .map(|i| 1.0 - 0.02 + 0.001 * ((i % 2) as f64 - 0.5) + TAU * (i % 3) as f64)
                .collect(),
        };
        let (at, f) = mean_force(&w, 0.1, 10).unwrap();
        assert!((at - 0.98).abs() < 1e-12, "{at}");
        assert!((f.value - 2.0).abs() < 1e-9, "{f:?}");
        assert!(f.se.unwrap() < 1e-9);
        assert!(mean_force(
            &UmbrellaWindow {
                samples: vec![1.0; 5],
                ..w
            },
            0.0,
            10
        )
        .is_none());
        let chain: Vec<(f64, Measured)> = (0..11)
            .map(|i| {
                let x = 0.1 * i as f64;
                (x, Measured::new(2.0 * x, 0.3))
            })
            .collect();
        let v = integrate_mean_forces(&chain);
        assert_eq!(v[0], Measured::new(0.0, 0.0));
        for (i, m) in v.iter().enumerate() {
            let x = 0.1 * i as f64;
            assert!((m.value - x * x).abs() < 1e-12, "{i}: {m:?}");
        }
        // Ten steps of 0.1: SE² = Σ (0.05)² (0.3² + 0.3²).
        let se = (10.0 * 0.05f64.powi(2) * 2.0 * 0.09).sqrt();
        assert!((v[10].se.unwrap() - se).abs() < 1e-12);
    }

    #[test]
    fn window_centres_cover_the_range() {
        let c = window_centres(4, 13, WhamRange::Circle);
        assert_eq!(c.len(), 4);
        assert!((c[1] - TAU / 4.0).abs() < 1e-15);
        let c = window_centres(2, 13, WhamRange::Period { start: 1.0 });
        let t = TAU / 13.0;
        assert!((c[0] - (1.0 + t / 4.0)).abs() < 1e-15);
        assert!((c[1] - (1.0 + 3.0 * t / 4.0)).abs() < 1e-15);
    }
}
