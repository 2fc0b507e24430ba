//! `polytube.Config`: a run configuration resolved the CLI's way (`polytube_io::config`).
//!
//! A `Config` is the fully resolved [`RunConfig`] of `polytube run`: every key of the
//! `[model]`, `[dynamics]` and `[output]` tables known, validated. It is made from a
//! configuration file (a path), configuration text (TOML), a dict with the shape of the
//! file (`{"preset": "wobble", "model": {"N": 8}, "dynamics": {"steps": 1000}}`), or
//! nothing (the default preset), with an optional preset and `--set`-style overrides
//! laid over it in the CLI's order: [`RunConfig::resolve_text`]. A dict is written out as
//! TOML and read back, so it means exactly what the same file would (a file without a
//! `preset` key starts from the core's defaults, not from a preset).

use crate::convert::bad;
use crate::model::{sizes_repr, Model};
use polytube_io::config::{ConfigError, RunConfig};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyString};
use std::path::{Path, PathBuf};

/// A configuration error as `PolytubeError`, its one-line message.
pub fn config_err(e: ConfigError) -> PyErr {
    bad(crate::runs::pythonic(&e.to_string()))
}

/// Checks a model and dynamics given as keyword arguments against the limits a
/// configuration has (polytube-io's `RunConfig::validate`, the CLI's: the lattice's size
/// cap, integers a TOML file can hold), with the message of a parameter (`` `model.N` =
/// …: expected … ``) rather than of a file.
pub fn check_limits(
    model: &polytube_core::ModelParams,
    dynamics: Option<&polytube_core::DynamicsParams>,
) -> PyResult<()> {
    let cfg = RunConfig {
        model: model.clone(),
        dynamics: dynamics.cloned().unwrap_or_default(),
        ..RunConfig::default()
    };
    match cfg.validate() {
        Ok(()) => Ok(()),
        Err(ConfigError::Invalid {
            key,
            value,
            expected,
            ..
        }) => Err(crate::convert::param_err(
            polytube_core::params::ParamError {
                key,
                value,
                expected,
            },
        )),
        Err(e) => Err(config_err(e)),
    }
}

/// The overrides of a `set=` argument: one `table.key=value` string or a list of them.
pub fn sets_arg(set: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(set) = set.filter(|s| !s.is_none()) else {
        return Ok(Vec::new());
    };
    if let Ok(s) = set.extract::<String>() {
        return Ok(vec![s]);
    }
    let what = || {
        bad(format!(
            "set: expected a \"table.key=value\" string or a list of them, got {}",
            set.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    };
    set.try_iter()
        .map_err(|_| what())?
        .map(|item| item.and_then(|i| i.extract::<String>()).map_err(|_| what()))
        .collect()
}

/// A Python value of a config dict as TOML; `key` names it in errors.
fn toml_value(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(toml::Value::String(s.extract::<String>()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(toml_table(d, key)?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract::<f64>()?));
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    let ty = v
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default();
    Err(bad(format!(
        "config: `{key}` = {}: expected a number, a string, true/false or a table, got {ty}",
        v.repr().map(|r| r.to_string()).unwrap_or_default()
    )))
}

fn toml_table(d: &Bound<'_, PyDict>, prefix: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let k: String = k
            .extract()
            .map_err(|_| bad(format!("config: a key of `{prefix}` is not a string")))?;
        let full = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        t.insert(k, toml_value(&v, &full)?);
    }
    Ok(t)
}

/// Whether a string given as a configuration is TOML text rather than a path: it does not
/// name an existing file and has a line break, an `=` or a `[`.
fn is_text(s: &str) -> bool {
    !Path::new(s).is_file() && (s.contains('\n') || s.contains('=') || s.contains('['))
}

/// Resolves a configuration given as `None`, a path (`str` or `os.PathLike`), TOML text, a
/// dict or a `Config`, with a preset and overrides: the CLI's resolution. Also returns a
/// name for a default run directory (the preset's or the file's stem, else `run`).
pub fn resolve(
    spec: Option<&Bound<'_, PyAny>>,
    preset: Option<&str>,
    sets: &[String],
) -> PyResult<(RunConfig, String)> {
    let spec = spec.filter(|s| !s.is_none());
    let Some(spec) = spec else {
        let cfg = RunConfig::resolve_text(None, preset, sets).map_err(config_err)?;
        let name = preset.unwrap_or(polytube_io::presets::DEFAULT_PRESET);
        return Ok((cfg, name.to_string()));
    };
    if let Ok(c) = spec.cast::<Config>() {
        let c = c.get();
        let mut cfg = c.config.clone();
        if preset.is_some() {
            return Err(bad(
                "config: a preset cannot be laid over a Config (it is already resolved)",
            ));
        }
        for s in sets {
            cfg.apply_set(s).map_err(config_err)?;
        }
        cfg.validate().map_err(config_err)?;
        return Ok((cfg, c.name.clone()));
    }
    if let Ok(d) = spec.cast::<PyDict>() {
        let table = toml_table(d, "")?;
        let name = preset
            .map(str::to_string)
            .or_else(|| {
                table
                    .get("preset")
                    .and_then(|p| p.as_str().map(String::from))
            })
            .unwrap_or_else(|| "run".to_string());
        let text = toml::to_string(&table).map_err(|e| {
            bad(format!(
                "config: {}",
                polytube_io::config::one_line(&e.to_string())
            ))
        })?;
        let cfg = RunConfig::resolve_text(Some((&text, "config dict")), preset, sets)
            .map_err(config_err)?;
        return Ok((cfg, name));
    }
    if let Ok(s) = spec.cast::<PyString>() {
        let s: String = s.extract()?;
        if is_text(&s) {
            let cfg = RunConfig::resolve_text(Some((&s, "config text")), preset, sets)
                .map_err(config_err)?;
            return Ok((cfg, preset.unwrap_or("run").to_string()));
        }
    }
    let path: PathBuf = spec.extract().map_err(|_| {
        bad(format!(
            "config: expected a path, TOML text, a dict or a Config, got {}",
            spec.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    let cfg = RunConfig::resolve(Some(&path), preset, sets).map_err(config_err)?;
    let name = match preset {
        Some(p) => p.to_string(),
        None => path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "run".to_string()),
    };
    Ok((cfg, name))
}

/// Python's `json.loads(text)`.
pub fn json_loads<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// A serializable value as Python objects (through JSON: dicts, lists, floats, ints, str).
pub fn to_python<'py, T: serde::Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    json_loads(py, &text)
}

/// A run configuration, resolved and validated as `polytube run` resolves it.
///
/// `Config(config=None, *, preset=None, set=())`: `config` is a path to a TOML file,
/// TOML text, a dict of the file's shape, another `Config`, or `None` for the default
/// preset (`wobble`); `preset` starts from a named preset (`polytube presets`), `set`
/// is a list of `table.key=value` overrides (`"dynamics.steps=1000"`), applied in order.
#[pyclass(frozen, module = "polytube._polytube")]
pub struct Config {
    /// The resolved configuration.
    pub config: RunConfig,
    /// A name for a default run directory.
    pub name: String,
}

#[pymethods]
impl Config {
    #[new]
    #[pyo3(signature = (config=None, *, preset=None, set=None))]
    fn new(
        config: Option<Bound<'_, PyAny>>,
        preset: Option<&str>,
        set: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Config> {
        let set = sets_arg(set.as_ref())?;
        let (config, name) = resolve(config.as_ref(), preset, &set)?;
        Ok(Config { config, name })
    }

    /// A copy with `table.key=value` overrides applied (`cfg.replace("dynamics.steps=10")`).
    #[pyo3(signature = (*set))]
    fn replace(&self, set: Vec<String>) -> PyResult<Config> {
        let mut config = self.config.clone();
        for s in &set {
            config.apply_set(s).map_err(config_err)?;
        }
        config.validate().map_err(config_err)?;
        Ok(Config {
            config,
            name: self.name.clone(),
        })
    }

    /// The configuration as a dict: `version`, `model`, `dynamics`, `output` (the tables of
    /// `config.toml`, every key).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.config)
    }

    /// The configuration as `config.toml` text, byte for byte what `polytube run` writes.
    fn to_toml(&self) -> PyResult<String> {
        self.config.to_toml_string().map_err(config_err)
    }

    /// The `[model]` table as a `Model`.
    #[getter]
    fn model(&self) -> PyResult<Model> {
        Model::from_params(&self.config.model)
    }

    /// The `[dynamics]` table, a dict.
    #[getter]
    fn dynamics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.config.dynamics)
    }

    /// The `[output]` table, a dict.
    #[getter]
    fn output<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.config.output)
    }

    /// The name a default run directory takes (`runs/NAME-TIMESTAMP`).
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// The names of the presets, the default (`wobble`) first.
    #[staticmethod]
    fn preset_names() -> Vec<&'static str> {
        polytube_io::presets::names()
    }

    /// The presets: name → one-line description.
    #[staticmethod]
    fn presets<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for p in polytube_io::presets::all() {
            d.set_item(p.name, p.description)?;
        }
        Ok(d)
    }

    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.to_dict(py)?.get_item(key)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<Config>()
            .is_ok_and(|o| o.get().config == self.config)
    }

    fn __repr__(&self) -> String {
        let c = &self.config;
        format!(
            "Config({}, T={}, steps={}, seed={})",
            sizes_repr(&c.model),
            c.dynamics.t,
            c.dynamics.steps,
            c.dynamics.seed
        )
    }
}
