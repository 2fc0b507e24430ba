//! How far a point's replicas got: the state of a run directory, read from its files.

use super::plan::{Plan, PointSpec};
use super::{files, COLLECTED_FORMAT};
use anyhow::Result;
use polytube_io::config::one_line;
use polytube_io::error::InputError;
use polytube_io::run_files::{names, RunState};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// The state of one replica's run directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplicaState {
    /// Nothing to continue: starts from step 0.
    Fresh,
    /// A checkpoint at this step: continues from it.
    Resume(u64),
    /// Finished: `summary.json` has the configured number of steps.
    Done,
}

/// The state of a point: every replica's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointStatus {
    /// No replica started.
    Pending,
    /// Some replica started or finished, not all finished.
    Partial,
    /// Every replica finished.
    Done,
    /// A replica's last run failed (its run directory holds a `failure.json`) and it has
    /// not run again since.
    Failed,
}

impl PointStatus {
    /// The name written to `index.json`.
    pub fn name(self) -> &'static str {
        match self {
            PointStatus::Pending => "pending",
            PointStatus::Partial => "partial",
            PointStatus::Done => "done",
            PointStatus::Failed => "failed",
        }
    }
}

/// Why a replica's last run failed: its `failure.json`.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Failure {
    /// The error, in one line.
    pub error: String,
    /// The log of the process that ran it (`sweep --log`, which the Slurm script passes),
    /// if it was given one.
    pub log: Option<String>,
}

impl Failure {
    /// The failure recorded in run directory `dir`, if any.
    pub fn read(dir: &Path) -> Option<Failure> {
        let text = std::fs::read_to_string(dir.join(super::files::FAILURE)).ok()?;
        serde_json::from_str(&text).ok()
    }

    /// Records it in run directory `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self)? + "\n";
        polytube_io::fsio::write_atomic(&dir.join(super::files::FAILURE), text.as_bytes())
    }

    /// Removes the record of run directory `dir` (before it runs again).
    pub fn clear(dir: &Path) -> Result<()> {
        let path = dir.join(super::files::FAILURE);
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                Err(anyhow::Error::new(e).context(format!("cannot remove `{}`", path.display())))
            }
            _ => Ok(()),
        }
    }
}

/// A point's status, the first failure recorded among its unfinished replicas, and its
/// finished replicas (index, directory).
pub(super) type PointFiles = (PointStatus, Option<Failure>, Vec<(usize, PathBuf)>);

/// A point's status from the files of its replicas' run directories (runs of `target`
/// steps), with its failure and finished replicas ([`PointFiles`]).
pub(super) fn point_status(
    point_dir: &Path,
    replicas: usize,
    target: u64,
) -> Result<PointFiles, InputError> {
    let mut done = Vec::new();
    let mut started = false;
    let mut failure = None;
    for (r, d) in replica_dirs(point_dir, replicas).into_iter().enumerate() {
        match replica_state(&d, target)? {
            ReplicaState::Done => {
                done.push((r, d));
                continue;
            }
            ReplicaState::Resume(_) => started = true,
            ReplicaState::Fresh => {}
        }
        if failure.is_none() {
            failure = Failure::read(&d);
        }
    }
    let status = if failure.is_some() {
        PointStatus::Failed
    } else if done.len() == replicas {
        PointStatus::Done
    } else if !done.is_empty() || started {
        PointStatus::Partial
    } else {
        PointStatus::Pending
    };
    Ok((status, failure, done))
}

/// A replica's `summary.json` (at `path`) as JSON.
pub(super) fn read_summary(path: &Path) -> Result<Value, InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(format!("cannot read `{}`: {e}", path.display())))?;
    serde_json::from_str(&text).map_err(|e| {
        InputError::new(format!(
            "`{}` is not JSON: {}",
            path.display(),
            one_line(&e.to_string())
        ))
    })
}

/// The `steps` of a `summary.json`.
fn summary_steps(path: &Path) -> Result<u64, InputError> {
    read_summary(path)?
        .get("steps")
        .and_then(Value::as_u64)
        .ok_or_else(|| InputError::new(format!("`{}` has no `steps`", path.display())))
}

/// The state of a replica's run directory for a run of `target` steps.
pub fn replica_state(dir: &Path, target: u64) -> Result<ReplicaState, InputError> {
    let summary = dir.join(names::SUMMARY);
    if summary.exists() && summary_steps(&summary)? == target {
        return Ok(ReplicaState::Done);
    }
    let cp = dir.join(names::CHECKPOINT);
    if cp.exists() {
        let state = RunState::read(&cp).map_err(|e| InputError::new(format!("{e:#}")))?;
        if state.sim.step > target {
            return Err(InputError::new(format!(
                "`{}` is at step {}, beyond the {target} steps the plan asks for",
                cp.display(),
                state.sim.step
            )));
        }
        return Ok(ReplicaState::Resume(state.sim.step));
    }
    Ok(ReplicaState::Fresh)
}

/// The run directories of a point's replicas (the point folder itself for one replica).
pub fn replica_dirs(point_dir: &Path, replicas: usize) -> Vec<PathBuf> {
    if replicas == 1 {
        vec![point_dir.to_path_buf()]
    } else {
        (0..replicas)
            .map(|r| point_dir.join(format!("replica-{r:03}")))
            .collect()
    }
}

/// A point's entry in `index.json`.
pub(super) fn index_entry(spec: &PointSpec, status: &str, failure: Option<&Failure>) -> Value {
    let mut p = json!({
        "index": spec.index,
        "dir": format!("{}/{}", files::POINTS, spec.dir_name),
        "parameters": spec.params_json(),
        "seed": spec.seed,
        "status": status,
    });
    if let Some(f) = failure {
        p["error"] = json!(f.error);
        p["log"] = json!(f.log);
    }
    p
}

/// Writes the sweep folder `dir`'s `index.json` with these point entries (the caller
/// holds the sweep's lock).
pub(super) fn write_index_file(dir: &Path, plan: &Plan, points: Vec<Value>) -> Result<()> {
    let doc = json!({
        "format": COLLECTED_FORMAT,
        "name": plan.name,
        "seed": plan.seed,
        "replicas": plan.replicas,
        "grid": plan.grid.iter().map(|a| a.key.clone()).collect::<Vec<_>>(),
        "points": points,
    });
    let text = serde_json::to_string_pretty(&doc)? + "\n";
    polytube_io::fsio::write_atomic(&dir.join(files::INDEX), text.as_bytes())
}
