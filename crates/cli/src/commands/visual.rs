//! `polytube render FRAME --out PNG` (a picture of one frame of the lattice) and
//! `polytube export-vtk RUN_DIR` (a run's trajectory as VTK PolyData frames for ParaView).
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
//! cell data `s2` and `curved` (0 straight, 1 curved: nearer the curved minimum than 0,
//! SPEC §7) of the hinge the triangle's square belongs to. Square (k, j), between rings
//! k and k+1 and columns j and j+1, belongs to dimer k/2 and touches exactly one hinge:
//! the hinge (k/2, j) of the same column, its top edge for even k and its bottom edge for
//! odd k. Both triangles of the square take that hinge's values. Frames are read and
//! written one at a time, so a long trajectory is never held in memory; the `.pvd`
//! lists every frame with its `Time`.

use crate::config::RunConfig;
use crate::error::InputError;
use crate::render::{self, Framing, RenderError, RenderOptions, Scene, View};
use crate::rundir::centerline;
use crate::rundir::names;
use crate::vtk::{DataArray, Encoding, Frame, Series, VtkError};
use crate::xyz::{read_frame, ExpectedCount, FrameReader, Which};
use anyhow::{Context, Result};
use clap::Args;
use polytube_core::energy::ForceField;
use polytube_core::ground_state::{curved_minimum, is_curved};
use std::path::{Path, PathBuf};

/// Arguments of `polytube render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The frame: an XYZ file (a run's trajectory.xyz or final.xyz, or any plain or
    /// extended XYZ in SPEC vertex order); the last frame unless --frame K.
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
    /// Title (default: the file, frame, step and time).
    #[arg(long)]
    pub title: Option<String>,
    /// Half-range R of the colour map: s is coloured by s/R (default: |s*| of the curved
    /// minimum, or the frame's largest |s| when the well has none).
    #[arg(long)]
    pub range: Option<f64>,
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

/// Runs `polytube render`.
pub fn render(args: &RenderArgs) -> Result<()> {
    let config = args.source.resolve_for_frame(&args.frame)?;
    let model = &config.model;
    let which = args.frame_index.map_or(Which::Last, Which::Index);
    let frame = read_frame(&args.frame, which, Some(ExpectedCount::for_model(model)))
        .map_err(InputError::from)?;
    let x = &frame.positions;
    if let Some(i) = x.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
        return Err(InputError::new(format!(
            "`{}`: vertex {i} has a non-finite position",
            args.frame.display()
        ))
        .into());
    }
    let ff = ForceField::new(model).map_err(|e| InputError::new(e.to_string()))?;
    let lattice = ff.lattice();
    let p = lattice.p;
    let s2 = ff.vertex_hinge_sines(&ff.hinge_sines(x));
    let triangles = lattice.display_triangles();
    let edges: Vec<[usize; 2]> = lattice
        .b1
        .iter()
        .chain(&lattice.b2)
        .chain(&lattice.b3)
        .map(|e| [e[0] as usize, e[1] as usize])
        .collect();
    let clamped: Vec<usize> = (0..config.dynamics.clamp_rings * p).collect();
    let line = centerline(x, p);

    // Portrait for a tube taller than wide (seen from the side), landscape otherwise.
    let (lo, hi) = x.iter().fold(
        ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
        |(lo, hi), v| {
            (
                [lo[0].min(v[0]), lo[1].min(v[1]), lo[2].min(v[2])],
                [hi[0].max(v[0]), hi[1].max(v[1]), hi[2].max(v[2])],
            )
        },
    );
    let wide = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let tall = hi[2] - lo[2] > wide;
    let (dw, dh) = if tall { (750, 1200) } else { (1200, 900) };
    let range = match args.range {
        Some(r) => Some(r),
        None => {
            let prm = ff.params();
            curved_minimum(prm.a, prm.b, prm.c).map(f64::abs)
        }
    };
    let title = match &args.title {
        Some(t) => t.clone(),
        None => {
            let name = args
                .frame
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let mut t = name;
            if let Some(k) = args.frame_index {
                t.push_str(&format!(", frame {k}"));
            }
            if let Some(s) = frame.step {
                t.push_str(&format!(", step {s}"));
            }
            if let Some(time) = frame.time {
                t.push_str(&format!(", t = {time} τ"));
            }
            t.push_str(&format!(
                "  (P = {}, N = {}, T = {})",
                model.p, model.n, config.dynamics.t
            ));
            t
        }
    };
    let opts = RenderOptions {
        width: args.width.unwrap_or(dw),
        height: args.height.unwrap_or(dh),
        view: View {
            azimuth_deg: args.azimuth.unwrap_or_else(|| side_azimuth(&line)),
            elevation_deg: args.elevation,
            zoom: args.zoom,
        },
        framing: Framing::Auto,
        color_range: range,
        title,
        ..RenderOptions::default()
    };
    let scene = Scene {
        positions: x,
        triangles: &triangles,
        scalar: &s2,
        clamped: &clamped,
        edges: &edges,
        centerline: &line,
    };
    render::render_png(&scene, &opts, &args.out).map_err(render_error)?;
    println!(
        "{} ({}×{}) ← {}",
        args.out.display(),
        opts.width,
        opts.height,
        args.frame.display()
    );
    Ok(())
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

/// Exports one run directory's trajectory into `out`; returns the frames written.
fn export_one(
    traj: &Path,
    config: &RunConfig,
    out: &Path,
    every: usize,
    encoding: Encoding,
) -> Result<usize> {
    let model = &config.model;
    let ff = ForceField::new(model).map_err(|e| InputError::new(e.to_string()))?;
    let lattice = ff.lattice();
    let p = lattice.p;
    let triangles = lattice.display_triangles();
    // Each display triangle lies in square t/2 = k·P + j (SPEC §2's order).
    debug_assert_eq!(triangles.len(), 4 * lattice.n * p);
    let hinge_of = triangle_hinges(p, triangles.len());
    let prm = ff.params();
    let sc = curved_minimum(prm.a, prm.b, prm.c);
    let clamped: Vec<i32> = (0..lattice.vertex_count())
        .map(|i| i32::from(i < config.dynamics.clamp_rings * p))
        .collect();
    std::fs::create_dir_all(out).with_context(|| format!("cannot create `{}`", out.display()))?;
    // Remove the frames of an earlier export, which a shorter one would leave behind.
    for e in std::fs::read_dir(out).with_context(|| format!("cannot read `{}`", out.display()))? {
        let e = e?;
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with("trajectory_") && name.ends_with(".vtp") {
            std::fs::remove_file(e.path())?;
        }
    }
    let mut series = Series::new(out, "trajectory", encoding).map_err(vtk_error)?;
    let reader =
        FrameReader::open(traj, Some(ExpectedCount::for_model(model))).map_err(InputError::from)?;
    let mut written = 0;
    for (i, frame) in reader.enumerate() {
        let frame = frame.map_err(InputError::from)?;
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
        // Keep the collection current, so that an interrupted export is still readable.
        if written % 100 == 0 {
            series.finish().map_err(vtk_error)?;
        }
    }
    if written == 0 {
        return Err(InputError::new(format!("`{}` has no frame", traj.display())).into());
    }
    series.finish().map_err(vtk_error)?;
    Ok(written)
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
        let n = export_one(&traj, &config, &out, args.every, encoding)?;
        println!(
            "{n} frame{} → {}",
            if n == 1 { "" } else { "s" },
            out.join("trajectory.pvd").display()
        );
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
