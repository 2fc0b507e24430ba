//! The renderer: the passes of [`render`], then the title and the colour bar.

use super::*;

use crate::plot::{self, diverging_color, PlotError, MISSING_COLOR};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

/// Screen regions in final pixels.
pub(super) struct Layout {
    /// The part of the image the scene is fitted into: (x0, y0, x1, y1).
    pub(super) viewport: (f64, f64, f64, f64),
    /// Text scale relative to a 900 pixel high image.
    pub(super) ui: f64,
    pub(super) title_height: f64,
    pub(super) legend: bool,
}

impl Layout {
    pub(super) fn new(opts: &RenderOptions, has_scalar: bool) -> Self {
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
    check_edge_styles(scene, opts)?;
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
    let own_styles = !opts.edge_colors.is_empty() || !opts.edge_widths.is_empty();
    if opts.draw_edges && own_styles && !scene.edges.is_empty() {
        // A colour and a width per given edge (e.g. by bond type): drawn opaque, in order.
        for (i, &[u, v]) in scene.edges.iter().enumerate() {
            let width = opts.edge_widths.get(i).copied().unwrap_or(opts.edge_width);
            let c = opts.edge_colors.get(i).copied().unwrap_or(opts.edge_color);
            if width > 0.0 {
                let radius = 0.5 * width * ss as f64;
                canvas.line(projected[u], projected[v], radius, bias, rgb_f32(c), 1.0);
            }
        }
    } else if opts.draw_edges && opts.edge_width > 0.0 {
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
        edges.sort_unstable();
        edges.dedup();
        for [u, v] in edges {
            canvas.line(projected[u], projected[v], radius, bias, color, 0.55);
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

/// Title and colour bar, drawn at the final resolution with plotters' text.
pub(super) fn draw_annotations(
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

pub(super) fn text<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// A colour bar tick: three significant digits of the range, no trailing zeros, a
/// typographic minus.
pub(super) fn format_tick(v: f64, range: f64) -> String {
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
pub(super) fn draw_text(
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
