//! The observer of `minimize_observed` sees the iterations as they go, and observing
//! changes nothing: the same positions and report as `minimize`.

use polytube_core::minimize::{minimize, minimize_observed, MinimizeOptions, OBSERVE_EVERY};
use polytube_core::{ForceField, ModelParams};

#[test]
fn observing_a_minimisation_changes_nothing() {
    let model = ModelParams {
        n: 3,
        ..ModelParams::default()
    };
    let ff = ForceField::new(&model).unwrap();
    let mut start = ff.lattice().reference.clone();
    // Bend every free vertex a little so that there is something to minimise.
    for (i, v) in start.iter_mut().enumerate().skip(2 * model.p) {
        v[0] += 0.01 * (i as f64).sin();
        v[1] += 0.01 * (i as f64).cos();
    }
    let opts = MinimizeOptions {
        ftol: 1e-12,
        max_steps: 3 * OBSERVE_EVERY + 5,
        ..MinimizeOptions::default()
    };
    let mut a = start.clone();
    let ra = minimize(&ff, &mut a, 2 * model.p, &opts);
    let mut b = start;
    let mut seen = Vec::new();
    let rb = minimize_observed(&ff, &mut b, 2 * model.p, &opts, &mut |k, f| {
        seen.push((k, f))
    });
    assert_eq!(ra, rb);
    assert_eq!(a, b);
    let steps: Vec<usize> = seen.iter().map(|s| s.0).collect();
    let expected: Vec<usize> = (1..=rb.steps / OBSERVE_EVERY)
        .map(|k| k * OBSERVE_EVERY)
        .collect();
    assert_eq!(steps, expected);
    assert!(!steps.is_empty());
    assert!(seen.iter().all(|s| s.1.is_finite() && s.1 > 0.0));
}
