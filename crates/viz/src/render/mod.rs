//! A small software renderer for the lattice: shaded triangles in 3D, written to PNG.
//!
//! `polytube render` calls [`render_png`] with one frame: the vertex positions, the
//! triangles, a scalar per vertex (the hinge sine) coloured on the blue–white–red map of
//! [`crate::plot`] (symmetric about zero), optionally the clamped vertices (dark grey), the
//! lattice edges and the centerline. The projection is orthographic, seen from an azimuth
//! and elevation ([`View`]).
//!
//! How a frame is drawn, in order:
//! 1. every triangle is rasterised into a z-buffer at `supersample`× the final size; its
//!    colour is the vertex scalar interpolated across it, mapped, then shaded with the
//!    triangle's normal (Lambert, both faces lit, plus a faint highlight);
//! 2. edges (the given ones, or every triangle edge) are drawn as thin dark lines, or
//!    each in a colour and width of its own, depth tested against the surface with a
//!    small bias so that hidden edges stay hidden; clamped vertices get dark dots the
//!    same way;
//! 3. the centerline is drawn on top of everything (it lies inside the tube, so a depth
//!    test would hide it), with a white halo;
//! 4. the image is averaged down to its final size, and the title and colour bar are
//!    drawn with plotters' text on the embedded fonts.
//!
//! Input is validated first: out-of-range indices, non-finite positions, mismatched
//! lengths and absurd sizes are a [`RenderError`], never a panic. A non-finite scalar
//! value is drawn in the neutral "missing" grey.
//!
//! To add a kind of overlay (e.g. arrows), add its data to [`Scene`], its style to
//! [`RenderOptions`], and a pass in [`render`] between the surface and the downsampling,
//! using `Canvas::line` or `Canvas::dot` (depth tested) or `Canvas::overlay_line` (not).
//!
//! The parts: the camera and framing (`camera.rs`), the checks (`check.rs`), the
//! rasteriser (`canvas.rs`), the passes and annotations (`draw.rs`) and the lattice as a
//! scene (`lattice.rs`).

use crate::plot::{self, PlotError, Rgb};
use plotters::prelude::*;
use std::path::Path;

mod camera;
mod canvas;
mod check;
mod draw;
mod lattice;
#[cfg(test)]
mod tests;

pub use camera::framing_around;
pub use draw::render;
pub use lattice::{LatticeDrawing, SEAM_COLOR};

use camera::*;
use canvas::*;
use check::*;
use draw::*;

/// Largest number of supersampled pixels one render may allocate.
pub const MAX_SAMPLES: u64 = 64_000_000;

/// Everything that can go wrong while rendering.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The scene is inconsistent (indices, lengths, non-finite positions).
    #[error("invalid scene: {0}")]
    Scene(String),
    /// The options are invalid (sizes, angles, ranges).
    #[error("invalid render options: {0}")]
    Options(String),
    /// Drawing text or writing the PNG failed.
    #[error(transparent)]
    Output(#[from] PlotError),
}

/// One frame to draw. Only `positions` and `triangles` are required; the other slices
/// may be empty.
#[derive(Debug, Clone, Copy, Default)]
pub struct Scene<'a> {
    /// Vertex positions (lengths in d).
    pub positions: &'a [[f64; 3]],
    /// Triangles as vertex indices. For the crossed lattice pass one mesh only (e.g. the
    /// rising one): two meshes over the same squares would fight in the z-buffer.
    pub triangles: &'a [[usize; 3]],
    /// A scalar per vertex (the hinge sine), or empty for an uncoloured surface.
    pub scalar: &'a [f64],
    /// Indices of clamped vertices: drawn as dark dots, and triangles whose three
    /// vertices are all clamped are dark grey.
    pub clamped: &'a [usize],
    /// Edges to draw as lines when `RenderOptions::draw_edges` is set (e.g. the B1, B2
    /// and B3 edges only); empty means every triangle edge.
    pub edges: &'a [[usize; 2]],
    /// The centerline as a polyline, drawn on top; may be empty.
    pub centerline: &'a [[f64; 3]],
}

/// Where the camera looks from. The lab Z axis points up in the image at elevation 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Azimuth of the camera about Z in degrees, from the X axis towards Y.
    pub azimuth_deg: f64,
    /// Elevation of the camera above the XY plane in degrees, in [−90, 90].
    pub elevation_deg: f64,
    /// Magnification relative to the framing (> 0; 1 fits the frame).
    pub zoom: f64,
}

impl Default for View {
    fn default() -> Self {
        View {
            azimuth_deg: -60.0,
            elevation_deg: 15.0,
            zoom: 1.0,
        }
    }
}

/// How the scene is placed in the image.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Framing {
    /// Fit the projected scene into the image (each frame on its own).
    #[default]
    Auto,
    /// A fixed frame, the same for every image of a sequence: `center` at the middle of
    /// the image and `half_height` lengths (in d) from the middle to the top edge.
    Fixed {
        /// The point drawn at the image centre.
        center: [f64; 3],
        /// Half the visible height, in d (> 0).
        half_height: f64,
    },
}

/// Style and size of a rendering. `Default` gives a 1200×900 image with edges, a colour
/// bar and 3× supersampling.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Camera direction and zoom.
    pub view: View,
    /// Placement of the scene in the image.
    pub framing: Framing,
    /// Half-range of the colour map: `s` is coloured by `s / range` in [−1, 1]; `None`
    /// takes the largest |s| of the frame (positive and finite if given).
    pub color_range: Option<f64>,
    /// Direction towards the light in camera coordinates (x right, y up, z towards the
    /// viewer); need not be normalised, must not be zero.
    pub light: [f64; 3],
    /// Fraction of the colour that is ambient light, in [0, 1].
    pub ambient: f64,
    /// Strength of the white highlight (Blinn–Phong), in [0, 1]; 0 for pure Lambert.
    pub specular: f64,
    /// Draw edges as thin lines.
    pub draw_edges: bool,
    /// Edge colour.
    pub edge_color: Rgb,
    /// One colour per edge of `Scene::edges` (same length), overriding `edge_color`; empty
    /// for the single colour.
    pub edge_colors: Vec<Rgb>,
    /// Edge width in final pixels.
    pub edge_width: f64,
    /// One width per edge of `Scene::edges` (same length, final pixels, 0 to 100),
    /// overriding `edge_width`; empty for the single width. Edges with a colour or a
    /// width of their own are drawn opaque, in the order given (the last on top).
    pub edge_widths: Vec<f64>,
    /// Colour of fully clamped triangles and of the clamped-vertex dots.
    pub clamped_color: Rgb,
    /// Centerline colour.
    pub centerline_color: Rgb,
    /// Centerline width in final pixels.
    pub centerline_width: f64,
    /// Background colour.
    pub background: Rgb,
    /// Title at the top; empty for none.
    pub title: String,
    /// Draw the colour bar (only when the scene has a scalar).
    pub legend: bool,
    /// Label along the colour bar.
    pub legend_label: String,
    /// Samples per pixel along each axis, 1 to 4 (anti-aliasing).
    pub supersample: u32,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 1200,
            height: 900,
            view: View::default(),
            framing: Framing::Auto,
            color_range: None,
            light: [-0.3, 0.4, 1.0],
            ambient: 0.4,
            specular: 0.15,
            draw_edges: true,
            edge_color: [40, 40, 40],
            edge_colors: Vec::new(),
            edge_width: 1.0,
            edge_widths: Vec::new(),
            clamped_color: [85, 85, 85],
            centerline_color: [20, 20, 20],
            centerline_width: 3.0,
            background: [255, 255, 255],
            title: String::new(),
            legend: true,
            legend_label: "hinge sine".to_string(),
            supersample: 3,
        }
    }
}

/// An 8-bit RGB image, rows from top to bottom.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height × 3` bytes.
    pub data: Vec<u8>,
}

impl RgbImage {
    /// The colour at (x, y), if inside the image.
    pub fn pixel(&self, x: u32, y: u32) -> Option<Rgb> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        Some([self.data[i], self.data[i + 1], self.data[i + 2]])
    }
}

/// Renders the scene and writes it to `path` as PNG (atomically).
pub fn render_png(scene: &Scene, opts: &RenderOptions, path: &Path) -> Result<(), RenderError> {
    let image = render(scene, opts)?;
    plot::write_png_atomic(path, image.width, image.height, &image.data)?;
    Ok(())
}
