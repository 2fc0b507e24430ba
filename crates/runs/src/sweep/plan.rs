//! The plan file: its keys and values read and checked (every key named with its line in
//! errors), the plan it gives, and whether two plans describe the same sweep.

use super::{MAX_POINTS, MAX_REPLICAS, PLAN_VERSION};
use anyhow::Result;
use polytube_io::config::{
    one_line, ConfigError, RunConfig, DYNAMICS_KEYS, MODEL_KEYS, OUTPUT_KEYS, TABLES,
};
use polytube_io::error::InputError;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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
    pub(super) lines: BTreeMap<String, usize>,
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

pub(super) fn toml_to_json(v: &toml::Value) -> Value {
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
pub(super) fn plan_err(
    origin: &str,
    line: Option<usize>,
    msg: impl std::fmt::Display,
) -> InputError {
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
    let stored = |doc: &toml::Value| doc.get(table).and_then(|t| t.get(name)).cloned();
    if let Some(v) = stored(&doc) {
        return Ok(v);
    }
    // A key the configuration leaves out at its default (`model.start = 0`, `model.mu_l =
    // 0`), type-checked by `apply_set`: stored in the type the key has when written out.
    let mut probe = RunConfig::default();
    let float = probe.apply_set(&format!("{key}=1")).is_ok()
        && toml::Value::try_from(&probe)
            .ok()
            .as_ref()
            .and_then(stored)
            .is_some_and(|v| v.is_float());
    Ok(match value {
        toml::Value::Integer(i) if float => toml::Value::Float(*i as f64),
        v => v.clone(),
    })
}

fn short(s: &str) -> String {
    let s = one_line(s);
    if s.chars().count() > 60 {
        format!("{}...", s.chars().take(57).collect::<String>())
    } else {
        s
    }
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
        let text = polytube_io::fsio::read_text_limited(path, polytube_io::fsio::MAX_TEXT_BYTES)
            .map_err(|e| {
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
}

impl Plan {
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
