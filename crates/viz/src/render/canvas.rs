//! Rasterisation: the supersampled z-buffered canvas, its triangles, lines and dots.

use super::*;

use crate::plot::Rgb;

/// The supersampled colour and depth buffers.
pub(super) struct Canvas {
    w: usize,
    h: usize,
    color: Vec<[f32; 3]>,
    depth: Vec<f64>,
}

impl Canvas {
    pub(super) fn new(w: usize, h: usize, background: Rgb) -> Self {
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
    pub(super) fn triangle(
        &mut self,
        v: [(f64, f64, f64); 3],
        shade: impl Fn([f64; 3]) -> [f32; 3],
    ) {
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
    pub(super) fn segment_samples(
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
    pub(super) fn line(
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
    pub(super) fn dot(&mut self, c: (f64, f64, f64), radius: f64, bias: f64, color: [f32; 3]) {
        self.line(c, c, radius, bias, color, 1.0);
    }

    /// A line drawn over everything.
    pub(super) fn overlay_line(
        &mut self,
        a: (f64, f64),
        b: (f64, f64),
        radius: f64,
        color: [f32; 3],
    ) {
        let mut hits = Vec::new();
        self.segment_samples(a, b, radius, |i, _| hits.push(i));
        for i in hits {
            self.color[i] = color;
        }
    }

    /// Averages `ss × ss` blocks into an 8-bit image.
    pub(super) fn downsample(&self, ss: usize) -> RgbImage {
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

pub(super) fn blend(dst: &mut [f32; 3], src: [f32; 3], alpha: f32) {
    for k in 0..3 {
        dst[k] += (src[k] - dst[k]) * alpha;
    }
}

pub(super) fn rgb_f32(c: Rgb) -> [f32; 3] {
    [c[0] as f32, c[1] as f32, c[2] as f32]
}
