//! A run's trajectory as VTK PolyData frames for ParaView (`polytube export-vtk`): one
//! `.vtp` per frame and a `.pvd` collection listing every frame with its `Time`.
//!
//! # What a VTK frame holds
//! Points: the vertices, with point data `s2` (the per-vertex hinge sine,
//! `ForceField::vertex_hinge_sines`, computed from the positions) and `clamped` (1 for a
//! clamped vertex). Cells: the triangles of one mesh (the rising one for the crossed
//! split, as in a picture), with cell data `s2` and `curved` (0 straight, 1 curved: nearer
//! the curved minimum than 0, as in docs/model.md) of the hinge the triangle's square
//! belongs to, [`Lattice::display_triangle_hinges`]: the square of a dimer's lower half
//! has the dimer's hinge as its top edge, the upper half's as its bottom edge, and both
//! triangles of a square take that hinge's values. Frames are read and written one at a
//! time, so a long trajectory is never held in memory.
//!
//! [`Lattice::display_triangle_hinges`]: polytube_core::Lattice::display_triangle_hinges

use anyhow::{Context, Result};
use polytube_core::energy::ForceField;
use polytube_core::ground_state::{curved_minimum, is_curved};
use polytube_io::config::RunConfig;
use polytube_io::error::InputError;
use polytube_io::frames::run_dir_config;
use polytube_io::run_files::names;
use polytube_io::vtk::{DataArray, Encoding, Frame, Series, VtkError};
use polytube_io::xyz::{is_cut_tail, ExpectedCount, FrameReader};
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};

/// What an export of a run directory does: its configuration, and one job per trajectory
/// (the run's own, or each replica's into a sub-folder of the same name).
#[derive(Debug, Clone)]
pub struct ExportPlan {
    /// The run directory's configuration.
    pub config: RunConfig,
    /// The trajectories and the folders they are exported into, in order.
    pub jobs: Vec<ExportJob>,
}

/// One trajectory to export.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportJob {
    /// The trajectory.xyz.
    pub trajectory: PathBuf,
    /// The output folder.
    pub out: PathBuf,
}

impl ExportJob {
    /// Exports the trajectory (every `every`-th frame, from 0), atomically as a whole.
    pub fn run(
        &self,
        config: &RunConfig,
        every: NonZeroUsize,
        encoding: Encoding,
    ) -> Result<Exported> {
        export_one(&self.trajectory, config, &self.out, every, encoding)
    }

    /// The collection file the export writes.
    pub fn collection(&self) -> PathBuf {
        self.out.join("trajectory.pvd")
    }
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

/// What [`ExportJob::run`] did: the frames written, and the reading error of a last
/// frame that the trajectory ends before completing (left out).
#[derive(Debug, Clone, PartialEq)]
pub struct Exported {
    /// The frames written.
    pub frames: usize,
    /// The index and reading error of a cut last frame.
    pub cut: Option<(usize, String)>,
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
    every: NonZeroUsize,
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
    every: NonZeroUsize,
    encoding: Encoding,
) -> Result<Exported> {
    let model = &config.model;
    let ff = ForceField::new(model).map_err(|e| InputError::new(e.to_string()))?;
    let lattice = ff.lattice();
    let triangles = lattice.display_triangles();
    let hinge_of = lattice.display_triangle_hinges();
    let prm = ff.params();
    let sc = curved_minimum(prm.a, prm.b, prm.c);
    let mut clamped = vec![0i32; lattice.vertex_count()];
    for v in 0..lattice.clamped(config.dynamics.clamp_rings) {
        clamped[v] = 1;
    }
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
        if i % every.get() != 0 {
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

/// The export of the run directory `dir` into `out` (default: `dir/vtk`): its
/// configuration (`config.toml`, or a replica's parent's) and its trajectories (its own,
/// else those of its `replica-*` folders, each into `out/replica-*`).
pub fn plan(dir: &Path, out: Option<&Path>) -> Result<ExportPlan> {
    if !dir.is_dir() {
        return Err(InputError::new(format!("`{}` is not a run directory", dir.display())).into());
    }
    let cfg_path = if dir.join(names::CONFIG).exists() {
        dir.join(names::CONFIG)
    } else {
        run_dir_config(&dir.join(names::TRAJECTORY)).ok_or_else(|| {
            InputError::new(format!(
                "`{}` is not a run directory: it has no {}",
                dir.display(),
                names::CONFIG
            ))
        })?
    };
    let config = RunConfig::from_file(&cfg_path).map_err(InputError::from)?;
    let out = out.map_or_else(|| dir.join("vtk"), Path::to_path_buf);
    let traj = dir.join(names::TRAJECTORY);
    let mut jobs = Vec::new();
    if traj.exists() {
        jobs.push(ExportJob {
            trajectory: traj,
            out: out.clone(),
        });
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
            jobs.push(ExportJob {
                trajectory: r.join(names::TRAJECTORY),
                out: out.join(name),
            });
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
    Ok(ExportPlan { config, jobs })
}
