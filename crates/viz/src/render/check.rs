//! The checks of a scene and of the options before anything is drawn.

use super::*;

use crate::plot;

pub(super) fn check_scene(scene: &Scene) -> Result<(), RenderError> {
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

pub(super) fn check_options(o: &RenderOptions) -> Result<(), RenderError> {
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

/// The per-edge colours and widths: none, or one for every edge of the scene.
pub(super) fn check_edge_styles(scene: &Scene, o: &RenderOptions) -> Result<(), RenderError> {
    let edges = scene.edges.len();
    for (name, len) in [
        ("edge colours", o.edge_colors.len()),
        ("edge widths", o.edge_widths.len()),
    ] {
        if len != 0 && len != edges {
            return Err(RenderError::Options(format!(
                "{len} {name} for the scene's {edges} edges"
            )));
        }
    }
    if let Some(i) = o
        .edge_widths
        .iter()
        .position(|w| !(w.is_finite() && (0.0..=100.0).contains(w)))
    {
        return Err(RenderError::Options(format!(
            "edge width {} (edge {i}) must be within [0, 100] pixels",
            o.edge_widths[i]
        )));
    }
    Ok(())
}
