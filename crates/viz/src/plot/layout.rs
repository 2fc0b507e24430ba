//! The layout and style shared by figures and heat maps: margins, fonts, the title strip,
//! clipping, the frame, and what draws itself on any backend.

use super::*;
use plotters::coord::Shift;
use plotters::prelude::*;

pub(super) const MARGIN: u32 = 18;
pub(super) const X_LABEL_AREA: u32 = 62;
pub(super) const Y_LABEL_AREA: u32 = 92;
pub(super) const TITLE_SIZE: f64 = 26.0;
pub(super) const DESC_SIZE: f64 = 21.0;
pub(super) const TICK_SIZE: f64 = 17.0;
pub(super) const LEGEND_SIZE: f64 = 17.0;
pub(super) const AXIS_COLOR: RGBColor = RGBColor(40, 40, 40);
pub(super) const GRID_MAJOR: RGBColor = RGBColor(222, 222, 222);
pub(super) const GRID_MINOR: RGBColor = RGBColor(241, 241, 241);

pub(super) fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

pub(super) fn font(size: f64) -> TextStyle<'static> {
    ("sans-serif", size).into_font().color(&AXIS_COLOR)
}

/// The title strip (if any) and the rest of `root`.
pub(super) fn split_title<DB: DrawingBackend>(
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
pub(super) fn clip_segment(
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

/// Something that draws itself on any plotters backend.
pub(super) trait Drawable {
    fn draw<'a, DB: DrawingBackend + 'a>(
        &self,
        root: &'a DrawingArea<DB, Shift>,
    ) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static;
}

/// A figure or heat map as error messages name it.
pub(super) trait Named {
    /// Its title, perhaps empty.
    fn title(&self) -> &str;

    /// What names it without a title.
    const UNTITLED: &'static str;

    /// Its title, or [`Named::UNTITLED`].
    fn name(&self) -> String {
        if self.title().is_empty() {
            Self::UNTITLED.to_string()
        } else {
            self.title().to_string()
        }
    }

    /// An invalid description of it.
    fn invalid(&self, reason: String) -> PlotError {
        PlotError::Invalid {
            figure: self.name(),
            reason,
        }
    }
}
