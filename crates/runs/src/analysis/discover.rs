//! The run directories to pool: [`discover`] finds them under the paths given and checks
//! that their configurations agree on everything but seed and length.

use super::input_err;
use anyhow::Result;
use polytube_io::config::RunConfig;
use polytube_io::error::InputError;
use polytube_io::run_files::names;
use std::path::{Path, PathBuf};

/// One run directory to read.
#[derive(Debug, Clone, PartialEq)]
pub struct RunDir {
    /// The directory holding `timeseries.csv` (and `trajectory.xyz`).
    pub dir: PathBuf,
    /// The `config.toml` that describes it (its own, or its parent's for a replica).
    pub config_path: PathBuf,
}

/// The run directories to pool, with their shared configuration.
#[derive(Debug, Clone)]
pub struct RunSet {
    /// The paths as given.
    pub given: Vec<PathBuf>,
    /// The run directories found, in order.
    pub runs: Vec<RunDir>,
    /// The configuration of the first run (the others match it; see [`discover`]).
    pub config: RunConfig,
}

fn is_replica_name(p: &Path) -> bool {
    p.file_name()
        .is_some_and(|n| n.to_string_lossy().starts_with("replica-"))
}

/// Finds the run directories under the given paths and checks that they can be pooled.
///
/// A path is a run directory when it holds `timeseries.csv`; otherwise its `replica-*`
/// subdirectories that hold one are taken, in name order. A run directory's configuration
/// is its `config.toml`, or, for a `replica-*` directory without one, its parent's. Every
/// run must have the same model, the same dynamics apart from `seed` and `steps`, and the
/// same `timeseries_every` and `trajectory_every`. Every failure is an [`InputError`].
pub fn discover(paths: &[PathBuf]) -> Result<RunSet> {
    if paths.is_empty() {
        return Err(input_err("no run directory given"));
    }
    let mut runs = Vec::new();
    for p in paths {
        let shown = p.display();
        if !p.exists() {
            return Err(input_err(format!("`{shown}`: no such directory")));
        }
        if !p.is_dir() {
            return Err(input_err(format!("`{shown}` is not a directory")));
        }
        if p.join(names::TIMESERIES).is_file() {
            runs.push(run_dir(p)?);
            continue;
        }
        let mut reps: Vec<PathBuf> = std::fs::read_dir(p)
            .map_err(|e| input_err(format!("cannot read `{shown}`: {e}")))?
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|d| d.is_dir() && is_replica_name(d) && d.join(names::TIMESERIES).is_file())
            .collect();
        if reps.is_empty() {
            return Err(input_err(format!(
                "`{shown}` is not a run directory: it has no {} and no replica-* directories with one",
                names::TIMESERIES
            )));
        }
        reps.sort();
        for r in reps {
            runs.push(run_dir(&r)?);
        }
    }
    let mut seen: Vec<PathBuf> = Vec::new();
    for r in &runs {
        let canon = r.dir.canonicalize().unwrap_or_else(|_| r.dir.clone());
        if seen.contains(&canon) {
            return Err(input_err(format!(
                "`{}` is given twice: a run pooled with itself is not a replica",
                r.dir.display()
            )));
        }
        seen.push(canon);
    }
    let mut configs = Vec::new();
    for r in &runs {
        let c = RunConfig::from_file(&r.config_path).map_err(InputError::from)?;
        configs.push(c);
    }
    let first = &configs[0];
    for (r, c) in runs.iter().zip(&configs).skip(1) {
        if let Some(what) = config_difference(first, c) {
            return Err(input_err(format!(
                "`{}` cannot be pooled with `{}`: {what}",
                r.dir.display(),
                runs[0].dir.display()
            )));
        }
    }
    Ok(RunSet {
        given: paths.to_vec(),
        runs,
        config: configs.swap_remove(0),
    })
}

fn run_dir(dir: &Path) -> Result<RunDir> {
    let own = dir.join(names::CONFIG);
    if own.is_file() {
        return Ok(RunDir {
            dir: dir.to_path_buf(),
            config_path: own,
        });
    }
    if is_replica_name(dir) {
        if let Some(parent) = dir.parent() {
            let shared = parent.join(names::CONFIG);
            if shared.is_file() {
                return Ok(RunDir {
                    dir: dir.to_path_buf(),
                    config_path: shared,
                });
            }
        }
    }
    Err(input_err(format!(
        "`{}` has no {} (nor its parent, for a replica)",
        dir.display(),
        names::CONFIG
    )))
}

/// The first difference that forbids pooling two runs, named by its TOML key.
fn config_difference(a: &RunConfig, b: &RunConfig) -> Option<String> {
    let differ = |table: &str, x: serde_json::Value, y: serde_json::Value, skip: &[&str]| {
        let (serde_json::Value::Object(x), serde_json::Value::Object(y)) = (&x, &y) else {
            return (x != y).then(|| format!("[{table}] differs"));
        };
        for (k, vx) in x {
            if skip.contains(&k.as_str()) {
                continue;
            }
            let vy = y.get(k).cloned().unwrap_or(serde_json::Value::Null);
            if *vx != vy {
                return Some(format!("{table}.{k} differs ({vy} vs {vx})"));
            }
        }
        None
    };
    let js = |v: &dyn erased::Ser| v.to_json();
    differ("model", js(&a.model), js(&b.model), &[])
        .or_else(|| {
            differ(
                "dynamics",
                js(&a.dynamics),
                js(&b.dynamics),
                &["seed", "steps"],
            )
        })
        .or_else(|| {
            let pick = |c: &RunConfig| {
                serde_json::json!({
                    "timeseries_every": c.output.timeseries_every,
                    "trajectory_every": c.output.trajectory_every,
                })
            };
            differ("output", pick(a), pick(b), &[])
        })
}

/// Serialisation to a JSON value behind a trait object (the tables have different types).
mod erased {
    pub trait Ser {
        fn to_json(&self) -> serde_json::Value;
    }
    impl<T: serde::Serialize> Ser for T {
        fn to_json(&self) -> serde_json::Value {
            serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
        }
    }
}

// ---------------------------------------------------------------------------------------
// The report
