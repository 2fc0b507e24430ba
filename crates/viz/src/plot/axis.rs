//! Axes: one concrete plotters coordinate for linear and logarithmic axes, with our own
//! tick choice and labels (plotters' log axis labels every value as "100.0"), and the checks
//! of ranges and sizes.

use super::*;
use plotters::coord::ranged1d::{
    KeyPointHint, KeyPointWeight, NoDefaultFormatting, Ranged, ValueFormatter,
};
use std::ops::Range;

/// One axis: its range, scale and precomputed ticks.
#[derive(Debug, Clone)]
pub(super) struct Axis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) log: bool,
    pub(super) major: Vec<f64>,
    pub(super) minor: Vec<f64>,
    /// Decimals of linear tick labels.
    pub(super) decimals: usize,
    /// Linear tick labels in scientific notation (huge or tiny values).
    pub(super) scientific: bool,
    /// A log axis too narrow for mantissa ticks, ticked and labelled like a linear one.
    pub(super) linear_labels: bool,
}

/// 1, 2 or 5 times a power of ten, the smallest such ≥ `x` (x > 0).
pub(super) fn nice_step(x: f64) -> f64 {
    let e = x.log10().floor();
    let base = 10f64.powf(e);
    let m = x / base;
    let n = if m <= 1.0 + 1e-9 {
        1.0
    } else if m <= 2.0 + 1e-9 {
        2.0
    } else if m <= 5.0 + 1e-9 {
        5.0
    } else {
        10.0
    };
    n * base
}

impl Axis {
    pub(super) fn new(lo: f64, hi: f64, log: bool) -> Self {
        let mut axis = Axis {
            lo,
            hi,
            log,
            major: Vec::new(),
            minor: Vec::new(),
            decimals: 0,
            scientific: false,
            linear_labels: !log,
        };
        if log {
            axis.log_ticks();
        } else {
            axis.linear_ticks();
        }
        axis
    }

    pub(super) fn linear_ticks(&mut self) {
        let (lo, hi) = (self.lo, self.hi);
        let step = nice_step((hi - lo) / 6.0);
        let sub = if (step / 10f64.powf(step.log10().floor()) - 2.0).abs() < 1e-6 {
            4.0
        } else {
            5.0
        };
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        for i in first..=last {
            let v = i as f64 * step;
            // Snap -0.0 and rounding noise onto the exact multiple.
            self.major.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
        }
        let minor_step = step / sub;
        let first = (lo / minor_step).ceil() as i64;
        let last = (hi / minor_step).floor() as i64;
        for i in first..=last {
            self.minor.push(i as f64 * minor_step);
        }
        let max_abs = lo.abs().max(hi.abs());
        self.scientific = !(1e-3..1e5).contains(&max_abs);
        self.decimals = (-(step.log10().floor())).max(0.0) as usize;
    }

    pub(super) fn log_ticks(&mut self) {
        let (llo, lhi) = (self.lo.log10(), self.hi.log10());
        let (e0, e1) = (llo.floor() as i32, lhi.ceil() as i32);
        let inside = |v: f64| v >= self.lo * (1.0 - 1e-12) && v <= self.hi * (1.0 + 1e-12);
        let decades = lhi - llo;
        let every = (decades / 8.0).ceil().max(1.0) as i32;
        let mut major = Vec::new();
        let mut minor = Vec::new();
        for e in e0..=e1 {
            let base = 10f64.powi(e);
            if inside(base) && e.rem_euclid(every) == 0 {
                major.push(base);
            }
            for m in 1..10 {
                let v = m as f64 * base;
                if inside(v) && decades <= 6.0 {
                    minor.push(v);
                }
            }
        }
        if major.len() < 2 {
            // Less than about a decade shown: label 1-2-5 mantissas, else every mantissa.
            major = minor
                .iter()
                .copied()
                .filter(|v| {
                    let m = (v / 10f64.powf(v.log10().floor())).round();
                    m == 1.0 || m == 2.0 || m == 5.0
                })
                .collect();
        }
        self.major = major;
        self.minor = minor;
        if self.major.len() < 3 {
            // Less than a decade with fewer than three 1-2-5 values (e.g. 8 … 20, where
            // they are 10 and 20 only): finer mantissas, kept about evenly spaced on the
            // log scale (8, 10, 12, 14, 16, 20).
            let fine = self.fine_log_ticks();
            if fine.len() >= 3 {
                self.decimals = fine.iter().map(|&v| decimals_of(v)).max().unwrap_or(0);
                let max_abs = self.lo.abs().max(self.hi.abs());
                self.scientific = !(1e-3..1e5).contains(&max_abs);
                self.major = fine;
                self.linear_labels = true;
                return;
            }
        }
        if self.major.len() < 3 {
            // Well inside one decade (e.g. 12 … 13): linear ticks read best.
            let mut lin = Axis {
                log: false,
                major: Vec::new(),
                minor: Vec::new(),
                ..self.clone()
            };
            lin.linear_ticks();
            self.major = lin.major.into_iter().filter(|v| *v > 0.0).collect();
            self.minor = lin.minor.into_iter().filter(|v| *v > 0.0).collect();
            self.decimals = lin.decimals;
            self.scientific = lin.scientific;
            self.linear_labels = true;
        }
    }

    /// Mantissas 1, 1.2, 1.4, … 2, 2.5, 3, … 9 of every decade inside the axis, thinned
    /// so that neighbours are at least an eighth of the axis apart on the log scale.
    pub(super) fn fine_log_ticks(&self) -> Vec<f64> {
        const MANTISSAS: [f64; 14] = [
            1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0,
        ];
        let (llo, lhi) = (self.lo.log10(), self.hi.log10());
        let gap = (lhi - llo) / 8.0;
        let mut out: Vec<f64> = Vec::new();
        for e in llo.floor() as i32..=lhi.ceil() as i32 {
            for m in MANTISSAS {
                let v = m * 10f64.powi(e);
                if v < self.lo * (1.0 - 1e-12) || v > self.hi * (1.0 + 1e-12) {
                    continue;
                }
                if out
                    .last()
                    .is_none_or(|&p| v.log10() - p.log10() >= gap * (1.0 - 1e-9))
                {
                    out.push(v);
                }
            }
        }
        out
    }

    pub(super) fn fraction(&self, v: f64) -> f64 {
        if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }

    /// Value into the axis' linear working space (log10 on a log axis).
    pub(super) fn value_to_space(&self, v: f64) -> f64 {
        if self.log {
            v.log10()
        } else {
            v
        }
    }

    pub(super) fn space_to_value(&self, u: f64) -> f64 {
        if self.log {
            10f64.powf(u)
        } else {
            u
        }
    }

    /// The tick label of `v`, with a typographic minus sign.
    pub(super) fn label(&self, v: f64) -> String {
        self.plain_label(v).replace('-', "−")
    }

    pub(super) fn plain_label(&self, v: f64) -> String {
        if !self.linear_labels {
            format_log_tick(v)
        } else if v == 0.0 {
            "0".to_string()
        } else if self.scientific {
            format_scientific(v)
        } else {
            format!("{:.*}", self.decimals, v)
        }
    }
}

/// The decimals that print `v` exactly (up to 6).
pub(super) fn decimals_of(v: f64) -> usize {
    (0..6)
        .find(|&d| {
            let f = 10f64.powi(d as i32);
            ((v * f).round() / f - v).abs() <= 1e-9 * v.abs().max(1e-300)
        })
        .unwrap_or(6)
}

pub(super) fn superscript(n: i32) -> String {
    pub(super) const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if n < 0 {
        s.push('⁻');
    }
    for c in n.unsigned_abs().to_string().bytes() {
        s.push(DIGITS[(c - b'0') as usize]);
    }
    s
}

pub(super) fn format_scientific(v: f64) -> String {
    let e = v.abs().log10().floor() as i32;
    let m = v / 10f64.powi(e);
    let m = format!("{m:.2}");
    let m = m.trim_end_matches('0').trim_end_matches('.');
    if m == "1" {
        format!("10{}", superscript(e))
    } else if m == "-1" {
        format!("-10{}", superscript(e))
    } else {
        format!("{m}×10{}", superscript(e))
    }
}

pub(super) fn format_log_tick(v: f64) -> String {
    let e = v.log10().floor() as i32;
    let m = (v / 10f64.powi(e)).round();
    if (-2..=3).contains(&e) {
        let decimals = (-e).max(0) as usize;
        format!("{v:.decimals$}")
    } else if m == 1.0 {
        format!("10{}", superscript(e))
    } else {
        format!("{m}×10{}", superscript(e))
    }
}

impl Ranged for Axis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let f = self.fraction(*value);
        // Keep off-range values representable (they are clipped before drawing anyway).
        let f = if f.is_finite() {
            f.clamp(-10.0, 11.0)
        } else {
            -10.0
        };
        (limit.0 as f64 + f * (limit.1 - limit.0) as f64).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        match hint.weight() {
            KeyPointWeight::Bold => self.major.clone(),
            KeyPointWeight::Any => self.minor.clone(),
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for Axis {
    fn format(value: &f64) -> String {
        format!("{value}")
    }

    fn format_ext(&self, value: &f64) -> String {
        self.label(*value)
    }
}

/// The range of `values` on an axis (positive values only on a log axis), padded by 5 %
/// of its width in the axis' working space; a single value is widened around itself.
pub(super) fn fit_range(values: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values {
        if !v.is_finite() || (log && v <= 0.0) {
            continue;
        }
        let u = if log { v.log10() } else { v };
        lo = lo.min(u);
        hi = hi.max(u);
    }
    if lo > hi {
        return None;
    }
    let width = hi - lo;
    let (lo, hi) = if width > 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        (lo - 0.05 * width, hi + 0.05 * width)
    } else if log {
        (lo - 0.5, hi + 0.5)
    } else {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - d, hi + d)
    };
    Some(if log {
        (10f64.powf(lo), 10f64.powf(hi))
    } else {
        (lo, hi)
    })
}

pub(super) fn check_range(
    figure: &str,
    what: &str,
    r: (f64, f64),
    log: bool,
) -> Result<(), PlotError> {
    let ok = r.0.is_finite() && r.1.is_finite() && r.0 < r.1 && (!log || r.0 > 0.0);
    if ok {
        Ok(())
    } else {
        Err(PlotError::Invalid {
            figure: figure.to_string(),
            reason: format!(
                "{what} range ({}, {}) must be finite and increasing{}",
                r.0,
                r.1,
                if log { " with a positive start" } else { "" }
            ),
        })
    }
}

pub(super) fn check_size(figure: &str, size: (u32, u32), min: (u32, u32)) -> Result<(), PlotError> {
    if size.0 < min.0 || size.1 < min.1 || size.0 > MAX_IMAGE_SIDE || size.1 > MAX_IMAGE_SIDE {
        return Err(PlotError::Invalid {
            figure: figure.to_string(),
            reason: format!(
                "size {}×{} must be between {}×{} and {MAX_IMAGE_SIDE}×{MAX_IMAGE_SIDE} pixels",
                size.0, size.1, min.0, min.1
            ),
        });
    }
    Ok(())
}
