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
//! 2. edges (the given ones, or every triangle edge) are drawn as thin dark lines, depth
//!    tested against the surface with a small bias so that hidden edges stay hidden;
//!    clamped vertices get dark dots the same way;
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

use super::plot::{self, diverging_color, PlotError, Rgb, MISSING_COLOR};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;
use polytube_core::ForceField;
use polytube_runs::rundir::centerline;
use std::path::Path;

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

// ---------------------------------------------------------------------------------------
// Geometry helpers

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// The orthographic camera: screen axes in the lab frame, and the map to sample pixels.
#[derive(Debug, Clone, Copy)]
struct Camera {
    right: V3,
    up: V3,
    /// Towards the viewer.
    back: V3,
    scale: f64,
    /// Sample coordinates of the projected origin.
    offset: (f64, f64),
}

impl Camera {
    fn axes(view: &View) -> (V3, V3, V3) {
        let (a, e) = (
            view.azimuth_deg.to_radians(),
            view.elevation_deg.to_radians(),
        );
        let back = [e.cos() * a.cos(), e.cos() * a.sin(), e.sin()];
        let right = [-a.sin(), a.cos(), 0.0];
        let up = cross(back, right);
        (right, up, back)
    }

    /// Screen coordinates (samples, y down) and depth (smaller is nearer).
    fn project(&self, p: V3) -> (f64, f64, f64) {
        (
            self.offset.0 + self.scale * dot(p, self.right),
            self.offset.1 - self.scale * dot(p, self.up),
            -dot(p, self.back),
        )
    }

    /// A lab-frame direction in camera coordinates.
    fn in_camera(&self, v: V3) -> V3 {
        [dot(v, self.right), dot(v, self.up), dot(v, self.back)]
    }
}

// ---------------------------------------------------------------------------------------
// Validation

fn check_scene(scene: &Scene) -> Result<(), RenderError> {
    let n = scene.positions.len();
    let bad = |m: String| Err(RenderError::Scene(m));
    if n == 0 || scene.triangles.is_empty() {
        return bad("nothing to draw: no vertices or no triangles".into());
    }
    if let Some(i) = scene
        .positions
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        return bad(format!("vertex {i} has a non-finite position"));
    }
    if let Some(t) = scene
        .triangles
        .iter()
        .position(|t| t.iter().any(|&v| v >= n))
    {
        return bad(format!(
            "triangle {t} {:?} refers to a vertex beyond the {n} given",
            scene.triangles[t]
        ));
    }
    if !scene.scalar.is_empty() && scene.scalar.len() != n {
        return bad(format!(
            "{} scalar values for {n} vertices",
            scene.scalar.len()
        ));
    }
    if let Some(&c) = scene.clamped.iter().find(|&&c| c >= n) {
        return bad(format!("clamped vertex {c} is beyond the {n} given"));
    }
    if let Some(e) = scene.edges.iter().position(|e| e.iter().any(|&v| v >= n)) {
        return bad(format!(
            "edge {e} {:?} refers to a vertex beyond the {n} given",
            scene.edges[e]
        ));
    }
    if let Some(i) = scene
        .centerline
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        return bad(format!("centerline point {i} is not finite"));
    }
    Ok(())
}

fn check_options(o: &RenderOptions) -> Result<(), RenderError> {
    let bad = |m: String| Err(RenderError::Options(m));
    if !(16..=plot::MAX_IMAGE_SIDE).contains(&o.width)
        || !(16..=plot::MAX_IMAGE_SIDE).contains(&o.height)
    {
        return bad(format!(
            "image size {}×{} must be between 16 and {} pixels a side",
            o.width,
            o.height,
            plot::MAX_IMAGE_SIDE
        ));
    }
    if !(1..=4).contains(&o.supersample) {
        return bad(format!("supersample {} must be 1 to 4", o.supersample));
    }
    let samples = o.width as u64 * o.height as u64 * (o.supersample as u64).pow(2);
    if samples > MAX_SAMPLES {
        return bad(format!(
            "{samples} samples exceed the limit of {MAX_SAMPLES}: lower the size or supersample"
        ));
    }
    let v = &o.view;
    if !v.azimuth_deg.is_finite() || !(-90.0..=90.0).contains(&v.elevation_deg) {
        return bad(format!(
            "view azimuth {} must be finite and elevation {} within [−90, 90]",
            v.azimuth_deg, v.elevation_deg
        ));
    }
    if !(v.zoom.is_finite() && v.zoom > 0.0) {
        return bad(format!("zoom {} must be positive", v.zoom));
    }
    if let Framing::Fixed {
        center,
        half_height,
    } = o.framing
    {
        if center.iter().any(|c| !c.is_finite()) || !(half_height.is_finite() && half_height > 0.0)
        {
            return bad("a fixed frame needs a finite centre and a positive half height".into());
        }
    }
    if let Some(r) = o.color_range {
        if !(r.is_finite() && r > 0.0) {
            return bad(format!("colour range {r} must be positive"));
        }
    }
    if o.light.iter().any(|c| !c.is_finite()) || norm(o.light) == 0.0 {
        return bad("the light direction must be finite and non-zero".into());
    }
    for (name, x) in [("ambient", o.ambient), ("specular", o.specular)] {
        if !(0.0..=1.0).contains(&x) {
            return bad(format!("{name} {x} must be within [0, 1]"));
        }
    }
    for (name, x) in [
        ("edge width", o.edge_width),
        ("centerline width", o.centerline_width),
    ] {
        if !(x.is_finite() && (0.0..=100.0).contains(&x)) {
            return bad(format!("{name} {x} must be within [0, 100] pixels"));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Rasterisation

/// The supersampled colour and depth buffers.
struct Canvas {
    w: usize,
    h: usize,
    color: Vec<[f32; 3]>,
    depth: Vec<f64>,
}

impl Canvas {
    fn new(w: usize, h: usize, background: Rgb) -> Self {
        let bg = [
            background[0] as f32,
            background[1] as f32,
            background[2] as f32,
        ];
        Canvas {
            w,
            h,
            color: vec![bg; w * h],
            depth: vec![f64::INFINITY; w * h],
        }
    }

    /// Rasterises a triangle given in samples (x, y, depth), with a colour function of
    /// its barycentric coordinates. Sample centres are at half-integers.
    fn triangle(&mut self, v: [(f64, f64, f64); 3], shade: impl Fn([f64; 3]) -> [f32; 3]) {
        let [(x0, y0, z0), (x1, y1, z1), (x2, y2, z2)] = v;
        let area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
        if area.abs() < 1e-12 {
            return;
        }
        let xmin = x0.min(x1).min(x2).floor().max(0.0) as usize;
        let ymin = y0.min(y1).min(y2).floor().max(0.0) as usize;
        let xmax = (x0.max(x1).max(x2).ceil().max(0.0) as usize).min(self.w);
        let ymax = (y0.max(y1).max(y2).ceil().max(0.0) as usize).min(self.h);
        let inv = 1.0 / area;
        for py in ymin..ymax {
            let y = py as f64 + 0.5;
            for px in xmin..xmax {
                let x = px as f64 + 0.5;
                let b0 = ((x1 - x) * (y2 - y) - (x2 - x) * (y1 - y)) * inv;
                let b1 = ((x2 - x) * (y0 - y) - (x0 - x) * (y2 - y)) * inv;
                let b2 = 1.0 - b0 - b1;
                // A tiny tolerance closes the seams between neighbouring triangles.
                if b0 < -1e-9 || b1 < -1e-9 || b2 < -1e-9 {
                    continue;
                }
                let z = b0 * z0 + b1 * z1 + b2 * z2;
                let i = py * self.w + px;
                if z < self.depth[i] {
                    self.depth[i] = z;
                    self.color[i] = shade([b0, b1, b2]);
                }
            }
        }
    }

    /// Visits the samples within `radius` of the segment a–b, with the parameter t.
    fn segment_samples(
        &self,
        a: (f64, f64),
        b: (f64, f64),
        radius: f64,
        mut visit: impl FnMut(usize, f64),
    ) {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        let xmin = (a.0.min(b.0) - radius).floor().max(0.0) as usize;
        let ymin = (a.1.min(b.1) - radius).floor().max(0.0) as usize;
        let xmax = ((a.0.max(b.0) + radius).ceil().max(0.0) as usize).min(self.w);
        let ymax = ((a.1.max(b.1) + radius).ceil().max(0.0) as usize).min(self.h);
        for py in ymin..ymax {
            let y = py as f64 + 0.5;
            for px in xmin..xmax {
                let x = px as f64 + 0.5;
                let t = if len2 > 0.0 {
                    (((x - a.0) * dx + (y - a.1) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (cx, cy) = (a.0 + t * dx, a.1 + t * dy);
                if (x - cx).powi(2) + (y - cy).powi(2) <= radius * radius {
                    visit(py * self.w + px, t);
                }
            }
        }
    }

    /// A depth-tested line: drawn where it is no deeper than the surface plus `bias`.
    fn line(
        &mut self,
        a: (f64, f64, f64),
        b: (f64, f64, f64),
        radius: f64,
        bias: f64,
        color: [f32; 3],
        alpha: f32,
    ) {
        let mut hits = Vec::new();
        self.segment_samples((a.0, a.1), (b.0, b.1), radius, |i, t| hits.push((i, t)));
        for (i, t) in hits {
            let z = a.2 + t * (b.2 - a.2);
            if z <= self.depth[i] + bias {
                blend(&mut self.color[i], color, alpha);
            }
        }
    }

    /// A depth-tested dot.
    fn dot(&mut self, c: (f64, f64, f64), radius: f64, bias: f64, color: [f32; 3]) {
        self.line(c, c, radius, bias, color, 1.0);
    }

    /// A line drawn over everything.
    fn overlay_line(&mut self, a: (f64, f64), b: (f64, f64), radius: f64, color: [f32; 3]) {
        let mut hits = Vec::new();
        self.segment_samples(a, b, radius, |i, _| hits.push(i));
        for i in hits {
            self.color[i] = color;
        }
    }

    /// Averages `ss × ss` blocks into an 8-bit image.
    fn downsample(&self, ss: usize) -> RgbImage {
        let (w, h) = (self.w / ss, self.h / ss);
        let mut data = Vec::with_capacity(w * h * 3);
        let norm = 1.0 / (ss * ss) as f32;
        for y in 0..h {
            for x in 0..w {
                let mut acc = [0f32; 3];
                for sy in 0..ss {
                    for sx in 0..ss {
                        let c = self.color[(y * ss + sy) * self.w + x * ss + sx];
                        for k in 0..3 {
                            acc[k] += c[k];
                        }
                    }
                }
                for a in acc {
                    data.push((a * norm).round().clamp(0.0, 255.0) as u8);
                }
            }
        }
        RgbImage {
            width: w as u32,
            height: h as u32,
            data,
        }
    }
}

fn blend(dst: &mut [f32; 3], src: [f32; 3], alpha: f32) {
    for k in 0..3 {
        dst[k] += (src[k] - dst[k]) * alpha;
    }
}

fn rgb_f32(c: Rgb) -> [f32; 3] {
    [c[0] as f32, c[1] as f32, c[2] as f32]
}

// ---------------------------------------------------------------------------------------
// The renderer

/// Screen regions in final pixels.
struct Layout {
    /// The part of the image the scene is fitted into: (x0, y0, x1, y1).
    viewport: (f64, f64, f64, f64),
    /// Text scale relative to a 900 pixel high image.
    ui: f64,
    title_height: f64,
    legend: bool,
}

impl Layout {
    fn new(opts: &RenderOptions, has_scalar: bool) -> Self {
        let (w, h) = (opts.width as f64, opts.height as f64);
        let ui = (h.min(w) / 900.0).max(0.4);
        let title_height = if opts.title.is_empty() {
            0.0
        } else {
            60.0 * ui
        };
        let legend = opts.legend && has_scalar && w >= 200.0;
        let legend_width = if legend { 170.0 * ui } else { 0.0 };
        Layout {
            viewport: (0.0, title_height, w - legend_width, h),
            ui,
            title_height,
            legend,
        }
    }
}

/// Renders the scene into an RGB image (no file is written).
pub fn render(scene: &Scene, opts: &RenderOptions) -> Result<RgbImage, RenderError> {
    check_scene(scene)?;
    check_options(opts)?;
    let ss = opts.supersample as usize;
    let layout = Layout::new(opts, !scene.scalar.is_empty());
    let camera = place_camera(scene, opts, &layout);
    let mut canvas = Canvas::new(
        opts.width as usize * ss,
        opts.height as usize * ss,
        opts.background,
    );

    let range = opts.color_range.unwrap_or_else(|| {
        let m = scene
            .scalar
            .iter()
            .filter(|s| s.is_finite())
            .fold(0.0f64, |m, s| m.max(s.abs()));
        if m > 0.0 {
            m
        } else {
            1.0
        }
    });
    let mut is_clamped = vec![false; scene.positions.len()];
    for &c in scene.clamped {
        is_clamped[c] = true;
    }
    let projected: Vec<(f64, f64, f64)> =
        scene.positions.iter().map(|p| camera.project(*p)).collect();

    // Lighting in camera coordinates, so that it does not turn with the view.
    let l = opts.light;
    let light = [l[0] / norm(l), l[1] / norm(l), l[2] / norm(l)];
    let half = {
        let h = [light[0], light[1], light[2] + 1.0];
        let n = norm(h);
        [h[0] / n, h[1] / n, h[2] / n]
    };
    let uncoloured = rgb_f32([225, 225, 225]);
    for tri in scene.triangles {
        let [a, b, c] = *tri;
        let p = [scene.positions[a], scene.positions[b], scene.positions[c]];
        let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        let len = norm(n);
        if len == 0.0 || !len.is_finite() {
            continue;
        }
        let nc = camera.in_camera([n[0] / len, n[1] / len, n[2] / len]);
        // Both faces lit: the inside of an open tube is as visible as the outside.
        let diffuse = dot(nc, light).abs();
        let highlight = opts.specular * dot(nc, half).abs().powi(40);
        let intensity = (opts.ambient + (1.0 - opts.ambient) * diffuse) as f32;
        let highlight = (255.0 * highlight) as f32;
        let all_clamped = is_clamped[a] && is_clamped[b] && is_clamped[c];
        let values = if scene.scalar.is_empty() {
            None
        } else {
            Some([scene.scalar[a], scene.scalar[b], scene.scalar[c]])
        };
        let shade = |bary: [f64; 3]| -> [f32; 3] {
            let base = if all_clamped {
                rgb_f32(opts.clamped_color)
            } else {
                match values {
                    None => uncoloured,
                    Some(v) if v.iter().any(|s| !s.is_finite()) => rgb_f32(MISSING_COLOR),
                    Some(v) => {
                        let s = bary[0] * v[0] + bary[1] * v[1] + bary[2] * v[2];
                        rgb_f32(diverging_color(0.5 + 0.5 * s / range))
                    }
                }
            };
            [
                (base[0] * intensity + highlight).min(255.0),
                (base[1] * intensity + highlight).min(255.0),
                (base[2] * intensity + highlight).min(255.0),
            ]
        };
        canvas.triangle([projected[a], projected[b], projected[c]], shade);
    }

    // Depth bias for lines on the surface: a quarter of the mean edge length, far less
    // than the tube's diameter, so back edges stay hidden.
    let mean_edge = {
        let (sum, count) = scene.triangles.iter().fold((0.0, 0usize), |(s, n), t| {
            (
                s + norm(sub(scene.positions[t[0]], scene.positions[t[1]])),
                n + 1,
            )
        });
        if count > 0 && sum > 0.0 {
            sum / count as f64
        } else {
            1.0
        }
    };
    let bias = 0.25 * mean_edge;
    if opts.draw_edges && opts.edge_width > 0.0 {
        let radius = 0.5 * opts.edge_width * ss as f64;
        let color = rgb_f32(opts.edge_color);
        let mut edges: Vec<[usize; 2]> = if scene.edges.is_empty() {
            scene
                .triangles
                .iter()
                .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
                .map(|[u, v]| [u.min(v), u.max(v)])
                .collect()
        } else {
            scene.edges.to_vec()
        };
        if opts.edge_colors.len() == scene.edges.len() && !scene.edges.is_empty() {
            // One colour per given edge (e.g. by bond type): drawn opaque, in order.
            for (&[u, v], &c) in scene.edges.iter().zip(&opts.edge_colors) {
                canvas.line(projected[u], projected[v], radius, bias, rgb_f32(c), 1.0);
            }
        } else {
            edges.sort_unstable();
            edges.dedup();
            for [u, v] in edges {
                canvas.line(projected[u], projected[v], radius, bias, color, 0.55);
            }
        }
    }
    if !scene.clamped.is_empty() {
        let radius = (0.12 * camera.scale).clamp(1.5 * ss as f64, 4.5 * ss as f64);
        let color = rgb_f32([30, 30, 30]);
        for &c in scene.clamped {
            canvas.dot(projected[c], radius, bias, color);
        }
    }
    if scene.centerline.len() > 1 && opts.centerline_width > 0.0 {
        let radius = 0.5 * opts.centerline_width * ss as f64;
        let pts: Vec<(f64, f64)> = scene
            .centerline
            .iter()
            .map(|p| {
                let (x, y, _) = camera.project(*p);
                (x, y)
            })
            .collect();
        let halo = radius + 1.5 * ss as f64;
        for w in pts.windows(2) {
            canvas.overlay_line(w[0], w[1], halo, rgb_f32([255, 255, 255]));
        }
        for w in pts.windows(2) {
            canvas.overlay_line(w[0], w[1], radius, rgb_f32(opts.centerline_color));
        }
    }

    let mut image = canvas.downsample(ss);
    draw_annotations(&mut image, opts, &layout, range)?;
    Ok(image)
}

/// The [`Framing::Fixed`] that does for every point of `points` at once what
/// [`Framing::Auto`] does for one scene (of a scalar-coloured lattice, whose colour bar
/// takes room): so that a sequence of pictures of moving frames keeps one framing.
pub fn framing_around<'a>(
    points: impl IntoIterator<Item = &'a [f64; 3]>,
    opts: &RenderOptions,
) -> Framing {
    let (right, up, _) = Camera::axes(&opts.view);
    let layout = Layout::new(opts, true);
    let ((u, v), scale) = fit(points, right, up, &layout);
    let (_, y0, _, y1) = layout.viewport;
    Framing::Fixed {
        center: [
            u * right[0] + v * up[0],
            u * right[1] + v * up[1],
            u * right[2] + v * up[2],
        ],
        half_height: 0.5 * (y1 - y0).max(1.0) / scale,
    }
}

/// The centre (screen axes) and scale that fit `points` into the viewport with a margin.
fn fit<'a>(
    points: impl IntoIterator<Item = &'a [f64; 3]>,
    right: V3,
    up: V3,
    layout: &Layout,
) -> ((f64, f64), f64) {
    let (x0, y0, x1, y1) = layout.viewport;
    let (vw, vh) = ((x1 - x0).max(1.0), (y1 - y0).max(1.0));
    let mut lo = (f64::INFINITY, f64::INFINITY);
    let mut hi = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for p in points {
        let (u, v) = (dot(*p, right), dot(*p, up));
        lo = (lo.0.min(u), lo.1.min(v));
        hi = (hi.0.max(u), hi.1.max(v));
    }
    let (dw, dh) = ((hi.0 - lo.0).max(1e-9), (hi.1 - lo.1).max(1e-9));
    let scale = 0.9 * (vw / dw).min(vh / dh);
    ((0.5 * (lo.0 + hi.0), 0.5 * (lo.1 + hi.1)), scale)
}

/// Chooses the scale and offset that place the scene in the viewport.
fn place_camera(scene: &Scene, opts: &RenderOptions, layout: &Layout) -> Camera {
    let ss = opts.supersample as f64;
    let (right, up, back) = Camera::axes(&opts.view);
    let (x0, y0, x1, y1) = layout.viewport;
    let vh = (y1 - y0).max(1.0);
    let (vcx, vcy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (center, scale) = match opts.framing {
        Framing::Auto => fit(
            scene.positions.iter().chain(scene.centerline),
            right,
            up,
            layout,
        ),
        Framing::Fixed {
            center,
            half_height,
        } => (
            (dot(center, right), dot(center, up)),
            0.5 * vh / half_height,
        ),
    };
    let scale = scale * opts.view.zoom * ss;
    Camera {
        right,
        up,
        back,
        scale,
        offset: (vcx * ss - scale * center.0, vcy * ss + scale * center.1),
    }
}

/// Title and colour bar, drawn at the final resolution with plotters' text.
fn draw_annotations(
    image: &mut RgbImage,
    opts: &RenderOptions,
    layout: &Layout,
    range: f64,
) -> Result<(), RenderError> {
    if !layout.legend && opts.title.is_empty() {
        return Ok(());
    }
    let (w, h) = (image.width, image.height);
    let ui = layout.ui;
    if layout.legend {
        // The bar itself, pixel by pixel, so it matches the surface colours exactly.
        let bar_w = (26.0 * ui).round().max(4.0) as u32;
        let bar_h = (0.55 * (h as f64 - layout.title_height)).round().max(8.0) as u32;
        let left = (layout.viewport.2 + 20.0 * ui).round() as u32;
        let top = (layout.title_height + 0.5 * (h as f64 - layout.title_height - bar_h as f64))
            .round() as u32;
        for y in 0..bar_h {
            let t = 1.0 - (y as f64 + 0.5) / bar_h as f64;
            let c = diverging_color(t);
            for x in 0..bar_w {
                let (px, py) = (left + x, top + y);
                if px < w && py < h {
                    let i = 3 * (py as usize * w as usize + px as usize);
                    image.data[i..i + 3].copy_from_slice(&c);
                }
            }
        }
        draw_text(image, |root| {
            let (l, t, bw, bh) = (left as i32, top as i32, bar_w as i32, bar_h as i32);
            root.draw(&Rectangle::new(
                [(l, t), (l + bw, t + bh)],
                RGBColor(40, 40, 40).stroke_width(1),
            ))
            .map_err(text)?;
            let size = 19.0 * ui;
            let style = ("sans-serif", size)
                .into_font()
                .color(&RGBColor(30, 30, 30))
                .pos(Pos::new(HPos::Left, VPos::Center));
            for (frac, value) in [
                (0.0, -range),
                (0.25, -0.5 * range),
                (0.5, 0.0),
                (0.75, 0.5 * range),
                (1.0, range),
            ] {
                let y = t + bh - (frac * bh as f64).round() as i32;
                root.draw(&PathElement::new(
                    vec![(l + bw, y), (l + bw + 5, y)],
                    RGBColor(40, 40, 40).stroke_width(1),
                ))
                .map_err(text)?;
                root.draw(&Text::new(
                    format_tick(value, range),
                    (l + bw + 8, y),
                    style.clone(),
                ))
                .map_err(text)?;
            }
            if !opts.legend_label.is_empty() {
                let label = ("sans-serif", 21.0 * ui)
                    .into_font()
                    .color(&RGBColor(30, 30, 30))
                    .transform(FontTransform::Rotate270)
                    .pos(Pos::new(HPos::Center, VPos::Center));
                root.draw(&Text::new(
                    opts.legend_label.clone(),
                    (l + bw + (100.0 * ui) as i32, t + bh / 2),
                    label,
                ))
                .map_err(text)?;
            }
            Ok(())
        })?;
    }
    if !opts.title.is_empty() {
        let title_h = layout.title_height;
        draw_text(image, |root| {
            let style = ("sans-serif", 28.0 * ui)
                .into_font()
                .color(&RGBColor(0, 0, 0))
                .pos(Pos::new(HPos::Center, VPos::Center));
            root.draw(&Text::new(
                opts.title.clone(),
                ((w / 2) as i32, (0.55 * title_h) as i32),
                style,
            ))
            .map_err(text)
        })?;
    }
    Ok(())
}

fn text<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// A colour bar tick: three significant digits of the range, no trailing zeros, a
/// typographic minus.
fn format_tick(v: f64, range: f64) -> String {
    let decimals = (2.0 - range.log10().floor()).clamp(0.0, 8.0) as usize;
    let mut s = format!("{v:.decimals$}");
    if s.contains('.') {
        s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    }
    if s == "-0" {
        s = "0".to_string();
    }
    s.replace('-', "−")
}

/// Runs plotters drawing commands on the image buffer in place.
fn draw_text(
    image: &mut RgbImage,
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), String>,
) -> Result<(), RenderError> {
    plot::ensure_fonts()?;
    let size = (image.width, image.height);
    let root = BitMapBackend::with_buffer(&mut image.data, size).into_drawing_area();
    draw(&root).map_err(|e| RenderError::Output(PlotError::Draw(e)))?;
    root.present()
        .map_err(|e| RenderError::Output(PlotError::Draw(e.to_string())))
}

// ---------------------------------------------------------------------------------------
// Lattice frames

/// What a picture of one lattice frame draws, computed from its positions: the per-vertex
/// hinge sines, one mesh's triangles, the B1, B2 and B3 edges (the diagonals left out, so
/// that the dimers read as squares), the clamped vertices and the centerline.
pub struct LatticeDrawing {
    s2: Vec<f64>,
    triangles: Vec<[usize; 3]>,
    edges: Vec<[usize; 2]>,
    clamped: Vec<usize>,
    /// The centerline (ring means).
    pub line: Vec<[f64; 3]>,
}

impl LatticeDrawing {
    /// The drawing of positions `x` of `ff`'s lattice with its first `clamp_rings` rings
    /// clamped.
    pub fn new(ff: &ForceField, clamp_rings: usize, x: &[[f64; 3]]) -> LatticeDrawing {
        let lattice = ff.lattice();
        let p = lattice.p;
        LatticeDrawing {
            s2: ff.vertex_hinge_sines(&ff.hinge_sines(x)),
            triangles: lattice.display_triangles(),
            edges: lattice
                .b1
                .iter()
                .chain(&lattice.b2)
                .chain(&lattice.b3)
                .map(|e| [e[0] as usize, e[1] as usize])
                .collect(),
            clamped: (0..clamp_rings * p).collect(),
            line: centerline(x, p),
        }
    }

    /// The scene of positions `x` (the ones the drawing was made from).
    pub fn scene<'a>(&'a self, x: &'a [[f64; 3]]) -> Scene<'a> {
        Scene {
            positions: x,
            triangles: &self.triangles,
            scalar: &self.s2,
            clamped: &self.clamped,
            edges: &self.edges,
            centerline: &self.line,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The reference cylinder: P columns, `rings` rings, vertex (k, j) at index k·P + j.
    fn cylinder(p: usize, rings: usize) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
        let r = 1.0 / (2.0 * (PI / p as f64).sin());
        let mut pos = Vec::new();
        for k in 0..rings {
            for j in 0..p {
                let th = 2.0 * PI * j as f64 / p as f64;
                pos.push([r * th.cos(), r * th.sin(), k as f64]);
            }
        }
        let mut tris = Vec::new();
        for k in 0..rings - 1 {
            for j in 0..p {
                let (a, b) = (k * p + j, k * p + (j + 1) % p);
                let (c, d) = ((k + 1) * p + (j + 1) % p, (k + 1) * p + j);
                tris.push([a, b, c]);
                tris.push([a, c, d]);
            }
        }
        (pos, tris)
    }

    fn plain(width: u32, height: u32) -> RenderOptions {
        RenderOptions {
            width,
            height,
            view: View {
                azimuth_deg: 0.0,
                elevation_deg: 0.0,
                zoom: 1.0,
            },
            legend: false,
            draw_edges: false,
            specular: 0.0,
            supersample: 1,
            ..RenderOptions::default()
        }
    }

    fn is_background(c: Rgb) -> bool {
        c == [255, 255, 255]
    }

    #[test]
    fn cylinder_fills_a_symmetric_box() {
        let (pos, tris) = cylinder(13, 9);
        let scalar = vec![0.0; pos.len()];
        let scene = Scene {
            positions: &pos,
            triangles: &tris,
            scalar: &scalar,
            ..Scene::default()
        };
        let img = render(&scene, &plain(400, 400)).unwrap();
        assert_eq!(
            (img.width, img.height, img.data.len()),
            (400, 400, 400 * 400 * 3)
        );
        // The tube covers the centre, not the corners.
        assert!(!is_background(img.pixel(200, 200).unwrap()));
        assert!(is_background(img.pixel(2, 2).unwrap()));
        // Seen along +X at elevation 0 the tube is mirror symmetric left to right: the
        // covered pixels of every row are mirror images.
        let mut asym = 0;
        let mut covered = 0;
        let (mut xmin, mut xmax, mut ymin, mut ymax) = (u32::MAX, 0, u32::MAX, 0);
        for y in 0..400 {
            for x in 0..400 {
                let here = !is_background(img.pixel(x, y).unwrap());
                let mirror = !is_background(img.pixel(399 - x, y).unwrap());
                if here {
                    covered += 1;
                    (xmin, xmax, ymin, ymax) = (xmin.min(x), xmax.max(x), ymin.min(y), ymax.max(y));
                }
                if here != mirror {
                    asym += 1;
                }
            }
        }
        assert!(asym * 1000 <= covered, "{asym} asymmetric of {covered}");
        // The covered box has the tube's projected aspect: height 8, width 2R·max sin θ.
        let r = 1.0 / (2.0 * (PI / 13.0).sin());
        let half_width = (0..13)
            .map(|j| r * (2.0 * PI * j as f64 / 13.0).sin())
            .fold(0.0f64, f64::max);
        let expected = 8.0 / (2.0 * half_width);
        let got = (ymax - ymin + 1) as f64 / (xmax - xmin + 1) as f64;
        assert!(
            (got / expected - 1.0).abs() < 0.02,
            "aspect {got} vs {expected}"
        );
        // And it fills the box nearly completely (a projected cylinder is a rectangle).
        let box_area = ((xmax - xmin + 1) * (ymax - ymin + 1)) as f64;
        assert!(covered as f64 > 0.98 * box_area);
    }

    #[test]
    fn colours_follow_the_scalar_and_clamping() {
        let (pos, tris) = cylinder(13, 9);
        let scalar: Vec<f64> = (0..pos.len())
            .map(|i| if i / 13 >= 4 { 1.0 } else { -1.0 })
            .collect();
        let clamped: Vec<usize> = (0..26).collect();
        let scene = Scene {
            positions: &pos,
            triangles: &tris,
            scalar: &scalar,
            clamped: &clamped,
            ..Scene::default()
        };
        let img = render(&scene, &plain(300, 600)).unwrap();
        // Find the tube's vertical extent along the centre column.
        let col: Vec<Rgb> = (0..600).map(|y| img.pixel(150, y).unwrap()).collect();
        let top = col.iter().position(|c| !is_background(*c)).unwrap() as f64;
        let bottom = col.iter().rposition(|c| !is_background(*c)).unwrap() as f64;
        let at = |z: f64| col[(bottom - z / 8.0 * (bottom - top)).round() as usize];
        let red = at(7.0);
        let blue = at(2.5);
        let grey = at(0.5);
        assert!(red[0] > red[2] + 60, "{red:?}");
        assert!(blue[2] > blue[0] + 60, "{blue:?}");
        let spread = grey.iter().max().unwrap() - grey.iter().min().unwrap();
        assert!(spread < 10 && grey[0] < 120, "{grey:?}");
    }

    #[test]
    fn z_buffer_keeps_the_nearest_surface() {
        // Two squares facing the camera (+X), the nearer one (x = 1) red, drawn first or last.
        let pos = vec![
            [0.0, -1.0, -1.0],
            [0.0, 1.0, -1.0],
            [0.0, 1.0, 1.0],
            [0.0, -1.0, 1.0],
            [1.0, -0.5, -0.5],
            [1.0, 0.5, -0.5],
            [1.0, 0.5, 0.5],
            [1.0, -0.5, 0.5],
        ];
        let scalar = vec![-1.0, -1.0, -1.0, -1.0, 1.0, 1.0, 1.0, 1.0];
        for far_first in [true, false] {
            let far = [[0, 1, 2], [0, 2, 3]];
            let near = [[4, 5, 6], [4, 6, 7]];
            let tris: Vec<[usize; 3]> = if far_first {
                far.iter().chain(&near).copied().collect()
            } else {
                near.iter().chain(&far).copied().collect()
            };
            let scene = Scene {
                positions: &pos,
                triangles: &tris,
                scalar: &scalar,
                ..Scene::default()
            };
            let img = render(&scene, &plain(200, 200)).unwrap();
            let c = img.pixel(100, 100).unwrap();
            assert!(c[0] > c[2] + 60, "centre should be red, got {c:?}");
            let c = img.pixel(100, 30).unwrap();
            assert!(c[2] > c[0] + 60, "rim should be blue, got {c:?}");
        }
    }

    #[test]
    fn hidden_edges_stay_hidden() {
        let (pos, tris) = cylinder(13, 9);
        let scene = Scene {
            positions: &pos,
            triangles: &tris,
            ..Scene::default()
        };
        let without = render(&scene, &plain(300, 300)).unwrap();
        let opts = RenderOptions {
            draw_edges: true,
            edge_width: 1.5,
            ..plain(300, 300)
        };
        let with = render(&scene, &opts).unwrap();
        let darker = without
            .data
            .iter()
            .zip(&with.data)
            .filter(|(a, b)| (**b as i32) + 20 < **a as i32)
            .count()
            / 3;
        assert!(darker > 500, "edges should show, {darker} darker pixels");
        // Seen from 30° above, the back half of the tube is hidden by the front (except
        // where the open top shows the inside): far fewer edge pixels than the same edges
        // drawn with no surface to hide them.
        let top = RenderOptions {
            view: View {
                azimuth_deg: 0.0,
                elevation_deg: 30.0,
                zoom: 1.0,
            },
            ..opts
        };
        let shaded = render(&scene, &top).unwrap();
        let edges_only = {
            let mut c = Canvas::new(300, 300, [255, 255, 255]);
            let layout = Layout::new(&top, false);
            let cam = place_camera(&scene, &top, &layout);
            let p: Vec<_> = pos.iter().map(|v| cam.project(*v)).collect();
            for t in &tris {
                for (u, v) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                    c.line(p[u], p[v], 0.75, f64::INFINITY, [40.0; 3], 1.0);
                }
            }
            c.downsample(1)
        };
        let dark = |img: &RgbImage| {
            img.data
                .chunks(3)
                .filter(|c| c.iter().all(|v| *v < 90))
                .count()
        };
        assert!(
            dark(&shaded) < dark(&edges_only) * 3 / 4,
            "{} vs {}",
            dark(&shaded),
            dark(&edges_only)
        );
    }

    #[test]
    fn writes_a_png_of_the_right_size() {
        let (pos, tris) = cylinder(13, 9);
        let scalar: Vec<f64> = (0..pos.len())
            .map(|i| ((i % 13) as f64 - 6.0) / 6.0)
            .collect();
        let centerline: Vec<[f64; 3]> = (0..9).map(|k| [0.0, 0.0, k as f64]).collect();
        let scene = Scene {
            positions: &pos,
            triangles: &tris,
            scalar: &scalar,
            centerline: &centerline,
            ..Scene::default()
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("tube.png");
        let opts = RenderOptions {
            width: 320,
            height: 240,
            title: "reference cylinder".into(),
            ..RenderOptions::default()
        };
        render_png(&scene, &opts, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(plot::png_dimensions(&bytes).unwrap(), (320, 240));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn colour_bar_ticks() {
        assert_eq!(format_tick(0.35, 0.35), "0.35");
        assert_eq!(format_tick(-0.175, 0.35), "−0.175");
        assert_eq!(format_tick(-0.0, 0.35), "0");
        assert_eq!(format_tick(20.0, 40.0), "20");
    }

    #[test]
    fn bad_input_is_an_error() {
        let (pos, tris) = cylinder(5, 3);
        let ok = Scene {
            positions: &pos,
            triangles: &tris,
            ..Scene::default()
        };
        let o = plain(64, 64);
        assert!(render(&ok, &o).is_ok());
        let bad_tri = [[0, 1, 99]];
        let s = Scene {
            triangles: &bad_tri,
            ..ok
        };
        assert!(matches!(render(&s, &o), Err(RenderError::Scene(_))));
        let mut nan = pos.clone();
        nan[3][1] = f64::NAN;
        let s = Scene {
            positions: &nan,
            ..ok
        };
        assert!(matches!(render(&s, &o), Err(RenderError::Scene(_))));
        let short = [1.0, 2.0];
        let s = Scene {
            scalar: &short,
            ..ok
        };
        assert!(matches!(render(&s, &o), Err(RenderError::Scene(_))));
        let s = Scene {
            clamped: &[1000],
            ..ok
        };
        assert!(matches!(render(&s, &o), Err(RenderError::Scene(_))));
        let s = Scene {
            edges: &[[0, 1000]],
            ..ok
        };
        assert!(matches!(render(&s, &o), Err(RenderError::Scene(_))));
        let s = Scene {
            triangles: &[],
            ..ok
        };
        assert!(matches!(render(&s, &o), Err(RenderError::Scene(_))));
        for bad in [
            RenderOptions {
                width: 0,
                ..o.clone()
            },
            RenderOptions {
                supersample: 0,
                ..o.clone()
            },
            RenderOptions {
                width: 16000,
                height: 16000,
                supersample: 4,
                ..o.clone()
            },
            RenderOptions {
                color_range: Some(0.0),
                ..o.clone()
            },
            RenderOptions {
                light: [0.0; 3],
                ..o.clone()
            },
            RenderOptions {
                view: View {
                    zoom: -1.0,
                    ..o.view
                },
                ..o.clone()
            },
            RenderOptions {
                view: View {
                    elevation_deg: 91.0,
                    ..o.view
                },
                ..o.clone()
            },
            RenderOptions {
                framing: Framing::Fixed {
                    center: [0.0; 3],
                    half_height: 0.0,
                },
                ..o.clone()
            },
        ] {
            assert!(
                matches!(render(&ok, &bad), Err(RenderError::Options(_))),
                "{bad:?}"
            );
        }
        // Degenerate triangles (all vertices at one point) draw nothing but do not fail.
        let same = vec![[1.0, 1.0, 1.0]; 3];
        let s = Scene {
            positions: &same,
            triangles: &[[0, 1, 2]],
            ..ok
        };
        assert!(render(&s, &o).is_ok());
    }

    #[test]
    fn fixed_framing_is_independent_of_the_data() {
        let (pos, tris) = cylinder(13, 9);
        let opts = RenderOptions {
            framing: Framing::Fixed {
                center: [0.0, 0.0, 4.0],
                half_height: 10.0,
            },
            ..plain(200, 200)
        };
        let short: Vec<[usize; 3]> = tris[..13 * 2].to_vec();
        let a = render(
            &Scene {
                positions: &pos,
                triangles: &tris,
                ..Scene::default()
            },
            &opts,
        )
        .unwrap();
        let b = render(
            &Scene {
                positions: &pos,
                triangles: &short,
                ..Scene::default()
            },
            &opts,
        )
        .unwrap();
        // The bottom ring row (z = 0 … 1) lands on the same pixels in both images.
        let (cam_y0, cam_y1) = (100.0 + 4.0 * 10.0, 100.0 + 3.0 * 10.0);
        let y = (0.5 * (cam_y0 + cam_y1)) as u32;
        assert_eq!(a.pixel(100, y), b.pixel(100, y));
        assert!(!is_background(a.pixel(100, y).unwrap()));
        // Half height 10 over 100 pixels: the tube (8 tall) spans about 80 pixels.
        let rows = (0..200)
            .filter(|&y| !is_background(a.pixel(100, y).unwrap()))
            .count();
        assert!((78..=82).contains(&rows), "{rows}");
    }
}
