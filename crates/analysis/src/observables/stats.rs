//! Statistics shared by the observables: means with standard errors, block averaging,
//! the delete-one jackknife, least-squares lines, and circular helpers.
//!
//! Every error bar of [`crate::observables`] is built from these pieces, so their
//! conventions hold everywhere:
//! - a standard error (SE) is the standard deviation of the estimator, estimated from the
//!   sample standard deviation with the n − 1 divisor;
//! - correlated data get their SE from blocks (batch means): the series is cut into
//!   consecutive blocks, one value per block, SE = sd(blocks)/√B;
//! - nonlinear estimators get theirs from the delete-one-block jackknife.
//!
//! To add a helper: keep it a pure function or a small accumulator with no I/O, return
//! [`Result`] when the input can be too short, and test it against a closed form.

use serde::Serialize;

use super::{ObservablesError, Result};

/// A value with its standard error: the one shape of an estimate with an error bar, from
/// the observables here to `analysis.json`, `umbrella.json` and the reproduction summaries.
///
/// `se` is `None` when the data do not give one (fewer than two complete blocks, a
/// jackknife without replicates); estimators whose SE always exists (the bootstrap, a
/// line fit) give `Some`. How many values went in, when it matters, is a field of the
/// result beside it (e.g. [`BlockedStats::count`], `frames` of a summary).
///
/// It serializes as `{"value": …, "se": …}` (`se` null when `None`; serde_json writes a
/// non-finite number as null too). A result whose JSON holds its estimates as flat keys
/// `x` and `x_se` keeps them with [`se_keys`].
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// The estimate.
    pub value: f64,
    /// Its standard error (`None` when the data do not give one).
    pub se: Option<f64>,
}

impl Measured {
    /// `value` ± `se`.
    pub fn new(value: f64, se: f64) -> Self {
        Self {
            value,
            se: Some(se),
        }
    }

    /// `value` without an SE.
    pub fn without_se(value: f64) -> Self {
        Self { value, se: None }
    }

    /// The SE, NaN when there is none (for tables and plots, where NaN marks a gap).
    pub fn se_or_nan(&self) -> f64 {
        self.se.unwrap_or(f64::NAN)
    }

    /// The estimate times a constant `k`, its SE times |k|.
    pub fn times(self, k: f64) -> Self {
        Self {
            value: self.value * k,
            se: self.se.map(|s| s * k.abs()),
        }
    }

    /// The estimate over a constant `k`, its SE over |k|.
    pub fn over(self, k: f64) -> Self {
        Self {
            value: self.value / k,
            se: self.se.map(|s| s / k.abs()),
        }
    }
}

/// Serde helpers writing a [`Measured`] (or an `Option<Measured>`, two nulls for `None`)
/// as two flat keys of the struct it is a field of, the value's and the SE's:
///
/// ```
/// use polytube_analysis::observables::stats::{se_keys, Measured};
///
/// #[derive(serde::Serialize)]
/// struct Fit {
///     #[serde(flatten, with = "se_keys::slope")]
///     slope: Measured,
/// }
/// let json = serde_json::to_string(&Fit { slope: Measured::new(2.0, 0.5) }).unwrap();
/// assert_eq!(json, r#"{"slope":2.0,"slope_se":0.5}"#);
/// ```
///
/// One module per pair of keys: `x` writes `x` and `x_se`, but [`se_keys::d`] and
/// [`se_keys::c`] write `d`/`c` and `se`. Add a pair to the list when a new field needs it.
pub mod se_keys {
    use super::Measured;
    use serde::ser::{SerializeMap, Serializer};

    /// What these helpers write: a value and an SE, each `None` (null) when missing.
    pub trait Flat {
        /// The value and the SE.
        fn parts(&self) -> (Option<f64>, Option<f64>);
    }

    impl Flat for Measured {
        fn parts(&self) -> (Option<f64>, Option<f64>) {
            (Some(self.value), self.se)
        }
    }

    impl Flat for Option<Measured> {
        fn parts(&self) -> (Option<f64>, Option<f64>) {
            self.map_or((None, None), |m| m.parts())
        }
    }

    fn write<S: Serializer, M: Flat>(
        m: &M,
        value_key: &'static str,
        se_key: &'static str,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        let (value, se) = m.parts();
        let mut map = s.serialize_map(Some(2))?;
        map.serialize_entry(value_key, &value)?;
        map.serialize_entry(se_key, &se)?;
        map.end()
    }

    macro_rules! keys {
        ($($name:ident: $value:literal, $se:literal;)*) => {$(
            #[doc = concat!("Writes the keys `", $value, "` and `", $se, "`.")]
            pub mod $name {
                /// Writes the value and the SE under the two keys.
                pub fn serialize<S: serde::Serializer, M: super::Flat>(
                    m: &M,
                    s: S,
                ) -> Result<S::Ok, S::Error> {
                    super::write(m, $value, $se, s)
                }
            }
        )*};
    }

    keys! {
        c: "c", "se";
        coherence_length: "coherence_length", "coherence_length_se";
        d: "d", "se";
        delta_e: "delta_e", "delta_e_se";
        delta_e_kt: "delta_e_kt", "delta_e_kt_se";
        intercept: "intercept", "intercept_se";
        kappa: "kappa", "kappa_se";
        kappa_quadratic: "kappa_quadratic", "kappa_quadratic_se";
        mean_abs_slope: "mean_abs_slope", "mean_abs_slope_se";
        mean_slope: "mean_slope", "mean_slope_se";
        phase_max: "phase_max", "phase_max_se";
        phase_min: "phase_min", "phase_min_se";
        slope: "slope", "slope_se";
        zigzag: "zigzag", "zigzag_se";
    }
}

/// Mean and SE = sd/√n (n − 1 in the variance) of independent values. Needs at least two
/// values.
pub fn mean_se(xs: &[f64]) -> Result<Measured> {
    let mut r = RunningStats::new();
    for &x in xs {
        r.push(x);
    }
    r.mean_se()
}

/// Welford's running mean and variance: O(1) memory, numerically stable.
#[derive(Serialize, Debug, Clone, Copy, Default, PartialEq)]
pub struct RunningStats {
    n: usize,
    mean: f64,
    m2: f64,
}

impl RunningStats {
    /// An empty accumulator.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one value.
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let delta = x - self.mean;
        self.mean += delta / self.n as f64;
        self.m2 += delta * (x - self.mean);
    }

    /// Number of values pushed.
    pub fn count(&self) -> usize {
        self.n
    }

    /// Mean of the values (0 when empty).
    pub fn mean(&self) -> f64 {
        self.mean
    }

    /// Sample variance with the n − 1 divisor (0 for fewer than two values).
    pub fn variance(&self) -> f64 {
        if self.n < 2 {
            0.0
        } else {
            self.m2 / (self.n - 1) as f64
        }
    }

    /// Mean and SE = sd/√n assuming independent values; needs two values.
    pub fn mean_se(&self) -> Result<Measured> {
        if self.n < 2 {
            return Err(ObservablesError::TooFew {
                what: "values for a standard error",
                needed: 2,
                got: self.n,
            });
        }
        Ok(Measured::new(
            self.mean,
            (self.variance() / self.n as f64).sqrt(),
        ))
    }
}

/// Streaming block average (batch means) for correlated series.
///
/// Values are grouped into consecutive blocks of `block_len`; the mean is over all values,
/// the SE is sd(block means)/√B over the complete blocks. Blocks longer than the
/// correlation time make the SE honest; `block_len = 1` is the independent-sample SE.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct BlockedStats {
    block_len: usize,
    all: RunningStats,
    current: RunningStats,
    blocks: RunningStats,
}

impl BlockedStats {
    /// An empty accumulator with blocks of `block_len` values (at least 1).
    pub fn new(block_len: usize) -> Result<Self> {
        if block_len == 0 {
            return Err(ObservablesError::InvalidParameter {
                name: "block_len",
                reason: "must be at least 1".into(),
            });
        }
        Ok(Self {
            block_len,
            all: RunningStats::new(),
            current: RunningStats::new(),
            blocks: RunningStats::new(),
        })
    }

    /// Adds one value.
    pub fn push(&mut self, x: f64) {
        self.all.push(x);
        self.current.push(x);
        if self.current.count() == self.block_len {
            self.blocks.push(self.current.mean());
            self.current = RunningStats::new();
        }
    }

    /// Number of values pushed.
    pub fn count(&self) -> usize {
        self.all.count()
    }

    /// Mean over all values pushed (0 when empty), whatever the number of blocks.
    pub fn plain_mean(&self) -> f64 {
        self.all.mean()
    }

    /// Number of complete blocks.
    pub fn blocks(&self) -> usize {
        self.blocks.count()
    }

    /// Mean over all values and SE from the complete blocks (needs two blocks).
    pub fn mean_se(&self) -> Result<Measured> {
        let b = self
            .blocks
            .mean_se()
            .map_err(|_| ObservablesError::TooFew {
                what: "complete blocks",
                needed: 2,
                got: self.blocks.count(),
            })?;
        Ok(Measured {
            value: self.all.mean(),
            se: b.se,
        })
    }

    /// Mean over all values (0 when empty), with the SE from the complete blocks when
    /// there are two of them ([`BlockedStats::mean_se`]), else without one.
    pub fn measured(&self) -> Measured {
        Measured {
            value: self.all.mean(),
            se: self.mean_se().ok().and_then(|m| m.se),
        }
    }
}

/// Means of `n_blocks` consecutive blocks of equal length (a remainder at the end is
/// dropped). Needs at least one value per block.
pub fn block_means(xs: &[f64], n_blocks: usize) -> Result<Vec<f64>> {
    if n_blocks == 0 || xs.len() < n_blocks {
        return Err(ObservablesError::TooFew {
            what: "values for the blocks",
            needed: n_blocks.max(1),
            got: xs.len(),
        });
    }
    let len = xs.len() / n_blocks;
    Ok(xs
        .chunks_exact(len)
        .take(n_blocks)
        .map(|c| c.iter().sum::<f64>() / len as f64)
        .collect())
}

/// Delete-one jackknife SE from the leave-one-out estimates θ₍₋ᵢ₎:
/// SE² = (B − 1)/B · Σ (θ₍₋ᵢ₎ − θ̄)². Needs two estimates.
pub fn jackknife_se(leave_one_out: &[f64]) -> Result<f64> {
    let b = leave_one_out.len();
    if b < 2 {
        return Err(ObservablesError::TooFew {
            what: "jackknife replicates",
            needed: 2,
            got: b,
        });
    }
    let mean = leave_one_out.iter().sum::<f64>() / b as f64;
    let ss: f64 = leave_one_out.iter().map(|t| (t - mean).powi(2)).sum();
    Ok((ss * (b - 1) as f64 / b as f64).sqrt())
}

/// A straight-line least-squares fit y = slope·x + intercept.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct LinearFit {
    /// Fitted slope, with its SE from the residuals assuming independent equal-variance
    /// errors (always given: 0 when there are no residuals to estimate it from).
    #[serde(flatten, with = "se_keys::slope")]
    pub slope: Measured,
    /// Fitted intercept (0 for a fit through the origin), its SE the same way (0 for a fit
    /// through the origin).
    #[serde(flatten, with = "se_keys::intercept")]
    pub intercept: Measured,
    /// Number of points.
    pub n: usize,
}

fn check_xy(x: &[f64], y: &[f64], needed: usize) -> Result<()> {
    if x.len() != y.len() {
        return Err(ObservablesError::WrongLength {
            what: "y values of the fit",
            expected: x.len(),
            got: y.len(),
        });
    }
    if x.len() < needed {
        return Err(ObservablesError::TooFew {
            what: "points for the fit",
            needed,
            got: x.len(),
        });
    }
    if x.iter().chain(y).any(|v| !v.is_finite()) {
        return Err(ObservablesError::NonFinite {
            what: "points of the fit",
        });
    }
    Ok(())
}

/// Ordinary least squares y = a·x + b. Needs two points with distinct x; the SEs need
/// three points (they are 0 with two).
pub fn fit_line(x: &[f64], y: &[f64]) -> Result<LinearFit> {
    check_xy(x, y, 2)?;
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|xi| (xi - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return Err(ObservablesError::Undefined(
            "all x values of the line fit are equal".into(),
        ));
    }
    let sxy: f64 = x.iter().zip(y).map(|(xi, yi)| (xi - mx) * (yi - my)).sum();
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let (slope_se, intercept_se) = if x.len() > 2 {
        let rss: f64 = x
            .iter()
            .zip(y)
            .map(|(xi, yi)| (yi - slope * xi - intercept).powi(2))
            .sum();
        let s2 = rss / (n - 2.0);
        ((s2 / sxx).sqrt(), (s2 * (1.0 / n + mx * mx / sxx)).sqrt())
    } else {
        (0.0, 0.0)
    };
    Ok(LinearFit {
        slope: Measured::new(slope, slope_se),
        intercept: Measured::new(intercept, intercept_se),
        n: x.len(),
    })
}

/// Least squares through the origin y = a·x. Needs one point with x ≠ 0; the SE needs two.
pub fn fit_through_origin(x: &[f64], y: &[f64]) -> Result<LinearFit> {
    check_xy(x, y, 1)?;
    let sxx: f64 = x.iter().map(|xi| xi * xi).sum();
    if sxx <= 0.0 {
        return Err(ObservablesError::Undefined(
            "all x values of the fit through the origin are 0".into(),
        ));
    }
    let slope = x.iter().zip(y).map(|(xi, yi)| xi * yi).sum::<f64>() / sxx;
    let slope_se = if x.len() > 1 {
        let rss: f64 = x
            .iter()
            .zip(y)
            .map(|(xi, yi)| (yi - slope * xi).powi(2))
            .sum();
        (rss / (x.len() - 1) as f64 / sxx).sqrt()
    } else {
        0.0
    };
    Ok(LinearFit {
        slope: Measured::new(slope, slope_se),
        intercept: Measured::new(0.0, 0.0),
        n: x.len(),
    })
}

/// Wraps an angle into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let mut w = a - tau * (a / tau).round();
    if w <= -std::f64::consts::PI {
        w += tau;
    }
    w
}

/// Wraps `a` into [−period/2, period/2).
pub fn wrap_period(a: f64, period: f64) -> f64 {
    a - period * (a / period + 0.5).floor()
}

/// Circular mean atan2(Σ sin, Σ cos) of angles, `None` when the mean resultant length
/// is below 1e-9 (no preferred direction, e.g. an empty set or a symmetric one).
pub fn circular_mean(angles: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (mut s, mut c, mut n) = (0.0, 0.0, 0usize);
    for a in angles {
        s += a.sin();
        c += a.cos();
        n += 1;
    }
    if n == 0 || (s * s + c * c).sqrt() < 1e-9 * n as f64 {
        None
    } else {
        Some(s.atan2(c))
    }
}

/// The generator of the block bootstrap: the core's SplitMix64 ([`polytube_core::seeding`]).
pub(crate) use polytube_core::seeding::SplitMix64;

/// Uniform index in 0..n (n ≥ 1) from `rng`, by Lemire's multiply-shift (bias < n/2⁶⁴).
pub(crate) fn below(rng: &mut SplitMix64, n: usize) -> usize {
    use polytube_core::seeding::RngCore;
    ((rng.next_u64() as u128 * n as u128) >> 64) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_se_match_closed_form() {
        let xs = [1.0, 2.0, 3.0, 4.0];
        let m = mean_se(&xs).unwrap();
        assert!((m.value - 2.5).abs() < 1e-15);
        // sd = sqrt(5/3), se = sd/2
        assert!((m.se.unwrap() - (5.0f64 / 3.0).sqrt() / 2.0).abs() < 1e-15);
        assert!(mean_se(&[1.0]).is_err());
    }

    #[test]
    fn blocked_stats_match_block_means() {
        let xs: Vec<f64> = (0..100).map(|i| ((i * 37) % 11) as f64).collect();
        let mut b = BlockedStats::new(10).unwrap();
        xs.iter().for_each(|&x| b.push(x));
        let bm = block_means(&xs, 10).unwrap();
        let direct = mean_se(&bm).unwrap();
        let got = b.mean_se().unwrap();
        assert!((got.se.unwrap() - direct.se.unwrap()).abs() < 1e-12);
        assert!((got.value - xs.iter().sum::<f64>() / 100.0).abs() < 1e-12);
        assert!(BlockedStats::new(0).is_err());
    }

    #[test]
    fn line_fits_recover_exact_lines_and_known_se() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y: Vec<f64> = x.iter().map(|v| 2.0 * v - 1.0).collect();
        let f = fit_line(&x, &y).unwrap();
        assert!((f.slope.value - 2.0).abs() < 1e-14 && (f.intercept.value + 1.0).abs() < 1e-14);
        assert!(f.slope.se.unwrap() < 1e-14);
        let y2 = [1.0, 0.0, 1.0, 4.0];
        let f2 = fit_line(&x, &y2).unwrap();
        // sxx = 5, sxy = (−1.5)(−0.5)+(−0.5)(−1.5)+0.5(−0.5)+1.5(2.5) = 5 → slope 1
        assert!((f2.slope.value - 1.0).abs() < 1e-14);
        // intercept 1.5 − 1.5 = 0; residuals 1, −1, −1, 1 → s² = 4/2 = 2, se = sqrt(2/5)
        assert!((f2.slope.se.unwrap() - (0.4f64).sqrt()).abs() < 1e-14);
        let o = fit_through_origin(&[1.0, 2.0], &[2.0, 4.0]).unwrap();
        assert!((o.slope.value - 2.0).abs() < 1e-15);
        assert!(fit_line(&[1.0, 1.0], &[0.0, 1.0]).is_err());
        assert!(fit_line(&[1.0, 2.0], &[0.0, f64::NAN]).is_err());
    }

    #[test]
    fn jackknife_of_a_mean_is_the_usual_se() {
        let xs = [1.0, 4.0, 2.0, 8.0, 5.0];
        let n = xs.len() as f64;
        let total: f64 = xs.iter().sum();
        let loo: Vec<f64> = xs.iter().map(|x| (total - x) / (n - 1.0)).collect();
        let se = jackknife_se(&loo).unwrap();
        assert!((se - mean_se(&xs).unwrap().se.unwrap()).abs() < 1e-12);
    }

    #[test]
    fn angle_helpers() {
        use std::f64::consts::PI;
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5 + 4.0 * PI) - 0.5).abs() < 1e-12);
        assert!((wrap_period(0.9, 1.0) + 0.1).abs() < 1e-12);
        assert!((wrap_period(-0.5, 1.0) + 0.5).abs() < 1e-12);
        let m = circular_mean([PI - 0.1, -PI + 0.1]).unwrap();
        assert!((wrap_angle(m - PI)).abs() < 1e-12);
        assert!(circular_mean([0.0, PI]).is_none());
        assert!(circular_mean(std::iter::empty()).is_none());
        use polytube_core::seeding::SeedableRng;
        let mut g = SplitMix64::seed_from_u64(1);
        let draws: Vec<usize> = (0..1000).map(|_| below(&mut g, 7)).collect();
        assert!(draws.iter().all(|&i| i < 7));
        assert!((0..7).all(|i| draws.contains(&i)));
    }
}
