//! The zero-temperature tools, as `polytube energy`, `minimize` and `ground-state` give
//! their results: the energy of one frame (with a configured umbrella bias as a term of
//! its own), the report of a minimisation, the table of a ground-state search.

use anyhow::Result;
use polytube_core::energy::ForceField;
use polytube_core::ground_state::{classify_rings, curved_minimum, GroundState};
use polytube_core::minimize::MinimizeReport;
use polytube_core::EnergyTerms;
use polytube_io::config::RunConfig;
use polytube_io::error::InputError;
use serde_json::{json, Map, Value};
use std::path::{Path, PathBuf};

/// The ten energy keys as a JSON object (and the forces, if given).
pub fn energy_json(e: &EnergyTerms, forces: Option<&[[f64; 3]]>) -> Value {
    let mut m = Map::new();
    for (k, v) in EnergyTerms::KEYS.iter().zip(e.values()) {
        m.insert((*k).to_string(), json!(v));
    }
    if let Some(f) = forces {
        m.insert("forces".into(), json!(f));
    }
    Value::Object(m)
}

/// The energy of the positions `x` (read from `file`) in the model of `config`, as a
/// JSON object: the ten terms, with `forces` the forces −∇`total` in vertex order; with a
/// `[bias]` in `config` its energy as `bias` (not in `total`, the lattice's energy) and,
/// with `forces`, its forces −∇`bias` as `bias_forces`: each energy beside its own forces
/// (the biased dynamics feels `forces` + `bias_forces`). A frame the model cannot evaluate (a coordinate near the largest
/// float, vertices on top of each other) is bad input, not a result.
pub fn frame_energy(
    config: &RunConfig,
    x: &[[f64; 3]],
    forces: bool,
    file: &Path,
) -> Result<Value> {
    let ff = ForceField::new(&config.model).map_err(|e| InputError::new(e.to_string()))?;
    let (e, f) = ff.energy_forces(x);
    let bad_term = EnergyTerms::KEYS
        .iter()
        .zip(e.values())
        .find(|(_, v)| !v.is_finite());
    let bad_force = f.iter().position(|v| v.iter().any(|c| !c.is_finite()));
    if bad_term.is_some() || bad_force.is_some() {
        let what = match (bad_term, bad_force) {
            (Some((k, v)), _) => format!("the energy term {k} is {v}"),
            (None, Some(i)) => format!("the force on vertex {i} is not finite"),
            (None, None) => unreachable!("checked"),
        };
        return Err(InputError::new(format!(
            "`{}`: {what}: the frame's positions give no finite energy (overlapping vertices or coordinates too large)",
            file.display()
        ))
        .into());
    }
    let bias = match crate::umbrella::bias_of(config)? {
        Some(b) => {
            let mut bf = vec![[0.0; 3]; x.len()];
            let energy = b
                .apply(x, &mut bf)
                .map_err(|e| InputError::new(format!("`{}`: {e}", file.display())))?;
            Some((energy, bf))
        }
        None => None,
    };
    let mut out = energy_json(&e, forces.then_some(&f[..]));
    if let (Some((b, bf)), Value::Object(m)) = (bias, &mut out) {
        m.insert("bias".into(), json!(b));
        if forces {
            m.insert("bias_forces".into(), json!(bf));
        }
    }
    Ok(out)
}

/// The report of a minimisation that ended at `x`: converged, steps, largest force, the
/// energy by term and the ring states.
pub fn minimize_json(
    config: &RunConfig,
    ff: &ForceField,
    rep: &MinimizeReport,
    x: &[[f64; 3]],
) -> Value {
    let m = &config.model;
    let sc = curved_minimum(m.a, m.b, m.c);
    let rings = classify_rings(&ff.hinge_sines(x), ff.lattice(), sc);
    json!({
        "converged": rep.converged,
        "steps": rep.steps,
        "max_force": rep.max_force,
        "energy": energy_json(&rep.energy, None),
        "rings": rings,
    })
}

/// `OUT.unconverged.xyz` for `OUT.xyz` (the extension kept, "unconverged" before it).
pub fn unconverged_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = out
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_else(|| "xyz".into());
    out.with_file_name(format!("{stem}.unconverged.{ext}"))
}

/// A loose tolerance to suggest after a failure: the largest force reached, rounded up to
/// one significant digit.
pub fn looser_ftol(fmax: f64) -> String {
    if !(fmax.is_finite() && fmax > 0.0) {
        return "1e-3".into();
    }
    let e = fmax.log10().floor();
    let m = (fmax / 10f64.powf(e)).ceil();
    let (m, e) = if m >= 10.0 { (1.0, e + 1.0) } else { (m, e) };
    format!("{m}e{e}")
}

/// The table of a ground-state search: the model, one line per start (the lowest marked
/// `*`) and the lowest.
pub fn ground_state_table(config: &RunConfig, gs: &GroundState) -> String {
    let m = &config.model;
    let ring_names = |rings: &[polytube_core::ground_state::RingState]| -> Vec<String> {
        rings
            .iter()
            .map(|r| format!("{r:?}").to_lowercase())
            .collect()
    };
    let mut t = format!(
        "ground-state search: P = {}, N = {}, {} split, μs = {}, μb1 = {}, μc = {}\n",
        m.p,
        m.n,
        m.diagonals.name(),
        m.mu_s,
        m.mu_b1,
        m.mu_c
    );
    t += &format!(
        "  {:<18} {:>14} {:>6} {:>9}  rings / hinge pattern\n",
        "start", "energy", "conv", "max|F|"
    );
    for (i, c) in gs.candidates.iter().enumerate() {
        t += &format!(
            "{} {:<18} {:>14.5} {:>6} {:>9.1e}  {} {}\n",
            if i == gs.best { "*" } else { " " },
            c.start,
            c.energy.total,
            c.minimize.converged,
            c.minimize.max_force,
            summarize_rings(&ring_names(&c.rings)),
            if c.pattern.len() <= 4 {
                c.pattern.join("|")
            } else {
                String::new()
            }
        );
    }
    let b = gs.best();
    t += &format!(
        "lowest: `{}`, E = {:.5}, {}\n",
        b.start,
        b.energy.total,
        summarize_rings(&ring_names(&b.rings))
    );
    t
}

fn summarize_rings(rings: &[String]) -> String {
    if rings.len() == 1 {
        return rings[0].clone();
    }
    let count = |k: &str| rings.iter().filter(|r| *r == k).count();
    format!(
        "{} cylinder, {} partial, {} full",
        count("cylinder"),
        count("partial"),
        count("full")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unconverged_frame_sits_beside_the_output() {
        assert_eq!(
            unconverged_path(Path::new("a/min.xyz")),
            PathBuf::from("a/min.unconverged.xyz")
        );
        assert_eq!(
            unconverged_path(Path::new("min")),
            PathBuf::from("min.unconverged.xyz")
        );
    }

    #[test]
    fn a_looser_tolerance_rounds_up() {
        assert_eq!(looser_ftol(7.779e-5), "8e-5");
        assert_eq!(looser_ftol(28.81), "3e1");
        assert_eq!(looser_ftol(9.5), "1e1");
        assert_eq!(looser_ftol(f64::NAN), "1e-3");
    }
}
