//! `polytube.theory`: the paper's phenomenological models, the `polytube theory …`
//! subcommands with the same arguments and the same checks, returning the object the
//! CLI prints with `--json` (as JSON text, which `python/polytube/theory.py` parses and
//! turns into dicts with numpy arrays). The checks, the numbers and the object come from
//! [`polytube_analysis::theory::report`], as the CLI's.

use crate::convert::bad;
use polytube_analysis::theory::{
    hinge::HingeSplit,
    report::{
        ArgumentError, Coefficients, HingeRequest, KinkDeflectionRequest, KinkDensityRequest,
        KinkRequest, Naming, Report, RotorRequest, Scan, ThreeCircleRequest,
    },
};
use pyo3::prelude::*;

type R<T> = PyResult<T>;

/// The request's JSON object as text, or its bad argument as a `PolytubeError`.
fn text<T: Report>(result: Result<T, ArgumentError>) -> R<String> {
    let r = result.map_err(|e| bad(e.to_string()))?;
    serde_json::to_string(&r.to_json()).map_err(|e| bad(e.to_string()))
}

const N: Naming = Naming::Keywords;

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
    let request = ThreeCircleRequest {
        mu_s,
        p: P,
        hinge: Coefficients { a: A, b: B, c: C },
        scan: scan.map(|(from, to, steps)| Scan::Range(from, to, steps)),
        log,
    };
    text(request.evaluate(N))
}

/// The confostack kink at the barrier.
#[pyfunction]
#[pyo3(signature = (cp, w, length, P=13, profile=false, points=201))]
#[allow(non_snake_case)]
pub fn _kink(cp: f64, w: f64, length: f64, P: i64, profile: bool, points: i64) -> R<String> {
    let request = KinkRequest {
        cp,
        w,
        length,
        p: P,
        profile: profile.then(|| usize::try_from(points).unwrap_or(0)),
    };
    text(request.evaluate(N))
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
    let request = KinkDensityRequest {
        p,
        barrier,
        sections,
        temperature,
    };
    text(request.evaluate(N))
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
    let request = RotorRequest {
        kappa,
        sections,
        temperature,
        barrier,
        p: P,
        gamma,
        mass,
        from_arc,
        clamp_rings,
    };
    text(request.evaluate(N))
}

/// The single short kink model: √⟨y²(s)⟩ over the kink positions.
#[pyfunction]
#[pyo3(signature = (kappa, sections, P=13, points_per_d=1))]
#[allow(non_snake_case)]
pub fn _kink_deflection(kappa: f64, sections: i64, P: i64, points_per_d: i64) -> R<String> {
    let request = KinkDeflectionRequest {
        kappa,
        sections,
        p: P,
        points_per_d,
    };
    text(request.evaluate(N))
}

/// The derived figures of the hinge double well A s⁴ + B s³ + C s², per hinge and for
/// the lattice's split.
#[pyfunction]
#[pyo3(signature = (A=3350.0, B=2960.0, C=290.0, diagonals="crossed"))]
#[allow(non_snake_case)]
pub fn _hinge(A: f64, B: f64, C: f64, diagonals: &str) -> R<String> {
    let split = match diagonals {
        "crossed" => HingeSplit::Crossed,
        "zigzag" => HingeSplit::Zigzag,
        "uniform" => HingeSplit::Uniform,
        other => {
            // A bad coefficient is reported before a bad split.
            Coefficients { a: A, b: B, c: C }
                .check_hinge(N)
                .map_err(|e| bad(e.to_string()))?;
            return Err(bad(format!(
                "diagonals = {other:?}: expected \"crossed\", \"zigzag\" or \"uniform\""
            )));
        }
    };
    let request = HingeRequest {
        hinge: Coefficients { a: A, b: B, c: C },
        split,
    };
    text(request.evaluate(N))
}
