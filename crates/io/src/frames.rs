//! The one frame a tool reads (`polytube energy`, `minimize`, `render`, …) and the model
//! it is read with, and the one frame `minimize` and `ground-state` write.
//!
//! A frame's model is the caller's configuration file or preset when given one, else the
//! `config.toml` of the run directory the frame sits in (for a `replica-*` folder
//! without one, its parent's), else the default preset; `--set` overrides apply on top.

use crate::config::RunConfig;
use crate::error::InputError;
use crate::fsio::write_atomic;
use crate::run_files::names;
use crate::xyz::{format_frame, read_frame, ExpectedCount, FrameOut, Precision, Species, Which};
use polytube_core::energy::ForceField;
use polytube_core::ModelParams;
use std::path::{Path, PathBuf};

/// The run directory's configuration for a file in it: `config.toml` next to the file,
/// or in the parent of a `replica-*` folder.
pub fn run_dir_config(file: &Path) -> Option<PathBuf> {
    let dir = file.parent()?;
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let here = dir.join(names::CONFIG);
    if here.exists() {
        return Some(here);
    }
    let is_replica = dir
        .file_name()
        .is_some_and(|n| n.to_string_lossy().starts_with("replica-"));
    if is_replica {
        let up = dir.parent()?.join(names::CONFIG);
        if up.exists() {
            return Some(up);
        }
    }
    None
}

/// The model of a frame: `config` or `preset` if given, else the run directory's
/// configuration ([`run_dir_config`]), else the default preset; `sets` on top.
pub fn frame_config(
    frame: &Path,
    config: Option<&Path>,
    preset: Option<&str>,
    sets: &[String],
) -> Result<RunConfig, InputError> {
    let found;
    let file = match (config, preset) {
        (Some(c), _) => Some(c),
        (None, Some(_)) => None,
        (None, None) => {
            found = run_dir_config(frame);
            found.as_deref()
        }
    };
    RunConfig::resolve(file, preset, sets).map_err(InputError::from)
}

/// The positions of frame `frame` of an XYZ file (the last without one), checked against
/// the model's vertex count.
pub fn read_positions(
    path: &Path,
    frame: Option<usize>,
    model: &ModelParams,
) -> Result<Vec<[f64; 3]>, InputError> {
    let which = frame.map_or(Which::Last, Which::Index);
    let f = read_frame(path, which, Some(ExpectedCount::for_model(model)))?;
    Ok(f.positions)
}

/// Writes positions as one full-precision extended XYZ frame (atomically), with the
/// per-vertex hinge sines as `s2` and the first `fixed` vertices as species `B`.
pub fn write_positions(
    path: &Path,
    ff: &ForceField,
    x: &[[f64; 3]],
    fixed: usize,
) -> anyhow::Result<()> {
    let s2 = ff.vertex_hinge_sines(&ff.hinge_sines(x));
    let species: Vec<&str> = (0..x.len())
        .map(|i| if i < fixed { "B" } else { "C" })
        .collect();
    let text = format_frame(
        &FrameOut {
            positions: x,
            species: Species::PerVertex(&species),
            scalar: Some(("s2", &s2)),
            time: 0.0,
            step: 0,
        },
        Precision::Full,
    )?;
    write_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_replica_takes_its_parents_config() {
        let dir = tempfile::tempdir().unwrap();
        let rep = dir.path().join("replica-001");
        std::fs::create_dir(&rep).unwrap();
        assert_eq!(run_dir_config(&rep.join("final.xyz")), None);
        std::fs::write(dir.path().join(names::CONFIG), "").unwrap();
        assert_eq!(
            run_dir_config(&rep.join("final.xyz")),
            Some(dir.path().join(names::CONFIG))
        );
        std::fs::write(rep.join(names::CONFIG), "").unwrap();
        assert_eq!(
            run_dir_config(&rep.join("final.xyz")),
            Some(rep.join(names::CONFIG))
        );
    }
}
