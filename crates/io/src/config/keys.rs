//! The tables and their keys: which keys a table has, the names an enum-valued key
//! takes, and what a key's value must be, in words.

use super::{
    one_line, OutputParams, RunConfig, BIAS_KEYS, DYNAMICS_KEYS, MODEL_KEYS, OUTPUT_KEYS,
    TOML_INT_MAX,
};
use polytube_core::bias::BiasParams;
use polytube_core::params::{DynamicsParams, ModelParams};

/// The three tables, as an enum so that a key check cannot name a fourth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Table {
    Model,
    Dynamics,
    Output,
    Bias,
}

impl Table {
    pub(super) fn from_name(name: &str) -> Option<Table> {
        match name {
            "model" => Some(Table::Model),
            "dynamics" => Some(Table::Dynamics),
            "output" => Some(Table::Output),
            "bias" => Some(Table::Bias),
            _ => None,
        }
    }

    pub(super) fn name(self) -> &'static str {
        match self {
            Table::Model => "model",
            Table::Dynamics => "dynamics",
            Table::Output => "output",
            Table::Bias => "bias",
        }
    }

    pub(super) fn keys(self) -> &'static [&'static str] {
        match self {
            Table::Model => &MODEL_KEYS,
            Table::Dynamics => &DYNAMICS_KEYS,
            Table::Output => &OUTPUT_KEYS,
            Table::Bias => &BIAS_KEYS,
        }
    }

    /// Deserializes the table from a one-key table: Ok when the value has the right type
    /// for the key (the key itself is checked against [`Table::keys`] before).
    pub(super) fn check_value(self, key: &str, value: &toml::Value) -> bool {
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
        ("dynamics", "precision") => Some(&["f64", "mixed"]),
        _ => None,
    }
}

/// The default value of `key` in `table` (the built-in defaults, with a default bias), of
/// the key's type: the model's later parameters, which a configuration leaves out at their
/// default 0, are given a value so that they are written.
fn default_value(table: Table, key: &str) -> Option<toml::Value> {
    let mut model = ModelParams {
        start: 1,
        ..ModelParams::default()
    };
    for r in polytube_core::params::REAL_PARAMS
        .iter()
        .filter(|r| r.later)
    {
        *(r.field)(&mut model) = 1.0;
    }
    toml::Value::try_from(RunConfig {
        model,
        bias: Some(BiasParams::default()),
        ..RunConfig::default()
    })
    .ok()?
    .get(table.name())?
    .get(key)
    .cloned()
}

/// The largest integer a float holds exactly with all the integers below it (2⁵³).
const EXACT_FLOAT_INT: f64 = 9_007_199_254_740_992.0;

/// An integer key's value written as a float (`1e5`, `2.0e6`), as the integer it is
/// exactly; other values as given. A float with a fraction, or beyond 2⁵³, stays a float
/// (and is refused, with the advice to write the integer in digits).
pub(super) fn exact_integer(table: Table, key: &str, value: toml::Value) -> toml::Value {
    match value {
        toml::Value::Float(f)
            if f.fract() == 0.0
                && f.abs() <= EXACT_FLOAT_INT
                && matches!(default_value(table, key), Some(toml::Value::Integer(_))) =>
        {
            toml::Value::Integer(f as i64)
        }
        v => v,
    }
}

/// What a key's value must be, in words, taken from the type of its default.
pub(super) fn expected_type(table: Table, key: &str) -> String {
    if let Some(names) = choices(table.name(), key) {
        return format!("one of {}", quoted_list(names));
    }
    match default_value(table, key) {
        Some(toml::Value::Float(_)) => "a number".to_string(),
        Some(toml::Value::Integer(_)) => match (table.name(), key) {
            ("model", "P") => polytube_core::params::P_RANGE.to_string(),
            ("model", "N") => polytube_core::params::N_RANGE.to_string(),
            ("model", polytube_core::params::START_KEY) => {
                polytube_core::params::START_RANGE.to_string()
            }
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
pub(super) fn show_value(v: &toml::Value) -> String {
    let s = one_line(&v.to_string());
    if s.chars().count() > 60 {
        let cut: String = s.chars().take(57).collect();
        format!("{cut}...")
    } else {
        s
    }
}
