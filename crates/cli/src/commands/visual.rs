//! `polytube render FRAME --out PNG` (a picture of one frame of the lattice),
//! `polytube movie TRAJECTORY --out DIR` (pictures of many frames with one camera, to
//! watch confoplexes and kinks come and go) and `polytube export-vtk RUN_DIR` (a run's
//! trajectory as VTK PolyData frames for ParaView).
//!
//! Both compute the hinge sines from the positions with the model's force field (the
//! `s2` column of a trajectory has 6 decimals; the positions give the sines the
//! dynamics saw, to that precision). The model comes from `--config`/`--preset`/`--set`,
//! or else from the `config.toml` of the run directory the file sits in (for a replica
//! folder, its parent's).
//!
//! # What a picture shows
//! The triangles of one mesh (the rising one for the crossed split, where the two meshes
//! would fight in the z-buffer), coloured by the per-vertex hinge sine
//! (`ForceField::vertex_hinge_sines`) on a blue–white–red map symmetric about 0 whose
//! half-range is, by default, |s*| of the curved minimum of the hinge well (so a fully
//! curved hinge is full blue, whatever the frame); the lattice's B1, B2 and B3 edges (the
//! diagonals are left out, so that the dimers read as squares); the clamped vertices
//! (the first `dynamics.clamp_rings` rings) as dark dots; and the centerline (the ring
//! means) as a black line with a white halo. The default view is from the side, Z up,
//! 10° above the horizontal, from the azimuth that shows the end's deflection in the
//! image plane (the tube bends to the right).
//!
//! # What a VTK frame holds
//! Points: the vertices, with point data `s2` (the per-vertex hinge sine) and `clamped`
//! (1 for a clamped vertex). Cells: the triangles of one mesh (as in a picture), with
//! cell data `s2` and `curved` (0 straight, 1 curved: nearer the curved minimum than 0, as in
//! docs/model.md) of the hinge the triangle's square belongs to. Square (k, j), between rings
//! k and k+1 and columns j and j+1, belongs to dimer k/2 and touches exactly one hinge:
//! the hinge (k/2, j) of the same column, its top edge for even k and its bottom edge for
//! odd k. Both triangles of the square take that hinge's values. Frames are read and
//! written one at a time, so a long trajectory is never held in memory; the `.pvd`
//! lists every frame with its `Time`.

use anyhow::{Context, Result};
use clap::Args;
use polytube_core::energy::ForceField;
use polytube_core::ground_state::{curved_minimum, is_curved};
use polytube_io::config::RunConfig;
use polytube_io::error::InputError;
use polytube_io::run_files::names;
use polytube_io::vtk::{DataArray, Encoding, Frame, Series, VtkError};
use polytube_io::xyz::{is_cut_tail, read_frame, ExpectedCount, FrameReader, Which};
use polytube_runs::rundir::centerline;
use polytube_viz::render::{self, Framing, LatticeDrawing, RenderError, RenderOptions, View};
use std::path::{Path, PathBuf};

/// Arguments of `polytube render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The frame: an XYZ file (a run's trajectory.xyz or final.xyz, or any plain or
    /// extended XYZ with the vertices in the program's order, docs/model.md); the last
    /// frame unless --frame K.
    pub frame: PathBuf,
    /// The PNG to write.
    #[arg(long)]
    pub out: PathBuf,
    /// The model (default: the run directory's config.toml next to the frame, else the
    /// preset).
    #[command(flatten)]
    pub source: crate::commands::tools::ModelSource,
    /// Frame number K (from 0) of a multi-frame file.
    #[arg(long = "frame", value_name = "K")]
    pub frame_index: Option<usize>,
    /// Camera, size and colours.
    #[command(flatten)]
    pub view: ViewArgs,
    /// Title (default: the frame number, its time and the model).
    #[arg(long)]
    pub title: Option<String>,
}

/// Camera, image size and colour range of `render` and `movie`.
#[derive(Debug, Args)]
pub struct ViewArgs {
    /// Camera azimuth about Z in degrees, from X towards Y (default: side-on to the end's
    /// deflection).
    #[arg(long, allow_hyphen_values = true)]
    pub azimuth: Option<f64>,
    /// Camera elevation above the XY plane in degrees, −90 to 90.
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true)]
    pub elevation: f64,
    /// Magnification (1 fits the tube in the image).
    #[arg(long, default_value_t = 1.0)]
    pub zoom: f64,
    /// Image width in pixels (default: 750 for a tube taller than wide, else 1200).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels (default: 1200 for a tube taller than wide, else 900).
    #[arg(long)]
    pub height: Option<u32>,
    /// Half-range R of the colour map: s is coloured by s/R (default: |s*| of the curved
    /// minimum, or the frame's largest |s| when the well has none).
    #[arg(long)]
    pub range: Option<f64>,
}

/// Arguments of `polytube movie`.
#[derive(Debug, Args)]
pub struct MovieArgs {
    /// The trajectory: a multi-frame XYZ file (a run's trajectory.xyz, or any plain or
    /// extended XYZ with the vertices in the program's order, docs/model.md).
    pub trajectory: PathBuf,
    /// The folder to write `frame-00000.png`, `frame-00001.png`, … into.
    #[arg(long)]
    pub out: PathBuf,
    /// The model (default: the run directory's config.toml next to the trajectory, else
    /// the preset).
    #[command(flatten)]
    pub source: crate::commands::tools::ModelSource,
    /// First frame (from 0).
    #[arg(long, default_value_t = 0, value_name = "K")]
    pub first: usize,
    /// Take every K-th frame from the first.
    #[arg(long, default_value_t = 1, value_name = "K")]
    pub every: usize,
    /// Largest number of pictures (the printout says how many selected frames were left
    /// out). The `frame-*.png` of an earlier movie in the folder are removed first.
    #[arg(long, default_value_t = 300, value_name = "N")]
    pub count: usize,
    /// Camera, size and colours (one camera and framing for the whole movie: the view of
    /// the first picture, the frame fitted around every picture's tube).
    #[command(flatten)]
    pub view: ViewArgs,
}

/// Arguments of `polytube export-vtk`.
#[derive(Debug, Args)]
pub struct ExportVtkArgs {
    /// The run directory (with config.toml and trajectory.xyz; a directory of replicas
    /// exports each into its own sub-folder).
    pub run_dir: PathBuf,
    /// Output folder (default: RUN_DIR/vtk).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write every K-th frame (frames 0, K, 2K, …).
    #[arg(long, default_value_t = 1, value_name = "K")]
    pub every: usize,
    /// Write the arrays as ASCII text instead of base64 binary.
    #[arg(long)]
    pub ascii: bool,
}

/// The default camera azimuth: side-on to the end's deflection from the base, so that
/// the bend lies in the image plane (to the right); −90° for a straight tube.
fn side_azimuth(line: &[[f64; 3]]) -> f64 {
    let (Some(a), Some(b)) = (line.first(), line.last()) else {
        return -90.0;
    };
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    if dx.hypot(dy) < 1e-6 {
        return -90.0;
    }
    dy.atan2(dx).to_degrees() - 90.0
}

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
    view: &ViewArgs,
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
fn frame_title(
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

/// Refuses an output file whose name does not end in `.png` (any case).
fn check_png_name(out: &Path) -> Result<()> {
    if out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        return Ok(());
    }
    Err(InputError::new(format!(
        "--out `{}`: the picture is written as PNG, so its name must end in .png",
        out.display()
    ))
    .into())
}

/// Runs `polytube render`.
pub fn render(args: &RenderArgs) -> Result<()> {
    check_png_name(&args.out)?;
    let config = args.source.resolve_for_frame(&args.frame)?;
    let model = &config.model;
    let which = args.frame_index.map_or(Which::Last, Which::Index);
    let frame = read_frame(&args.frame, which, Some(ExpectedCount::for_model(model)))
        .map_err(InputError::from)?;
    let x = &frame.positions;
    check_finite(x, &args.frame, args.frame_index.unwrap_or(0))?;
    let ff = ForceField::new(model).map_err(|e| InputError::new(e.to_string()))?;
    let drawing = LatticeDrawing::new(&ff, config.dynamics.clamp_rings, x);
    let title = args
        .title
        .clone()
        .unwrap_or_else(|| frame_title(args.frame_index, &frame, &config));
    let opts = picture_options(&args.view, &ff, bounds(x), &drawing.line, title);
    render::render_png(&drawing.scene(x), &opts, &args.out).map_err(render_error)?;
    println!(
        "{} ({}×{}) ← {}",
        args.out.display(),
        opts.width,
        opts.height,
        args.frame.display()
    );
    Ok(())
}

/// Runs `polytube movie`: the selected frames read one pass, then drawn in parallel with
/// one camera and one framing (the box around every selected frame).
pub fn movie(args: &MovieArgs) -> Result<()> {
    if args.every == 0 {
        return Err(InputError::new("--every must be at least 1").into());
    }
    if args.count == 0 {
        return Err(InputError::new("--count must be at least 1").into());
    }
    if args.out.exists() && !args.out.is_dir() {
        return Err(InputError::new(format!(
            "--out `{}` exists and is not a directory",
            args.out.display()
        ))
        .into());
    }
    let config = args.source.resolve_for_frame(&args.trajectory)?;
    let ff = ForceField::new(&config.model).map_err(|e| InputError::new(e.to_string()))?;
    let reader = FrameReader::open(
        &args.trajectory,
        Some(ExpectedCount::for_model(&config.model)),
    )
    .map_err(InputError::from)?;
    let vertices = ExpectedCount::for_model(&config.model).vertices;
    let mut frames = Vec::new();
    // Frames selected by --first and --every, drawn or not (past --count).
    let mut selected = 0usize;
    let mut cut = None;
    for (k, frame) in reader.enumerate() {
        let selects = k >= args.first && (k - args.first).is_multiple_of(args.every);
        let frame = match frame {
            Ok(f) => f,
            Err(e) if k > 0 && is_cut_tail(&e, &args.trajectory, vertices) => {
                cut = Some((k, e));
                break;
            }
            Err(e) => return Err(InputError::from(e).into()),
        };
        if !selects {
            continue;
        }
        selected += 1;
        if frames.len() < args.count {
            check_finite(&frame.positions, &args.trajectory, k)?;
            frames.push((k, frame));
        }
    }
    let Some((k0, f0)) = frames.first() else {
        return Err(InputError::new(format!(
            "`{}` has no frame from {} on",
            args.trajectory.display(),
            args.first
        ))
        .into());
    };
    let (lo, hi) = bounds(frames.iter().flat_map(|(_, f)| f.positions.iter()));
    let first = LatticeDrawing::new(&ff, config.dynamics.clamp_rings, &f0.positions);
    let mut base = picture_options(
        &args.view,
        &ff,
        (lo, hi),
        &first.line,
        frame_title(Some(*k0), f0, &config),
    );
    // One framing for every picture: what fits every selected frame (and centerline).
    let lines: Vec<Vec<[f64; 3]>> = frames
        .iter()
        .map(|(_, f)| centerline(&f.positions, config.model.p))
        .collect();
    base.framing = render::framing_around(
        frames
            .iter()
            .flat_map(|(_, f)| f.positions.iter())
            .chain(lines.iter().flatten()),
        &base,
    );
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create `{}`", args.out.display()))?;
    let stale = remove_movie_frames(&args.out)?;
    use rayon::prelude::*;
    frames
        .par_iter()
        .enumerate()
        .map(|(i, (k, frame))| {
            let x = &frame.positions;
            let drawing = LatticeDrawing::new(&ff, config.dynamics.clamp_rings, x);
            let opts = RenderOptions {
                title: frame_title(Some(*k), frame, &config),
                ..base.clone()
            };
            let path = args.out.join(format!("frame-{i:05}.png"));
            render::render_png(&drawing.scene(x), &opts, &path).map_err(render_error)
        })
        .collect::<Result<Vec<()>>>()?;
    println!(
        "{} pictures ({}×{}) of frames {} … {} of `{}` → {}/frame-00000.png …; \
         e.g. `ffmpeg -framerate 20 -i {}/frame-%05d.png movie.mp4`",
        frames.len(),
        base.width,
        base.height,
        k0,
        frames.last().map_or(*k0, |f| f.0),
        args.trajectory.display(),
        args.out.display(),
        args.out.display()
    );
    if stale > 0 {
        println!(
            "removed the {stale} frame-*.png of an earlier movie from {} first",
            args.out.display()
        );
    }
    if frames.len() < selected {
        println!(
            "drew {} of {selected} frames; --count to draw more",
            frames.len()
        );
    }
    if let Some((k, e)) = cut {
        eprintln!(
            "polytube: warning: {e}: frame {k}, the last, is cut short (a run stopped while \
             writing it); it was left out"
        );
    }
    Ok(())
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

/// The hinge index `n·P + j` of each display triangle (see the module docs).
pub fn triangle_hinges(p: usize, triangles: usize) -> Vec<usize> {
    (0..triangles)
        .map(|t| {
            let square = t / 2;
            let (k, j) = (square / p, square % p);
            (k / 2) * p + j
        })
        .collect()
}

fn vtk_error(e: VtkError) -> anyhow::Error {
    match e {
        VtkError::Invalid(m) => InputError::new(m).into(),
        io => anyhow::Error::new(io),
    }
}

/// The folder inside the output folder that an export is written into, whole, before its
/// files are moved out of it: a failed export leaves neither it nor partial files.
const VTK_STAGING: &str = ".export-vtk.tmp";

/// Whether `name` is a file of an export: `trajectory.pvd` or `trajectory_NNNNNN.vtp`.
fn is_vtk_output(name: &str) -> bool {
    name == "trajectory.pvd"
        || name
            .strip_prefix("trajectory_")
            .and_then(|r| r.strip_suffix(".vtp"))
            .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
}

/// What [`export_one`] did: the frames written, and the reading error of a last frame
/// that the trajectory ends before completing (left out).
struct Exported {
    frames: usize,
    cut: Option<(usize, String)>,
}

/// Exports one run directory's trajectory into `out`: every frame is written into a
/// staging folder first, and only when all are written are the files of an earlier
/// export removed from `out` and the new ones moved in. Any error leaves `out` as it was.
/// A last frame that the trajectory ends before completing (a run stopped while writing
/// it) is left out.
fn export_one(
    traj: &Path,
    config: &RunConfig,
    out: &Path,
    every: usize,
    encoding: Encoding,
) -> Result<Exported> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create `{}`", out.display()))?;
    let stage = out.join(VTK_STAGING);
    // The staging folder of an export that was killed.
    if stage.exists() {
        std::fs::remove_dir_all(&stage)
            .with_context(|| format!("cannot remove `{}`", stage.display()))?;
    }
    std::fs::create_dir(&stage).with_context(|| format!("cannot create `{}`", stage.display()))?;
    let written = write_vtk_frames(traj, config, &stage, every, encoding)
        .and_then(|done| publish_vtk(&stage, out).map(|()| done));
    let _ = std::fs::remove_dir_all(&stage);
    written
}

/// Moves the files of a finished export from `stage` into `out`, after removing the
/// files of an earlier export there (which a shorter export would leave behind); the
/// collection last.
fn publish_vtk(stage: &Path, out: &Path) -> Result<()> {
    let names = |dir: &Path| -> Result<Vec<String>> {
        let mut v = Vec::new();
        for e in
            std::fs::read_dir(dir).with_context(|| format!("cannot read `{}`", dir.display()))?
        {
            let e = e.with_context(|| format!("cannot read `{}`", dir.display()))?;
            let name = e.file_name().to_string_lossy().into_owned();
            if is_vtk_output(&name) {
                v.push(name);
            }
        }
        v.sort();
        Ok(v)
    };
    for name in names(out)? {
        let p = out.join(name);
        std::fs::remove_file(&p).with_context(|| format!("cannot remove `{}`", p.display()))?;
    }
    let mut new = names(stage)?;
    // The collection last, once every frame it lists is in place.
    new.sort_by_key(|n| n.ends_with(".pvd"));
    for name in new {
        let (from, to) = (stage.join(&name), out.join(&name));
        std::fs::rename(&from, &to)
            .with_context(|| format!("cannot move `{}` to `{}`", from.display(), to.display()))?;
    }
    Ok(())
}

/// Writes the VTK frames of the trajectory `traj` and their collection into `dir`.
fn write_vtk_frames(
    traj: &Path,
    config: &RunConfig,
    dir: &Path,
    every: usize,
    encoding: Encoding,
) -> Result<Exported> {
    let model = &config.model;
    let ff = ForceField::new(model).map_err(|e| InputError::new(e.to_string()))?;
    let lattice = ff.lattice();
    let p = lattice.p;
    let triangles = lattice.display_triangles();
    // Each display triangle lies in square t/2 = k·P + j (the vertex order of
    // docs/model.md).
    debug_assert_eq!(triangles.len(), 4 * lattice.n * p);
    let hinge_of = triangle_hinges(p, triangles.len());
    let prm = ff.params();
    let sc = curved_minimum(prm.a, prm.b, prm.c);
    let clamped: Vec<i32> = (0..lattice.vertex_count())
        .map(|i| i32::from(i < config.dynamics.clamp_rings * p))
        .collect();
    let mut series = Series::new(dir, "trajectory", encoding).map_err(vtk_error)?;
    let expected = ExpectedCount::for_model(model);
    let vertices = expected.vertices;
    let reader = FrameReader::open(traj, Some(expected)).map_err(InputError::from)?;
    let mut written = 0;
    let mut cut = None;
    for (i, frame) in reader.enumerate() {
        let frame = match frame {
            Ok(f) => f,
            Err(e) if i > 0 && is_cut_tail(&e, traj, vertices) => {
                cut = Some((i, e.to_string()));
                break;
            }
            Err(e) => return Err(InputError::from(e).into()),
        };
        if i % every != 0 {
            continue;
        }
        let x = &frame.positions;
        let hs = ff.hinge_sines(x);
        let vs = ff.vertex_hinge_sines(&hs);
        let cell_s: Vec<f64> = hinge_of.iter().map(|&h| hs[h]).collect();
        let cell_state: Vec<i32> = hinge_of
            .iter()
            .map(|&h| i32::from(is_curved(hs[h], sc)))
            .collect();
        let vtk_frame = Frame {
            points: x,
            triangles: &triangles,
            point_data: vec![
                DataArray::scalars("s2", &vs),
                DataArray::integers("clamped", &clamped),
            ],
            cell_data: vec![
                DataArray::scalars("s2", &cell_s),
                DataArray::integers("curved", &cell_state),
            ],
        };
        let time = frame.time.unwrap_or(i as f64);
        series.write_frame(time, &vtk_frame).map_err(|e| match e {
            VtkError::Invalid(m) => {
                InputError::new(format!("{}: frame {i}: {m}", traj.display())).into()
            }
            io => anyhow::Error::new(io),
        })?;
        written += 1;
    }
    if written == 0 {
        return Err(InputError::new(format!("`{}` has no frame", traj.display())).into());
    }
    series.finish().map_err(vtk_error)?;
    Ok(Exported {
        frames: written,
        cut,
    })
}

/// Runs `polytube export-vtk`.
pub fn export_vtk(args: &ExportVtkArgs) -> Result<()> {
    if args.every == 0 {
        return Err(InputError::new("--every must be at least 1").into());
    }
    let dir = &args.run_dir;
    if !dir.is_dir() {
        return Err(InputError::new(format!("`{}` is not a run directory", dir.display())).into());
    }
    let cfg_path = if dir.join(names::CONFIG).exists() {
        dir.join(names::CONFIG)
    } else {
        crate::commands::tools::run_dir_config(&dir.join(names::TRAJECTORY)).ok_or_else(|| {
            InputError::new(format!(
                "`{}` is not a run directory: it has no {}",
                dir.display(),
                names::CONFIG
            ))
        })?
    };
    let config = RunConfig::from_file(&cfg_path).map_err(InputError::from)?;
    let out = args.out.clone().unwrap_or_else(|| dir.join("vtk"));
    let encoding = if args.ascii {
        Encoding::Ascii
    } else {
        Encoding::Base64
    };
    let traj = dir.join(names::TRAJECTORY);
    let mut jobs: Vec<(PathBuf, PathBuf)> = Vec::new();
    if traj.exists() {
        jobs.push((traj, out.clone()));
    } else {
        let mut reps: Vec<PathBuf> = std::fs::read_dir(dir)
            .with_context(|| format!("cannot read `{}`", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.is_dir()
                    && p.file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with("replica-"))
                    && p.join(names::TRAJECTORY).exists()
            })
            .collect();
        reps.sort();
        for r in reps {
            let name = r.file_name().map(|n| n.to_os_string()).unwrap_or_default();
            jobs.push((r.join(names::TRAJECTORY), out.join(name)));
        }
    }
    if jobs.is_empty() {
        return Err(InputError::new(format!(
            "`{}` has no {} (nor replica folders with one)",
            dir.display(),
            names::TRAJECTORY
        ))
        .into());
    }
    for (traj, out) in jobs {
        let done = export_one(&traj, &config, &out, args.every, encoding)?;
        let n = done.frames;
        println!(
            "{n} frame{} → {}",
            if n == 1 { "" } else { "s" },
            out.join("trajectory.pvd").display()
        );
        if let Some((k, e)) = done.cut {
            eprintln!(
                "polytube: warning: {e}: frame {k}, the last, is cut short (a run stopped \
                 while writing it); it was left out"
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use polytube_core::lattice::Lattice;
    use polytube_core::params::Diagonals;

    /// The hinge a triangle is given is an edge of its square (the shared hinge edge).
    #[test]
    fn each_triangle_touches_its_hinge() {
        for diag in [Diagonals::Crossed, Diagonals::Zigzag, Diagonals::Uniform] {
            let (p, n) = (5, 3);
            let lat = Lattice::new(p, n, diag);
            let tris = lat.display_triangles();
            for (t, h) in triangle_hinges(p, tris.len()).into_iter().enumerate() {
                let e = lat.b2[h];
                // Both hinge vertices are corners of the square the triangle lies in.
                let square = t / 2;
                let (k, j) = (square / p, square % p);
                let corners = [
                    lat.vertex(k, j),
                    lat.vertex(k, j + 1),
                    lat.vertex(k + 1, j),
                    lat.vertex(k + 1, j + 1),
                ];
                for v in e {
                    assert!(corners.contains(&(v as usize)), "{diag:?} t {t} h {h}");
                }
                for v in tris[t] {
                    assert!(corners.contains(&v), "{diag:?}: triangle {t} not in square");
                }
            }
        }
    }

    #[test]
    fn side_azimuth_puts_the_bend_to_the_right() {
        let line = [[0.0, 0.0, 0.0], [0.0, 2.0, 10.0]];
        assert!((side_azimuth(&line) - 0.0).abs() < 1e-12);
        assert_eq!(side_azimuth(&[[0.0; 3], [0.0, 0.0, 5.0]]), -90.0);
    }
}
