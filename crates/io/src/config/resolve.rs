//! A configuration resolved: the defaults, the preset, the file and each `--set` applied
//! in order, validated once at the end, and written back as TOML.

use super::parse::{overlay, param_error, parse_assignment, parse_file, Provenance};
use super::{
    io_reason, one_line, ConfigError, RunConfig, BYTES_PER_VERTEX, CONFIG_VERSION, MAX_VERTICES,
    TOML_INT_MAX,
};
use crate::presets;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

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
        RunConfig::resolve_named(file, preset, sets).map(|(config, _)| config)
    }

    /// [`RunConfig::resolve`], with the name of the preset the configuration starts from
    /// (`None`: a file without a `preset` key, on the built-in defaults).
    pub fn resolve_named<S: AsRef<str>>(
        file: Option<&Path>,
        preset: Option<&str>,
        sets: &[S],
    ) -> Result<(RunConfig, Option<String>), ConfigError> {
        match file {
            None => RunConfig::resolve_text_named(None, preset, sets),
            Some(path) => {
                let name = path.display().to_string();
                let text = crate::fsio::read_text_limited(path, crate::fsio::MAX_TEXT_BYTES)
                    .map_err(|e| ConfigError::Read {
                        path: name.clone(),
                        reason: io_reason(&e),
                    })?;
                RunConfig::resolve_text_named(Some((&text, &name)), preset, sets)
            }
        }
    }

    /// [`RunConfig::resolve`] on text already read: `file` is (text, name for errors).
    pub fn resolve_text<S: AsRef<str>>(
        file: Option<(&str, &str)>,
        preset: Option<&str>,
        sets: &[S],
    ) -> Result<RunConfig, ConfigError> {
        RunConfig::resolve_text_named(file, preset, sets).map(|(config, _)| config)
    }

    /// [`RunConfig::resolve_text`], with the name of the preset it starts from.
    fn resolve_text_named<S: AsRef<str>>(
        file: Option<(&str, &str)>,
        preset: Option<&str>,
        sets: &[S],
    ) -> Result<(RunConfig, Option<String>), ConfigError> {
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
        Ok((config, base_preset.map(|(name, _)| name)))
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
        // The model's ranges are checked: P ≤ 1000 and N ≤ 100000 keep the count in range.
        let vertices = self.model.vertex_count();
        if vertices as u64 > MAX_VERTICES {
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
                    "a lattice of at most {MAX_VERTICES} vertices (about {:.1} GB): P·(2N+1){} = {} · {}{} = {vertices} vertices would need about {:.1} GB",
                    MAX_VERTICES as f64 * BYTES_PER_VERTEX as f64 / 1e9,
                    if self.model.start > 0 { " + S" } else { "" },
                    self.model.p,
                    2 * self.model.n + 1,
                    if self.model.start > 0 { format!(" + {}", self.model.start) } else { String::new() },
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
