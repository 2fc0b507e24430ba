//! Parameter sweeps: a plan (a grid of parameter points × replicas), its tasks, their
//! seeds, running them (locally in parallel, or one task per process on a cluster) and
//! collecting the finished tasks into one file.
//!
//! # The plan file
//!
//! ```toml
//! version = 1                      # optional; the only version read is 1
//! name = "wobble-scan"             # optional (default: the file's stem); names the
//!                                  # default output folder sweeps/NAME
//! base = "wobble"                  # a preset, or base_config = "path.toml" (relative
//!                                  # to the plan's folder); neither: the default preset
//! replicas = 4                     # optional, default 1: independent runs per point
//! seed = 1                         # optional, default 0: the plan's seed
//! [set]                            # fixed overrides for every point
//! "dynamics.steps" = 200000
//! [grid]                           # every combination of these values is a point
//! "model.N" = [10, 15, 20]
//! "dynamics.T" = [3.0, 6.0]
//! ```
//!
//! Keys of `[set]` and `[grid]` are the `table.key` names of `--set` (see
//! [`polytube_io::config`]); quoted (`"model.N" = …`) or dotted (`model.N = …`) both work.
//! Every `[grid]` value is a non-empty list of distinct values. `dynamics.seed` may not be
//! set: the plan derives it. A key may not be both in `[set]` and `[grid]`. Every point is
//! resolved and validated when the plan is read, so a bad plan (unknown key, empty list,
//! wrong type, out-of-range value at some point) is refused before anything runs, with
//! an [`InputError`] naming the plan file, the line and the key.
//!
//! # Points and their order
//!
//! The grid's keys are taken in the order of the file (keys the scanner cannot place,
//! e.g. from an inline table, come last, by name); points are numbered row-major, the
//! first key varying slowest, like nested loops written in the file's order. With no
//! `[grid]` the plan has one point.
//!
//! # Seeds
//!
//! A point's `dynamics.seed` is derived from the plan's `seed` and the point's *parameter
//! values*, not its index: `splitmix64(seed ⊕ splitmix64(fnv1a(text)))` with the top bit
//! cleared (TOML integers are signed), where `text` is `key=value\n` for each grid key in
//! sorted order, the value in its canonical TOML form (`3` given for a float key is
//! `3.0`). So adding a value to a grid list, or reordering the keys, leaves every other
//! point's seed unchanged (its index and folder may move). `[set]` values do not enter the
//! seed: two plans that differ only there use common random numbers. Within a point, the
//! replica index selects the noise stream (`polytube_core::dynamics::noise_stream`), as
//! `polytube run --replicas` does. A replica's result is thus a function of (its point's
//! configuration, its replica index) alone: whatever the process, the machine's thread
//! count or the order in which tasks ran.
//!
//! # Layout of an output folder
//!
//! ```text
//! DIR/plan.toml                    the plan, copied
//! DIR/index.json                   every point: index, folder, parameters, seed, status
//! DIR/points/<index>-<slug>/       a run directory (config.toml; with one replica the
//!                                  run files, else replica-000/, replica-001/, … as
//!                                  `polytube run --replicas` writes them)
//! DIR/collected.json               after `collect`: every point's numbers
//! DIR/slurm/                       logs of an `--emit-slurm` job array
//! ```
//!
//! `<index>` has at least three digits; `<slug>` joins `keyvalue` for each grid key
//! (`N10_T3.0`). A point folder is an ordinary run directory: `polytube run --resume` and
//! `polytube export-vtk` work on it.
//!
//! # Tasks
//!
//! A task is one point with all its replicas. [`Sweep::run_tasks`] runs any subset, its
//! (point, replica) pairs in parallel; a replica with a finished `summary.json` is
//! skipped, one with a checkpoint resumes, others start afresh. Fresh replicas run
//! together in SIMD lanes, up to `LANES` to a thread, when there are enough of them to pay
//! for a group (`rundir::lanes_pay_off`): those of one point and those of points whose
//! configurations differ only in T and seed (an N × T grid groups by N). The files are
//! the same, bit for bit. Tasks may run in any
//! order, in separate processes, on any machine that sees `DIR` (never the same task in
//! two processes at once). [`collect`] checks that every replica of every point finished
//! and writes `collected.json`, which depends only on the files of the run directories:
//! the same whatever order or process the tasks ran in. It holds, per replica, the
//! numbers of `summary.json` except the wall-clock ones (`wall_seconds`,
//! `steps_per_second`), all of which cover the whole run, resumed or not.
//!
//! A folder holds one plan: running a different plan into it is refused, except that
//! `[set]` values of `dynamics.steps` and the checkpoint and progress settings may change (more steps extend every
//! run from its checkpoint, as `polytube run --resume --set dynamics.steps=…` does).
//! `index.json` is rewritten by every process when it finishes; its statuses are a
//! snapshot of the files, which `collect` refreshes.
//!
//! To add a plan key: add it to `RawPlan`, to [`Plan`] and to [`Plan::same_sweep`].

use crate::progress::ProgressFactory;
use crate::rundir::Summary;
use crate::schedule::{run_jobs, Job};
use anyhow::{Context, Result};
use polytube_io::config::{
    one_line, ConfigError, RunConfig, DYNAMICS_KEYS, MODEL_KEYS, OUTPUT_KEYS, TABLES,
};
use polytube_io::error::InputError;
use polytube_io::fsio::{fnv1a, write_atomic, DirLock, LOCK_FILE};
use polytube_io::run_files::{names, RunState};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// The only plan format version this program reads.
pub const PLAN_VERSION: u32 = 1;

/// Largest number of points a plan may have.
pub const MAX_POINTS: usize = 100_000;

/// Largest number of replicas per point.
pub const MAX_REPLICAS: usize = 10_000;

/// The format version of `collected.json` and `index.json`.
pub const COLLECTED_FORMAT: u32 = 1;

/// The names of the files of a sweep folder.
pub mod files {
    /// The copy of the plan.
    pub const PLAN: &str = "plan.toml";
    /// The list of points and their status.
    pub const INDEX: &str = "index.json";
    /// The merged results.
    pub const COLLECTED: &str = "collected.json";
    /// The folder of the point run directories.
    pub const POINTS: &str = "points";
    /// The folder of the job array's logs.
    pub const SLURM: &str = "slurm";
}

/// Where the points' configurations start from.
#[derive(Debug, Clone, PartialEq)]
pub enum Base {
    /// A preset, by name.
    Preset(String),
    /// A configuration file, as written in the plan (relative to the plan's folder).
    Config(PathBuf),
}

/// One key of the grid with its values (canonical TOML values, distinct).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// `table.key`.
    pub key: String,
    /// The values, in the order of the file.
    pub values: Vec<toml::Value>,
}

/// A parsed plan. Its points' configurations are resolved by [`Plan::point_config`].
#[derive(Debug, Clone)]
pub struct Plan {
    /// The plan file's name, for messages.
    pub origin: String,
    /// The folder relative to which `base_config` is read.
    pub folder: PathBuf,
    /// The file's text as read (copied into the output folder).
    pub text: String,
    /// The sweep's name.
    pub name: String,
    /// Where every point starts from.
    pub base: Base,
    /// Replicas per point (≥ 1).
    pub replicas: usize,
    /// The plan's seed.
    pub seed: u64,
    /// Fixed overrides `(table.key, canonical value)`, in the order of the file.
    pub set: Vec<(String, toml::Value)>,
    /// The grid's keys, in the order of the file.
    pub grid: Vec<Axis>,
    /// The line of each key of `[set]` and `[grid]`, when known, for messages.
    lines: BTreeMap<String, usize>,
}

/// One point of a plan: its parameters, seed and folder name (no configuration file is
/// read to make it).
#[derive(Debug, Clone, PartialEq)]
pub struct PointSpec {
    /// The point's number, row-major over the grid.
    pub index: usize,
    /// `(table.key, value)` for each grid key, in the grid's order.
    pub params: Vec<(String, toml::Value)>,
    /// The derived `dynamics.seed`.
    pub seed: u64,
    /// The folder's name under `DIR/points`.
    pub dir_name: String,
}

impl PointSpec {
    /// The parameters as `key=value` words separated by spaces (`(no grid)` for none).
    pub fn params_text(&self) -> String {
        if self.params.is_empty() {
            return "(no grid)".to_string();
        }
        self.params
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// The parameters as a JSON object.
    pub fn params_json(&self) -> Value {
        let mut m = serde_json::Map::new();
        for (k, v) in &self.params {
            m.insert(k.clone(), toml_to_json(v));
        }
        Value::Object(m)
    }
}

fn toml_to_json(v: &toml::Value) -> Value {
    serde_json::to_value(v).unwrap_or(Value::Null)
}

/// The plan as read, before any check of keys or values.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlan {
    version: Option<toml::Value>,
    name: Option<toml::Value>,
    base: Option<toml::Value>,
    base_config: Option<toml::Value>,
    replicas: Option<toml::Value>,
    seed: Option<toml::Value>,
    set: Option<toml::Value>,
    grid: Option<toml::Value>,
}

/// Builds a one-line input error about the plan.
fn plan_err(origin: &str, line: Option<usize>, msg: impl std::fmt::Display) -> InputError {
    match line {
        Some(l) => InputError::new(format!("{origin}:{l}: {msg}")),
        None => InputError::new(format!("{origin}: {msg}")),
    }
}

/// A table's entries flattened to dotted keys (`{dynamics = {steps = 1}}` →
/// `dynamics.steps`); a value that is a table below the second level is left as is
/// (and refused by the key check).
fn flatten(table: &toml::Table) -> Vec<(String, toml::Value)> {
    let mut out = Vec::new();
    for (k, v) in table {
        match v {
            toml::Value::Table(inner) if !k.contains('.') => {
                for (k2, v2) in inner {
                    out.push((format!("{k}.{k2}"), v2.clone()));
                }
            }
            _ => out.push((k.clone(), v.clone())),
        }
    }
    out
}

/// The line (from 1) on which `key` is assigned in section `[section]` of `text`, found
/// by a scan of the lines (quoted or dotted keys, spaces around dots); None if not found.
fn key_line(text: &str, section: &str, key: &str) -> Option<usize> {
    let mut inside = false;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with('[') {
            let name: String = line
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .chars()
                .filter(|c| !c.is_whitespace())
                .collect();
            inside = name == section;
            continue;
        }
        if !inside {
            continue;
        }
        let Some(eq) = assignment_eq(line) else {
            continue;
        };
        let lhs: String = line[..eq]
            .chars()
            .filter(|c| !c.is_whitespace() && *c != '"' && *c != '\'')
            .collect();
        if lhs == key {
            return Some(i + 1);
        }
    }
    None
}

/// The byte offset of the `=` of a `key = value` line (outside quotes), if any.
fn assignment_eq(line: &str) -> Option<usize> {
    let mut quote: Option<char> = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '=') => return Some(i),
            (None, '#') => return None,
            _ => {}
        }
    }
    None
}

/// Checks that `key` is a settable `table.key`; returns a message otherwise.
fn check_key(key: &str) -> Result<(), String> {
    let Some((table, name)) = key.split_once('.') else {
        return Err(format!(
            "key `{key}`: expected table.key with table one of {}",
            TABLES.join(", ")
        ));
    };
    let keys: &[&str] = match table {
        "model" => &MODEL_KEYS,
        "dynamics" => &DYNAMICS_KEYS,
        "output" => &OUTPUT_KEYS,
        "bias" => &polytube_io::config::BIAS_KEYS,
        _ => {
            return Err(format!(
                "key `{key}`: unknown table `{table}`; expected one of {}",
                TABLES.join(", ")
            ))
        }
    };
    if !keys.contains(&name) {
        return Err(format!(
            "unknown key `{key}`; [{table}] has {}",
            keys.join(", ")
        ));
    }
    if key == "dynamics.seed" {
        return Err(
            "`dynamics.seed` cannot be set: the plan's `seed` derives every point's seed"
                .to_string(),
        );
    }
    Ok(())
}

/// The value as the configuration stores it (type-checked; `3` for a float key becomes
/// `3.0`), or a message saying what was expected.
fn canonical(key: &str, value: &toml::Value) -> Result<toml::Value, String> {
    if matches!(value, toml::Value::Table(_) | toml::Value::Array(_)) {
        return Err(format!(
            "{key} = {}: expected a single value",
            short(&value.to_string())
        ));
    }
    let mut c = RunConfig::default();
    c.apply_set(&format!("{key}={value}"))
        .map_err(|e| match e {
            ConfigError::Invalid {
                key,
                value,
                expected,
                ..
            } => format!("{key} = {value}: expected {expected}"),
            other => other.to_string(),
        })?;
    let doc = toml::Value::try_from(&c).map_err(|e| one_line(&e.to_string()))?;
    let (table, name) = key.split_once('.').unwrap_or((key, ""));
    doc.get(table)
        .and_then(|t| t.get(name))
        .cloned()
        .ok_or_else(|| format!("{key}: not found in the configuration"))
}

fn short(s: &str) -> String {
    let s = one_line(s);
    if s.chars().count() > 60 {
        format!("{}...", s.chars().take(57).collect::<String>())
    } else {
        s
    }
}

/// The seed of a point: from the plan's seed and the point's grid values (see the
/// module docs), at most 2⁶³−1.
pub fn point_seed(plan_seed: u64, params: &[(String, toml::Value)]) -> u64 {
    let mut sorted: Vec<&(String, toml::Value)> = params.iter().collect();
    sorted.sort_by(|a, b| a.0.cmp(&b.0));
    let mut text = String::new();
    for (k, v) in sorted {
        text.push_str(k);
        text.push('=');
        text.push_str(&v.to_string());
        text.push('\n');
    }
    polytube_core::seeding::mix(plan_seed, fnv1a(text.as_bytes())) & (i64::MAX as u64)
}

/// A value as it appears in a folder name: letters, digits, `.`, `+` and `-` only.
fn slug_value(v: &toml::Value) -> String {
    let raw = match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    raw.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '+' | '-') {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// A plan file as read: its text, its name in errors, the folder its relative paths start
/// from and its stem (the plan's default name). Sweep and umbrella plans read the same way.
pub(crate) struct PlanFile {
    pub(crate) text: String,
    pub(crate) origin: String,
    pub(crate) folder: PathBuf,
    pub(crate) stem: String,
}

impl PlanFile {
    /// Reads `path`; `default_stem` names a plan whose path has no stem. The error is the
    /// reason alone (without the OS error number).
    pub(crate) fn read(path: &Path, default_stem: &str) -> Result<PlanFile, String> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            e.to_string()
                .split(" (os error")
                .next()
                .unwrap_or("unreadable")
                .to_string()
        })?;
        Ok(PlanFile {
            text,
            origin: path.display().to_string(),
            folder: path
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_else(|| PathBuf::from(".")),
            stem: path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| default_stem.to_string()),
        })
    }
}

impl Plan {
    /// Reads and parses a plan file, and checks every key and value (not the points'
    /// configurations: see [`Plan::check_points`]).
    pub fn from_file(path: &Path) -> Result<Plan, InputError> {
        let f = PlanFile::read(path, "sweep").map_err(|why| {
            InputError::new(format!("cannot read plan `{}`: {why}", path.display()))
        })?;
        Plan::from_text(&f.text, &f.origin, &f.folder, &f.stem)
    }

    /// Parses plan text; `origin` names it in errors, `folder` is where `base_config` is
    /// looked for, `stem` the default name.
    pub fn from_text(
        text: &str,
        origin: &str,
        folder: &Path,
        stem: &str,
    ) -> Result<Plan, InputError> {
        let err = |line: Option<usize>, msg: String| plan_err(origin, line, msg);
        let top_line = |key: &str| {
            text.lines()
                .position(|l| {
                    assignment_eq(l.trim())
                        .is_some_and(|eq| l.trim()[..eq].trim().trim_matches(['"', '\'']) == key)
                })
                .map(|i| i + 1)
        };
        let raw: RawPlan = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text.as_bytes()[..s.start.min(text.len())].iter().filter(|&&b| b == b'\n').count() + 1);
            let msg = one_line(e.message());
            let msg = match msg.strip_prefix("unknown field ") {
                Some(rest) => format!(
                    "unknown plan key {}; expected version, name, base, base_config, replicas, seed, [set], [grid]",
                    rest.split(',').next().unwrap_or(rest)
                ),
                None => msg,
            };
            err(line, msg)
        })?;
        if let Some(v) = &raw.version {
            if v.as_integer() != Some(i64::from(PLAN_VERSION)) {
                return Err(err(
                    top_line("version"),
                    format!(
                        "version = {}: expected {PLAN_VERSION} (the only plan version this program reads)",
                        short(&v.to_string())
                    ),
                ));
            }
        }
        let name = match &raw.name {
            None => stem.to_string(),
            Some(toml::Value::String(s)) => s.clone(),
            Some(v) => {
                return Err(err(
                    top_line("name"),
                    format!("name = {}: expected a string", short(&v.to_string())),
                ))
            }
        };
        if name.is_empty()
            || name.starts_with('.')
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        {
            return Err(err(
                top_line("name"),
                format!("name = \"{name}\": expected letters, digits, `-`, `_` or `.` (it names a folder)"),
            ));
        }
        let base = match (&raw.base, &raw.base_config) {
            (Some(_), Some(_)) => {
                return Err(err(
                    top_line("base_config"),
                    "give either `base` (a preset) or `base_config` (a file), not both".to_string(),
                ))
            }
            (Some(toml::Value::String(s)), None) => {
                polytube_io::presets::lookup(s, "base")
                    .map_err(|e| err(top_line("base"), e.to_string()))?;
                Base::Preset(s.clone())
            }
            (None, Some(toml::Value::String(s))) if !s.is_empty() => Base::Config(PathBuf::from(s)),
            (Some(v), None) => {
                return Err(err(
                    top_line("base"),
                    format!("base = {}: expected a preset name", short(&v.to_string())),
                ))
            }
            (None, Some(v)) => {
                return Err(err(
                    top_line("base_config"),
                    format!(
                        "base_config = {}: expected a file name",
                        short(&v.to_string())
                    ),
                ))
            }
            (None, None) => Base::Preset(polytube_io::presets::DEFAULT_PRESET.to_string()),
        };
        let replicas = match &raw.replicas {
            None => 1,
            Some(toml::Value::Integer(r)) if *r >= 1 && *r as u64 <= MAX_REPLICAS as u64 => {
                *r as usize
            }
            Some(v) => {
                return Err(err(
                    top_line("replicas"),
                    format!(
                        "replicas = {}: expected an integer from 1 to {MAX_REPLICAS}",
                        short(&v.to_string())
                    ),
                ))
            }
        };
        let seed = match &raw.seed {
            None => 0,
            Some(toml::Value::Integer(s)) if *s >= 0 => *s as u64,
            Some(v) => {
                return Err(err(
                    top_line("seed"),
                    format!("seed = {}: expected an integer ≥ 0", short(&v.to_string())),
                ))
            }
        };
        let section = |v: &Option<toml::Value>,
                       name: &str|
         -> Result<Vec<(String, toml::Value)>, InputError> {
            match v {
                None => Ok(Vec::new()),
                Some(toml::Value::Table(t)) => Ok(flatten(t)),
                Some(other) => Err(err(
                    top_line(name),
                    format!(
                        "{name} = {}: expected a table [{name}]",
                        short(&other.to_string())
                    ),
                )),
            }
        };
        let mut lines = BTreeMap::new();
        let mut set = Vec::new();
        for (key, value) in section(&raw.set, "set")? {
            let line = key_line(text, "set", &key);
            if let Some(l) = line {
                lines.insert(key.clone(), l);
            }
            check_key(&key).map_err(|m| err(line, format!("[set] {m}")))?;
            let v = canonical(&key, &value).map_err(|m| err(line, format!("[set] {m}")))?;
            set.push((line.unwrap_or(usize::MAX), key, v));
        }
        set.sort_by(|a, b| (a.0, &a.1).cmp(&(b.0, &b.1)));
        let set: Vec<(String, toml::Value)> = set.into_iter().map(|(_, k, v)| (k, v)).collect();
        let mut grid = Vec::new();
        for (key, value) in section(&raw.grid, "grid")? {
            let line = key_line(text, "grid", &key);
            if let Some(l) = line {
                lines.insert(key.clone(), l);
            }
            check_key(&key).map_err(|m| err(line, format!("[grid] {m}")))?;
            if set.iter().any(|(k, _)| *k == key) {
                return Err(err(
                    line,
                    format!("[grid] {key}: also in [set]; a key is either fixed or varied"),
                ));
            }
            let toml::Value::Array(list) = value else {
                return Err(err(
                    line,
                    format!(
                        "[grid] {key} = {}: expected a list of values, e.g. [1, 2]",
                        short(&value.to_string())
                    ),
                ));
            };
            if list.is_empty() {
                return Err(err(
                    line,
                    format!("[grid] {key} = []: the list is empty (a grid key needs at least one value)"),
                ));
            }
            let mut values = Vec::with_capacity(list.len());
            for item in &list {
                let v = canonical(&key, item).map_err(|m| err(line, format!("[grid] {m}")))?;
                if values.contains(&v) {
                    return Err(err(
                        line,
                        format!("[grid] {key}: the value {v} appears twice"),
                    ));
                }
                values.push(v);
            }
            grid.push((line.unwrap_or(usize::MAX), Axis { key, values }));
        }
        grid.sort_by(|a, b| (a.0, &a.1.key).cmp(&(b.0, &b.1.key)));
        let grid: Vec<Axis> = grid.into_iter().map(|(_, a)| a).collect();
        let mut count: usize = 1;
        for a in &grid {
            count = count
                .checked_mul(a.values.len())
                .filter(|c| *c <= MAX_POINTS)
                .ok_or_else(|| err(None, format!("the grid has more than {MAX_POINTS} points")))?;
        }
        Ok(Plan {
            origin: origin.to_string(),
            folder: folder.to_path_buf(),
            text: text.to_string(),
            name,
            base,
            replicas,
            seed,
            set,
            grid,
            lines,
        })
    }

    /// The number of points (the product of the grid's list lengths).
    pub fn point_count(&self) -> usize {
        self.grid.iter().map(|a| a.values.len()).product()
    }

    /// Every point, in order.
    pub fn points(&self) -> Vec<PointSpec> {
        let count = self.point_count();
        let width = (count.saturating_sub(1)).to_string().len().max(3);
        (0..count)
            .map(|index| {
                // Row-major: the last axis varies fastest.
                let mut rest = index;
                let mut picks = vec![0; self.grid.len()];
                for (a, axis) in self.grid.iter().enumerate().rev() {
                    picks[a] = rest % axis.values.len();
                    rest /= axis.values.len();
                }
                let params: Vec<(String, toml::Value)> = self
                    .grid
                    .iter()
                    .zip(&picks)
                    .map(|(axis, &p)| (axis.key.clone(), axis.values[p].clone()))
                    .collect();
                let slug: Vec<String> = params
                    .iter()
                    .map(|(k, v)| {
                        let short = k.split_once('.').map_or(k.as_str(), |(_, s)| s);
                        format!("{short}{}", slug_value(v))
                    })
                    .collect();
                let mut slug = slug.join("_");
                if slug.len() > 80 {
                    slug.truncate(80);
                }
                let dir_name = if slug.is_empty() {
                    format!("{index:0width$}")
                } else {
                    format!("{index:0width$}-{slug}")
                };
                PointSpec {
                    index,
                    seed: point_seed(self.seed, &params),
                    params,
                    dir_name,
                }
            })
            .collect()
    }

    /// The resolved, validated configuration of a point: the base, then `[set]`, then
    /// the point's grid values, then its derived seed.
    pub fn point_config(&self, point: &PointSpec) -> Result<RunConfig, InputError> {
        let mut sets: Vec<String> = Vec::new();
        let mut from: Vec<(String, &'static str)> = Vec::new();
        for (k, v) in &self.set {
            sets.push(format!("{k}={v}"));
            from.push((k.clone(), "[set]"));
        }
        for (k, v) in &point.params {
            sets.push(format!("{k}={v}"));
            from.push((k.clone(), "[grid]"));
        }
        sets.push(format!("dynamics.seed={}", point.seed));
        let resolved = match &self.base {
            Base::Preset(name) => RunConfig::resolve_text(None, Some(name), &sets),
            Base::Config(path) => RunConfig::resolve(Some(&self.folder.join(path)), None, &sets),
        };
        resolved.map_err(|e| {
            let at = if point.params.is_empty() {
                String::new()
            } else {
                format!(" (point {}: {})", point.index, point.params_text())
            };
            match &e {
                ConfigError::Invalid {
                    origin,
                    key,
                    value,
                    expected,
                } if origin.starts_with("--set ") => {
                    let section = from
                        .iter()
                        .find(|(k, _)| k == key)
                        .map_or("[set]", |(_, s)| *s);
                    plan_err(
                        &self.origin,
                        self.lines.get(key).copied(),
                        format!("{section} {key} = {value}: expected {expected}{at}"),
                    )
                }
                _ => {
                    let what = match &self.base {
                        Base::Preset(name) => format!("base = \"{name}\""),
                        Base::Config(p) => format!("base_config = \"{}\"", p.display()),
                    };
                    plan_err(&self.origin, None, format!("{what}: {e}{at}"))
                }
            }
        })
    }

    /// Resolves every point's configuration, so that a bad value anywhere in the grid is
    /// reported before anything runs.
    pub fn check_points(&self) -> Result<Vec<(PointSpec, RunConfig)>, InputError> {
        self.points()
            .into_iter()
            .map(|p| {
                let c = self.point_config(&p)?;
                Ok((p, c))
            })
            .collect()
    }

    /// Whether `other` describes the same sweep: the same name, base, replicas, seed and
    /// grid, and the same `[set]` except for `dynamics.steps` and the checkpoint and progress settings. Returns a
    /// description of the first difference.
    pub fn same_sweep(&self, other: &Plan) -> Result<(), String> {
        if self.name != other.name {
            return Err(format!("name \"{}\" vs \"{}\"", other.name, self.name));
        }
        if self.base != other.base {
            return Err("base".to_string());
        }
        if self.replicas != other.replicas {
            return Err(format!(
                "replicas = {} vs {}",
                other.replicas, self.replicas
            ));
        }
        if self.seed != other.seed {
            return Err(format!("seed = {} vs {}", other.seed, self.seed));
        }
        if self.grid != other.grid {
            return Err("[grid]".to_string());
        }
        let frozen = |p: &Plan| -> BTreeMap<String, toml::Value> {
            p.set
                .iter()
                // The sampling intervals stay: rows and frames already written follow them.
                .filter(|(k, _)| {
                    !matches!(
                        k.as_str(),
                        "dynamics.steps"
                            | "output.checkpoint_every"
                            | "output.checkpoint_seconds"
                            | "output.progress"
                    )
                })
                .cloned()
                .collect()
        };
        if frozen(self) != frozen(other) {
            return Err(
                "[set] (only dynamics.steps and the checkpoint and progress settings may change)"
                    .to_string(),
            );
        }
        Ok(())
    }
}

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

/// The `steps` of a `summary.json`.
fn summary_steps(path: &Path) -> Result<u64, InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(format!("cannot read `{}`: {e}", path.display())))?;
    let v: Value = serde_json::from_str(&text).map_err(|e| {
        InputError::new(format!(
            "`{}` is not JSON: {}",
            path.display(),
            one_line(&e.to_string())
        ))
    })?;
    v.get("steps")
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

/// What a call of [`Sweep::run_tasks`] did.
#[derive(Debug, Clone, Default)]
pub struct RunReport {
    /// Points that were already finished.
    pub skipped: usize,
    /// Points run (or continued) to the end in this call.
    pub finished: usize,
    /// Points with a failed replica: (index, message).
    pub failed: Vec<(usize, String)>,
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
        self.write_index(&BTreeMap::new())?;
        Ok(())
    }

    /// The point's status, from its files.
    pub fn status(&self, index: usize) -> Result<PointStatus, InputError> {
        let (_, config) = &self.points[index];
        let dir = self.point_dir(index);
        let mut done = 0;
        let mut started = false;
        for d in replica_dirs(&dir, self.plan.replicas) {
            match replica_state(&d, config.dynamics.steps)? {
                ReplicaState::Done => done += 1,
                ReplicaState::Resume(_) => started = true,
                ReplicaState::Fresh => {}
            }
        }
        Ok(if done == self.plan.replicas {
            PointStatus::Done
        } else if done > 0 || started {
            PointStatus::Partial
        } else {
            PointStatus::Pending
        })
    }

    /// Writes `index.json`: every point with its status from the files, or `failed` and
    /// the message for those in `failed`.
    pub fn write_index(&self, failed: &BTreeMap<usize, String>) -> Result<()> {
        // Under the sweep's lock, so that the statuses read are those of the files when
        // it is written, and the last task to finish writes the last word.
        let _lock = DirLock::acquire_wait(&self.out)?;
        let mut points = Vec::new();
        for (spec, _) in &self.points {
            let mut p = json!({
                "index": spec.index,
                "dir": format!("{}/{}", files::POINTS, spec.dir_name),
                "parameters": spec.params_json(),
                "seed": spec.seed,
            });
            let status = match failed.get(&spec.index) {
                Some(msg) => {
                    p["error"] = json!(msg);
                    "failed".to_string()
                }
                None => match self.status(spec.index) {
                    Ok(s) => s.name().to_string(),
                    Err(e) => {
                        p["error"] = json!(e.to_string());
                        "unreadable".to_string()
                    }
                },
            };
            p["status"] = json!(status);
            points.push(p);
        }
        let doc = json!({
            "format": COLLECTED_FORMAT,
            "name": self.plan.name,
            "seed": self.plan.seed,
            "replicas": self.plan.replicas,
            "grid": self.plan.grid.iter().map(|a| a.key.clone()).collect::<Vec<_>>(),
            "points": points,
        });
        let text = serde_json::to_string_pretty(&doc)? + "\n";
        write_atomic(&self.out.join(files::INDEX), text.as_bytes())
    }

    /// Prepares a point's folder: writes its `config.toml`, or checks the one there
    /// (updating it when only `dynamics.steps` or the checkpoint settings changed), and makes the replica
    /// folders.
    fn prepare_point(&self, index: usize) -> Result<()> {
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

    /// Runs the given tasks (points, all replicas each) on a pool of `threads` (all cores
    /// by default), (point, replica) pairs in parallel (fresh replicas of points that
    /// differ at most in T and seed in SIMD lanes when that pays off), skipping finished
    /// replicas and resuming started ones. Shows one progress bar and a line per finished point;
    /// rewrites `index.json` at the end.
    pub fn run_tasks(
        &self,
        tasks: &[usize],
        threads: Option<usize>,
        progress: &dyn ProgressFactory,
    ) -> Result<RunReport> {
        struct Pending {
            point: usize,
            replica: usize,
            dir: PathBuf,
            state: ReplicaState,
        }
        let mut report = RunReport::default();
        let mut pending = Vec::new();
        let mut pending_points = Vec::new();
        for &i in tasks {
            if i >= self.points.len() {
                return Err(InputError::new(format!(
                    "task {i} does not exist: the plan has {} (0 … {})",
                    self.points.len(),
                    self.points.len().saturating_sub(1)
                ))
                .into());
            }
            self.prepare_point(i)?;
            let target = self.points[i].1.dynamics.steps;
            let mut any = false;
            for (r, d) in replica_dirs(&self.point_dir(i), self.plan.replicas)
                .into_iter()
                .enumerate()
            {
                let state = replica_state(&d, target)?;
                if state != ReplicaState::Done {
                    any = true;
                    pending.push(Pending {
                        point: i,
                        replica: r,
                        dir: d,
                        state,
                    });
                }
            }
            if any {
                pending_points.push(i);
            } else {
                report.skipped += 1;
            }
        }
        let total_steps: u64 = pending
            .iter()
            .map(|j| {
                let target = self.points[j.point].1.dynamics.steps;
                match j.state {
                    ReplicaState::Resume(s) => target.saturating_sub(s),
                    _ => target,
                }
            })
            .sum();
        let show_bar = self.points.first().is_some_and(|(_, c)| c.output.progress);
        let progress = progress.start(total_steps, pending_points.len(), show_bar);
        if report.skipped > 0 {
            progress.line(&format!(
                "polytube sweep: {} of {} point{} already done",
                report.skipped,
                tasks.len(),
                if tasks.len() == 1 { "" } else { "s" }
            ));
        }
        let mut remaining: BTreeMap<usize, AtomicUsize> = BTreeMap::new();
        for j in &pending {
            remaining
                .entry(j.point)
                .or_insert_with(|| AtomicUsize::new(0))
                .fetch_add(1, Ordering::Relaxed);
        }
        let jobs: Vec<Job> = pending
            .iter()
            .map(|j| Job {
                dir: j.dir.clone(),
                replica: j.replica as u64,
                config: &self.points[j.point].1,
                resume: matches!(j.state, ReplicaState::Resume(_)),
            })
            .collect();
        let results: Mutex<BTreeMap<usize, ReplicaResults>> = Mutex::new(BTreeMap::new());
        let start = Instant::now();
        let on_done = |i: usize, r: &Result<Summary>| {
            let job = &pending[i];
            let r = match r {
                Ok(s) => Ok(s.clone()),
                Err(e) => Err(polytube_io::error::one_line(e)),
            };
            let mut all = results.lock().unwrap_or_else(|p| p.into_inner());
            all.entry(job.point).or_default().push((job.replica, r));
            let left = remaining
                .get(&job.point)
                .map_or(0, |c| c.fetch_sub(1, Ordering::AcqRel) - 1);
            if left == 0 {
                let list = all.entry(job.point).or_default();
                list.sort_by_key(|x| x.0);
                let line = point_line(
                    &self.points[job.point].0,
                    list,
                    start.elapsed().as_secs_f64(),
                );
                drop(all);
                progress.item_done(&line);
            }
        };
        run_jobs(&jobs, threads, progress.as_ref(), &on_done)?;
        progress.finish();
        let results = results.into_inner().unwrap_or_else(|p| p.into_inner());
        let mut failed = BTreeMap::new();
        for (point, list) in &results {
            let errs: Vec<String> = list
                .iter()
                .filter_map(|(r, res)| res.as_ref().err().map(|e| format!("replica {r}: {e}")))
                .collect();
            if errs.is_empty() {
                report.finished += 1;
            } else {
                let msg = errs.join("; ");
                failed.insert(*point, msg.clone());
                report.failed.push((*point, msg));
            }
        }
        self.write_index(&failed)?;
        Ok(report)
    }
}

/// The results of a point's replicas: (replica, summary or error message).
type ReplicaResults = Vec<(usize, Result<Summary, String>)>;

/// The line printed when a point finishes.
fn point_line(
    spec: &PointSpec,
    results: &[(usize, Result<Summary, String>)],
    elapsed: f64,
) -> String {
    let ok: Vec<&Summary> = results
        .iter()
        .filter_map(|(_, r)| r.as_ref().ok())
        .collect();
    if ok.len() < results.len() {
        return format!(
            "point {} ({}): FAILED: {}",
            spec.dir_name,
            spec.params_text(),
            results
                .iter()
                .filter_map(|(r, res)| res.as_ref().err().map(|e| format!("replica {r}: {e}")))
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
    let n = ok.len().max(1) as f64;
    let e = ok.iter().map(|s| s.energy.total).sum::<f64>() / n;
    let (cyl, part, full) = ok.iter().fold((0, 0, 0), |a, s| {
        (
            a.0 + s.rings.cylinder,
            a.1 + s.rings.partial,
            a.2 + s.rings.full,
        )
    });
    format!(
        "point {} ({}) done at {elapsed:.1} s: {} replica{}, mean E = {e:.4}, rings {cyl} cylinder / {part} partial / {full} full",
        spec.dir_name,
        spec.params_text(),
        ok.len(),
        if ok.len() == 1 { "" } else { "s" },
    )
}

/// The numbers of one finished replica for `collected.json`.
fn replica_numbers(dir: &Path, replica: usize) -> Result<Value, InputError> {
    let path = dir.join(names::SUMMARY);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| InputError::new(format!("cannot read `{}`: {e}", path.display())))?;
    let s: Value = serde_json::from_str(&text).map_err(|e| {
        InputError::new(format!(
            "`{}` is not JSON: {}",
            path.display(),
            one_line(&e.to_string())
        ))
    })?;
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

/// Checks that every replica of every point in the sweep folder `dir` finished, and
/// writes `DIR/collected.json` (also refreshing `index.json`); returns its path and the
/// number of points. Reads only `DIR`: the plan copy and the run directories.
pub fn collect(dir: &Path) -> Result<(PathBuf, usize)> {
    let plan_path = dir.join(files::PLAN);
    if !plan_path.exists() {
        return Err(InputError::new(format!(
            "`{}` is not a sweep folder: it has no {}",
            dir.display(),
            files::PLAN
        ))
        .into());
    }
    let plan = Plan::from_file(&plan_path)?;
    let specs = plan.points();
    let mut unfinished = Vec::new();
    let mut points = Vec::new();
    let mut statuses = Vec::new();
    for spec in &specs {
        let pdir = dir.join(files::POINTS).join(&spec.dir_name);
        let cfg_path = pdir.join(names::CONFIG);
        let config = if cfg_path.exists() {
            Some(RunConfig::from_file(&cfg_path).map_err(InputError::from)?)
        } else {
            None
        };
        let mut replicas = Vec::new();
        let mut done = 0;
        let mut started = false;
        if let Some(c) = &config {
            for (r, d) in replica_dirs(&pdir, plan.replicas).into_iter().enumerate() {
                match replica_state(&d, c.dynamics.steps)? {
                    ReplicaState::Done => {
                        done += 1;
                        replicas.push(replica_numbers(&d, r)?);
                    }
                    ReplicaState::Resume(_) => started = true,
                    ReplicaState::Fresh => {}
                }
            }
        }
        let status = if done == plan.replicas {
            PointStatus::Done
        } else if done > 0 || started {
            PointStatus::Partial
        } else {
            PointStatus::Pending
        };
        statuses.push(status);
        if status != PointStatus::Done {
            unfinished.push(format!("{} ({})", spec.index, status.name()));
            continue;
        }
        points.push(json!({
            "index": spec.index,
            "dir": format!("{}/{}", files::POINTS, spec.dir_name),
            "parameters": spec.params_json(),
            "seed": spec.seed,
            "replicas": replicas,
        }));
    }
    // Refresh index.json from the files (under the sweep's lock, see Sweep::write_index).
    let _lock = DirLock::acquire_wait(dir)?;
    let index_points: Vec<Value> = specs
        .iter()
        .zip(&statuses)
        .map(|(spec, st)| {
            json!({
                "index": spec.index,
                "dir": format!("{}/{}", files::POINTS, spec.dir_name),
                "parameters": spec.params_json(),
                "seed": spec.seed,
                "status": st.name(),
            })
        })
        .collect();
    let grid: Vec<String> = plan.grid.iter().map(|a| a.key.clone()).collect();
    let index = json!({
        "format": COLLECTED_FORMAT,
        "name": plan.name,
        "seed": plan.seed,
        "replicas": plan.replicas,
        "grid": grid,
        "points": index_points,
    });
    write_atomic(
        &dir.join(files::INDEX),
        (serde_json::to_string_pretty(&index)? + "\n").as_bytes(),
    )?;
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

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(text: &str) -> Result<Plan, InputError> {
        Plan::from_text(text, "p.toml", Path::new("."), "p")
    }

    #[test]
    fn grid_order_indices_and_slugs() {
        let p = plan(
            "seed = 3\nreplicas = 2\n[set]\n\"dynamics.steps\" = 10\n[grid]\n\"model.N\" = [2, 3]\ndynamics.T = [1, 2.5]\n",
        )
        .unwrap();
        assert_eq!(p.grid[0].key, "model.N");
        assert_eq!(p.grid[1].key, "dynamics.T");
        let pts = p.points();
        assert_eq!(pts.len(), 4);
        assert_eq!(pts[1].dir_name, "001-N2_T2.5");
        assert_eq!(pts[2].params_text(), "model.N=3 dynamics.T=1.0");
        let c = p.point_config(&pts[3]).unwrap();
        assert_eq!((c.model.n, c.dynamics.t, c.dynamics.steps), (3, 2.5, 10));
        assert_eq!(c.dynamics.seed, pts[3].seed);
    }

    #[test]
    fn seeds_follow_values_not_indices() {
        let a = plan("seed = 1\n[grid]\n\"model.N\" = [2, 3]\n\"dynamics.T\" = [1.0]\n").unwrap();
        let b =
            plan("seed = 1\n[grid]\n\"dynamics.T\" = [1, 4.0]\n\"model.N\" = [5, 3, 2]\n").unwrap();
        let find = |p: &Plan, n: i64| {
            p.points()
                .into_iter()
                .find(|s| {
                    s.params
                        .contains(&("model.N".into(), toml::Value::Integer(n)))
                        && s.params
                            .contains(&("dynamics.T".into(), toml::Value::Float(1.0)))
                })
                .unwrap()
                .seed
        };
        assert_eq!(find(&a, 2), find(&b, 2));
        assert_eq!(find(&a, 3), find(&b, 3));
        assert_ne!(find(&a, 2), find(&a, 3));
        let c = plan("seed = 2\n[grid]\n\"model.N\" = [2, 3]\n\"dynamics.T\" = [1.0]\n").unwrap();
        assert_ne!(find(&a, 2), find(&c, 2));
    }

    #[test]
    fn bad_plans_name_the_key() {
        let cases = [
            ("[grid]\n\"model.X\" = [1]\n", "model.X"),
            ("[grid]\n\"model.N\" = []\n", "empty"),
            ("[grid]\n\"model.N\" = [\"a\"]\n", "model.N"),
            ("[grid]\n\"dynamics.seed\" = [1]\n", "dynamics.seed"),
            ("[set]\nfoo = 1\n", "foo"),
            ("[grid]\n\"model.N\" = 3\n", "list"),
            ("replicas = 0\n", "replicas"),
            ("colour = 1\n", "colour"),
            (
                "[set]\n\"model.N\" = 2\n[grid]\n\"model.N\" = [3]\n",
                "also in [set]",
            ),
            ("[grid]\n\"model.N\" = [2, 2]\n", "twice"),
        ];
        for (text, needle) in cases {
            let e = plan(text).unwrap_err().to_string();
            assert!(e.starts_with("p.toml"), "{e}");
            assert!(e.contains(needle), "`{needle}` not in `{e}`");
            assert!(!e.contains('\n'));
        }
        // Range errors appear when the points are resolved.
        let p = plan("[grid]\n\"model.N\" = [2, 0]\n").unwrap();
        let e = p.check_points().unwrap_err().to_string();
        assert!(e.starts_with("p.toml:2: [grid] model.N = 0"), "{e}");
    }

    #[test]
    fn same_sweep_allows_more_steps_only() {
        let a = plan("[set]\n\"dynamics.steps\" = 10\n[grid]\n\"model.N\" = [2]\n").unwrap();
        let b = plan("[set]\n\"dynamics.steps\" = 20\n[grid]\n\"model.N\" = [2]\n").unwrap();
        let c = plan("[set]\n\"dynamics.T\" = 2.0\n[grid]\n\"model.N\" = [2]\n").unwrap();
        assert!(a.same_sweep(&b).is_ok());
        assert!(a.same_sweep(&c).is_err());
    }
}
