//! Drawing a [`Figure`]: its series, legend and axes.

use super::*;
use plotters::chart::SeriesAnno;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// A figure checked and with its axes fixed, ready to draw on any backend.
pub(super) struct PreparedFigure<'a> {
    fig: &'a Figure,
    pub(super) x: Axis,
    pub(super) y: Axis,
    colors: Vec<Rgb>,
}

impl Named for Figure {
    fn title(&self) -> &str {
        &self.title
    }

    const UNTITLED: &'static str = "(untitled)";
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

    pub(super) fn usable(&self, x: f64, y: f64) -> bool {
        x.is_finite() && y.is_finite() && (!self.x_log || x > 0.0) && (!self.y_log || y > 0.0)
    }

    pub(super) fn prepare(&self) -> Result<PreparedFigure<'_>, PlotError> {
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
    pub(super) fn x_values_for_range(&self) -> impl Iterator<Item = f64> + '_ {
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
    pub(super) fn y_values_for_range(&self) -> impl Iterator<Item = f64> + '_ {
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
    pub(super) fn equalise(&self, x: (f64, f64), y: (f64, f64)) -> ((f64, f64), (f64, f64)) {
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
    pub(super) fn plot_pixels(&self) -> (f64, f64) {
        let title = if self.title.is_empty() {
            0.0
        } else {
            // plotters' `titled` reserves the text height plus a small gap.
            TITLE_SIZE * 1.4
        };
        let legend = if self.legend == LegendPosition::Outside {
            outside_legend_width(self) as f64
        } else {
            0.0
        };
        let w = self.size.0 as f64 - 2.0 * MARGIN as f64 - Y_LABEL_AREA as f64 - legend;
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
pub(super) fn histogram_bars(s: &Series, fig: &Figure) -> Option<Vec<(f64, f64, f64)>> {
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

pub(super) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Axis, Axis>>;

/// Gives a series its legend mark. Each kind gets its own closure because plotters'
/// boxed elements would tie the legend to `'static` backends.
pub(super) fn set_legend_mark<DB: DrawingBackend>(
    ann: &mut SeriesAnno<'_, DB>,
    s: &Series,
    color: RGBColor,
) {
    let line = color.stroke_width(3);
    if s.kind == SeriesKind::Points && s.marker != Marker::Circle {
        let marker = s.marker;
        ann.legend(move |(x, y)| marker_element((x + 12, y), marker, color));
        return;
    }
    match s.kind {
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

/// A marker of `marker`'s shape centred on the pixel `at`, about 9 pixels across (the
/// disc is drawn by [`Circle`] elsewhere; here as a polygon of 12 sides like the others).
pub(super) fn marker_element(
    at: (i32, i32),
    marker: Marker,
    color: RGBColor,
) -> Polygon<(i32, i32)> {
    let (x, y) = at;
    let r = 5.0f64;
    let pts: Vec<(f64, f64)> = match marker {
        Marker::Circle => (0..12)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 12.0;
                (0.9 * r * a.cos(), 0.9 * r * a.sin())
            })
            .collect(),
        Marker::Square => vec![(-4.0, -4.0), (4.0, -4.0), (4.0, 4.0), (-4.0, 4.0)],
        Marker::Triangle => vec![(0.0, -r - 1.0), (r + 0.5, r - 1.0), (-r - 0.5, r - 1.0)],
        Marker::Diamond => vec![(0.0, -r - 1.0), (r, 0.0), (0.0, r + 1.0), (-r, 0.0)],
        Marker::Cross => {
            let (a, b) = (1.6, r);
            vec![
                (-a, -b),
                (a, -b),
                (a, -a),
                (b, -a),
                (b, a),
                (a, a),
                (a, b),
                (-a, b),
                (-a, a),
                (-b, a),
                (-b, -a),
                (-a, -a),
            ]
        }
    };
    Polygon::new(
        pts.into_iter()
            .map(|(dx, dy)| (x + dx.round() as i32, y + dy.round() as i32))
            .collect::<Vec<_>>(),
        color.filled(),
    )
}

/// The width in pixels of a legend drawn [`LegendPosition::Outside`]: its longest label
/// (at about 0.55 of the font size a character) and its mark, at most half the figure.
pub(super) fn outside_legend_width(fig: &Figure) -> u32 {
    let chars = fig
        .series
        .iter()
        .map(|s| s.name.chars().count())
        .max()
        .unwrap_or(0);
    let w = 48.0 + 0.55 * LEGEND_SIZE * chars as f64;
    (w.ceil() as u32).min(fig.size.0 / 2)
}

/// Draws a thin box around the plotting area (plotters draws only the left and bottom axes).
pub(super) fn draw_frame<DB: DrawingBackend>(chart: &Chart<'_, DB>) -> Result<(), PlotError>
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
        let outside =
            fig.legend == LegendPosition::Outside && fig.series.iter().any(|s| !s.name.is_empty());
        let (area, legend_area) = if outside {
            let w = area.dim_in_pixel().0;
            let (plot, legend) =
                area.split_horizontally(w.saturating_sub(outside_legend_width(fig)));
            (plot, Some(legend))
        } else {
            (area, None)
        };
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
        let mut labelled = Vec::new();
        for (s, color) in fig.series.iter().zip(&self.colors) {
            let color = rgb(*color);
            let drawn = self.draw_series(&mut chart, s, color)?;
            if let (Some(ann), false) = (drawn, s.name.is_empty()) {
                ann.label(s.name.as_str());
                set_legend_mark(ann, s, color);
                any_label = true;
                labelled.push((s, color));
            }
        }
        draw_frame(&chart)?;
        if let Some(legend) = legend_area {
            draw_outside_legend(&legend, &labelled)?;
        }
        let position = match fig.legend {
            LegendPosition::UpperRight => Some(SeriesLabelPosition::UpperRight),
            LegendPosition::UpperLeft => Some(SeriesLabelPosition::UpperLeft),
            LegendPosition::LowerRight => Some(SeriesLabelPosition::LowerRight),
            LegendPosition::LowerLeft => Some(SeriesLabelPosition::LowerLeft),
            LegendPosition::Outside | LegendPosition::None => None,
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

/// The legend beside the plot ([`LegendPosition::Outside`]): one row per labelled series,
/// its mark and its name, from the top of `area`.
fn draw_outside_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    labelled: &[(&Series, RGBColor)],
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let row = (1.5 * LEGEND_SIZE).round() as i32;
    let top = MARGIN as i32 + row / 2;
    for (i, (s, color)) in labelled.iter().enumerate() {
        let y = top + i as i32 * row;
        let (x, c) = (8, *color);
        let line = c.stroke_width(3);
        match s.kind {
            SeriesKind::Points => area.draw(&marker_element((x + 12, y), s.marker, c)),
            SeriesKind::Circles => area.draw(&Circle::new((x + 12, y), 7, c.stroke_width(2))),
            SeriesKind::Line => area.draw(&PathElement::new(vec![(x, y), (x + 24, y)], line)),
            SeriesKind::DashedLine => area.draw(&DashedPathElement::new(
                vec![(x, y), (x + 24, y)],
                8,
                5,
                line,
            )),
            SeriesKind::Histogram => area.draw(&Rectangle::new(
                [(x + 2, y - 6), (x + 22, y + 6)],
                c.mix(0.5).filled(),
            )),
        }
        .map_err(draw_err)?;
        let style = font(LEGEND_SIZE).pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Left,
            plotters::style::text_anchor::VPos::Center,
        ));
        area.draw(&Text::new(s.name.as_str(), (x + 34, y), style))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// Draws one polyline of a line series, solid or dashed.
pub(super) fn draw_line<'c, 'b, DB: DrawingBackend + 'b>(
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
    pub(super) fn polylines(&self, s: &Series) -> Vec<Vec<(f64, f64)>> {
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

    pub(super) fn inside(&self, x: f64, y: f64) -> bool {
        self.fig.usable(x, y)
            && x >= self.x.lo
            && x <= self.x.hi
            && y >= self.y.lo
            && y <= self.y.hi
    }

    /// Draws one series; returns its legend annotation if it drew anything.
    pub(super) fn draw_series<'c, 'b, DB: DrawingBackend + 'b>(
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

    pub(super) fn draw_points<'c, 'b, DB: DrawingBackend + 'b>(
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
        } else if s.marker == Marker::Circle {
            chart
                .draw_series(pts.into_iter().map(|p| Circle::new(p, 4, color.filled())))
                .map_err(draw_err)?
        } else {
            let marker = s.marker;
            chart
                .draw_series(
                    pts.into_iter()
                        .map(|p| EmptyElement::at(p) + marker_element((0, 0), marker, color)),
                )
                .map_err(draw_err)?
        };
        Ok(Some(anno))
    }
}
