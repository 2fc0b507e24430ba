//! Drawing a [`Heatmap`]: the cells (binned down to at most [`MAX_HEATMAP_CELLS`] a
//! side) and the colour bar.

use super::*;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;
use std::ops::Range;
use std::path::{Path, PathBuf};

pub(super) struct PreparedHeatmap<'a> {
    map: &'a Heatmap,
    /// Binned cells, row-major, `rows × cols`.
    pub(super) cells: Vec<f64>,
    pub(super) rows: usize,
    pub(super) cols: usize,
    pub(super) lo: f64,
    pub(super) hi: f64,
}

impl Named for Heatmap {
    fn title(&self) -> &str {
        &self.title
    }

    const UNTITLED: &'static str = "(untitled heat map)";
}

impl Heatmap {
    pub(super) fn prepare(&self) -> Result<PreparedHeatmap<'_>, PlotError> {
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

pub(super) const COLORBAR_AREA: u32 = 130;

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
    pub(super) fn draw_colorbar<DB: DrawingBackend>(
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
