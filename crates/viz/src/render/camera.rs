//! The orthographic camera: geometry helpers, the camera of a view, and the framing that
//! fits a scene (or every frame of a movie) into the viewport.

use super::*;

pub(super) type V3 = [f64; 3];

pub(super) fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(super) fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(super) fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(super) fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// The orthographic camera: screen axes in the lab frame, and the map to sample pixels.
#[derive(Debug, Clone, Copy)]
pub(super) struct Camera {
    pub(super) right: V3,
    pub(super) up: V3,
    /// Towards the viewer.
    pub(super) back: V3,
    pub(super) scale: f64,
    /// Sample coordinates of the projected origin.
    pub(super) offset: (f64, f64),
}

impl Camera {
    pub(super) fn axes(view: &View) -> (V3, V3, V3) {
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
    pub(super) fn project(&self, p: V3) -> (f64, f64, f64) {
        (
            self.offset.0 + self.scale * dot(p, self.right),
            self.offset.1 - self.scale * dot(p, self.up),
            -dot(p, self.back),
        )
    }

    /// A lab-frame direction in camera coordinates.
    pub(super) fn in_camera(&self, v: V3) -> V3 {
        [dot(v, self.right), dot(v, self.up), dot(v, self.back)]
    }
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
pub(super) fn fit<'a>(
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
pub(super) fn place_camera(scene: &Scene, opts: &RenderOptions, layout: &Layout) -> Camera {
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
