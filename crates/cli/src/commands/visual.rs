//! `polytube render FRAME --out PNG` (a picture of one frame of the lattice),
//! `polytube movie TRAJECTORY --out DIR` (pictures of many frames with one camera) and
//! `polytube export-vtk RUN_DIR` (a run's trajectory as VTK PolyData frames for
//! ParaView): the arguments, and calls of `polytube_viz::pictures` (what a picture shows)
//! and `polytube_runs::export_vtk` (what a VTK frame holds).
//!
//! The model comes from `--config`/`--preset`/`--set`, or else from the `config.toml` of
//! the run directory the file sits in (for a replica folder, its parent's).

use anyhow::Result;
use clap::Args;
use polytube_io::error::InputError;
use polytube_io::vtk::Encoding;
use polytube_runs::export_vtk;
use polytube_viz::pictures::{self, MovieOptions, PictureView};
use std::num::NonZeroUsize;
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
    /// Take every K-th frame from the first (default: the stride that spreads --count
    /// pictures over the whole trajectory).
    #[arg(long, value_name = "K")]
    pub every: Option<usize>,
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

impl ViewArgs {
    fn view(&self) -> PictureView {
        PictureView {
            azimuth: self.azimuth,
            elevation: self.elevation,
            zoom: self.zoom,
            width: self.width,
            height: self.height,
            range: self.range,
        }
    }
}

/// `--flag`'s value, at least 1.
fn at_least_one(flag: &str, v: usize) -> Result<NonZeroUsize> {
    NonZeroUsize::new(v).ok_or_else(|| InputError::new(format!("{flag} must be at least 1")).into())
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
    let (width, height) = pictures::render_frame(
        &args.frame,
        args.frame_index,
        &config,
        &args.view.view(),
        args.title.clone(),
        &args.out,
    )?;
    println!(
        "{} ({width}×{height}) ← {}",
        args.out.display(),
        args.frame.display()
    );
    Ok(())
}

/// Runs `polytube movie`.
pub fn movie(args: &MovieArgs) -> Result<()> {
    let every = args.every.map(|e| at_least_one("--every", e)).transpose()?;
    let count = at_least_one("--count", args.count)?;
    if args.out.exists() && !args.out.is_dir() {
        return Err(InputError::new(format!(
            "--out `{}` exists and is not a directory",
            args.out.display()
        ))
        .into());
    }
    let config = args.source.resolve_for_frame(&args.trajectory)?;
    let opts = MovieOptions {
        first: args.first,
        every,
        count,
        view: args.view.view(),
    };
    let m = pictures::movie(&args.trajectory, &config, &opts, &args.out)?;
    println!(
        "{} pictures ({}×{}) of frames {} … {} of `{}` → {}/frame-00000.png …; \
         e.g. `ffmpeg -framerate 20 -i {}/frame-%05d.png movie.mp4`",
        m.pictures,
        m.size.0,
        m.size.1,
        m.frames.0,
        m.frames.1,
        args.trajectory.display(),
        args.out.display(),
        args.out.display()
    );
    if m.removed > 0 {
        println!(
            "removed the {} frame-*.png of an earlier movie from {} first",
            m.removed,
            args.out.display()
        );
    }
    if m.pictures < m.selected {
        println!(
            "drew {} of {} frames; --count to draw more",
            m.pictures, m.selected
        );
    }
    if let Some((k, e)) = m.cut {
        warn_cut(k, &e);
    }
    Ok(())
}

/// The warning for a last frame a stopped run cut short.
fn warn_cut(k: usize, e: &str) {
    eprintln!(
        "polytube: warning: {e}: frame {k}, the last, is cut short (a run stopped while \
         writing it); it was left out"
    );
}

/// Runs `polytube export-vtk`.
pub fn export_vtk(args: &ExportVtkArgs) -> Result<()> {
    let every = at_least_one("--every", args.every)?;
    let plan = export_vtk::plan(&args.run_dir, args.out.as_deref())?;
    let encoding = if args.ascii {
        Encoding::Ascii
    } else {
        Encoding::Base64
    };
    for job in &plan.jobs {
        let done = job.run(&plan.config, every, encoding)?;
        let n = done.frames;
        println!(
            "{n} frame{} → {}",
            if n == 1 { "" } else { "s" },
            job.collection().display()
        );
        if let Some((k, e)) = done.cut {
            warn_cut(k, &e);
        }
    }
    Ok(())
}
