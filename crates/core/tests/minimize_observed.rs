//! The observer of `minimize_observed` sees the iterations as they go, and observing
//! changes nothing: the same positions and report as `minimize`; `minimize_restrained`
//! adds a restraint's forces and nothing else; a hinge restraint's forces are its exact
//! gradient.

mod common;

use polytube_core::minimize::{
    minimize, minimize_observed, minimize_restrained, HingeRestraint, MinimizeOptions,
    OBSERVE_EVERY,
};
use polytube_core::{Diagonals, ForceField, ModelParams};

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

/// A restraint's forces enter the minimisation: a zero restraint changes nothing, and a
/// spring pulling one free vertex holds it off the restraint-free minimum, where the
/// lattice's force on it balances the spring's.
#[test]
fn a_restraint_adds_its_forces_and_nothing_else() {
    let model = ModelParams {
        n: 2,
        ..ModelParams::default()
    };
    let ff = ForceField::new(&model).unwrap();
    let fixed = 2 * model.p;
    let opts = MinimizeOptions {
        ftol: 1e-9,
        ..MinimizeOptions::default()
    };
    let start = ff.lattice().reference.clone();
    let mut a = start.clone();
    let ra = minimize(&ff, &mut a, fixed, &opts);
    let mut b = start.clone();
    let rb = minimize_restrained(&ff, &mut b, fixed, &opts, &mut |_, _| {});
    assert_eq!((ra, a), (rb, b));

    let (i, k, pull) = (start.len() - 1, 50.0, [0.2, 0.0, 0.0]);
    let target = [start[i][0] + pull[0], start[i][1], start[i][2]];
    let mut c = start;
    let rc = minimize_restrained(&ff, &mut c, fixed, &opts, &mut |x, f| {
        f[i][0] -= k * (x[i][0] - target[0]);
    });
    assert!(rc.converged);
    let moved = c[i][0] - ff.lattice().reference[i][0];
    assert!(moved > 1e-3 && moved < pull[0], "moved {moved}");
    let (_, f) = ff.energy_forces(&c);
    let spring = -k * (c[i][0] - target[0]);
    assert!((f[i][0] + spring).abs() < 1e-8, "{} {}", f[i][0], spring);
}

/// The hinge restraint: its sine is the force field's, its forces are −∇ of its energy
/// (central differences) on a perturbed 13_3 tube in every split, at hinges beside the
/// seam, in the middle and at the ends; out-of-range input is an error naming the key.
#[test]
fn a_hinge_restraint_is_its_own_exact_gradient() {
    for diagonals in [Diagonals::Crossed, Diagonals::Zigzag, Diagonals::Uniform] {
        let model = ModelParams {
            n: 3,
            start: 3,
            diagonals,
            ..ModelParams::default()
        };
        let ff = ForceField::new(&model).unwrap();
        let lat = ff.lattice();
        let x = common::perturbed(lat, 0.03, 11);
        let sines = ff.hinge_sines(&x);
        for h in [0, 12, 13, 25, lat.hinge_count() - 1] {
            let r = HingeRestraint::new(lat, h, 400.0, 0.3).unwrap();
            let mut f = vec![[0.0; 3]; x.len()];
            let (e, s) = r.apply(&ff, &x, &mut f);
            assert!(
                (s - sines[h]).abs() < 1e-14,
                "{diagonals:?} {h}: {s} {}",
                sines[h]
            );
            assert!((e - 200.0 * (s - 0.3).powi(2)).abs() < 1e-12);
            let fmax = f.iter().flatten().fold(0.0f64, |m, c| m.max(c.abs()));
            assert!(fmax > 1.0, "{diagonals:?} {h}: no force");
            let worst = common::worst_force_error(&x, &f, |y| {
                r.apply(&ff, y, &mut vec![[0.0; 3]; y.len()]).0
            });
            assert!(worst < 1e-7 * fmax, "{diagonals:?} {h}: {worst} of {fmax}");
        }
    }
    let lat = ForceField::new(&ModelParams::default()).unwrap();
    let lat = lat.lattice();
    for (h, k, t, key) in [
        (lat.hinge_count(), 1.0, 0.0, "`hinge`"),
        (0, -1.0, 0.0, "`k`"),
        (0, f64::NAN, 0.0, "`k`"),
        (0, 1.0, 1.5, "`target`"),
    ] {
        let e = HingeRestraint::new(lat, h, k, t).unwrap_err().to_string();
        assert!(e.starts_with(key), "{e}");
    }
}
