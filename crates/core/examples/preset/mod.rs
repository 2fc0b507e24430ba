//! The configuration every benchmark and profiling example measures (issue 4's default
//! preset): P = 13, N sections, two rings clamped, T = 3, bbk; shared by the examples
//! (`mod preset;`) and the criterion benchmarks (`#[path]`).
#![allow(dead_code)] // each includer uses part of it

use polytube_core::{Diagonals, DynamicsParams, ModelParams, Simulation};

/// The preset's model and dynamics for `n` sections and the split `diagonals`.
pub fn preset(n: usize, diagonals: Diagonals) -> (ModelParams, DynamicsParams) {
    let model = ModelParams {
        n,
        diagonals,
        ..ModelParams::default()
    };
    let dynamics = DynamicsParams {
        clamp_rings: 2,
        ..DynamicsParams::default()
    };
    (model, dynamics)
}

/// The split named by a command-line argument: `crossed`, else zigzag.
pub fn split_arg(arg: Option<&str>) -> Diagonals {
    match arg {
        Some("crossed") => Diagonals::Crossed,
        _ => Diagonals::Zigzag,
    }
}

/// A thermalised configuration of the preset (2 000 steps from the reference cylinder).
pub fn thermal(model: &ModelParams, dynamics: &DynamicsParams) -> Vec<[f64; 3]> {
    let mut sim = Simulation::new(model, dynamics, 0, None).unwrap();
    sim.run(2000).unwrap();
    sim.positions().to_vec()
}
