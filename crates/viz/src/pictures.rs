//! Pictures of the frames of a file: one frame (`polytube render`) or many frames with
//! one camera and one framing (`polytube movie`, to watch confoplexes and kinks come and
//! go), from XYZ files and the model they belong to.
//!
//! Both compute the hinge sines from the positions with the model's force field (the
//! `s2` column of a trajectory has 6 decimals; the positions give the sines the
//! dynamics saw, to that precision).
//!
//! # What a picture shows
//! The triangles of one mesh (the rising one for the crossed split, where the two meshes
//! would fight in the z-buffer), coloured by the per-vertex hinge sine
//! (`ForceField::vertex_hinge_sines`) on a blue–white–red map symmetric about 0 whose
//! half-range is, by default, |s*| of the curved minimum of the hinge well (so a fully
//! curved hinge is full blue, whatever the frame); the lattice's B1, B2 and B3 edges (the
//! diagonals are left out, so that the dimers read as squares; on an S-start lattice the
//! dimer boundaries thick, and the lateral edges across the seam green, as
//! [`LatticeDrawing`] says); the clamped vertices
//! (the first `dynamics.clamp_rings` rings) as dark dots; and the centerline (the ring
//! means) as a black line with a white halo. The default view is from the side, Z up,
//! 10° above the horizontal, from the azimuth that shows the end's deflection in the
//! image plane (the tube bends to the right).

use crate::render::{self, Framing, LatticeDrawing, RenderError, RenderOptions, View};
use anyhow::{Context, Result};
use polytube_analysis::observables::centerline;
use polytube_core::energy::ForceField;
use polytube_core::ground_state::curved_minimum;
use polytube_io::config::RunConfig;
use polytube_io::error::InputError;
use polytube_io::xyz::{is_cut_tail, read_frame, ExpectedCount, FrameReader, Which};
use std::num::NonZeroUsize;
use std::path::Path;

/// Camera, image size and colour range of a picture; what is not given is chosen from
/// the frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PictureView {
    /// Camera azimuth about Z in degrees, from X towards Y (default: side-on to the end's
    /// deflection).
    pub azimuth: Option<f64>,
    /// Camera elevation above the XY plane in degrees, −90 to 90.
    pub elevation: f64,
    /// Magnification (1 fits the tube in the image).
    pub zoom: f64,
    /// Image width in pixels (default: 750 for a tube taller than wide, else 1200).
    pub width: Option<u32>,
    /// Image height in pixels (default: 1200 for a tube taller than wide, else 900).
    pub height: Option<u32>,
    /// Half-range R of the colour map (default: |s*| of the curved minimum, or the
    /// frame's largest |s| when the well has none).
    pub range: Option<f64>,
}

/// The default camera azimuth: side-on to the end's deflection from the base, so that
/// the bend lies in the image plane (to the right); −90° for a straight tube.
pub fn side_azimuth(line: &[[f64; 3]]) -> f64 {
    let (Some(a), Some(b)) = (line.first(), line.last()) else {
        return -90.0;
    };
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    if dx.hypot(dy) < 1e-6 {
        return -90.0;
    }
    dy.atan2(dx).to_degrees() - 90.0
}

/// A render's failure: writing the file is a failure, anything else (a bad view, an
/// empty scene) bad input.
fn render_error(e: RenderError) -> anyhow::Error {
    match e {
        RenderError::Output(o) => anyhow::Error::new(o),
        other => InputError::new(other.to_string()).into(),
    }
}

/// The bounding box of positions.
fn bounds<'a>(xs: impl IntoIterator<Item = &'a [f64; 3]>) -> ([f64; 3], [f64; 3]) {
    xs.into_iter().fold(
        ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
        |(lo, hi), v| {
            (
                std::array::from_fn(|c| lo[c].min(v[c])),
                std::array::from_fn(|c| hi[c].max(v[c])),
            )
        },
    )
}

/// The options of a picture: `view`'s camera and size, the defaults of a box `lo`–`hi`
/// (portrait for a tube taller than wide, seen from the side of `line`'s deflection).
fn picture_options(
    view: &PictureView,
    ff: &ForceField,
    (lo, hi): ([f64; 3], [f64; 3]),
    line: &[[f64; 3]],
    title: String,
) -> RenderOptions {
    let wide = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let tall = hi[2] - lo[2] > wide;
    let (dw, dh) = if tall { (750, 1200) } else { (1200, 900) };
    let range = view.range.or_else(|| {
        let prm = ff.params();
        curved_minimum(prm.a, prm.b, prm.c).map(f64::abs)
    });
    RenderOptions {
        width: view.width.unwrap_or(dw),
        height: view.height.unwrap_or(dh),
        view: View {
            azimuth_deg: view.azimuth.unwrap_or_else(|| side_azimuth(line)),
            elevation_deg: view.elevation,
            zoom: view.zoom,
        },
        framing: Framing::Auto,
        color_range: range,
        title,
        ..RenderOptions::default()
    }
}

/// The frame's number and time (its step when it has no time) and the model, as a title
/// short enough for a portrait picture.
pub fn frame_title(
    index: Option<usize>,
    frame: &polytube_io::xyz::Frame,
    config: &RunConfig,
) -> String {
    let mut parts = Vec::new();
    if let Some(k) = index {
        parts.push(format!("frame {k}"));
    }
    match (frame.time, frame.step) {
        (Some(time), _) => parts.push(format!("t = {time} τ")),
        (None, Some(step)) => parts.push(format!("step {step}")),
        (None, None) => {}
    }
    parts.push(format!(
        "P = {}, N = {}, T = {}",
        config.model.p, config.model.n, config.dynamics.t
    ));
    parts.join(" · ")
}

fn check_finite(x: &[[f64; 3]], file: &Path, frame: usize) -> Result<()> {
    if let Some(i) = x.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
        return Err(InputError::new(format!(
            "`{}` frame {frame}: vertex {i} has a non-finite position",
            file.display()
        ))
        .into());
    }
    Ok(())
}

/// Draws frame `index` of the XYZ file `frame` (the last without one) of the model of
/// `config` into the PNG `out`, titled `title` (default: [`frame_title`]); returns the
/// picture's width and height.
pub fn render_frame(
    frame: &Path,
    index: Option<usize>,
    config: &RunConfig,
    view: &PictureView,
    title: Option<String>,
    out: &Path,
) -> Result<(u32, u32)> {
    let model = &config.model;
    let which = index.map_or(Which::Last, Which::Index);
    let read = read_frame(frame, which, Some(ExpectedCount::for_model(model)))
        .map_err(InputError::from)?;
    let x = &read.positions;
    check_finite(x, frame, index.unwrap_or(0))?;
    let ff = ForceField::new(model).map_err(|e| InputError::new(e.to_string()))?;
    let drawing = LatticeDrawing::new(&ff, config.dynamics.clamp_rings, x);
    let title = title.unwrap_or_else(|| frame_title(index, &read, config));
    let opts =
        drawing.with_edge_styles(picture_options(view, &ff, bounds(x), &drawing.line, title));
    render::render_png(&drawing.scene(x), &opts, out).map_err(render_error)?;
    Ok((opts.width, opts.height))
}

/// Which frames of a trajectory a movie draws, and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovieOptions {
    /// The first frame (from 0).
    pub first: usize,
    /// Every `every`-th frame from the first; `None`: the stride that spreads `count`
    /// pictures over the whole trajectory (every frame if it has no more than `count`
    /// from the first on).
    pub every: Option<NonZeroUsize>,
    /// At most this many pictures.
    pub count: NonZeroUsize,
    /// The camera of the first picture, kept for all.
    pub view: PictureView,
}

/// What [`movie`] drew.
#[derive(Debug, Clone, PartialEq)]
pub struct Movie {
    /// The pictures written, `frame-00000.png` on.
    pub pictures: usize,
    /// Their width and height.
    pub size: (u32, u32),
    /// The trajectory's frames of the first and the last picture.
    pub frames: (usize, usize),
    /// The frames selected (drawn or past `count`).
    pub selected: usize,
    /// The `frame-*.png` of an earlier movie removed first.
    pub removed: usize,
    /// The index and reading error of a cut last frame, left out.
    pub cut: Option<(usize, String)>,
}

/// Draws the selected frames of `trajectory` into the folder `out` (created; the
/// `frame-*.png` of an earlier movie there removed first): the frames are read in one
/// pass, then drawn in parallel with one camera and one framing (the box around every
/// selected frame). A last frame that the trajectory ends before completing (a run stopped
/// while writing it) is left out.
pub fn movie(
    trajectory: &Path,
    config: &RunConfig,
    opts: &MovieOptions,
    out: &Path,
) -> Result<Movie> {
    let ff = ForceField::new(&config.model).map_err(|e| InputError::new(e.to_string()))?;
    let reader = FrameReader::open(trajectory, Some(ExpectedCount::for_model(&config.model)))
        .map_err(InputError::from)?;
    let vertices = ExpectedCount::for_model(&config.model).vertices;
    let every = match opts.every {
        Some(e) => e.get(),
        None => {
            // A first pass counts the frames from the first on (a bad one ends the count;
            // the drawing pass reports it).
            let counter =
                FrameReader::open(trajectory, Some(ExpectedCount::for_model(&config.model)))
                    .map_err(InputError::from)?;
            let n = counter
                .take_while(Result::is_ok)
                .count()
                .saturating_sub(opts.first);
            n.div_ceil(opts.count.get()).max(1)
        }
    };
    let mut frames = Vec::new();
    // Frames selected by --first and --every, drawn or not (past --count).
    let mut selected = 0usize;
    let mut cut = None;
    for (k, frame) in reader.enumerate() {
        let selects = k >= opts.first && (k - opts.first).is_multiple_of(every);
        let frame = match frame {
            Ok(f) => f,
            Err(e) if k > 0 && is_cut_tail(&e, trajectory, vertices) => {
                cut = Some((k, e));
                break;
            }
            Err(e) => return Err(InputError::from(e).into()),
        };
        if !selects {
            continue;
        }
        selected += 1;
        if frames.len() < opts.count.get() {
            check_finite(&frame.positions, trajectory, k)?;
            frames.push((k, frame));
        }
    }
    let Some((k0, f0)) = frames.first() else {
        return Err(InputError::new(format!(
            "`{}` has no frame from {} on",
            trajectory.display(),
            opts.first
        ))
        .into());
    };
    let (lo, hi) = bounds(frames.iter().flat_map(|(_, f)| f.positions.iter()));
    let first = LatticeDrawing::new(&ff, config.dynamics.clamp_rings, &f0.positions);
    // The edge styles are the lattice's, the same for every frame.
    let mut base = first.with_edge_styles(picture_options(
        &opts.view,
        &ff,
        (lo, hi),
        &first.line,
        frame_title(Some(*k0), f0, config),
    ));
    // One framing for every picture: what fits every selected frame (and centerline).
    let lines = frames
        .iter()
        .map(|(_, f)| centerline(&f.positions, ff.lattice()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| InputError::new(format!("`{}`: {e}", trajectory.display())))?;
    base.framing = render::framing_around(
        frames
            .iter()
            .flat_map(|(_, f)| f.positions.iter())
            .chain(lines.iter().flatten()),
        &base,
    );
    std::fs::create_dir_all(out).with_context(|| format!("cannot create `{}`", out.display()))?;
    let stale = remove_movie_frames(out)?;
    use rayon::prelude::*;
    frames
        .par_iter()
        .enumerate()
        .map(|(i, (k, frame))| {
            let x = &frame.positions;
            let drawing = LatticeDrawing::new(&ff, config.dynamics.clamp_rings, x);
            let opts = RenderOptions {
                title: frame_title(Some(*k), frame, config),
                ..base.clone()
            };
            let path = out.join(format!("frame-{i:05}.png"));
            render::render_png(&drawing.scene(x), &opts, &path).map_err(render_error)
        })
        .collect::<Result<Vec<()>>>()?;
    Ok(Movie {
        pictures: frames.len(),
        size: (base.width, base.height),
        frames: (*k0, frames.last().map_or(*k0, |f| f.0)),
        selected,
        removed: stale,
        cut: cut.map(|(k, e)| (k, e.to_string())),
    })
}

/// Whether `name` is one of the pictures `movie` writes, `frame-` and digits and `.png`.
fn is_movie_frame(name: &str) -> bool {
    name.strip_prefix("frame-")
        .and_then(|r| r.strip_suffix(".png"))
        .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
}

/// Removes the pictures of an earlier movie from `dir` (only `frame-NNNNN.png`: nothing
/// else there is touched); returns how many.
fn remove_movie_frames(dir: &Path) -> Result<usize> {
    let mut removed = 0;
    for e in std::fs::read_dir(dir).with_context(|| format!("cannot read `{}`", dir.display()))? {
        let e = e.with_context(|| format!("cannot read `{}`", dir.display()))?;
        if is_movie_frame(&e.file_name().to_string_lossy()) && e.path().is_file() {
            std::fs::remove_file(e.path())
                .with_context(|| format!("cannot remove `{}`", e.path().display()))?;
            removed += 1;
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn side_azimuth_puts_the_bend_to_the_right() {
        let line = [[0.0, 0.0, 0.0], [0.0, 2.0, 10.0]];
        assert!((side_azimuth(&line) - 0.0).abs() < 1e-12);
        assert_eq!(side_azimuth(&[[0.0; 3], [0.0, 0.0, 5.0]]), -90.0);
    }

    #[test]
    fn only_movie_frames_are_movie_frames() {
        assert!(is_movie_frame("frame-00012.png"));
        assert!(!is_movie_frame("frame-.png"));
        assert!(!is_movie_frame("frame-0001a.png"));
        assert!(!is_movie_frame("notes.png"));
    }
}
