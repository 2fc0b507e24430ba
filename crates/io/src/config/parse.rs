//! Reading configuration text and `--set` assignments into checked entries, every
//! error one line located at `file:line:col` (or naming the `--set`).

use super::keys::{exact_integer, expected_type, show_value, Table};
use super::{one_line, ConfigError, RunConfig, CONFIG_VERSION, TABLES};
use crate::presets;
use polytube_core::params::ParamError;
use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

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
pub(super) struct Entry {
    pub(super) table: Table,
    pub(super) key: String,
    pub(super) value: toml::Value,
    pub(super) origin: String,
}

/// A file, parsed and checked key by key (types, not ranges).
pub(super) struct ParsedFile {
    pub(super) origin: String,
    pub(super) preset: Option<(String, String)>,
    pub(super) entries: Vec<Entry>,
}

pub(super) fn parse_file(text: &str, origin: &str) -> Result<ParsedFile, ConfigError> {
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
    let value = exact_integer(table, &key, value);
    if !table.check_value(&key, &value) {
        let mut expected = expected_type(table, &key);
        if let toml::Value::Float(f) = value {
            if expected.starts_with("an integer") && f.is_finite() && f.fract() == 0.0 {
                expected.push_str(", written in digits (100000, not 1e5)");
            }
        }
        return Err(ConfigError::Invalid {
            origin,
            key: format!("{}.{key}", table.name()),
            value: show_value(&value),
            expected,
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
pub(super) fn parse_assignment(assignment: &str) -> Result<Entry, ConfigError> {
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
pub(super) fn overlay(base: &RunConfig, entries: &[Entry]) -> Result<RunConfig, ConfigError> {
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
pub(super) struct Provenance {
    pub(super) keys: BTreeMap<String, String>,
    pub(super) fallback: String,
}

impl Provenance {
    pub(super) fn origin(&self, key: &str) -> String {
        self.keys
            .get(key)
            .cloned()
            .unwrap_or_else(|| self.fallback.clone())
    }
}

pub(super) fn param_error(e: ParamError, prov: &Provenance) -> ConfigError {
    ConfigError::Invalid {
        origin: prov.origin(&e.key),
        key: e.key,
        value: e.value,
        expected: e.expected,
    }
}
