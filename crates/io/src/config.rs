//! The run configuration: a versioned TOML file, resolved into one [`RunConfig`].
//!
//! A file has up to three tables, every key optional (docs/configuration.md gives the
//! defaults):
//!
//! ```toml
//! version = 1          # optional, default 1; any other value is refused
//! preset = "wobble"    # optional: start from a named preset (see `presets`)
//! [model]              # P, N, diagonals, mu_s, mu_s4, mu_b1, mu_b3, mu_b4, A, B, C, mu_c
//! [dynamics]           # T, gamma, m, dt, integrator, seed, clamp_rings, steps
//! [output]             # trajectory_every, timeseries_every, checkpoint_every,
//!                      # checkpoint_seconds, progress
//! ```
//!
//! Resolution, each layer overriding the one before: the built-in defaults → the preset
//! (`--preset NAME` on the command line, else the file's `preset` key; with neither a file
//! nor a preset, the default preset [`presets::DEFAULT_PRESET`]) → the keys the file
//! sets → each `--set table.key=value`, in order. Only then is the whole validated, so
//! that `--set model.N=40 --set dynamics.clamp_rings=60` works in either order.
//!
//! Every error is one line naming where it comes from (`file:line:col`, `--set …`,
//! `--preset`), the key and what was expected. To add a key: add it to the parameter
//! struct (here for `[output]`, in `polytube_core::params` otherwise), to the key list
//! below ([`MODEL_KEYS`], …) and, if it is an enum, to [`choices`]; the tests check that
//! the lists and the structs agree.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use polytube_core::bias::BiasParams;
use polytube_core::params::{DynamicsParams, ModelParams, ParamError};
use serde::{Deserialize, Serialize};
use toml::Spanned;

use crate::presets;

/// The only configuration format version this program reads and writes.
pub const CONFIG_VERSION: u32 = 1;

/// The keys of `[model]`, in the order of docs/configuration.md.
pub const MODEL_KEYS: [&str; 12] = [
    "P",
    "N",
    "diagonals",
    "mu_s",
    "mu_s4",
    "mu_b1",
    "mu_b3",
    "mu_b4",
    "A",
    "B",
    "C",
    "mu_c",
];

/// The keys of `[dynamics]`.
pub const DYNAMICS_KEYS: [&str; 9] = [
    "T",
    "gamma",
    "m",
    "dt",
    "integrator",
    "seed",
    "clamp_rings",
    "steps",
    "initial",
];

/// The keys of `[output]`.
pub const OUTPUT_KEYS: [&str; 5] = [
    "trajectory_every",
    "timeseries_every",
    "checkpoint_every",
    "checkpoint_seconds",
    "progress",
];

/// The keys of the optional `[bias]` table (`polytube_core::bias::BiasParams`).
pub const BIAS_KEYS: [&str; 3] = ["kind", "k", "phi0"];

/// The tables of a configuration file (besides the optional `[bias]`).
pub const TABLES: [&str; 3] = ["model", "dynamics", "output"];

/// TOML integers are signed 64-bit: an unsigned value above this cannot be written back.
const TOML_INT_MAX: u64 = i64::MAX as u64;

/// What a run writes, and how often: the `[output]` table.
///
/// Intervals count integration steps; an interval of 0 turns that output off. A checkpoint
/// is written whenever either of its two intervals (`checkpoint_every` steps or
/// `checkpoint_seconds` of wall-clock time) has passed since the last one, and always at
/// the end of a run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputParams {
    /// Steps between two frames of the trajectory file (extended XYZ). Unit: steps;
    /// default 1000; 0 = no trajectory (the final frame is still written).
    pub trajectory_every: u64,
    /// Steps between two rows of the time series (energies, temperature, end point).
    /// Unit: steps; default 100; 0 = no time series.
    pub timeseries_every: u64,
    /// Steps between two checkpoints. Unit: steps; default 0 (off: checkpoints then
    /// follow `checkpoint_seconds` alone).
    pub checkpoint_every: u64,
    /// Wall-clock time between two checkpoints. Unit: seconds; default 300; 0 = off.
    pub checkpoint_seconds: u64,
    /// Whether to show a progress bar on the terminal. Default true.
    pub progress: bool,
}

impl Default for OutputParams {
    fn default() -> Self {
        OutputParams {
            trajectory_every: 1000,
            timeseries_every: 100,
            checkpoint_every: 0,
            checkpoint_seconds: 300,
            progress: true,
        }
    }
}

/// A fully resolved run configuration: every value known, nothing left to a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// The configuration format version; always [`CONFIG_VERSION`] once loaded.
    pub version: u32,
    /// The lattice and its energy (`[model]`; docs/model.md).
    pub model: ModelParams,
    /// The Langevin dynamics (`[dynamics]`; docs/model.md, *Dynamics*).
    pub dynamics: DynamicsParams,
    /// Output intervals (`[output]`).
    pub output: OutputParams,
    /// The bias on the end's azimuth φ (`[bias]`, umbrella sampling); `None` (no table,
    /// or `kind = "none"`) = off, and then the table is not written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias: Option<BiasParams>,
}

impl Default for RunConfig {
    /// The built-in defaults (docs/configuration.md), with no preset applied.
    fn default() -> Self {
        RunConfig {
            version: CONFIG_VERSION,
            model: ModelParams::default(),
            dynamics: DynamicsParams::default(),
            output: OutputParams::default(),
            bias: None,
        }
    }
}

/// Why a configuration could not be read: every variant displays as one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config `{path}`: {reason}")]
    Read {
        /// The path as given.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// The text is not valid TOML, or has a shape no configuration has.
    #[error("{origin}: {message}")]
    Syntax {
        /// Where: `file:line:col`.
        origin: String,
        /// What is wrong, on one line.
        message: String,
    },
    /// A table (or top-level key) that no configuration has.
    #[error("{origin}: unknown {what} `{name}`; expected one of {expected}")]
    UnknownTable {
        /// Where: `file:line:col` or `--set …`.
        origin: String,
        /// "table" or "top-level key".
        what: String,
        /// The name found.
        name: String,
        /// The names allowed there.
        expected: String,
    },
    /// A key that its table does not have.
    #[error("{origin}: unknown key `{key}` in [{table}]; expected one of {expected}")]
    UnknownKey {
        /// Where: `file:line:col` or `--set …`.
        origin: String,
        /// The table the key was found in.
        table: String,
        /// The key found.
        key: String,
        /// The keys of that table.
        expected: String,
    },
    /// A known key with a value of the wrong type or out of range.
    #[error("{origin}: {key} = {value}: expected {expected}")]
    Invalid {
        /// Where: `file:line:col`, `--set …`, `preset `x``, or the file when the value
        /// came from a preset or a default.
        origin: String,
        /// The full key, `table.key` (or `version`).
        key: String,
        /// The value found, as TOML.
        value: String,
        /// What the value must be.
        expected: String,
    },
    /// A preset name that does not exist.
    #[error("{origin}: unknown preset `{name}`; known presets: {known}")]
    UnknownPreset {
        /// Where the name was given.
        origin: String,
        /// The name given.
        name: String,
        /// The names of every preset.
        known: String,
    },
    /// A `--set` argument that is not of the form `table.key=value`.
    #[error("--set {assignment}: expected table.key=value ({reason})")]
    BadAssignment {
        /// The argument as given.
        assignment: String,
        /// What is missing.
        reason: String,
    },
    /// A configuration that cannot be written as TOML (an integer above 2⁶³−1).
    #[error("cannot write the configuration as TOML: {0}")]
    Write(String),
}

/// The three tables, as an enum so that a key check cannot name a fourth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Table {
    Model,
    Dynamics,
    Output,
    Bias,
}

impl Table {
    fn from_name(name: &str) -> Option<Table> {
        match name {
            "model" => Some(Table::Model),
            "dynamics" => Some(Table::Dynamics),
            "output" => Some(Table::Output),
            "bias" => Some(Table::Bias),
            _ => None,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Table::Model => "model",
            Table::Dynamics => "dynamics",
            Table::Output => "output",
            Table::Bias => "bias",
        }
    }

    fn keys(self) -> &'static [&'static str] {
        match self {
            Table::Model => &MODEL_KEYS,
            Table::Dynamics => &DYNAMICS_KEYS,
            Table::Output => &OUTPUT_KEYS,
            Table::Bias => &BIAS_KEYS,
        }
    }

    /// Deserializes the table from a one-key table: Ok when the value has the right type
    /// for the key (the key itself is checked against [`Table::keys`] before).
    fn check_value(self, key: &str, value: &toml::Value) -> bool {
        let mut t = toml::Table::new();
        t.insert(key.to_string(), value.clone());
        let v = toml::Value::Table(t);
        match self {
            Table::Model => v.try_into::<ModelParams>().is_ok(),
            Table::Dynamics => v.try_into::<DynamicsParams>().is_ok(),
            Table::Output => v.try_into::<OutputParams>().is_ok(),
            Table::Bias => v.try_into::<BiasParams>().is_ok(),
        }
    }
}

/// The allowed names of an enum-valued key, or None for other keys.
pub fn choices(table: &str, key: &str) -> Option<&'static [&'static str]> {
    match (table, key) {
        ("model", "diagonals") => Some(&["crossed", "zigzag", "uniform"]),
        ("dynamics", "integrator") => Some(&["bbk", "baoab", "gjf"]),
        ("bias", "kind") => Some(&["umbrella", "none"]),
        ("dynamics", "initial") => Some(&["cylinder", "full", "arc", "zigzag", "helix", "random"]),
        _ => None,
    }
}

/// What a key's value must be, in words, taken from the type of its default.
fn expected_type(table: Table, key: &str) -> String {
    if let Some(names) = choices(table.name(), key) {
        return format!("one of {}", quoted_list(names));
    }
    let defaults = toml::Value::try_from(RunConfig {
        bias: Some(BiasParams::default()),
        ..RunConfig::default()
    })
    .ok();
    let default = defaults
        .as_ref()
        .and_then(|d| d.get(table.name()))
        .and_then(|t| t.get(key));
    match default {
        Some(toml::Value::Float(_)) => "a number".to_string(),
        Some(toml::Value::Integer(_)) => match (table.name(), key) {
            ("model", "P") => "an integer ≥ 5".to_string(),
            ("model", "N") => "an integer ≥ 1".to_string(),
            _ => format!("an integer from 0 to {TOML_INT_MAX}"),
        },
        Some(toml::Value::Boolean(_)) => "true or false".to_string(),
        _ => "a value of the key's type".to_string(),
    }
}

fn quoted_list(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A value as TOML, on one line and at most 60 characters.
fn show_value(v: &toml::Value) -> String {
    let s = one_line(&v.to_string());
    if s.chars().count() > 60 {
        let cut: String = s.chars().take(57).collect();
        format!("{cut}...")
    } else {
        s
    }
}

/// Joins the non-empty lines of a message with "; " (TOML's errors span several lines).
pub fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// `origin:line:col` of a byte offset in `text` (lines and columns from 1, columns in
/// characters).
fn locate(origin: &str, text: &str, offset: usize) -> String {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = before[line_start..].chars().count() + 1;
    format!("{origin}:{line}:{col}")
}

/// The byte offset of `key` on the line of its value (which starts at `value_start`),
/// so that errors point at the key; the value's offset when the key is not found there.
fn key_offset(text: &str, value_start: usize, key: &str) -> usize {
    let Some(prefix) = text.get(..value_start) else {
        return value_start;
    };
    let line_start = prefix.rfind('\n').map_or(0, |i| i + 1);
    match prefix[line_start..].rfind(key) {
        Some(i) => {
            let at = line_start + i;
            // A quoted key: point at its opening quote.
            match prefix[..at].chars().next_back() {
                Some('"' | '\'') => at - 1,
                _ => at,
            }
        }
        None => value_start,
    }
}

/// The file as read, before any checks of keys or values: spans are kept for errors.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDoc {
    version: Option<Spanned<toml::Value>>,
    preset: Option<Spanned<toml::Value>>,
    model: Option<BTreeMap<String, Spanned<toml::Value>>>,
    dynamics: Option<BTreeMap<String, Spanned<toml::Value>>>,
    output: Option<BTreeMap<String, Spanned<toml::Value>>>,
    bias: Option<BTreeMap<String, Spanned<toml::Value>>>,
}

/// One checked key of a file or of `--set`, ready to lay over a configuration.
struct Entry {
    table: Table,
    key: String,
    value: toml::Value,
    origin: String,
}

/// A file, parsed and checked key by key (types, not ranges).
struct ParsedFile {
    origin: String,
    preset: Option<(String, String)>,
    entries: Vec<Entry>,
}

fn parse_file(text: &str, origin: &str) -> Result<ParsedFile, ConfigError> {
    let at = |offset: usize| locate(origin, text, offset);
    let plain: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Syntax {
        origin: e.span().map_or(origin.to_string(), |s| at(s.start)),
        message: one_line(e.message()),
    })?;
    let raw: RawDoc = toml::from_str(text).map_err(|e| raw_error(&e, &plain, origin, text))?;

    if let Some(v) = &raw.version {
        if v.get_ref().as_integer() != Some(i64::from(CONFIG_VERSION)) {
            return Err(ConfigError::Invalid {
                origin: at(v.span().start),
                key: "version".to_string(),
                value: show_value(v.get_ref()),
                expected: format!(
                    "{CONFIG_VERSION} (the only configuration version this program reads)"
                ),
            });
        }
    }
    let preset = match &raw.preset {
        None => None,
        Some(v) => match v.get_ref() {
            toml::Value::String(name) => Some((name.clone(), at(v.span().start))),
            other => {
                return Err(ConfigError::Invalid {
                    origin: at(v.span().start),
                    key: "preset".to_string(),
                    value: show_value(other),
                    expected: format!("a preset name, one of {}", presets::names().join(", ")),
                })
            }
        },
    };

    let mut spanned = Vec::new();
    for (table, map) in [
        (Table::Model, raw.model),
        (Table::Dynamics, raw.dynamics),
        (Table::Output, raw.output),
        (Table::Bias, raw.bias),
    ] {
        for (key, value) in map.into_iter().flatten() {
            let start = key_offset(text, value.span().start, &key);
            spanned.push((start, table, key, value.into_inner()));
        }
    }
    // Report the first error in the order of the file, not of the key names.
    spanned.sort_by_key(|(start, ..)| *start);
    let mut entries = Vec::with_capacity(spanned.len());
    for (start, table, key, value) in spanned {
        entries.push(check_entry(table, key, value, at(start))?);
    }
    Ok(ParsedFile {
        origin: origin.to_string(),
        preset,
        entries,
    })
}

/// Turns an error of the spanned parse (the text is valid TOML by then) into one line.
fn raw_error(e: &toml::de::Error, plain: &toml::Table, origin: &str, text: &str) -> ConfigError {
    let at = e
        .span()
        .map_or(origin.to_string(), |s| locate(origin, text, s.start));
    let message = one_line(e.message());
    if let Some(name) = message
        .strip_prefix("unknown field `")
        .and_then(|rest| rest.split('`').next())
    {
        let is_table = plain.get(name).is_some_and(toml::Value::is_table);
        return ConfigError::UnknownTable {
            origin: at,
            what: if is_table { "table" } else { "top-level key" }.to_string(),
            name: crate::util::clip(name, crate::util::NAME_CHARS),
            expected: "version, preset, [model], [dynamics], [output], [bias]".to_string(),
        };
    }
    // A table given as a plain value (`model = 3`), or a dotted key under a table key
    // where a plain value belongs (`[model] P.x = 5`): name the key.
    for t in TABLES {
        if let Some(v) = plain.get(t) {
            if !v.is_table() {
                return ConfigError::Invalid {
                    origin: at,
                    key: t.to_string(),
                    value: show_value(v),
                    expected: format!("a table [{t}]"),
                };
            }
        }
    }
    for name in ["version", "preset"] {
        if let Some(v) = plain.get(name).filter(|v| v.is_table()) {
            return ConfigError::Invalid {
                origin: at,
                key: name.to_string(),
                value: show_value(v),
                expected: "a single value, not a table".to_string(),
            };
        }
    }
    for t in TABLES {
        let Some(table) = plain.get(t).and_then(toml::Value::as_table) else {
            continue;
        };
        for (key, v) in table {
            if v.is_table() {
                let Some(tab) = Table::from_name(t) else {
                    continue;
                };
                if !tab.keys().contains(&key.as_str()) {
                    return unknown_key(tab, key, at);
                }
                return ConfigError::Invalid {
                    origin: at,
                    key: format!("{t}.{key}"),
                    value: show_value(v),
                    expected: expected_type(tab, key),
                };
            }
        }
    }
    ConfigError::Syntax {
        origin: at,
        message,
    }
}

fn unknown_key(table: Table, key: &str, origin: String) -> ConfigError {
    ConfigError::UnknownKey {
        origin,
        table: table.name().to_string(),
        key: crate::util::clip(key, crate::util::NAME_CHARS),
        expected: table.keys().join(", "),
    }
}

/// Checks that `key` belongs to `table` and that `value` has its type.
fn check_entry(
    table: Table,
    key: String,
    value: toml::Value,
    origin: String,
) -> Result<Entry, ConfigError> {
    if !table.keys().contains(&key.as_str()) {
        return Err(unknown_key(table, &key, origin));
    }
    if !table.check_value(&key, &value) {
        return Err(ConfigError::Invalid {
            origin,
            key: format!("{}.{key}", table.name()),
            value: show_value(&value),
            expected: expected_type(table, &key),
        });
    }
    Ok(Entry {
        table,
        key,
        value,
        origin,
    })
}

/// Parses `table.key=value`; the value is TOML, or a bare word taken as a string.
fn parse_assignment(assignment: &str) -> Result<Entry, ConfigError> {
    let shown = crate::util::clip(assignment, 60);
    let bad = |reason: &str| ConfigError::BadAssignment {
        assignment: shown.clone(),
        reason: reason.to_string(),
    };
    let origin = format!("--set {shown}");
    let (path, text) = assignment.split_once('=').ok_or_else(|| bad("no `=`"))?;
    let (table_name, key) = path
        .trim()
        .split_once('.')
        .ok_or_else(|| bad("no `.` between table and key"))?;
    let (table_name, key) = (table_name.trim(), key.trim());
    let table = Table::from_name(table_name).ok_or_else(|| ConfigError::UnknownTable {
        origin: origin.clone(),
        what: "table".to_string(),
        name: crate::util::clip(table_name, crate::util::NAME_CHARS),
        expected: format!("{}, bias", TABLES.join(", ")),
    })?;
    let text = text.trim();
    if text.is_empty() {
        return Err(bad("no value after `=`"));
    }
    let value = toml::Value::deserialize(toml::de::ValueDeserializer::new(text))
        .unwrap_or_else(|_| toml::Value::String(text.to_string()));
    check_entry(table, key.to_string(), value, origin)
}

/// Lays checked entries over a configuration.
fn overlay(base: &RunConfig, entries: &[Entry]) -> Result<RunConfig, ConfigError> {
    if entries.is_empty() {
        return Ok(base.clone());
    }
    let mut doc = match toml::Value::try_from(base) {
        Ok(toml::Value::Table(t)) => t,
        Ok(_) => return Err(ConfigError::Write("not a table".to_string())),
        Err(e) => return Err(ConfigError::Write(one_line(&e.to_string()))),
    };
    for e in entries {
        let table = doc
            .entry(e.table.name())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let toml::Value::Table(t) = table {
            t.insert(e.key.clone(), e.value.clone());
        }
    }
    // Each entry was type-checked alone, so this cannot fail; if it did, say where.
    toml::Value::Table(doc)
        .try_into::<RunConfig>()
        .map_err(|err| ConfigError::Syntax {
            origin: entries
                .last()
                .map_or_else(String::new, |e| e.origin.clone()),
            message: one_line(err.message()),
        })
}

/// Where each key got its value, for validation messages.
struct Provenance {
    keys: BTreeMap<String, String>,
    fallback: String,
}

impl Provenance {
    fn origin(&self, key: &str) -> String {
        self.keys
            .get(key)
            .cloned()
            .unwrap_or_else(|| self.fallback.clone())
    }
}

fn param_error(e: ParamError, prov: &Provenance) -> ConfigError {
    ConfigError::Invalid {
        origin: prov.origin(&e.key),
        key: e.key,
        value: e.value,
        expected: e.expected,
    }
}

impl RunConfig {
    /// Reads, resolves and validates a configuration file (no command-line preset, no
    /// `--set`).
    pub fn from_file(path: impl AsRef<Path>) -> Result<RunConfig, ConfigError> {
        RunConfig::resolve(Some(path.as_ref()), None, &[] as &[&str])
    }

    /// Reads, resolves and validates configuration text; `origin` names it in errors
    /// (a file name).
    pub fn from_str(text: &str, origin: &str) -> Result<RunConfig, ConfigError> {
        RunConfig::resolve_text(Some((text, origin)), None, &[] as &[&str])
    }

    /// The command line's resolution: an optional file, an optional `--preset NAME` (which
    /// takes precedence over the file's `preset` key) and the `--set` assignments, applied
    /// in order. With neither a file nor a preset, starts from
    /// [`presets::DEFAULT_PRESET`]. Validates the result.
    pub fn resolve<S: AsRef<str>>(
        file: Option<&Path>,
        preset: Option<&str>,
        sets: &[S],
    ) -> Result<RunConfig, ConfigError> {
        match file {
            None => RunConfig::resolve_text(None, preset, sets),
            Some(path) => {
                let name = path.display().to_string();
                let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Read {
                    path: name.clone(),
                    reason: io_reason(&e),
                })?;
                RunConfig::resolve_text(Some((&text, &name)), preset, sets)
            }
        }
    }

    /// [`RunConfig::resolve`] on text already read: `file` is (text, name for errors).
    pub fn resolve_text<S: AsRef<str>>(
        file: Option<(&str, &str)>,
        preset: Option<&str>,
        sets: &[S],
    ) -> Result<RunConfig, ConfigError> {
        let parsed = match file {
            Some((text, origin)) => Some(parse_file(text, origin)?),
            None => None,
        };
        let base_preset = match (preset, &parsed) {
            (Some(name), _) => Some((name.to_string(), "--preset".to_string())),
            (None, Some(p)) => p.preset.clone(),
            (None, None) => Some((
                presets::DEFAULT_PRESET.to_string(),
                "default preset".to_string(),
            )),
        };
        let mut prov = Provenance {
            keys: BTreeMap::new(),
            fallback: match (&parsed, &base_preset) {
                (Some(p), _) => p.origin.clone(),
                (None, Some((name, _))) => format!("preset `{name}`"),
                (None, None) => "defaults".to_string(),
            },
        };
        let mut config = match &base_preset {
            Some((name, origin)) => presets::lookup(name, origin)?,
            None => RunConfig::default(),
        };
        if let Some(p) = &parsed {
            config = overlay(&config, &p.entries)?;
            for e in &p.entries {
                prov.keys
                    .insert(format!("{}.{}", e.table.name(), e.key), e.origin.clone());
            }
        }
        for s in sets {
            let e = parse_assignment(s.as_ref())?;
            config = overlay(&config, std::slice::from_ref(&e))?;
            prov.keys
                .insert(format!("{}.{}", e.table.name(), e.key), e.origin);
        }
        config.bias_off_is_none();
        config.validate_with(&prov)?;
        Ok(config)
    }

    /// Applies one `--set table.key=value` override. The value is read as TOML
    /// (`dynamics.T=10`, `model.diagonals="zigzag"`), or as a string when it is not TOML
    /// (`model.diagonals=zigzag`). Checks the key and the value's type; ranges are checked
    /// by [`RunConfig::validate`] once every override is in.
    pub fn apply_set(&mut self, assignment: &str) -> Result<(), ConfigError> {
        let e = parse_assignment(assignment)?;
        *self = overlay(self, std::slice::from_ref(&e))?;
        self.bias_off_is_none();
        Ok(())
    }

    /// `[bias] kind = "none"` is the same as no `[bias]` table: drop it.
    fn bias_off_is_none(&mut self) {
        if self.bias.as_ref().is_some_and(|b| !b.is_on()) {
            self.bias = None;
        }
    }

    /// Checks every range: the model and dynamics (`polytube_core::params`), the version,
    /// and that every integer can be written back as TOML.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_with(&Provenance {
            keys: BTreeMap::new(),
            fallback: "config".to_string(),
        })
    }

    fn validate_with(&self, prov: &Provenance) -> Result<(), ConfigError> {
        if self.version != CONFIG_VERSION {
            return Err(ConfigError::Invalid {
                origin: prov.origin("version"),
                key: "version".to_string(),
                value: self.version.to_string(),
                expected: format!(
                    "{CONFIG_VERSION} (the only configuration version this program reads)"
                ),
            });
        }
        self.model.validate().map_err(|e| param_error(e, prov))?;
        let vertices = (self.model.p as u128) * (2 * self.model.n as u128 + 1);
        if vertices > MAX_VERTICES as u128 {
            let key = if prov.keys.contains_key("model.N") || !prov.keys.contains_key("model.P") {
                "model.N"
            } else {
                "model.P"
            };
            return Err(ConfigError::Invalid {
                origin: prov.origin(key),
                key: key.to_string(),
                value: if key == "model.N" { self.model.n.to_string() } else { self.model.p.to_string() },
                expected: format!(
                    "a lattice of at most {MAX_VERTICES} vertices (about {:.1} GB): P·(2N+1) = {} · {} = {vertices} vertices would need about {:.1} GB",
                    MAX_VERTICES as f64 * BYTES_PER_VERTEX as f64 / 1e9,
                    self.model.p,
                    2 * self.model.n as u128 + 1,
                    vertices as f64 * BYTES_PER_VERTEX as f64 / 1e9
                ),
            });
        }
        self.dynamics
            .validate(&self.model)
            .map_err(|e| param_error(e, prov))?;
        if let Some(b) = &self.bias {
            b.validate().map_err(|e| param_error(e, prov))?;
        }
        let d = &self.dynamics;
        let o = &self.output;
        for (key, value) in [
            ("dynamics.seed", d.seed),
            ("dynamics.steps", d.steps),
            ("output.trajectory_every", o.trajectory_every),
            ("output.timeseries_every", o.timeseries_every),
            ("output.checkpoint_every", o.checkpoint_every),
            ("output.checkpoint_seconds", o.checkpoint_seconds),
        ] {
            if value > TOML_INT_MAX {
                return Err(ConfigError::Invalid {
                    origin: prov.origin(key),
                    key: key.to_string(),
                    value: value.to_string(),
                    expected: format!(
                        "an integer ≤ {TOML_INT_MAX} (the largest a TOML file can hold)"
                    ),
                });
            }
        }
        Ok(())
    }

    /// The resolved configuration as a TOML file: every value written out, `version = 1`,
    /// no preset key. Reading it back gives an equal configuration.
    pub fn to_toml_string(&self) -> Result<String, ConfigError> {
        let body =
            toml::to_string(self).map_err(|e| ConfigError::Write(one_line(&e.to_string())))?;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "# polytube run configuration, fully resolved (every key written out)."
        );
        out.push_str(&body);
        Ok(out)
    }
}

/// The most vertices a lattice may have, P·(2N+1): refused before anything is allocated.
pub const MAX_VERTICES: u64 = 2_000_000;

/// Memory a run needs per vertex, about (the state, the lattice's index tables, the force
/// scratch; measured: 10.6 MB for N = 160, 6.7 MB for N = 20, P = 13).
pub const BYTES_PER_VERTEX: u64 = 1_100;

/// The operating system's reason, without Rust's " (os error N)" suffix.
fn io_reason(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.find(" (os error") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use polytube_core::params::{Diagonals, IntegratorKind};

    fn err(text: &str) -> String {
        match RunConfig::from_str(text, "config.toml") {
            Ok(c) => panic!("accepted {text:?} as {c:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn key_lists_match_the_structs() {
        let d = toml::Value::try_from(RunConfig::default()).unwrap();
        for t in TABLES {
            let table = Table::from_name(t).unwrap();
            let mut have: Vec<&str> = d[t]
                .as_table()
                .unwrap()
                .keys()
                .map(String::as_str)
                .collect();
            let mut want = table.keys().to_vec();
            have.sort_unstable();
            want.sort_unstable();
            assert_eq!(have, want, "keys of [{t}]");
        }
    }

    #[test]
    fn choices_match_the_enums() {
        for d in [Diagonals::Crossed, Diagonals::Zigzag, Diagonals::Uniform] {
            assert!(choices("model", "diagonals").unwrap().contains(&d.name()));
        }
        for i in [
            IntegratorKind::Bbk,
            IntegratorKind::Baoab,
            IntegratorKind::Gjf,
        ] {
            assert!(choices("dynamics", "integrator")
                .unwrap()
                .contains(&i.name()));
        }
        for name in choices("model", "diagonals").unwrap() {
            let c = RunConfig::from_str(&format!("[model]\ndiagonals = \"{name}\""), "x").unwrap();
            assert_eq!(c.model.diagonals.name(), *name);
        }
        for name in choices("dynamics", "integrator").unwrap() {
            let c =
                RunConfig::from_str(&format!("[dynamics]\nintegrator = \"{name}\""), "x").unwrap();
            assert_eq!(c.dynamics.integrator.name(), *name);
        }
        for name in choices("dynamics", "initial").unwrap() {
            let c = RunConfig::from_str(&format!("[dynamics]\ninitial = \"{name}\""), "x").unwrap();
            assert_eq!(c.dynamics.initial.name(), *name);
        }
    }

    #[test]
    fn empty_file_gives_spec_defaults() {
        assert_eq!(RunConfig::from_str("", "x").unwrap(), RunConfig::default());
        let c = RunConfig::from_str("[model]\nN = 7\n", "x").unwrap();
        assert_eq!(c.model.n, 7);
        assert_eq!(c.dynamics, DynamicsParams::default());
    }

    #[test]
    fn integers_are_accepted_for_numbers() {
        let c = RunConfig::from_str("[dynamics]\nT = 10\n[model]\nmu_s = 20000", "x").unwrap();
        assert_eq!((c.dynamics.t, c.model.mu_s), (10.0, 2.0e4));
    }

    #[test]
    fn dotted_and_inline_tables_work() {
        let c = RunConfig::from_str("model.P = 7\ndynamics = { T = 1.5 }\n", "x").unwrap();
        assert_eq!((c.model.p, c.dynamics.t), (7, 1.5));
    }

    #[test]
    fn errors_name_file_line_column_and_key() {
        let e = err("[model]\nP = 13\nmu_x = 3\n");
        assert!(
            e.starts_with(
                "config.toml:3:1: unknown key `mu_x` in [model]; expected one of P, N, diagonals"
            ),
            "{e}"
        );
        let e = err("[model]\nP = 4\n");
        assert!(
            e.starts_with("config.toml:2:1: model.P = 4: expected an integer ≥ 5"),
            "{e}"
        );
        let e = err("[model]\nmu_s = \"a\"\n");
        assert_eq!(e, "config.toml:2:1: model.mu_s = \"a\": expected a number");
        let e = err("[modl]\nP = 5\n");
        assert!(
            e.starts_with("config.toml:1:2: unknown table `modl`"),
            "{e}"
        );
        let e = err("foo = 5\n");
        assert!(
            e.starts_with("config.toml:1:1: unknown top-level key `foo`"),
            "{e}"
        );
        let e = err("model = 5\n");
        assert_eq!(e, "config.toml:1:9: model = 5: expected a table [model]");
        let e = err("[model]\nP.x = 5\n");
        assert!(
            e.contains("model.P = { x = 5 }: expected an integer"),
            "{e}"
        );
        let e = err("[model]\nP = \n");
        assert!(
            e.starts_with("config.toml:2:5: ") && !e.contains('\n'),
            "{e}"
        );
        let e = err("[dynamics]\nintegrator = \"rk4\"");
        assert!(
            e.contains(
                "dynamics.integrator = \"rk4\": expected one of \"bbk\", \"baoab\", \"gjf\""
            ),
            "{e}"
        );
    }

    #[test]
    fn first_error_in_file_order_is_reported() {
        // `mu_c` sorts before `zz` and `P`, but `zz` comes first in the file.
        let e = err("[model]\nzz = 1\nP = \"x\"\nmu_c = \"y\"\n");
        assert!(e.contains("unknown key `zz`"), "{e}");
    }

    #[test]
    fn columns_count_characters_not_bytes() {
        let e = err("# μ\n[model]\n\"é\" = 1\n");
        assert!(e.starts_with("config.toml:3:1: unknown key `é`"), "{e}");
    }

    #[test]
    fn missing_file_is_one_line() {
        let e = RunConfig::from_file("/nonexistent/x.toml")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "cannot read config `/nonexistent/x.toml`: No such file or directory"
        );
    }

    #[test]
    fn version_is_checked() {
        assert_eq!(RunConfig::from_str("version = 1", "x").unwrap().version, 1);
        let e = err("version = 2\n");
        assert!(
            e.starts_with("config.toml:1:11: version = 2: expected 1"),
            "{e}"
        );
        let e = err("version = \"1\"\n");
        assert!(e.contains("version = \"1\": expected 1"), "{e}");
    }

    #[test]
    fn preset_then_file_then_set() {
        let text = "preset = \"ring\"\n[dynamics]\nT = 0.5\n";
        let c =
            RunConfig::resolve_text(Some((text, "f")), None, &["dynamics.T=7", "model.mu_s=1e5"])
                .unwrap();
        assert_eq!(c.model.n, 1, "from the preset");
        assert_eq!(c.dynamics.t, 7.0, "--set beats the file");
        assert_eq!(c.model.mu_s, 1e5);
        let c = RunConfig::resolve_text(Some((text, "f")), None, &[] as &[&str]).unwrap();
        assert_eq!(c.dynamics.t, 0.5, "the file beats the preset");
        // The command line's preset beats the file's.
        let c = RunConfig::resolve_text(Some((text, "f")), Some("wobble"), &[] as &[&str]).unwrap();
        assert_eq!(
            (c.model.n, c.dynamics.clamp_rings, c.dynamics.t),
            (20, 2, 0.5)
        );
        // No file, no preset: the default preset.
        let c = RunConfig::resolve_text(None, None, &[] as &[&str]).unwrap();
        assert_eq!(c, presets::preset(presets::DEFAULT_PRESET).unwrap());
    }

    #[test]
    fn unknown_preset_lists_known_ones() {
        let e = err("preset = \"wibble\"\n");
        assert!(
            e.starts_with("config.toml:1:10: unknown preset `wibble`; known presets: wobble, ring"),
            "{e}"
        );
        let e = RunConfig::resolve_text(None, Some("nope"), &[] as &[&str])
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("--preset: unknown preset `nope`"), "{e}");
    }

    #[test]
    fn set_overrides() {
        let mut c = RunConfig::default();
        c.apply_set("dynamics.T=10").unwrap();
        assert_eq!(c.dynamics.t, 10.0);
        c.apply_set("model.diagonals=\"zigzag\"").unwrap();
        assert_eq!(c.model.diagonals, Diagonals::Zigzag);
        c.apply_set("model.diagonals=uniform").unwrap();
        assert_eq!(c.model.diagonals, Diagonals::Uniform);
        c.apply_set(" dynamics.integrator = baoab ").unwrap();
        assert_eq!(c.dynamics.integrator, IntegratorKind::Baoab);
        c.apply_set("output.progress=false").unwrap();
        assert!(!c.output.progress);
        c.apply_set("model.P=7").unwrap();
        assert_eq!(c.model.p, 7);
        c.validate().unwrap();

        let e = c.apply_set("model.mu_x=1").unwrap_err().to_string();
        assert_eq!(
            e,
            "--set model.mu_x=1: unknown key `mu_x` in [model]; expected one of P, N, diagonals, mu_s, mu_s4, mu_b1, mu_b3, mu_b4, A, B, C, mu_c"
        );
        let e = c.apply_set("modl.P=1").unwrap_err().to_string();
        assert!(e.starts_with("--set modl.P=1: unknown table `modl`"), "{e}");
        let e = c.apply_set("model.P=abc").unwrap_err().to_string();
        assert!(
            e.starts_with("--set model.P=abc: model.P = \"abc\": expected an integer"),
            "{e}"
        );
        let e = c.apply_set("model.P=-3").unwrap_err().to_string();
        assert!(e.contains("model.P = -3: expected an integer"), "{e}");
        let e = c.apply_set("dynamics.steps").unwrap_err().to_string();
        assert!(e.contains("expected table.key=value (no `=`)"), "{e}");
        let e = c.apply_set("steps=3").unwrap_err().to_string();
        assert!(e.contains("no `.`"), "{e}");
        let e = c.apply_set("dynamics.steps=").unwrap_err().to_string();
        assert!(e.contains("no value"), "{e}");
        let e = c.apply_set("model.diagonals=zz").unwrap_err().to_string();
        assert!(e.contains("expected one of \"crossed\""), "{e}");
        assert_eq!(
            c.model.p, 7,
            "a failed --set leaves the configuration as it was"
        );
    }

    #[test]
    fn set_ranges_are_checked_after_all_sets() {
        let sets = ["dynamics.clamp_rings=60", "model.N=40"];
        let c = RunConfig::resolve_text(None, None, &sets).unwrap();
        assert_eq!(c.dynamics.clamp_rings, 60);
        let e = RunConfig::resolve_text(None, None, &["model.P=4"])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("--set model.P=4: model.P = 4: expected an integer ≥ 5"),
            "{e}"
        );
        // A range error on a key the user did not set names the file.
        let e = RunConfig::resolve_text(
            Some(("[model]\nN = 1\n", "c.toml")),
            Some("wobble"),
            &["dynamics.clamp_rings=4"],
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("--set dynamics.clamp_rings=4: dynamics.clamp_rings = 4: expected an integer ≤ 2N+1 = 3"), "{e}");
    }

    #[test]
    fn resolved_config_round_trips() {
        let mut c = presets::preset("coop-helix-200").unwrap();
        c.model.mu_s = 1e-300;
        c.model.mu_c = 5e-324;
        c.model.a = f64::MAX;
        c.model.b = -0.0;
        c.model.c = 0.1 + 0.2;
        c.dynamics.seed = TOML_INT_MAX;
        c.dynamics.integrator = IntegratorKind::Gjf;
        c.model.diagonals = Diagonals::Zigzag;
        c.output.progress = false;
        let text = c.to_toml_string().unwrap();
        assert!(
            text.contains("version = 1") && !text.contains("preset"),
            "{text}"
        );
        let back = RunConfig::from_str(&text, "resolved.toml").unwrap();
        assert_eq!(back, c);
        assert_eq!(back.model.b.to_bits(), (-0.0f64).to_bits());
        for key in MODEL_KEYS.iter().chain(&DYNAMICS_KEYS).chain(&OUTPUT_KEYS) {
            assert!(
                text.lines().any(|l| l.starts_with(&format!("{key} = "))),
                "{key} missing"
            );
        }
    }

    #[test]
    fn unwritable_integers_are_refused() {
        let mut c = RunConfig::default();
        c.dynamics.seed = u64::MAX;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("dynamics.seed = 18446744073709551615: expected an integer ≤ 9223372036854775807 (the largest"), "{e}");
        assert!(c.to_toml_string().is_err());
    }

    /// Every file in tests/configs/good is accepted; every file in tests/configs/bad is
    /// refused with an error containing the fragment of its first line `# expect: …`.
    #[test]
    fn example_configs() {
        let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/configs"));
        let list = |dir: &str| -> Vec<std::path::PathBuf> {
            let mut v: Vec<_> = std::fs::read_dir(root.join(dir))
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect();
            v.sort();
            v
        };
        let good = list("good");
        let bad = list("bad");
        assert!(good.len() >= 5, "too few good examples: {good:?}");
        assert!(bad.len() >= 15, "too few bad examples: {bad:?}");
        for path in good {
            if let Err(e) = RunConfig::from_file(&path) {
                panic!("{} refused: {e}", path.display());
            }
        }
        for path in bad {
            let text = std::fs::read_to_string(&path).unwrap();
            let first = text.lines().next().unwrap_or_default();
            let fragment = first
                .strip_prefix("# expect:")
                .unwrap_or_else(|| panic!("{}: no `# expect:` line", path.display()))
                .trim();
            assert!(
                !fragment.is_empty(),
                "{}: empty expectation",
                path.display()
            );
            // An optional second line `# set: table.key=value` adds a --set override.
            let sets: Vec<&str> = text
                .lines()
                .filter_map(|l| l.strip_prefix("# set:").map(str::trim))
                .collect();
            match RunConfig::resolve(Some(&path), None, &sets) {
                Ok(c) => panic!("{} accepted: {c:?}", path.display()),
                Err(e) => {
                    let msg = e.to_string();
                    assert!(
                        msg.contains(fragment),
                        "{}: error `{msg}` lacks `{fragment}`",
                        path.display()
                    );
                    assert!(!msg.contains('\n'), "{}: multi-line error", path.display());
                    assert!(
                        msg.contains(&path.display().to_string()) || msg.starts_with("--set"),
                        "{}: error does not name the file: {msg}",
                        path.display()
                    );
                }
            }
        }
    }
}
