//! The grid expanded into points: their order, folder names and seeds, and each point's
//! resolved configuration.

use super::plan::{plan_err, Base, Plan, PointSpec};
use anyhow::Result;
use polytube_io::config::{ConfigError, RunConfig};
use polytube_io::error::InputError;
use polytube_io::fsio::fnv1a;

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

impl Plan {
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
}
