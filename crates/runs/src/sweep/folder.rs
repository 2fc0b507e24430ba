//! A plan bound to an output folder: the folder's setup (the plan copy, its checks and
//! `index.json`), each point's folder and configuration file.

use super::files;
use super::plan::{Base, Plan, PointSpec};
use super::status::{
    index_entry, point_status, replica_dirs, write_index_file, Failure, PointStatus,
};
use anyhow::{Context, Result};
use polytube_io::config::RunConfig;
use polytube_io::error::InputError;
use polytube_io::fsio::{write_atomic, DirLock, LOCK_FILE};
use polytube_io::run_files::names;
use serde_json::json;
use std::path::{Path, PathBuf};

/// A plan bound to an output folder.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The plan.
    pub plan: Plan,
    /// The output folder.
    pub out: PathBuf,
    /// Every point with its configuration.
    pub points: Vec<(PointSpec, RunConfig)>,
}

impl Sweep {
    /// Binds a plan to a folder (default `sweeps/NAME`) and checks every point, without
    /// writing anything.
    pub fn new(plan: Plan, out: Option<&Path>) -> Result<Sweep, InputError> {
        let out = match out {
            Some(o) => o.to_path_buf(),
            None => Path::new("sweeps").join(&plan.name),
        };
        let points = plan.check_points()?;
        Ok(Sweep { plan, out, points })
    }

    /// The run directory of point `index`.
    pub fn point_dir(&self, index: usize) -> PathBuf {
        self.out
            .join(files::POINTS)
            .join(&self.points[index].0.dir_name)
    }

    /// Creates the folder, or checks that it holds the same plan; copies the plan and
    /// writes `index.json`. Safe to call from many processes at once.
    pub fn setup(&self) -> Result<()> {
        let out = &self.out;
        let plan_copy = out.join(files::PLAN);
        if out.exists() && !out.is_dir() {
            return Err(InputError::new(format!(
                "`{}` exists and is not a directory",
                out.display()
            ))
            .into());
        }
        std::fs::create_dir_all(out)
            .with_context(|| format!("cannot create `{}`", out.display()))?;
        // The shared files are checked and written under the sweep's lock, which every
        // task takes in turn for a moment.
        let _lock = DirLock::acquire_wait(out)?;
        if plan_copy.exists() {
            let old = Plan::from_file(&plan_copy)?;
            self.plan.same_sweep(&old).map_err(|what| {
                InputError::new(format!(
                    "`{}` holds a different sweep ({what} differs from {}): choose another --out",
                    out.display(),
                    self.plan.origin
                ))
            })?;
        } else if std::fs::read_dir(out)
            .with_context(|| format!("cannot read `{}`", out.display()))?
            .filter_map(|e| e.ok())
            .any(|e| e.file_name() != LOCK_FILE)
        {
            return Err(InputError::new(format!(
                "`{}` is not empty and holds no {}: choose another --out",
                out.display(),
                files::PLAN
            ))
            .into());
        }
        std::fs::create_dir_all(out.join(files::POINTS))
            .with_context(|| format!("cannot create `{}`", out.display()))?;
        let same_text =
            std::fs::read_to_string(&plan_copy).ok().as_deref() == Some(&self.plan.text);
        if !same_text {
            write_atomic(&plan_copy, self.plan.text.as_bytes())?;
        }
        if let Base::Config(p) = &self.plan.base {
            // Keep what the base file was, since the plan copy only names it.
            let src = self.plan.folder.join(p);
            let bytes =
                std::fs::read(&src).with_context(|| format!("cannot read `{}`", src.display()))?;
            let dst = out.join("base_config.toml");
            if std::fs::read(&dst).ok().as_deref() != Some(&bytes[..]) {
                write_atomic(&dst, &bytes)?;
            }
        }
        self.write_index()?;
        Ok(())
    }

    /// The point's status, from its files.
    pub fn status(&self, index: usize) -> Result<PointStatus, InputError> {
        Ok(self.status_and_failure(index)?.0)
    }

    /// The point's status and the first failure recorded among its unfinished replicas.
    pub fn status_and_failure(
        &self,
        index: usize,
    ) -> Result<(PointStatus, Option<Failure>), InputError> {
        let (_, config) = &self.points[index];
        let (status, failure, _) = point_status(
            &self.point_dir(index),
            self.plan.replicas,
            config.dynamics.steps,
        )?;
        Ok((status, failure))
    }

    /// Writes `index.json`: every point with its status from the files (a failed one with
    /// its error and log).
    pub fn write_index(&self) -> Result<()> {
        // Under the sweep's lock, so that the statuses read are those of the files when
        // it is written, and the last task to finish writes the last word.
        let _lock = DirLock::acquire_wait(&self.out)?;
        let points: Vec<_> = self
            .points
            .iter()
            .map(|(spec, _)| match self.status_and_failure(spec.index) {
                Ok((status, failure)) => index_entry(spec, status.name(), failure.as_ref()),
                Err(e) => {
                    let mut p = index_entry(spec, "unreadable", None);
                    p["error"] = json!(e.to_string());
                    p
                }
            })
            .collect();
        write_index_file(&self.out, &self.plan, points)
    }

    /// Prepares a point's folder: writes its `config.toml`, or checks the one there
    /// (updating it when only `dynamics.steps` or the checkpoint settings changed), and makes the replica
    /// folders.
    pub(super) fn prepare_point(&self, index: usize) -> Result<()> {
        let (_, config) = &self.points[index];
        let dir = self.point_dir(index);
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create `{}`", dir.display()))?;
        let cfg_path = dir.join(names::CONFIG);
        let text = config.to_toml_string().map_err(InputError::from)?;
        if cfg_path.exists() {
            let old = RunConfig::from_file(&cfg_path).map_err(InputError::from)?;
            if old != *config {
                let mut frozen = config.clone();
                frozen.dynamics.steps = old.dynamics.steps;
                frozen.output = old.output.clone();
                if frozen != old {
                    return Err(InputError::new(format!(
                        "`{}` differs from what the plan gives for point {}: choose another --out",
                        cfg_path.display(),
                        index
                    ))
                    .into());
                }
                if config.dynamics.steps < old.dynamics.steps {
                    return Err(InputError::new(format!(
                        "`{}` asks for {} steps, the plan for fewer ({})",
                        cfg_path.display(),
                        old.dynamics.steps,
                        config.dynamics.steps
                    ))
                    .into());
                }
                write_atomic(&cfg_path, text.as_bytes())?;
            }
        } else {
            write_atomic(&cfg_path, text.as_bytes())?;
        }
        for d in replica_dirs(&dir, self.plan.replicas) {
            std::fs::create_dir_all(&d)
                .with_context(|| format!("cannot create `{}`", d.display()))?;
        }
        Ok(())
    }
}
