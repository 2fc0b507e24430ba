//! Angular diffusion of the tube's end (docs/model.md; paper Sec. IV A 3): the mean-square
//! displacement MSD(t) = ⟨(φ(t0 + t) − φ(t0))²⟩ over all time origins t0 and over replicas,
//! and D_φ from MSD = 2 D_φ t.
//!
//! Method, stated once:
//! - the input is the *unwrapped* azimuth (see [`super::geometry::PhaseUnwrapper`]),
//!   one or more series (replicas) with the same sampling interval `dt`;
//! - the MSD is computed directly at every time origin, but only at lags on a log-spaced
//!   grid, O(n · #lags), which for 10⁷ samples and ~70 lags is a fraction of a second per
//!   lag decade; no FFT is needed and the values are exact (no windowing);
//! - D comes from an ordinary least-squares line MSD = 2 D t + b on the lags of the fit
//!   range [t_min, t_max]; the free intercept b absorbs the fast in-well motion that makes
//!   the short-time MSD non-linear when there is a barrier;
//! - the SE comes from blocks: every series is cut into B consecutive blocks (default 10),
//!   D is fitted in each block on the same lags, and SE = sd(D_blocks)/√(R·B) over the R·B
//!   blocks of all replicas. Blocks never span two replicas;
//! - the default fit range is 1 % … 10 % of the block length (so 0.1 % … 1 % of a series
//!   split in 10 blocks): short enough that every block holds ≥ 10 independent
//!   displacements at t_max, long enough to be past the in-well relaxation in typical
//!   runs. Give `fit_range` explicitly when the barrier-crossing time is longer.
//!
//! To add another estimator (e.g. a weighted fit), reuse [`msd_at_lags`] and keep the
//! block SE computed the same way as the estimate.

use serde::Serialize;

use super::stats::{fit_line, mean_se, se_keys, Measured};
use super::{ObservablesError, Result};

/// Options of [`angular_diffusion`].
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct DiffusionOptions {
    /// Time between consecutive samples (τ). Must be positive.
    pub dt: f64,
    /// Fit range [t_min, t_max] in time units; `None` for 1 % … 10 % of the block length.
    pub fit_range: Option<(f64, f64)>,
    /// Blocks per series for the SE (default 10); with R replicas there are R·B blocks.
    pub blocks_per_series: usize,
    /// Density of the log-spaced lag grids (default 10 per decade): the returned MSD curve,
    /// and the fitted lags (log-spaced over the fit range, at least 4 of them).
    pub lags_per_decade: usize,
    /// Largest lag (in samples) of the returned curve; `None` for max(n/10, fit lags).
    pub max_lag: Option<usize>,
}

impl Default for DiffusionOptions {
    fn default() -> Self {
        Self {
            dt: 1.0,
            fit_range: None,
            blocks_per_series: 10,
            lags_per_decade: 10,
            max_lag: None,
        }
    }
}

/// One point of the MSD curve.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct MsdPoint {
    /// Lag in samples.
    pub lag: usize,
    /// Lag in time, lag·dt.
    pub t: f64,
    /// ⟨(φ(t0 + t) − φ(t0))²⟩ over all origins and replicas.
    pub msd: f64,
    /// Number of (t0, replica) pairs averaged.
    pub pairs: u64,
}

/// D_φ with its error, fit range and MSD curve.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct DiffusionEstimate {
    /// D_φ = slope/2 of the MSD line on the fit range, from all data, with its block SE:
    /// sd of the per-block D over √(number of blocks) (keys `d` and `se`).
    #[serde(flatten, with = "se_keys::d")]
    pub d: Measured,
    /// Intercept b of MSD = 2 D t + b (rad²).
    pub intercept: f64,
    /// Fit range actually used, in time units (the smallest and largest fitted lags).
    pub fit_t_min: f64,
    /// Upper end of the fit range.
    pub fit_t_max: f64,
    /// The fitted lags, in samples.
    pub fit_lags: Vec<usize>,
    /// D of every block (replica-major), for diagnostics.
    pub block_d: Vec<f64>,
    /// The MSD on the log-spaced grid (and the fit lags).
    pub curve: Vec<MsdPoint>,
}

impl DiffusionEstimate {
    /// Mobility D̃_φ = D_φ / (k_B T) and its SE; `kt` is k_B T = T.
    pub fn mobility(&self, kt: f64) -> Result<Measured> {
        if !(kt > 0.0 && kt.is_finite()) {
            return Err(ObservablesError::InvalidParameter {
                name: "kt",
                reason: format!("must be positive and finite, got {kt}"),
            });
        }
        Ok(self.d.over(kt))
    }
}

/// Distinct integer lags 1 … `max_lag`, log-spaced with `per_decade` points per decade
/// (every lag below `per_decade` is kept, since rounding would merge them).
pub fn log_lag_grid(max_lag: usize, per_decade: usize) -> Vec<usize> {
    let per_decade = per_decade.max(1);
    let mut lags = Vec::new();
    if max_lag == 0 {
        return lags;
    }
    let decades = (max_lag as f64).log10();
    let steps = (decades * per_decade as f64).ceil() as usize;
    for i in 0..=steps {
        let l = 10f64.powf(i as f64 / per_decade as f64).round() as usize;
        lags.push(l.clamp(1, max_lag));
    }
    lags.push(max_lag);
    lags.sort_unstable();
    lags.dedup();
    lags
}

fn geomspace_lags(lo: usize, hi: usize, per_decade: usize) -> Vec<usize> {
    let n = ((per_decade as f64 * (hi as f64 / lo as f64).log10()).ceil() as usize + 1).max(4);
    let (a, b) = ((lo as f64).ln(), (hi as f64).ln());
    let mut lags: Vec<usize> = (0..n)
        .map(|i| (a + (b - a) * i as f64 / (n - 1) as f64).exp().round() as usize)
        .map(|l| l.clamp(lo, hi))
        .collect();
    lags.dedup();
    lags
}

/// Sum of squared displacements at `lag` over all origins of one series, and their count.
fn ssd(x: &[f64], lag: usize) -> (f64, u64) {
    if lag >= x.len() {
        return (0.0, 0);
    }
    let s = x[lag..].iter().zip(x).map(|(b, a)| (b - a) * (b - a)).sum();
    (s, (x.len() - lag) as u64)
}

/// MSD at the given lags (in samples) over every time origin of every series, O(n·#lags).
/// A series shorter than a lag adds nothing at that lag; a lag with no pair has MSD NaN.
pub fn msd_at_lags<S: AsRef<[f64]>>(series: &[S], lags: &[usize], dt: f64) -> Vec<MsdPoint> {
    lags.iter()
        .map(|&lag| {
            let (s, n) = series
                .iter()
                .map(|x| ssd(x.as_ref(), lag))
                .fold((0.0, 0), |(s, n), (a, b)| (s + a, n + b));
            MsdPoint {
                lag,
                t: lag as f64 * dt,
                msd: if n > 0 { s / n as f64 } else { f64::NAN },
                pairs: n,
            }
        })
        .collect()
}

fn fit_d(points: &[MsdPoint]) -> Result<(f64, f64)> {
    let t: Vec<f64> = points.iter().map(|p| p.t).collect();
    let m: Vec<f64> = points.iter().map(|p| p.msd).collect();
    let f = fit_line(&t, &m)?;
    Ok((0.5 * f.slope.value, f.intercept.value))
}

/// D_φ from the MSD of one or more unwrapped φ series (replicas sampled at `opts.dt`),
/// with a block SE; see the module doc for the method and the default fit range.
pub fn angular_diffusion<S: AsRef<[f64]>>(
    series: &[S],
    opts: &DiffusionOptions,
) -> Result<DiffusionEstimate> {
    if !(opts.dt > 0.0 && opts.dt.is_finite()) {
        return Err(ObservablesError::InvalidParameter {
            name: "dt",
            reason: format!("must be positive and finite, got {}", opts.dt),
        });
    }
    if series.is_empty() {
        return Err(ObservablesError::TooFew {
            what: "series",
            needed: 1,
            got: 0,
        });
    }
    if series
        .iter()
        .any(|s| s.as_ref().iter().any(|v| !v.is_finite()))
    {
        return Err(ObservablesError::NonFinite { what: "φ series" });
    }
    let b = opts.blocks_per_series.max(1);
    let n_min = series.iter().map(|s| s.as_ref().len()).min().unwrap_or(0);
    let block_len = n_min / b;
    // A block needs at least a few lags and origins to give a slope.
    if block_len < 20 {
        return Err(ObservablesError::TooFew {
            what: "samples per block (shortest series / blocks_per_series)",
            needed: 20,
            got: block_len,
        });
    }
    let (lag_lo, lag_hi) = match opts.fit_range {
        None => {
            let lo = ((0.01 * block_len as f64).round() as usize).max(1);
            let hi = ((0.1 * block_len as f64).round() as usize).max(lo + 1);
            (lo, hi)
        }
        Some((t0, t1)) => {
            if !(t0 > 0.0 && t1 > t0 && t1.is_finite()) {
                return Err(ObservablesError::InvalidParameter {
                    name: "fit_range",
                    reason: format!("need 0 < t_min < t_max, got [{t0}, {t1}]"),
                });
            }
            let lo = ((t0 / opts.dt).round() as usize).max(1);
            let hi = ((t1 / opts.dt).round() as usize).max(lo + 1);
            (lo, hi)
        }
    };
    if lag_hi >= block_len {
        return Err(ObservablesError::InvalidParameter {
            name: "fit_range",
            reason: format!(
                "t_max = {} samples reaches the block length {block_len}: use fewer blocks or a shorter range",
                lag_hi
            ),
        });
    }
    let fit_lags = geomspace_lags(lag_lo, lag_hi, opts.lags_per_decade.max(1));
    if fit_lags.len() < 2 {
        return Err(ObservablesError::TooFew {
            what: "distinct lags in the fit range",
            needed: 2,
            got: fit_lags.len(),
        });
    }

    let max_lag = opts
        .max_lag
        .unwrap_or(n_min / 10)
        .max(lag_hi)
        .min(n_min - 1);
    let mut grid = log_lag_grid(max_lag, opts.lags_per_decade);
    grid.extend_from_slice(&fit_lags);
    grid.sort_unstable();
    grid.dedup();
    let curve = msd_at_lags(series, &grid, opts.dt);
    let fit_points: Vec<MsdPoint> = curve
        .iter()
        .filter(|p| fit_lags.binary_search(&p.lag).is_ok())
        .copied()
        .collect();
    let (d, intercept) = fit_d(&fit_points)?;

    let mut block_d = Vec::with_capacity(series.len() * b);
    for s in series {
        let x = s.as_ref();
        let len = x.len() / b;
        for i in 0..b {
            let end = if i + 1 == b { x.len() } else { (i + 1) * len };
            let pts = msd_at_lags(&[&x[i * len..end]], &fit_lags, opts.dt);
            block_d.push(fit_d(&pts)?.0);
        }
    }
    let se = mean_se(&block_d)
        .map_err(|_| ObservablesError::TooFew {
            what: "blocks (series × blocks_per_series)",
            needed: 2,
            got: block_d.len(),
        })?
        .se;
    Ok(DiffusionEstimate {
        d: Measured { value: d, se },
        intercept,
        fit_t_min: fit_lags[0] as f64 * opts.dt,
        fit_t_max: fit_lags[fit_lags.len() - 1] as f64 * opts.dt,
        fit_lags,
        block_d,
        curve,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn brownian(n: usize, d: f64, dt: f64, seed: u64) -> Vec<f64> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let normal = Normal::new(0.0, (2.0 * d * dt).sqrt()).unwrap();
        let mut x = 0.0;
        (0..n)
            .map(|_| {
                x += normal.sample(&mut rng);
                x
            })
            .collect()
    }

    #[test]
    fn msd_matches_brute_force() {
        let x = brownian(300, 1.0, 1.0, 5);
        let y = brownian(120, 1.0, 1.0, 6);
        let lags = [1, 7, 50, 200];
        let got = msd_at_lags(&[&x[..], &y[..]], &lags, 0.5);
        for p in &got {
            let mut s = 0.0;
            let mut n = 0u64;
            for series in [&x, &y] {
                for t0 in 0..series.len() {
                    if t0 + p.lag < series.len() {
                        s += (series[t0 + p.lag] - series[t0]).powi(2);
                        n += 1;
                    }
                }
            }
            assert_eq!(p.pairs, n);
            assert!((p.msd - s / n as f64).abs() < 1e-9 * p.msd);
            assert_eq!(p.t, 0.5 * p.lag as f64);
        }
        let grid = log_lag_grid(1000, 10);
        assert_eq!(grid[0], 1);
        assert_eq!(*grid.last().unwrap(), 1000);
        assert!(grid.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn brownian_d_is_recovered_and_its_se_matches_the_scatter() {
        let (d_true, dt, n) = (0.35, 0.01, 100_000);
        let opts = DiffusionOptions {
            dt,
            ..Default::default()
        };
        let mut estimates = Vec::new();
        let mut ses = Vec::new();
        for seed in 0..40 {
            let x = brownian(n, d_true, dt, 1000 + seed);
            let est = angular_diffusion(&[x], &opts).unwrap();
            estimates.push(est.d.value);
            ses.push(est.d.se.unwrap());
        }
        // Default range: 1 %..10 % of the 10⁴-sample block.
        let first = angular_diffusion(&[brownian(n, d_true, dt, 1000)], &opts).unwrap();
        assert!((first.fit_t_min - 100.0 * dt).abs() < 1e-12);
        assert!((first.fit_t_max - 1000.0 * dt).abs() < 1e-12);
        assert!(
            (first.d.value - d_true).abs() < 4.0 * first.d.se.unwrap(),
            "{first:?}"
        );
        let scatter = (estimates.iter().map(|d| (d - d_true).powi(2)).sum::<f64>() / 40.0).sqrt();
        let rms_se = (ses.iter().map(|s| s * s).sum::<f64>() / 40.0).sqrt();
        let ratio = scatter / rms_se;
        eprintln!(
            "Brownian D: truth {d_true}, first {} ± {}, scatter {scatter:.5}, rms SE {rms_se:.5}, ratio {ratio:.3}",
            first.d.value, first.d.se.unwrap()
        );
        assert!((1.0 / 1.5..1.5).contains(&ratio), "ratio {ratio}");
        let mean = estimates.iter().sum::<f64>() / 40.0;
        assert!((mean - d_true).abs() < 4.0 * scatter / 40f64.sqrt());
        let mob = first.mobility(3.0).unwrap();
        assert!((mob.value - first.d.value / 3.0).abs() < 1e-15);
        assert!((mob.se.unwrap() - first.d.se.unwrap() / 3.0).abs() < 1e-15);
    }

    #[test]
    fn replicas_and_explicit_range() {
        let d_true = 2.0;
        let reps: Vec<Vec<f64>> = (0..4)
            .map(|r| brownian(30_000, d_true, 1.0, 77 + r))
            .collect();
        let opts = DiffusionOptions {
            fit_range: Some((5.0, 200.0)),
            blocks_per_series: 5,
            ..Default::default()
        };
        let est = angular_diffusion(&reps, &opts).unwrap();
        assert_eq!(est.block_d.len(), 20);
        assert_eq!(est.fit_lags[0], 5);
        assert_eq!(*est.fit_lags.last().unwrap(), 200);
        eprintln!(
            "replicas D: truth {d_true}, {} ± {}",
            est.d.value,
            est.d.se.unwrap()
        );
        assert!((est.d.value - d_true).abs() < 4.0 * est.d.se.unwrap());
        assert!(est.d.se.unwrap() < 0.1 * d_true);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let x = brownian(1000, 1.0, 1.0, 1);
        let bad_dt = DiffusionOptions {
            dt: 0.0,
            ..Default::default()
        };
        assert!(angular_diffusion(&[&x[..]], &bad_dt).is_err());
        assert!(angular_diffusion(&[&x[..100]], &DiffusionOptions::default()).is_err());
        let too_long = DiffusionOptions {
            fit_range: Some((1.0, 500.0)),
            ..Default::default()
        };
        assert!(angular_diffusion(&[&x[..]], &too_long).is_err());
        let mut y = x.clone();
        y[3] = f64::NAN;
        assert!(angular_diffusion(&[y], &DiffusionOptions::default()).is_err());
        let empty: [&[f64]; 0] = [];
        assert!(angular_diffusion(&empty, &DiffusionOptions::default()).is_err());
    }
}
