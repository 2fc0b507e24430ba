//! Figures: one description of a plot, written both as `NAME.png` and `NAME.svg`.
//!
//! The layer is deliberately small. A [`Figure`] is a set of [`Series`] on two axes (each
//! linear or logarithmic); a [`Heatmap`] is a matrix of values drawn as coloured cells with
//! a colour bar (a kymograph when the columns are time). Both are plain data: build them,
//! then call `save(dir, stem)`, which draws the same description on plotters' bitmap and
//! SVG backends and writes each file atomically (to a temporary name, then renamed), so an
//! interrupted program never leaves a half-written plot behind.
//!
//! Input is checked before anything is drawn: mismatched lengths, a figure with nothing
//! finite to draw or an invalid range are a [`PlotError`], never a panic. Non-finite values
//! (and values ≤ 0 on a logarithmic axis) are skipped point by point.
//!
//! Fonts are the embedded DejaVu Sans ([`ensure_fonts`]), so nothing depends on the
//! system's fonts or fontconfig. Plotters' bitmap text does not place combining marks:
//! "D̃" comes out as "D˜" in the PNG (the SVG is fine), so prefer labels such as
//! "D_φ / kT"; precomposed characters, Greek letters, sub- and superscript digits work.
//!
//! To add a kind of series: add a variant to [`SeriesKind`], a constructor on [`Series`],
//! its drawing in `PreparedFigure::draw_series` and its legend mark in `set_legend_mark`. To add a colour map:
//! add a variant to [`Colormap`] and its formula in [`Colormap::color`]. The diverging
//! map and the PNG encoder here are shared with the 3D renderer (`render.rs`).

use plotters::chart::SeriesAnno;
use plotters::coord::ranged1d::{
    KeyPointHint, KeyPointWeight, NoDefaultFormatting, Ranged, ValueFormatter,
};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;
use std::fs;
use std::io;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// An RGB colour, 8 bits per channel.
pub type Rgb = [u8; 3];

/// The default colour cycle (matplotlib's "tab10"), used for series without a colour.
pub const PALETTE: [Rgb; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

/// Largest accepted image side in pixels (guards against absurd allocations).
pub const MAX_IMAGE_SIDE: u32 = 16_384;

/// Most cells a heat map draws along each axis; larger matrices are averaged into bins.
pub const MAX_HEATMAP_CELLS: usize = 600;

/// Everything that can go wrong while making a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Nothing finite (and, on a log axis, positive) to draw.
    #[error("figure `{0}` has no finite data to draw")]
    NoData(String),
    /// The description is inconsistent (lengths, ranges, sizes, names).
    #[error("invalid figure `{figure}`: {reason}")]
    Invalid {
        /// Title (or file stem) of the figure.
        figure: String,
        /// What is wrong.
        reason: String,
    },
    /// The embedded fonts could not be registered with plotters.
    #[error("cannot register the embedded DejaVu fonts")]
    Fonts,
    /// A plotters backend failed while drawing.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// Writing or renaming an output file failed.
    #[error("cannot write `{path}`: {source}")]
    Io {
        /// The file being written.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: io::Error,
    },
}

fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// Registers the embedded DejaVu Sans faces as plotters' `"sans-serif"` family (once per
/// process; later calls return the first call's outcome).
pub fn ensure_fonts() -> Result<(), PlotError> {
    static FONTS: OnceLock<bool> = OnceLock::new();
    let ok = *FONTS.get_or_init(|| {
        let faces: [(FontStyle, &'static [u8]); 4] = [
            (FontStyle::Normal, dejavu::sans::regular()),
            (FontStyle::Bold, dejavu::sans::bold()),
            (FontStyle::Oblique, dejavu::sans::oblique()),
            (FontStyle::Italic, dejavu::sans::oblique()),
        ];
        faces.into_iter().all(|(style, bytes)| {
            plotters::style::register_font("sans-serif", style, bytes).is_ok()
        })
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Fonts)
    }
}

/// The blue–white–red diverging map (ColorBrewer RdBu, reversed): `t = 0` is dark blue,
/// `t = 0.5` white, `t = 1` dark red. `t` is clamped to [0, 1]; a non-finite `t` gives
/// the neutral grey [`MISSING_COLOR`].
pub fn diverging_color(t: f64) -> Rgb {
    const ANCHORS: [Rgb; 9] = [
        [33, 102, 172],
        [67, 147, 195],
        [146, 197, 222],
        [209, 229, 240],
        [247, 247, 247],
        [253, 219, 199],
        [244, 165, 130],
        [214, 96, 77],
        [178, 24, 43],
    ];
    interpolate(&ANCHORS, t)
}

/// Colour of a value that is missing or not finite.
pub const MISSING_COLOR: Rgb = [190, 190, 190];

fn interpolate(anchors: &[Rgb], t: f64) -> Rgb {
    if !t.is_finite() || anchors.is_empty() {
        return MISSING_COLOR;
    }
    let t = t.clamp(0.0, 1.0) * (anchors.len() - 1) as f64;
    let i = (t.floor() as usize).min(anchors.len().saturating_sub(2));
    let f = t - i as f64;
    let a = anchors[i];
    let b = anchors[(i + 1).min(anchors.len() - 1)];
    let mix = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * f).round() as u8;
    [mix(a[0], b[0]), mix(a[1], b[1]), mix(a[2], b[2])]
}

/// A colour map for heat maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Colormap {
    /// Blue–white–red ([`diverging_color`]), for signed quantities such as a hinge sine.
    #[default]
    Diverging,
    /// Viridis, for positive quantities.
    Viridis,
}

impl Colormap {
    /// The colour of `t` in [0, 1] (clamped; non-finite gives [`MISSING_COLOR`]).
    pub fn color(self, t: f64) -> Rgb {
        match self {
            Colormap::Diverging => diverging_color(t),
            Colormap::Viridis => {
                const ANCHORS: [Rgb; 9] = [
                    [68, 1, 84],
                    [71, 44, 122],
                    [59, 81, 139],
                    [44, 113, 142],
                    [33, 144, 141],
                    [39, 173, 129],
                    [92, 200, 99],
                    [170, 220, 50],
                    [253, 231, 37],
                ];
                interpolate(&ANCHORS, t)
            }
        }
    }
}

/// How a series is drawn. Error bars are drawn for any kind whose series has `yerr`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SeriesKind {
    /// A solid polyline through the points in the given order.
    #[default]
    Line,
    /// A dashed polyline (fits, theory curves).
    DashedLine,
    /// Filled circular markers.
    Points,
    /// Hollow circles, larger than [`SeriesKind::Points`], for marking selected points
    /// on top of another series (e.g. transition states in red).
    Circles,
    /// A histogram: `xs` are bin centres (increasing), `ys` the bar heights; bin edges lie
    /// halfway between neighbouring centres.
    Histogram,
}

/// One named data series of a [`Figure`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend entry; an empty name keeps the series out of the legend.
    pub name: String,
    /// How the series is drawn.
    pub kind: SeriesKind,
    /// Abscissae.
    pub xs: Vec<f64>,
    /// Ordinates, as many as `xs`.
    pub ys: Vec<f64>,
    /// Symmetric one-sigma error of each ordinate, drawn as vertical bars; entries that
    /// are negative or not finite get no bar.
    pub yerr: Option<Vec<f64>>,
    /// Colour; `None` takes the next colour of [`PALETTE`].
    pub color: Option<Rgb>,
}

impl Series {
    fn with_kind(kind: SeriesKind, name: &str, xs: Vec<f64>, ys: Vec<f64>) -> Self {
        Series {
            name: name.to_string(),
            kind,
            xs,
            ys,
            yerr: None,
            color: None,
        }
    }

    /// A solid line.
    pub fn line(name: &str, xs: Vec<f64>, ys: Vec<f64>) -> Self {
        Self::with_kind(SeriesKind::Line, name, xs, ys)
    }

    /// A dashed line.
    pub fn dashed(name: &str, xs: Vec<f64>, ys: Vec<f64>) -> Self {
        Self::with_kind(SeriesKind::DashedLine, name, xs, ys)
    }

    /// Filled markers.
    pub fn points(name: &str, xs: Vec<f64>, ys: Vec<f64>) -> Self {
        Self::with_kind(SeriesKind::Points, name, xs, ys)
    }

    /// Hollow circles marking points.
    pub fn circles(name: &str, xs: Vec<f64>, ys: Vec<f64>) -> Self {
        Self::with_kind(SeriesKind::Circles, name, xs, ys)
    }

    /// A histogram over bin centres `xs`.
    pub fn histogram(name: &str, centres: Vec<f64>, heights: Vec<f64>) -> Self {
        Self::with_kind(SeriesKind::Histogram, name, centres, heights)
    }

    /// The same series with error bars.
    pub fn with_errors(mut self, yerr: Vec<f64>) -> Self {
        self.yerr = Some(yerr);
        self
    }

    /// The same series in a given colour.
    pub fn with_color(mut self, color: Rgb) -> Self {
        self.color = Some(color);
        self
    }
}

/// Where the legend sits inside the plotting area.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// Top right corner.
    #[default]
    UpperRight,
    /// Top left corner.
    UpperLeft,
    /// Bottom right corner.
    LowerRight,
    /// Bottom left corner.
    LowerLeft,
    /// No legend.
    None,
}

/// A 2D plot of one or more series. `save` writes `STEM.png` and `STEM.svg`.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title above the plot; may be empty.
    pub title: String,
    /// Label of the horizontal axis.
    pub x_label: String,
    /// Label of the vertical axis.
    pub y_label: String,
    /// Logarithmic horizontal axis (non-positive values are skipped).
    pub x_log: bool,
    /// Logarithmic vertical axis (non-positive values are skipped).
    pub y_log: bool,
    /// The data, drawn in order (later series on top).
    pub series: Vec<Series>,
    /// Fixed horizontal range; `None` fits the data with padding.
    pub x_range: Option<(f64, f64)>,
    /// Fixed vertical range; `None` fits the data with padding.
    pub y_range: Option<(f64, f64)>,
    /// Make one unit the same length on both axes (linear axes only), e.g. for the end
    /// point's path in the XY plane. The fitted ranges are widened to achieve it.
    pub equal_aspect: bool,
    /// Legend placement.
    pub legend: LegendPosition,
    /// Image size in pixels (SVG user units).
    pub size: (u32, u32),
}

impl Default for Figure {
    fn default() -> Self {
        Figure {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            x_log: false,
            y_log: false,
            series: Vec::new(),
            x_range: None,
            y_range: None,
            equal_aspect: false,
            legend: LegendPosition::UpperRight,
            size: (1000, 700),
        }
    }
}

/// How a heat map's values are mapped onto its colour map.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ColorRange {
    /// From the smallest to the largest finite value.
    Auto,
    /// Symmetric about zero, ±(largest finite |value|): white is zero on the diverging map.
    #[default]
    Symmetric,
    /// A fixed range (low, high), low < high; values outside are clamped.
    Fixed(f64, f64),
}

/// A matrix of values drawn as coloured cells, with a colour bar: for example a
/// kymograph of the hinge sine with one row per dimer ring and one column per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    /// Title above the plot; may be empty.
    pub title: String,
    /// Label of the horizontal axis (the columns, e.g. time).
    pub x_label: String,
    /// Label of the vertical axis (the rows).
    pub y_label: String,
    /// Label along the colour bar.
    pub colorbar_label: String,
    /// Number of rows; row 0 is drawn at the bottom.
    pub n_rows: usize,
    /// Number of columns; column 0 is drawn on the left.
    pub n_cols: usize,
    /// Row-major values, `values[row * n_cols + col]`; non-finite cells are grey.
    pub values: Vec<f64>,
    /// Horizontal coordinates of the left edge of column 0 and the right edge of the last.
    pub x_extent: (f64, f64),
    /// Vertical coordinates of the bottom edge of row 0 and the top edge of the last.
    pub y_extent: (f64, f64),
    /// Mapping of values onto colours.
    pub color_range: ColorRange,
    /// The colour map.
    pub colormap: Colormap,
    /// Image size in pixels (SVG user units).
    pub size: (u32, u32),
}

impl Default for Heatmap {
    fn default() -> Self {
        Heatmap {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            colorbar_label: String::new(),
            n_rows: 0,
            n_cols: 0,
            values: Vec::new(),
            x_extent: (0.0, 1.0),
            y_extent: (0.0, 1.0),
            color_range: ColorRange::Symmetric,
            colormap: Colormap::Diverging,
            size: (1000, 600),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Axes: one concrete plotters coordinate for linear and logarithmic axes, with our own
// tick choice and labels (plotters' log axis labels every value as "100.0").

/// One axis: its range, scale and precomputed ticks.
#[derive(Debug, Clone)]
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
    major: Vec<f64>,
    minor: Vec<f64>,
    /// Decimals of linear tick labels.
    decimals: usize,
    /// Linear tick labels in scientific notation (huge or tiny values).
    scientific: bool,
    /// A log axis too narrow for mantissa ticks, ticked and labelled like a linear one.
    linear_labels: bool,
}

/// 1, 2 or 5 times a power of ten, the smallest such ≥ `x` (x > 0).
fn nice_step(x: f64) -> f64 {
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
    fn new(lo: f64, hi: f64, log: bool) -> Self {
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

    fn linear_ticks(&mut self) {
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

    fn log_ticks(&mut self) {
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
    fn fine_log_ticks(&self) -> Vec<f64> {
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

    fn fraction(&self, v: f64) -> f64 {
        if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }

    /// Value into the axis' linear working space (log10 on a log axis).
    fn value_to_space(&self, v: f64) -> f64 {
        if self.log {
            v.log10()
        } else {
            v
        }
    }

    fn space_to_value(&self, u: f64) -> f64 {
        if self.log {
            10f64.powf(u)
        } else {
            u
        }
    }

    /// The tick label of `v`, with a typographic minus sign.
    fn label(&self, v: f64) -> String {
        self.plain_label(v).replace('-', "−")
    }

    fn plain_label(&self, v: f64) -> String {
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
fn decimals_of(v: f64) -> usize {
    (0..6)
        .find(|&d| {
            let f = 10f64.powi(d as i32);
            ((v * f).round() / f - v).abs() <= 1e-9 * v.abs().max(1e-300)
        })
        .unwrap_or(6)
}

fn superscript(n: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if n < 0 {
        s.push('⁻');
    }
    for c in n.unsigned_abs().to_string().bytes() {
        s.push(DIGITS[(c - b'0') as usize]);
    }
    s
}

fn format_scientific(v: f64) -> String {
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

fn format_log_tick(v: f64) -> String {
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
fn fit_range(values: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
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

fn check_range(figure: &str, what: &str, r: (f64, f64), log: bool) -> Result<(), PlotError> {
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

fn check_size(figure: &str, size: (u32, u32), min: (u32, u32)) -> Result<(), PlotError> {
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

// ---------------------------------------------------------------------------------------
// Layout shared by figures and heat maps.

const MARGIN: u32 = 18;
const X_LABEL_AREA: u32 = 62;
const Y_LABEL_AREA: u32 = 92;
const TITLE_SIZE: f64 = 26.0;
const DESC_SIZE: f64 = 21.0;
const TICK_SIZE: f64 = 17.0;
const LEGEND_SIZE: f64 = 17.0;
const AXIS_COLOR: RGBColor = RGBColor(40, 40, 40);
const GRID_MAJOR: RGBColor = RGBColor(222, 222, 222);
const GRID_MINOR: RGBColor = RGBColor(241, 241, 241);

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

fn font(size: f64) -> TextStyle<'static> {
    ("sans-serif", size).into_font().color(&AXIS_COLOR)
}

/// The title strip (if any) and the rest of `root`.
fn split_title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, PlotError> {
    if title.is_empty() {
        Ok(root.clone())
    } else {
        root.titled(title, ("sans-serif", TITLE_SIZE).into_font().color(&BLACK))
            .map_err(draw_err)
    }
}

/// Clips the segment a–b (in the axes' working space) to the box; Liang–Barsky.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    bx: (f64, f64),
    by: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [
        (-dx, a.0 - bx.0),
        (dx, bx.1 - a.0),
        (-dy, a.1 - by.0),
        (dy, by.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

// ---------------------------------------------------------------------------------------
// Figure

/// A figure checked and with its axes fixed, ready to draw on any backend.
struct PreparedFigure<'a> {
    fig: &'a Figure,
    x: Axis,
    y: Axis,
    colors: Vec<Rgb>,
}

impl Figure {
    /// A figure with the given title and axis labels and the default settings.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Figure {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            ..Figure::default()
        }
    }

    /// The same figure with one more series.
    pub fn with(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    fn name(&self) -> String {
        if self.title.is_empty() {
            "(untitled)".to_string()
        } else {
            self.title.clone()
        }
    }

    fn invalid(&self, reason: String) -> PlotError {
        PlotError::Invalid {
            figure: self.name(),
            reason,
        }
    }

    fn usable(&self, x: f64, y: f64) -> bool {
        x.is_finite() && y.is_finite() && (!self.x_log || x > 0.0) && (!self.y_log || y > 0.0)
    }

    fn prepare(&self) -> Result<PreparedFigure<'_>, PlotError> {
        check_size(&self.name(), self.size, (200, 150))?;
        for (i, s) in self.series.iter().enumerate() {
            if s.xs.len() != s.ys.len() {
                return Err(self.invalid(format!(
                    "series {i} `{}` has {} x values but {} y values",
                    s.name,
                    s.xs.len(),
                    s.ys.len()
                )));
            }
            if let Some(e) = &s.yerr {
                if e.len() != s.ys.len() {
                    return Err(self.invalid(format!(
                        "series {i} `{}` has {} y values but {} errors",
                        s.name,
                        s.ys.len(),
                        e.len()
                    )));
                }
            }
        }
        if self.equal_aspect && (self.x_log || self.y_log) {
            return Err(self.invalid("equal_aspect needs two linear axes".to_string()));
        }
        let usable_points = || {
            self.series.iter().flat_map(|s| {
                s.xs.iter()
                    .zip(&s.ys)
                    .filter(|(x, y)| self.usable(**x, **y))
                    .map(|(x, y)| (*x, *y))
            })
        };
        if usable_points().next().is_none() {
            return Err(PlotError::NoData(self.name()));
        }
        let x_range = match self.x_range {
            Some(r) => r,
            None => fit_range(self.x_values_for_range(), self.x_log)
                .ok_or_else(|| PlotError::NoData(self.name()))?,
        };
        let y_range = match self.y_range {
            Some(r) => r,
            None => fit_range(self.y_values_for_range(), self.y_log)
                .ok_or_else(|| PlotError::NoData(self.name()))?,
        };
        check_range(&self.name(), "x", x_range, self.x_log)?;
        check_range(&self.name(), "y", y_range, self.y_log)?;
        let (x_range, y_range) = if self.equal_aspect {
            self.equalise(x_range, y_range)
        } else {
            (x_range, y_range)
        };
        let mut next = 0;
        let colors = self
            .series
            .iter()
            .map(|s| {
                s.color.unwrap_or_else(|| {
                    let c = PALETTE[next % PALETTE.len()];
                    next += 1;
                    c
                })
            })
            .collect();
        Ok(PreparedFigure {
            fig: self,
            x: Axis::new(x_range.0, x_range.1, self.x_log),
            y: Axis::new(y_range.0, y_range.1, self.y_log),
            colors,
        })
    }

    /// Abscissae that the fitted range must show: the usable points, and for histograms
    /// their outer bin edges.
    fn x_values_for_range(&self) -> impl Iterator<Item = f64> + '_ {
        self.series.iter().flat_map(move |s| {
            let pts: Vec<f64> =
                s.xs.iter()
                    .zip(&s.ys)
                    .filter(|(x, y)| self.usable(**x, **y))
                    .map(|(x, _)| *x)
                    .collect();
            let mut extra = Vec::new();
            if s.kind == SeriesKind::Histogram {
                if let Some(bars) = histogram_bars(s, self) {
                    if let (Some(f), Some(l)) = (bars.first(), bars.last()) {
                        extra.push(f.0);
                        extra.push(l.1);
                    }
                }
            }
            pts.into_iter().chain(extra)
        })
    }

    /// Ordinates the fitted range must show: points, error bar ends, histogram baselines.
    fn y_values_for_range(&self) -> impl Iterator<Item = f64> + '_ {
        self.series.iter().flat_map(move |s| {
            let mut v = Vec::new();
            for (i, (x, y)) in s.xs.iter().zip(&s.ys).enumerate() {
                if !self.usable(*x, *y) {
                    continue;
                }
                v.push(*y);
                if let Some(e) = s.yerr.as_ref().and_then(|e| e.get(i)) {
                    if e.is_finite() && *e >= 0.0 {
                        v.push(y + e);
                        if !self.y_log || y - e > 0.0 {
                            v.push(y - e);
                        }
                    }
                }
            }
            if s.kind == SeriesKind::Histogram && !self.y_log && !v.is_empty() {
                v.push(0.0);
            }
            v
        })
    }

    /// Widens one range so that a unit has the same length in pixels on both axes.
    fn equalise(&self, x: (f64, f64), y: (f64, f64)) -> ((f64, f64), (f64, f64)) {
        let (pw, ph) = self.plot_pixels();
        let (sx, sy) = ((x.1 - x.0) / pw, (y.1 - y.0) / ph);
        if sx > sy {
            let c = 0.5 * (y.0 + y.1);
            let h = 0.5 * sx * ph;
            (x, (c - h, c + h))
        } else {
            let c = 0.5 * (x.0 + x.1);
            let h = 0.5 * sy * pw;
            ((c - h, c + h), y)
        }
    }

    /// Size of the plotting area in pixels, from the fixed layout.
    fn plot_pixels(&self) -> (f64, f64) {
        let title = if self.title.is_empty() {
            0.0
        } else {
            // plotters' `titled` reserves the text height plus a small gap.
            TITLE_SIZE * 1.4
        };
        let w = self.size.0 as f64 - 2.0 * MARGIN as f64 - Y_LABEL_AREA as f64;
        let h = self.size.1 as f64 - 2.0 * MARGIN as f64 - X_LABEL_AREA as f64 - title;
        (w.max(1.0), h.max(1.0))
    }

    /// Writes `dir/STEM.png` and `dir/STEM.svg` and returns their paths.
    pub fn save(&self, dir: &Path, stem: &str) -> Result<Vec<PathBuf>, PlotError> {
        let prepared = self.prepare()?;
        ensure_fonts()?;
        save_both(dir, stem, self.size, &prepared)
    }
}

/// The bars of a histogram series as (left, right, height), skipping unusable bins.
fn histogram_bars(s: &Series, fig: &Figure) -> Option<Vec<(f64, f64, f64)>> {
    let n = s.xs.len();
    if n == 0 {
        return None;
    }
    let log = fig.x_log;
    let space = |v: f64| if log { v.log10() } else { v };
    let back = |u: f64| if log { 10f64.powf(u) } else { u };
    let mut bars = Vec::new();
    for i in 0..n {
        let (x, y) = (s.xs[i], s.ys[i]);
        if !fig.usable(x, y) {
            continue;
        }
        let u = space(x);
        let left = (i > 0 && fig.usable(s.xs[i - 1], 1.0)).then(|| 0.5 * (u + space(s.xs[i - 1])));
        let right =
            (i + 1 < n && fig.usable(s.xs[i + 1], 1.0)).then(|| 0.5 * (u + space(s.xs[i + 1])));
        let (l, r) = match (left, right) {
            (Some(l), Some(r)) => (l, r),
            (Some(l), None) => (l, 2.0 * u - l),
            (None, Some(r)) => (2.0 * u - r, r),
            (None, None) => (u - 0.5, u + 0.5),
        };
        bars.push((back(l.min(r)), back(l.max(r)), y));
    }
    Some(bars)
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Axis, Axis>>;

/// Gives a series its legend mark. Each kind gets its own closure because plotters'
/// boxed elements would tie the legend to `'static` backends.
fn set_legend_mark<DB: DrawingBackend>(
    ann: &mut SeriesAnno<'_, DB>,
    kind: SeriesKind,
    color: RGBColor,
) {
    let line = color.stroke_width(3);
    match kind {
        SeriesKind::Line => {
            ann.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], line));
        }
        SeriesKind::DashedLine => {
            ann.legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 24, y)], 8, 5, line));
        }
        SeriesKind::Points => {
            ann.legend(move |(x, y)| Circle::new((x + 12, y), 4, color.filled()));
        }
        SeriesKind::Circles => {
            ann.legend(move |(x, y)| Circle::new((x + 12, y), 7, color.stroke_width(2)));
        }
        SeriesKind::Histogram => {
            ann.legend(move |(x, y)| {
                Rectangle::new([(x + 2, y - 6), (x + 22, y + 6)], color.mix(0.5).filled())
            });
        }
    }
}

/// Draws a thin box around the plotting area (plotters draws only the left and bottom axes).
fn draw_frame<DB: DrawingBackend>(chart: &Chart<'_, DB>) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let area = chart.plotting_area().strip_coord_spec();
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (w as i32 - 1, h as i32 - 1);
    area.draw(&PathElement::new(
        vec![(0, h), (0, 0), (w, 0), (w, h), (0, h)],
        AXIS_COLOR.stroke_width(1),
    ))
    .map_err(draw_err)
}

/// Something that draws itself on any plotters backend.
trait Drawable {
    fn draw<'a, DB: DrawingBackend + 'a>(
        &self,
        root: &'a DrawingArea<DB, Shift>,
    ) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static;
}

impl Drawable for PreparedFigure<'_> {
    fn draw<'a, DB: DrawingBackend + 'a>(
        &self,
        root: &'a DrawingArea<DB, Shift>,
    ) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static,
    {
        let fig = self.fig;
        root.fill(&WHITE).map_err(draw_err)?;
        let area = split_title(root, &fig.title)?;
        let mut chart = ChartBuilder::on(&area)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(self.x.clone(), self.y.clone())
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc(fig.x_label.as_str())
            .y_desc(fig.y_label.as_str())
            .axis_desc_style(font(DESC_SIZE))
            .label_style(font(TICK_SIZE))
            .axis_style(AXIS_COLOR.stroke_width(1))
            .bold_line_style(GRID_MAJOR.stroke_width(1))
            .light_line_style(GRID_MINOR.stroke_width(1))
            .set_all_tick_mark_size(6)
            .draw()
            .map_err(draw_err)?;
        let mut any_label = false;
        for (s, color) in fig.series.iter().zip(&self.colors) {
            let color = rgb(*color);
            let drawn = self.draw_series(&mut chart, s, color)?;
            if let (Some(ann), false) = (drawn, s.name.is_empty()) {
                ann.label(s.name.as_str());
                set_legend_mark(ann, s.kind, color);
                any_label = true;
            }
        }
        draw_frame(&chart)?;
        let position = match fig.legend {
            LegendPosition::UpperRight => Some(SeriesLabelPosition::UpperRight),
            LegendPosition::UpperLeft => Some(SeriesLabelPosition::UpperLeft),
            LegendPosition::LowerRight => Some(SeriesLabelPosition::LowerRight),
            LegendPosition::LowerLeft => Some(SeriesLabelPosition::LowerLeft),
            LegendPosition::None => None,
        };
        if let (Some(position), true) = (position, any_label) {
            chart
                .configure_series_labels()
                .position(position)
                .margin(12)
                .legend_area_size(34)
                .label_font(font(LEGEND_SIZE))
                .background_style(WHITE.mix(0.9))
                .border_style(RGBColor(170, 170, 170))
                .draw()
                .map_err(draw_err)?;
        }
        root.present().map_err(draw_err)
    }
}

/// Draws one polyline of a line series, solid or dashed.
fn draw_line<'c, 'b, DB: DrawingBackend + 'b>(
    chart: &'c mut Chart<'b, DB>,
    line: Vec<(f64, f64)>,
    kind: SeriesKind,
    color: RGBColor,
) -> Result<&'c mut SeriesAnno<'b, DB>, PlotError>
where
    DB::ErrorType: 'static,
{
    let style = color.stroke_width(2);
    if kind == SeriesKind::DashedLine {
        chart
            .draw_series(DashedLineSeries::new(line, 12, 7, style))
            .map_err(draw_err)
    } else {
        chart
            .draw_series(LineSeries::new(line, style))
            .map_err(draw_err)
    }
}

impl PreparedFigure<'_> {
    /// Polylines of the usable points, split at unusable ones and clipped to the axes.
    fn polylines(&self, s: &Series) -> Vec<Vec<(f64, f64)>> {
        let (bx, by) = (
            (
                self.x.value_to_space(self.x.lo),
                self.x.value_to_space(self.x.hi),
            ),
            (
                self.y.value_to_space(self.y.lo),
                self.y.value_to_space(self.y.hi),
            ),
        );
        let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut current: Vec<(f64, f64)> = Vec::new();
        let mut prev: Option<(f64, f64)> = None;
        for (x, y) in s.xs.iter().zip(&s.ys) {
            if !self.fig.usable(*x, *y) {
                prev = None;
                if current.len() > 1 {
                    out.push(std::mem::take(&mut current));
                }
                current.clear();
                continue;
            }
            let p = (self.x.value_to_space(*x), self.y.value_to_space(*y));
            if let Some(q) = prev {
                match clip_segment(q, p, bx, by) {
                    Some((a, b)) => {
                        let a = (self.x.space_to_value(a.0), self.y.space_to_value(a.1));
                        let b = (self.x.space_to_value(b.0), self.y.space_to_value(b.1));
                        if current.last() != Some(&a) {
                            if current.len() > 1 {
                                out.push(std::mem::take(&mut current));
                            }
                            current.clear();
                            current.push(a);
                        }
                        current.push(b);
                    }
                    None => {
                        if current.len() > 1 {
                            out.push(std::mem::take(&mut current));
                        }
                        current.clear();
                    }
                }
            }
            prev = Some(p);
        }
        if current.len() > 1 {
            out.push(current);
        }
        out
    }

    fn inside(&self, x: f64, y: f64) -> bool {
        self.fig.usable(x, y)
            && x >= self.x.lo
            && x <= self.x.hi
            && y >= self.y.lo
            && y <= self.y.hi
    }

    /// Draws one series; returns its legend annotation if it drew anything.
    fn draw_series<'c, 'b, DB: DrawingBackend + 'b>(
        &self,
        chart: &'c mut Chart<'b, DB>,
        s: &Series,
        color: RGBColor,
    ) -> Result<Option<&'c mut SeriesAnno<'b, DB>>, PlotError>
    where
        DB::ErrorType: 'static,
    {
        if let Some(errs) = &s.yerr {
            let bars: Vec<_> =
                s.xs.iter()
                    .zip(&s.ys)
                    .zip(errs)
                    .filter(|((x, y), e)| self.inside(**x, **y) && e.is_finite() && **e >= 0.0)
                    .map(|((x, y), e)| {
                        let lo = if self.y.log && y - e <= 0.0 {
                            self.y.lo
                        } else {
                            (y - e).max(self.y.lo)
                        };
                        let hi = (y + e).min(self.y.hi);
                        ErrorBar::new_vertical(*x, lo, *y, hi, color.stroke_width(2), 10)
                    })
                    .collect();
            chart.draw_series(bars).map_err(draw_err)?;
        }
        let anno = match s.kind {
            SeriesKind::Line | SeriesKind::DashedLine => {
                let mut lines = self.polylines(s);
                if lines.is_empty() {
                    // A lone usable point still shows, as a dot.
                    return self.draw_points(chart, s, color, SeriesKind::Points);
                }
                let Some(last) = lines.pop() else {
                    return Ok(None);
                };
                for line in lines {
                    draw_line(chart, line, s.kind, color)?;
                }
                Some(draw_line(chart, last, s.kind, color)?)
            }
            SeriesKind::Points | SeriesKind::Circles => {
                return self.draw_points(chart, s, color, s.kind)
            }
            SeriesKind::Histogram => {
                let base = if self.y.log {
                    self.y.lo
                } else {
                    0.0f64.max(self.y.lo)
                };
                let bars: Vec<(f64, f64, f64)> = histogram_bars(s, self.fig)
                    .unwrap_or_default()
                    .into_iter()
                    .filter_map(|(l, r, h)| {
                        let (l, r) = (l.max(self.x.lo), r.min(self.x.hi));
                        let h = h.clamp(self.y.lo, self.y.hi);
                        (l < r).then_some((l, r, h))
                    })
                    .collect();
                if bars.is_empty() {
                    None
                } else {
                    let fill = color.mix(0.35).filled();
                    chart
                        .draw_series(
                            bars.iter()
                                .map(|&(l, r, h)| Rectangle::new([(l, base), (r, h)], fill)),
                        )
                        .map_err(draw_err)?;
                    let mut outline = Vec::with_capacity(2 * bars.len() + 2);
                    outline.push((bars[0].0, base));
                    for (i, &(l, r, h)) in bars.iter().enumerate() {
                        if i > 0 && (bars[i - 1].1 - l).abs() > 1e-12 * l.abs().max(1.0) {
                            outline.push((bars[i - 1].1, base));
                            outline.push((l, base));
                        }
                        outline.push((l, h));
                        outline.push((r, h));
                    }
                    if let Some(last) = bars.last() {
                        outline.push((last.1, base));
                    }
                    Some(
                        chart
                            .draw_series(LineSeries::new(outline, color.stroke_width(2)))
                            .map_err(draw_err)?,
                    )
                }
            }
        };
        Ok(anno)
    }

    fn draw_points<'c, 'b, DB: DrawingBackend + 'b>(
        &self,
        chart: &'c mut Chart<'b, DB>,
        s: &Series,
        color: RGBColor,
        kind: SeriesKind,
    ) -> Result<Option<&'c mut SeriesAnno<'b, DB>>, PlotError>
    where
        DB::ErrorType: 'static,
    {
        let pts: Vec<(f64, f64)> =
            s.xs.iter()
                .zip(&s.ys)
                .filter(|(x, y)| self.inside(**x, **y))
                .map(|(x, y)| (*x, *y))
                .collect();
        if pts.is_empty() {
            return Ok(None);
        }
        let anno = if kind == SeriesKind::Circles {
            chart
                .draw_series(
                    pts.into_iter()
                        .map(|p| Circle::new(p, 7, color.stroke_width(2))),
                )
                .map_err(draw_err)?
        } else {
            chart
                .draw_series(pts.into_iter().map(|p| Circle::new(p, 4, color.filled())))
                .map_err(draw_err)?
        };
        Ok(Some(anno))
    }
}

// ---------------------------------------------------------------------------------------
// Heat map

struct PreparedHeatmap<'a> {
    map: &'a Heatmap,
    /// Binned cells, row-major, `rows × cols`.
    cells: Vec<f64>,
    rows: usize,
    cols: usize,
    lo: f64,
    hi: f64,
}

impl Heatmap {
    fn name(&self) -> String {
        if self.title.is_empty() {
            "(untitled heat map)".to_string()
        } else {
            self.title.clone()
        }
    }

    fn invalid(&self, reason: String) -> PlotError {
        PlotError::Invalid {
            figure: self.name(),
            reason,
        }
    }

    fn prepare(&self) -> Result<PreparedHeatmap<'_>, PlotError> {
        check_size(&self.name(), self.size, (300, 150))?;
        if self.n_rows == 0 || self.n_cols == 0 || self.values.is_empty() {
            return Err(PlotError::NoData(self.name()));
        }
        let expected = self.n_rows.checked_mul(self.n_cols);
        if expected != Some(self.values.len()) {
            return Err(self.invalid(format!(
                "{} values for {} rows × {} columns",
                self.values.len(),
                self.n_rows,
                self.n_cols
            )));
        }
        check_range(&self.name(), "x extent", self.x_extent, false)?;
        check_range(&self.name(), "y extent", self.y_extent, false)?;
        let finite = || self.values.iter().copied().filter(|v| v.is_finite());
        if finite().next().is_none() {
            return Err(PlotError::NoData(self.name()));
        }
        let (lo, hi) = match self.color_range {
            ColorRange::Fixed(lo, hi) => {
                check_range(&self.name(), "colour", (lo, hi), false)?;
                (lo, hi)
            }
            ColorRange::Symmetric => {
                let m = finite().fold(0.0f64, |m, v| m.max(v.abs()));
                let m = if m > 0.0 { m } else { 1.0 };
                (-m, m)
            }
            ColorRange::Auto => {
                let lo = finite().fold(f64::INFINITY, f64::min);
                let hi = finite().fold(f64::NEG_INFINITY, f64::max);
                if hi > lo {
                    (lo, hi)
                } else {
                    (lo - 1.0, hi + 1.0)
                }
            }
        };
        let rows = self.n_rows.min(MAX_HEATMAP_CELLS);
        let cols = self.n_cols.min(MAX_HEATMAP_CELLS);
        let mut sum = vec![0.0; rows * cols];
        let mut count = vec![0u32; rows * cols];
        for r in 0..self.n_rows {
            let br = r * rows / self.n_rows;
            for c in 0..self.n_cols {
                let v = self.values[r * self.n_cols + c];
                if v.is_finite() {
                    let bc = c * cols / self.n_cols;
                    sum[br * cols + bc] += v;
                    count[br * cols + bc] += 1;
                }
            }
        }
        let cells = sum
            .iter()
            .zip(&count)
            .map(|(s, n)| if *n > 0 { s / *n as f64 } else { f64::NAN })
            .collect();
        Ok(PreparedHeatmap {
            map: self,
            cells,
            rows,
            cols,
            lo,
            hi,
        })
    }

    /// Writes `dir/STEM.png` and `dir/STEM.svg` and returns their paths.
    pub fn save(&self, dir: &Path, stem: &str) -> Result<Vec<PathBuf>, PlotError> {
        let prepared = self.prepare()?;
        ensure_fonts()?;
        save_both(dir, stem, self.size, &prepared)
    }
}

const COLORBAR_AREA: u32 = 130;

impl Drawable for PreparedHeatmap<'_> {
    fn draw<'a, DB: DrawingBackend + 'a>(
        &self,
        root: &'a DrawingArea<DB, Shift>,
    ) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static,
    {
        let map = self.map;
        root.fill(&WHITE).map_err(draw_err)?;
        let area = split_title(root, &map.title)?;
        let width = area.dim_in_pixel().0;
        let (main, bar_area) = area.split_horizontally(width.saturating_sub(COLORBAR_AREA));
        let x = Axis::new(map.x_extent.0, map.x_extent.1, false);
        let y = Axis::new(map.y_extent.0, map.y_extent.1, false);
        let mut chart = ChartBuilder::on(&main)
            .margin(MARGIN)
            .margin_right(8)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(x, y)
            .map_err(draw_err)?;
        let (x0, x1) = map.x_extent;
        let (y0, y1) = map.y_extent;
        let (dx, dy) = ((x1 - x0) / self.cols as f64, (y1 - y0) / self.rows as f64);
        let span = self.hi - self.lo;
        let cells = (0..self.rows).flat_map(|r| {
            (0..self.cols).map(move |c| {
                let v = self.cells[r * self.cols + c];
                let col = map.colormap.color((v - self.lo) / span);
                Rectangle::new(
                    [
                        (x0 + c as f64 * dx, y0 + r as f64 * dy),
                        (x0 + (c + 1) as f64 * dx, y0 + (r + 1) as f64 * dy),
                    ],
                    rgb(col).filled(),
                )
            })
        });
        chart.draw_series(cells).map_err(draw_err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(map.x_label.as_str())
            .y_desc(map.y_label.as_str())
            .axis_desc_style(font(DESC_SIZE))
            .label_style(font(TICK_SIZE))
            .axis_style(AXIS_COLOR.stroke_width(1))
            .set_all_tick_mark_size(6)
            .draw()
            .map_err(draw_err)?;
        draw_frame(&chart)?;
        let (_, py) = chart.plotting_area().get_pixel_range();
        let (bx, _) = bar_area.get_pixel_range();
        self.draw_colorbar(root, bx.start + 14, py)?;
        root.present().map_err(draw_err)
    }
}

impl PreparedHeatmap<'_> {
    /// A vertical colour bar at pixel column `left`, spanning the plot's pixel rows.
    fn draw_colorbar<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        left: i32,
        rows: Range<i32>,
    ) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static,
    {
        const BAR_WIDTH: i32 = 24;
        let (top, bottom) = (rows.start, rows.end);
        let height = (bottom - top).max(1);
        let steps = height.clamp(2, 256);
        for i in 0..steps {
            let y_hi = bottom - (i * height) / steps;
            let y_lo = bottom - ((i + 1) * height) / steps;
            let t = (i as f64 + 0.5) / steps as f64;
            let c = rgb(self.map.colormap.color(t));
            root.draw(&Rectangle::new(
                [(left, y_lo), (left + BAR_WIDTH, y_hi)],
                c.filled(),
            ))
            .map_err(draw_err)?;
        }
        root.draw(&Rectangle::new(
            [(left, top), (left + BAR_WIDTH, bottom)],
            AXIS_COLOR.stroke_width(1),
        ))
        .map_err(draw_err)?;
        let axis = Axis::new(self.lo, self.hi, false);
        let label_style = font(TICK_SIZE).pos(Pos::new(HPos::Left, VPos::Center));
        for v in &axis.major {
            let f = (v - self.lo) / (self.hi - self.lo);
            let y = bottom - (f * height as f64).round() as i32;
            root.draw(&PathElement::new(
                vec![(left + BAR_WIDTH, y), (left + BAR_WIDTH + 5, y)],
                AXIS_COLOR.stroke_width(1),
            ))
            .map_err(draw_err)?;
            root.draw(&Text::new(
                axis.label(*v),
                (left + BAR_WIDTH + 8, y),
                label_style.clone(),
            ))
            .map_err(draw_err)?;
        }
        if !self.map.colorbar_label.is_empty() {
            let style = font(DESC_SIZE)
                .transform(FontTransform::Rotate270)
                .pos(Pos::new(HPos::Center, VPos::Center));
            root.draw(&Text::new(
                self.map.colorbar_label.clone(),
                (left + BAR_WIDTH + 76, (top + bottom) / 2),
                style,
            ))
            .map_err(draw_err)?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// Output files

fn check_stem(stem: &str) -> Result<(), PlotError> {
    let bad = stem.is_empty()
        || stem.starts_with('.')
        || stem.contains(['/', '\\'])
        || stem.chars().any(char::is_control);
    if bad {
        Err(PlotError::Invalid {
            figure: stem.to_string(),
            reason: "the file stem must be a plain, non-empty file name".to_string(),
        })
    } else {
        Ok(())
    }
}

/// The temporary name used while `path` (ending in `.EXT`) is written: `STEM.tmp.EXT`,
/// so that encoders that choose their format by extension still see `.EXT`.
pub fn temporary_path(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match path.extension() {
        Some(ext) => format!("{stem}.tmp.{}", ext.to_string_lossy()),
        None => format!("{stem}.tmp"),
    };
    path.with_file_name(name)
}

/// Writes `bytes` to `path` atomically: to [`temporary_path`] first, then renamed. An
/// error names `path` (not the temporary, which is removed).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    let tmp = temporary_path(path);
    fs::write(&tmp, bytes)
        .and_then(|()| fs::rename(&tmp, path))
        .map_err(|source| {
            let _ = fs::remove_file(&tmp);
            PlotError::Io {
                path: path.to_path_buf(),
                source,
            }
        })
}

/// Encodes an RGB buffer (`width × height × 3` bytes, rows top to bottom) as a PNG file,
/// atomically.
pub fn write_png_atomic(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), PlotError> {
    let expected = width as usize * height as usize * 3;
    if width == 0 || height == 0 || rgb.len() != expected {
        return Err(PlotError::Invalid {
            figure: path.display().to_string(),
            reason: format!(
                "an RGB buffer of {}×{} needs {expected} bytes, got {}",
                width,
                height,
                rgb.len()
            ),
        });
    }
    if !path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        return Err(PlotError::Invalid {
            figure: path.display().to_string(),
            reason: "a PNG file's name must end in .png".into(),
        });
    }
    // Encoded in memory (as plotters' bitmap backend would), so that a failed write is an
    // I/O error naming the file.
    use image::ImageEncoder as _;
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(rgb, width, height, image::ColorType::Rgb8)
        .map_err(|e| PlotError::Invalid {
            figure: path.display().to_string(),
            reason: format!("cannot encode the PNG: {e}"),
        })?;
    write_atomic(path, &bytes)
}

/// Draws one description on both backends and writes `STEM.png` and `STEM.svg`.
fn save_both(
    dir: &Path,
    stem: &str,
    size: (u32, u32),
    plot: &impl Drawable,
) -> Result<Vec<PathBuf>, PlotError> {
    check_stem(stem)?;
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));

    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        plot.draw(&root)?;
    }
    write_atomic(&svg, text.as_bytes())?;

    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        plot.draw(&root)?;
    }
    write_png_atomic(&png, size.0, size.1, &rgb)?;
    Ok(vec![png, svg])
}

#[cfg(test)]
/// Width and height from a PNG's IHDR, after checking the signature and every
/// chunk's CRC, and that the file ends with IEND.
pub(crate) fn png_dimensions(bytes: &[u8]) -> Result<(u32, u32), String> {
    const SIG: [u8; 8] = [137, 80, 78, 71, 13, 10, 26, 10];
    if bytes.len() < 33 || bytes[..8] != SIG {
        return Err("not a PNG".into());
    }
    let crc_table: Vec<u32> = (0..256u32)
        .map(|n| {
            (0..8).fold(n, |c, _| {
                if c & 1 == 1 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                }
            })
        })
        .collect();
    let crc = |data: &[u8]| {
        !data.iter().fold(!0u32, |c, b| {
            crc_table[((c ^ *b as u32) & 0xff) as usize] ^ (c >> 8)
        })
    };
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    let mut pos = 8;
    let mut size = None;
    let mut saw_idat = false;
    while pos + 12 <= bytes.len() {
        let len = be(&bytes[pos..]) as usize;
        let end = pos + 12 + len;
        if end > bytes.len() {
            return Err("truncated chunk".into());
        }
        let kind = &bytes[pos + 4..pos + 8];
        let body = &bytes[pos + 8..pos + 8 + len];
        if crc(&bytes[pos + 4..pos + 8 + len]) != be(&bytes[pos + 8 + len..]) {
            return Err(format!("bad CRC in {}", String::from_utf8_lossy(kind)));
        }
        match kind {
            b"IHDR" => size = Some((be(body), be(&body[4..]))),
            b"IDAT" => saw_idat = true,
            b"IEND" => {
                return match (size, saw_idat, end == bytes.len()) {
                    (Some(s), true, true) => Ok(s),
                    _ => Err("IHDR/IDAT missing or data after IEND".into()),
                }
            }
            _ => {}
        }
        pos = end;
    }
    Err("no IEND".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn power_law_figure() -> Figure {
        let ns = [7.0, 10.0, 13.0, 16.0, 20.0, 25.0];
        let d: Vec<f64> = ns.iter().map(|n: &f64| 3.0 * n.powf(-1.5)).collect();
        let err: Vec<f64> = d.iter().map(|v| 0.12 * v).collect();
        let fit_n: Vec<f64> = (0..50)
            .map(|i| 6.0 * (28.0f64 / 6.0).powf(i as f64 / 49.0))
            .collect();
        let fit: Vec<f64> = fit_n.iter().map(|n| 3.0 * n.powf(-1.5)).collect();
        Figure {
            x_log: true,
            y_log: true,
            ..Figure::new("Angular mobility", "N", "D̃_φ")
        }
        .with(Series::points("simulation", ns.to_vec(), d).with_errors(err))
        .with(Series::dashed("fit ∝ N^-1.5", fit_n, fit))
    }

    #[test]
    fn writes_png_and_svg_that_decode() {
        let dir = tempfile::tempdir().unwrap();
        let paths = power_law_figure().save(dir.path(), "mobility").unwrap();
        assert_eq!(paths.len(), 2);
        let png = fs::read(dir.path().join("mobility.png")).unwrap();
        assert_eq!(png_dimensions(&png).unwrap(), (1000, 700));
        let svg = fs::read_to_string(dir.path().join("mobility.svg")).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("Angular mobility") && svg.contains("simulation"));
        // No temporary file is left behind.
        let names: Vec<_> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
    }

    #[test]
    fn empty_and_inconsistent_data_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let empty = Figure::new("empty", "x", "y");
        assert!(matches!(
            empty.save(dir.path(), "e"),
            Err(PlotError::NoData(_))
        ));
        let nan = Figure::new("nan", "x", "y").with(Series::line("a", vec![f64::NAN], vec![1.0]));
        assert!(matches!(
            nan.save(dir.path(), "n"),
            Err(PlotError::NoData(_))
        ));
        let negative_log = Figure {
            y_log: true,
            ..Figure::new("log", "x", "y").with(Series::line("a", vec![1.0, 2.0], vec![-1.0, 0.0]))
        };
        assert!(matches!(
            negative_log.save(dir.path(), "l"),
            Err(PlotError::NoData(_))
        ));
        let mismatch =
            Figure::new("m", "x", "y").with(Series::line("a", vec![1.0, 2.0], vec![1.0]));
        assert!(matches!(
            mismatch.save(dir.path(), "m"),
            Err(PlotError::Invalid { .. })
        ));
        let bad_err = Figure::new("m", "x", "y")
            .with(Series::points("a", vec![1.0, 2.0], vec![1.0, 2.0]).with_errors(vec![0.1]));
        assert!(matches!(
            bad_err.save(dir.path(), "m"),
            Err(PlotError::Invalid { .. })
        ));
        let ok =
            Figure::new("ok", "x", "y").with(Series::line("a", vec![1.0, 2.0], vec![1.0, 3.0]));
        let bad_range = Figure {
            x_range: Some((2.0, 1.0)),
            ..ok.clone()
        };
        assert!(matches!(
            bad_range.save(dir.path(), "r"),
            Err(PlotError::Invalid { .. })
        ));
        assert!(matches!(
            ok.save(dir.path(), "../x"),
            Err(PlotError::Invalid { .. })
        ));
        assert!(matches!(
            ok.save(dir.path(), ""),
            Err(PlotError::Invalid { .. })
        ));
        let tiny = Figure {
            size: (0, 0),
            ..ok.clone()
        };
        assert!(matches!(
            tiny.save(dir.path(), "t"),
            Err(PlotError::Invalid { .. })
        ));
        // Nothing was written by the failed calls.
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn unusable_points_are_skipped_and_ranges_padded() {
        let fig = Figure {
            x_log: true,
            ..Figure::new("", "x", "y").with(Series::line(
                "",
                vec![-1.0, 0.0, 1.0, f64::INFINITY, 10.0, 100.0],
                vec![5.0, 5.0, 1.0, 2.0, f64::NAN, 3.0],
            ))
        };
        let p = fig.prepare().unwrap();
        // Usable: (1, 1) and (100, 3); padded by 5 % of two decades on the log axis.
        assert!((p.x.lo.log10() + 0.1).abs() < 1e-12, "{}", p.x.lo);
        assert!((p.x.hi.log10() - 2.1).abs() < 1e-12, "{}", p.x.hi);
        assert!((p.y.lo - 0.9).abs() < 1e-12 && (p.y.hi - 3.1).abs() < 1e-12);
        assert_eq!(p.x.major, vec![1.0, 10.0, 100.0]);
        // Unusable points leave gaps: (1, 1) and (100, 3) are not joined.
        assert!(p.polylines(&fig.series[0]).is_empty());
        let gap = Figure::new("", "", "").with(Series::line(
            "",
            vec![1.0, 2.0, 3.0, 4.0, 5.0],
            vec![1.0, 2.0, f64::NAN, 4.0, 5.0],
        ));
        let p = gap.prepare().unwrap();
        assert_eq!(
            p.polylines(&gap.series[0]),
            vec![vec![(1.0, 1.0), (2.0, 2.0)], vec![(4.0, 4.0), (5.0, 5.0)]]
        );
        // A constant series still gets a non-empty range.
        let flat = Figure::new("", "", "").with(Series::points("", vec![2.0, 2.0], vec![0.0, 0.0]));
        let p = flat.prepare().unwrap();
        assert!(p.x.lo < 2.0 && p.x.hi > 2.0 && p.y.lo < 0.0 && p.y.hi > 0.0);
    }

    #[test]
    fn error_bars_widen_the_range() {
        let fig = Figure::new("", "", "")
            .with(Series::points("", vec![0.0, 1.0], vec![1.0, 1.0]).with_errors(vec![0.5, 2.0]));
        let p = fig.prepare().unwrap();
        assert!(p.y.lo < -1.0 && p.y.hi > 3.0, "{:?}", (p.y.lo, p.y.hi));
    }

    #[test]
    fn equal_aspect_gives_equal_units() {
        let fig = Figure {
            equal_aspect: true,
            ..Figure::new("end point", "X", "Y").with(Series::points(
                "",
                vec![-1.0, 1.0],
                vec![-0.2, 0.2],
            ))
        };
        let p = fig.prepare().unwrap();
        let (pw, ph) = fig.plot_pixels();
        let sx = (p.x.hi - p.x.lo) / pw;
        let sy = (p.y.hi - p.y.lo) / ph;
        assert!((sx / sy - 1.0).abs() < 1e-12);
        let log = Figure { x_log: true, ..fig };
        assert!(matches!(log.prepare(), Err(PlotError::Invalid { .. })));
    }

    #[test]
    fn clipping_keeps_segments_inside() {
        let clipped = clip_segment((-1.0, 0.5), (2.0, 0.5), (0.0, 1.0), (0.0, 1.0)).unwrap();
        assert_eq!(clipped, ((0.0, 0.5), (1.0, 0.5)));
        assert!(clip_segment((-1.0, 2.0), (2.0, 2.0), (0.0, 1.0), (0.0, 1.0)).is_none());
    }

    #[test]
    fn tick_labels() {
        assert_eq!(format_log_tick(100.0), "100");
        assert_eq!(format_log_tick(0.01), "0.01");
        assert_eq!(format_log_tick(1e-5), "10⁻⁵");
        assert_eq!(format_log_tick(2e6), "2×10⁶");
        assert_eq!(format_scientific(2.5e-4), "2.5×10⁻⁴");
        let a = Axis::new(-0.13, 0.13, false);
        assert!(a.major.contains(&0.0));
        assert_eq!(a.label(0.05), "0.05");
        // Less than a decade: finer mantissas about evenly spread on the log scale,
        // rather than just 10 and 20 (or 8, 9, 10, 20).
        let narrow = Axis::new(6.0, 28.0, true);
        assert_eq!(narrow.major, vec![6.0, 8.0, 10.0, 14.0, 18.0, 25.0]);
        let fig8 = Axis::new(7.5, 21.0, true);
        assert_eq!(fig8.major, vec![8.0, 10.0, 12.0, 14.0, 16.0, 20.0]);
        assert_eq!(fig8.label(12.0), "12");
        let small = Axis::new(0.11, 0.33, true);
        assert!(small.major.contains(&0.12), "{:?}", small.major);
        assert_eq!(small.label(0.12), "0.12");
        let wide = Axis::new(0.5, 3000.0, true);
        assert_eq!(wide.major, vec![1.0, 10.0, 100.0, 1000.0]);
        let narrower = Axis::new(12.0, 18.0, true);
        assert_eq!(narrower.major, vec![12.0, 14.0, 16.0, 18.0]);
        let narrowest = Axis::new(12.0, 13.0, true);
        assert!(narrowest.major.len() >= 3);
        assert_eq!(narrower.label(14.0), "14");
    }

    #[test]
    fn diverging_map_is_blue_white_red() {
        let blue = diverging_color(0.0);
        let white = diverging_color(0.5);
        let red = diverging_color(1.0);
        assert!(blue[2] > blue[0] && red[0] > red[2]);
        assert!(white.iter().all(|c| *c > 240));
        assert_eq!(diverging_color(f64::NAN), MISSING_COLOR);
        assert_eq!(diverging_color(-3.0), blue);
    }

    #[test]
    fn heatmap_checks_and_bins() {
        let dir = tempfile::tempdir().unwrap();
        let bad = Heatmap {
            n_rows: 2,
            n_cols: 3,
            values: vec![0.0; 5],
            ..Heatmap::default()
        };
        assert!(matches!(
            bad.save(dir.path(), "h"),
            Err(PlotError::Invalid { .. })
        ));
        let nan = Heatmap {
            n_rows: 1,
            n_cols: 2,
            values: vec![f64::NAN; 2],
            ..Heatmap::default()
        };
        assert!(matches!(
            nan.save(dir.path(), "h"),
            Err(PlotError::NoData(_))
        ));
        assert!(matches!(
            Heatmap::default().save(dir.path(), "h"),
            Err(PlotError::NoData(_))
        ));
        let cols = 2 * MAX_HEATMAP_CELLS;
        let wide = Heatmap {
            n_rows: 2,
            n_cols: cols,
            values: (0..2 * cols)
                .map(|i| if i < cols { -1.0 } else { 0.5 })
                .collect(),
            ..Heatmap::default()
        };
        let p = wide.prepare().unwrap();
        assert_eq!((p.rows, p.cols), (2, MAX_HEATMAP_CELLS));
        assert_eq!((p.lo, p.hi), (-1.0, 1.0));
        assert!(p.cells[..MAX_HEATMAP_CELLS].iter().all(|v| *v == -1.0));
        assert!(p.cells[MAX_HEATMAP_CELLS..].iter().all(|v| *v == 0.5));
        let paths = wide.save(dir.path(), "kymo").unwrap();
        assert_eq!(
            png_dimensions(&fs::read(&paths[0]).unwrap()).unwrap(),
            (1000, 600)
        );
    }

    #[test]
    fn png_encoder_round_trips_size() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("raw.png");
        write_png_atomic(&path, 7, 5, &[200u8; 7 * 5 * 3]).unwrap();
        assert_eq!(png_dimensions(&fs::read(&path).unwrap()).unwrap(), (7, 5));
        assert!(write_png_atomic(&path, 7, 5, &[0u8; 3]).is_err());
        assert!(!temporary_path(&path).exists());
    }
}
