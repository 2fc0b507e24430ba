//! How far a point's replicas got: the state of a run directory, read from its files.

use anyhow::Result;
use polytube_io::config::one_line;
use polytube_io::error::InputError;
use polytube_io::run_files::{names, RunState};
use serde_json::Value;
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
}

impl PointStatus {
    /// The name written to `index.json`.
    pub fn name(self) -> &'static str {
        match self {
            PointStatus::Pending => "pending",
            PointStatus::Partial => "partial",
            PointStatus::Done => "done",
        }
    }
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
