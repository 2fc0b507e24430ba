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
//! map and the PNG encoder here are shared with the 3D renderer ([`crate::render`]).
//!
//! The parts: the descriptions (`model.rs`), colours (`color.rs`), axes and their ticks
//! (`axis.rs`), the layout both kinds share (`layout.rs`), drawing a figure (`figure.rs`)
//! and a heat map (`heatmap.rs`), and the files (`files.rs`).

use plotters::style::FontStyle;
use std::io;
use std::path::PathBuf;
use std::sync::OnceLock;

mod axis;
mod color;
mod figure;
mod files;
mod heatmap;
mod layout;
mod model;
#[cfg(test)]
mod tests;

pub use color::{diverging_color, Colormap, Rgb, MISSING_COLOR, PALETTE};
#[cfg(test)]
pub(crate) use files::png_dimensions;
pub use files::{temporary_path, write_atomic, write_png_atomic};
pub use model::{
    ColorRange, Figure, Heatmap, LegendPosition, Marker, Series, SeriesKind, MAX_HEATMAP_CELLS,
    MAX_IMAGE_SIDE,
};

use axis::*;
use figure::*;
use files::*;
use layout::*;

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
