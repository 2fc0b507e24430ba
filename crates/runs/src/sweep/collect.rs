//! Collecting a finished sweep into `collected.json`.

use super::plan::{toml_to_json, Plan};
use super::status::{
    index_entry, point_status, read_summary, write_index_file, Failure, PointStatus,
};
use super::{files, COLLECTED_FORMAT};
use anyhow::Result;
use polytube_io::config::RunConfig;
use polytube_io::error::InputError;
use polytube_io::fsio::{write_atomic, DirLock};
use polytube_io::run_files::names;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// The numbers of one finished replica for `collected.json`.
fn replica_numbers(dir: &Path, replica: usize) -> Result<Value, InputError> {
    let s = read_summary(&dir.join(names::SUMMARY))?;
    let get = |k: &str| s.get(k).cloned().unwrap_or(Value::Null);
    Ok(json!({
        "replica": replica,
        "steps": get("steps"),
        "time": get("time"),
        "energy": get("energy"),
        "rings": get("rings"),
        "mean_kinetic_temperature": get("mean_kinetic_temperature"),
        "phi_change": get("phi_change"),
    }))
}

/// The plan copy of the sweep folder `dir` (`DIR/plan.toml`); an [`InputError`] naming the
/// folder when it has none.
pub fn folder_plan(dir: &Path) -> Result<Plan> {
    let plan_path = dir.join(files::PLAN);
    if !plan_path.exists() {
        return Err(InputError::new(format!(
            "`{}` is not a sweep folder: it has no {}",
            dir.display(),
            files::PLAN
        ))
        .into());
    }
    Ok(Plan::from_file(&plan_path)?)
}

/// Checks that every replica of every point in the sweep folder `dir` finished, and
/// writes `DIR/collected.json` (also refreshing `index.json`); returns its path and the
/// number of points. Reads only `DIR`: the plan copy and the run directories.
pub fn collect(dir: &Path) -> Result<(PathBuf, usize)> {
    let plan = folder_plan(dir)?;
    let specs = plan.points();
    let mut unfinished = Vec::new();
    let mut points = Vec::new();
    let mut index_points = Vec::new();
    for spec in &specs {
        let pdir = dir.join(files::POINTS).join(&spec.dir_name);
        let cfg_path = pdir.join(names::CONFIG);
        let (status, failure, done) = if cfg_path.exists() {
            let config = RunConfig::from_file(&cfg_path).map_err(InputError::from)?;
            point_status(&pdir, plan.replicas, config.dynamics.steps)?
        } else {
            (PointStatus::Pending, None, Vec::new())
        };
        index_points.push(index_entry(spec, status.name(), failure.as_ref()));
        if status != PointStatus::Done {
            unfinished.push(match &failure {
                Some(Failure { log: Some(log), .. }) => {
                    format!("{} ({}, log {log})", spec.index, status.name())
                }
                _ => format!("{} ({})", spec.index, status.name()),
            });
            continue;
        }
        let replicas = done
            .iter()
            .map(|(r, d)| replica_numbers(d, *r))
            .collect::<Result<Vec<_>, _>>()?;
        points.push(json!({
            "index": spec.index,
            "dir": format!("{}/{}", files::POINTS, spec.dir_name),
            "parameters": spec.params_json(),
            "seed": spec.seed,
            "replicas": replicas,
        }));
    }
    // Refresh index.json from the files (under the sweep's lock, see Sweep::write_index).
    {
        let _lock = DirLock::acquire_wait(dir)?;
        write_index_file(dir, &plan, index_points)?;
    }
    let grid: Vec<String> = plan.grid.iter().map(|a| a.key.clone()).collect();
    if !unfinished.is_empty() {
        let shown: Vec<&str> = unfinished.iter().take(10).map(String::as_str).collect();
        return Err(InputError::new(format!(
            "{}: {} of {} tasks not finished: {}{}; run them with `polytube sweep PLAN --task I --out {}`",
            dir.display(),
            unfinished.len(),
            specs.len(),
            shown.join(", "),
            if unfinished.len() > shown.len() { ", …" } else { "" },
            dir.display()
        ))
        .into());
    }
    let doc = json!({
        "format": COLLECTED_FORMAT,
        "name": plan.name,
        "seed": plan.seed,
        "replicas": plan.replicas,
        "grid": grid,
        "set": plan.set.iter().map(|(k, v)| (k.clone(), toml_to_json(v))).collect::<serde_json::Map<_, _>>(),
        "points": points,
    });
    let path = dir.join(files::COLLECTED);
    write_atomic(
        &path,
        (serde_json::to_string_pretty(&doc)? + "\n").as_bytes(),
    )?;
    Ok((path, specs.len()))
}
