//! `polytube.theory`: the paper's phenomenological models, the `polytube theory …`
//! subcommands with the same arguments and the same checks, returning the object the
//! CLI prints with `--json` (as JSON text, which `python/polytube/theory.py` parses and
//! turns into dicts with numpy arrays). Every number comes from
//! [`polytube_analysis::theory`].

use crate::convert::bad;
use polytube_analysis::theory::{
    hinge::{self, HingeSplit},
    kink::{self, KinkParams, KinkRegime},
    kink_deflection, kink_density,
    rotor::{self, RotorParams},
    three_circle::{self, MuGrid, ThreeCircleParams},
};
use pyo3::prelude::*;
use serde_json::{json, Value};

/// The most beads `rotor(from_arc=True)` places (48 MB of positions), as the CLI.
const MAX_BEADS: u64 = 2_000_000;
/// The most points of `kink_deflection`'s profile.
const MAX_DEFLECTION_POINTS: u64 = 10_000_000;
/// The most (kink, point) evaluations of `kink_deflection`.
const MAX_DEFLECTION_WORK: u64 = 50_000_000;

type R<T> = PyResult<T>;

fn err(e: impl std::fmt::Display) -> PyErr {
    bad(e.to_string())
}

fn text(v: &Value) -> R<String> {
    serde_json::to_string(v).map_err(err)
}

fn finite(name: &str, v: f64) -> R<()> {
    if !v.is_finite() {
        return Err(bad(format!("{name} must be a finite number, got {v}")));
    }
    Ok(())
}

fn positive(name: &str, v: f64) -> R<()> {
    if !(v.is_finite() && v > 0.0) {
        return Err(bad(format!("{name} must be positive, got {v}")));
    }
    Ok(())
}

fn nonnegative(name: &str, v: f64) -> R<()> {
    if !(v.is_finite() && v >= 0.0) {
        return Err(bad(format!("{name} must be non-negative, got {v}")));
    }
    Ok(())
}

fn sections(name: &str, n: i64) -> R<u32> {
    if n < 1 {
        return Err(bad(format!("{name} must be at least 1, got {n}")));
    }
    u32::try_from(n).map_err(|_| bad(format!("{name} is too large: {n}")))
}

fn protofilaments(p: i64, min: u32) -> R<u32> {
    match u32::try_from(p) {
        Ok(p) if p >= min => Ok(p),
        _ => Err(bad(format!("P must be at least {min}, got {p}"))),
    }
}

/// The three-circle model of one section: the minimum at `mu_s` and/or a scan of μs
/// over `scan = (from, to, steps)` (`log`: evenly in ln μs).
#[pyfunction]
#[pyo3(signature = (mu_s=None, P=13, A=3350.0, B=2960.0, C=290.0, scan=None, log=false))]
#[allow(non_snake_case)]
pub fn _three_circle(
    mu_s: Option<f64>,
    P: i64,
    A: f64,
    B: f64,
    C: f64,
    scan: Option<(f64, f64, i64)>,
    log: bool,
) -> R<String> {
    let p = protofilaments(P, 1)?;
    positive("A", A)?;
    finite("B", B)?;
    finite("C", C)?;
    if let Some(mu) = mu_s {
        nonnegative("mu_s", mu)?;
    }
    let grid = match scan {
        None => None,
        Some((from, to, steps)) => {
            let usage = || {
                bad(format!(
                    "scan expects (from, to, steps) with 0 ≤ from < to and steps ≥ 2, got ({from}, {to}, {steps})"
                ))
            };
            let steps = usize::try_from(steps).map_err(|_| usage())?;
            if !(from.is_finite() && to.is_finite() && from >= 0.0 && to > from && steps >= 2) {
                return Err(usage());
            }
            if log && from <= 0.0 {
                return Err(bad(format!(
                    "scan with log=True needs from > 0, got {from}"
                )));
            }
            Some(MuGrid {
                from,
                to,
                steps,
                log,
            })
        }
    };
    if mu_s.is_none() && grid.is_none() {
        return Err(bad("three_circle needs mu_s or scan=(from, to, steps)"));
    }
    let base = ThreeCircleParams {
        mu_s: mu_s.unwrap_or(0.0),
        p,
        a: A,
        b: B,
        c: C,
    };
    let minimum = mu_s
        .map(|_| three_circle::minimise(&base))
        .transpose()
        .map_err(err)?;
    let scan = grid
        .map(|g| three_circle::scan(&base, &g))
        .transpose()
        .map_err(err)?;
    let mut v = json!({ "P": p, "A": A, "B": B, "C": C });
    if let Some(m) = &minimum {
        v["mu_s"] = json!(base.mu_s);
        v["delta_r"] = json!(m.delta_r);
        v["delta_x"] = json!(m.delta_x);
        v["energy"] = json!(m.energy);
        v["state"] = json!(m.state.as_str());
    }
    if let Some(s) = &scan {
        v["scan"] = serde_json::to_value(s).map_err(err)?;
    }
    text(&v)
}

/// The confostack kink at the barrier.
#[pyfunction]
#[pyo3(signature = (cp, w, length, P=13, profile=false, points=201))]
#[allow(non_snake_case)]
pub fn _kink(cp: f64, w: f64, length: f64, P: i64, profile: bool, points: i64) -> R<String> {
    positive("cp", cp)?;
    positive("w", w)?;
    positive("length", length)?;
    let p = protofilaments(P, 1)?;
    let points = usize::try_from(points).unwrap_or(0);
    if profile && points < 2 {
        return Err(bad(format!("points must be at least 2, got {points}")));
    }
    let sol = kink::solve_kink(&KinkParams { cp, w, length, p }).map_err(err)?;
    let regime = match sol.regime {
        KinkRegime::Uniform => "uniform",
        KinkRegime::Kink => "kink",
    };
    let mut v = json!({
        "cp": cp, "w": w, "length": length, "P": p,
        "ell": sol.ell, "cp_tilde": sol.cp_tilde, "critical_length": sol.critical_length,
        "regime": regime, "m": sol.m, "m_complement": sol.m_complement,
        "barrier": sol.barrier, "barrier_closed_form": sol.barrier_closed_form,
        "barrier_uniform": sol.barrier_uniform, "barrier_plateau": sol.barrier_plateau,
    });
    if profile {
        let pr = sol.profile(points);
        v["profile"] = json!({ "s": pr.s, "phi": pr.phi });
    }
    text(&v)
}

/// The kink density: from the probability `p` of a kink on the tube, or from a `barrier`.
#[pyfunction]
#[pyo3(signature = (sections, temperature, p=None, barrier=None))]
pub fn _kink_density(
    sections: i64,
    temperature: f64,
    p: Option<f64>,
    barrier: Option<f64>,
) -> R<String> {
    let n = self::sections("sections", sections)?;
    positive("temperature", temperature)?;
    let d = match (p, barrier) {
        (Some(p), None) => {
            if !(p > 0.0 && p < 1.0) {
                return Err(bad(format!("p must be strictly between 0 and 1, got {p}")));
            }
            kink_density::from_probability(p, n, temperature).map_err(err)?
        }
        (None, Some(de)) => {
            finite("barrier", de)?;
            kink_density::from_barrier(de, n, temperature).map_err(err)?
        }
        _ => return Err(bad("kink_density needs exactly one of p or barrier")),
    };
    text(&serde_json::to_value(d).map_err(err)?)
}

/// Rigid-rotor diffusion, and with `from_arc` the bead arc's exact friction.
#[pyfunction]
#[pyo3(signature = (kappa, sections, temperature, barrier=0.0, P=13, gamma=1.0, mass=1.0, from_arc=false, clamp_rings=0))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn _rotor(
    kappa: f64,
    sections: i64,
    temperature: f64,
    barrier: f64,
    P: i64,
    gamma: f64,
    mass: f64,
    from_arc: bool,
    clamp_rings: i64,
) -> R<String> {
    positive("kappa", kappa)?;
    let n = self::sections("sections", sections)?;
    positive("temperature", temperature)?;
    nonnegative("barrier", barrier)?;
    let p = protofilaments(P, if from_arc { 3 } else { 1 })?;
    if from_arc {
        let beads = (2 * u64::from(n) + 1) * u64::from(p);
        if beads > MAX_BEADS {
            return Err(bad(format!(
                "sections = {n} with P = {p} and from_arc: (2N+1)·P = {beads} beads; at most {MAX_BEADS}"
            )));
        }
    }
    positive("gamma", gamma)?;
    positive("mass", mass)?;
    let clamp = u32::try_from(clamp_rings)
        .ok()
        .filter(|&c| c <= 2 * n)
        .ok_or_else(|| {
            bad(format!(
                "clamp_rings must be from 0 to fewer than the 2N + 1 = {} rings, got {clamp_rings}",
                2 * n + 1
            ))
        })?;
    let params = RotorParams {
        kappa,
        sections: n,
        temperature,
        barrier,
        p,
        gamma,
        mass,
    };
    let r = rotor::rotor_diffusion(&params).map_err(err)?;
    let mut v = serde_json::to_value(r).map_err(err)?;
    if from_arc {
        let f = rotor::arc_friction(&params, clamp).map_err(err)?;
        v["arc"] = serde_json::to_value(f).map_err(err)?;
    }
    text(&v)
}

/// The single short kink model: √⟨y²(s)⟩ over the kink positions.
#[pyfunction]
#[pyo3(signature = (kappa, sections, P=13, points_per_d=1))]
#[allow(non_snake_case)]
pub fn _kink_deflection(kappa: f64, sections: i64, P: i64, points_per_d: i64) -> R<String> {
    nonnegative("kappa", kappa)?;
    let n = self::sections("sections", sections)?;
    let p = protofilaments(P, 1)?;
    let ppd = u32::try_from(points_per_d)
        .ok()
        .filter(|&k| k >= 1)
        .ok_or_else(|| {
            bad(format!(
                "points_per_d must be at least 1, got {points_per_d}"
            ))
        })?;
    let points = 2 * u64::from(n) * u64::from(ppd) + 1;
    let work = u64::from(n) * points;
    if points > MAX_DEFLECTION_POINTS || work > MAX_DEFLECTION_WORK {
        return Err(bad(format!(
            "sections = {n} with points_per_d = {ppd}: {points} points × {n} kinks = {work} evaluations; at most {MAX_DEFLECTION_POINTS} points and {MAX_DEFLECTION_WORK} evaluations"
        )));
    }
    let d = kink_deflection::kink_deflection(kappa, n, p, ppd).map_err(err)?;
    text(&json!({
        "kappa": d.kappa, "sections": d.sections, "P": d.p,
        "kink_positions": d.kink_positions,
        "s": d.s, "rms_y": d.rms_y, "max": d.max, "s_at_max": d.s_at_max,
    }))
}

/// The derived figures of the hinge double well A s⁴ + B s³ + C s², per hinge and for
/// the lattice's split.
#[pyfunction]
#[pyo3(signature = (A=3350.0, B=2960.0, C=290.0, diagonals="crossed"))]
#[allow(non_snake_case)]
pub fn _hinge(A: f64, B: f64, C: f64, diagonals: &str) -> R<String> {
    positive("A", A)?;
    finite("B", B)?;
    positive("C", C)?;
    let split = match diagonals {
        "crossed" => HingeSplit::Crossed,
        "zigzag" => HingeSplit::Zigzag,
        "uniform" => HingeSplit::Uniform,
        other => {
            return Err(bad(format!(
                "diagonals = {other:?}: expected \"crossed\", \"zigzag\" or \"uniform\""
            )))
        }
    };
    let one = hinge::hinge_figures(A, B, C, 1)
        .map_err(|e| bad(format!("A = {A}, B = {B}, C = {C}: {e}")))?;
    let lattice = hinge::hinge_figures_for(A, B, C, split).map_err(err)?;
    text(&json!({
        "diagonals": split,
        "per_hinge": one,
        "lattice": lattice,
    }))
}
