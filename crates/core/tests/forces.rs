//! Forces are the exact negative gradient of the energy, term by term and together, and
//! the energy has the symmetries and reference values that docs/model.md gives.

mod common;

use common::{partly_folded, perturbed, relative_force_error};
use polytube_core::energy::{laws, ForceField, Term};
use polytube_core::{Diagonals, ModelParams};

const SPLITS: [Diagonals; 3] = [Diagonals::Crossed, Diagonals::Zigzag, Diagonals::Uniform];

fn params(p: usize, n: usize, d: Diagonals) -> ModelParams {
    // Every rigidity non-zero, so that each term is exercised (the default μb1 and μl
    // are 0).
    ModelParams {
        p,
        n,
        diagonals: d,
        mu_b1: 300.0,
        mu_l: 40.0,
        ..ModelParams::default()
    }
}

#[test]
fn forces_match_central_differences_for_every_term_and_split() {
    for (p, n) in [(13, 3), (5, 2)] {
        for d in SPLITS {
            let base = ForceField::new(&params(p, n, d)).unwrap();
            let configs = [
                perturbed(base.lattice(), 0.05, 11),
                partly_folded(base.lattice(), 0.25, 0.03, 12),
            ];
            for (ci, x) in configs.iter().enumerate() {
                let mut sets: Vec<Vec<Term>> = Term::ALL.iter().map(|&t| vec![t]).collect();
                sets.push(Term::ALL.to_vec());
                for set in sets {
                    let ff = base.clone().with_terms(&set);
                    let (err, fmax) = relative_force_error(&ff, x);
                    assert!(fmax > 0.0, "{d:?} P={p} N={n} {set:?}: zero force");
                    assert!(
                        err < 1e-6,
                        "{d:?} P={p} N={n} config {ci} {set:?}: relative error {err:e}"
                    );
                }
            }
        }
    }
}

#[test]
fn reference_cylinder_is_stress_free() {
    for d in SPLITS {
        let ff = ForceField::new(&params(13, 3, d)).unwrap();
        let x = ff.lattice().reference.clone();
        let (e, f) = ff.energy_forces(&x);
        for (k, v) in polytube_core::energy::EnergyTerms::KEYS
            .iter()
            .zip(e.values())
        {
            assert!(v.abs() < 1e-18, "{d:?} {k} = {v}");
        }
        let fmax = f
            .iter()
            .flat_map(|v| v.iter())
            .fold(0.0f64, |m, c| m.max(c.abs()));
        assert!(fmax < 1e-9, "{d:?}: force {fmax}");
        let [s1, s2, s3, s4] = ff.sines(&x);
        let s30 = (2.0 * std::f64::consts::PI / 13.0).sin();
        assert!(s3.iter().all(|s| (s - s30).abs() < 1e-14), "{d:?} B3");
        for s in s1.iter().chain(&s2).chain(&s4) {
            assert!(s.abs() < 1e-14, "{d:?}: {s}");
        }
    }
}

fn rotate(x: &[[f64; 3]], axis: [f64; 3], angle: f64, shift: [f64; 3]) -> Vec<[f64; 3]> {
    let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let k = [axis[0] / n, axis[1] / n, axis[2] / n];
    let (s, c) = angle.sin_cos();
    x.iter()
        .map(|v| {
            let kv = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
            let kx = [
                k[1] * v[2] - k[2] * v[1],
                k[2] * v[0] - k[0] * v[2],
                k[0] * v[1] - k[1] * v[0],
            ];
            let mut r = [0.0; 3];
            for i in 0..3 {
                r[i] = v[i] * c + kx[i] * s + k[i] * kv * (1.0 - c) + shift[i];
            }
            r
        })
        .collect()
}

#[test]
fn energy_is_invariant_under_rigid_motions_and_forces_are_balanced() {
    for d in SPLITS {
        let ff = ForceField::new(&params(13, 3, d)).unwrap();
        let x = partly_folded(ff.lattice(), 0.25, 0.03, 5);
        let (e0, f) = ff.energy_forces(&x);
        let y = rotate(&x, [0.3, -1.0, 0.7], 1.234, [3.0, -2.0, 0.5]);
        let e1 = ff.energy(&y);
        assert!(
            (e1.total - e0.total).abs() < 1e-9 * e0.total.abs(),
            "{d:?}: {} vs {}",
            e1.total,
            e0.total
        );
        let fmax = f
            .iter()
            .flat_map(|v| v.iter())
            .fold(0.0f64, |m, c| m.max(c.abs()));
        let mut sum = [0.0; 3];
        let mut torque = [0.0; 3];
        for (r, fi) in x.iter().zip(&f) {
            for c in 0..3 {
                sum[c] += fi[c];
            }
            torque[0] += r[1] * fi[2] - r[2] * fi[1];
            torque[1] += r[2] * fi[0] - r[0] * fi[2];
            torque[2] += r[0] * fi[1] - r[1] * fi[0];
        }
        for c in 0..3 {
            assert!(sum[c].abs() < 1e-9 * fmax, "{d:?}: net force {sum:?}");
            assert!(
                torque[c].abs() < 1e-8 * fmax,
                "{d:?}: net torque {torque:?}"
            );
        }
    }
}

/// Rotates point `w` about the line through `a` with direction `axis` by `angle`.
fn rotate_about(w: [f64; 3], a: [f64; 3], axis: [f64; 3], angle: f64) -> [f64; 3] {
    let rel = [w[0] - a[0], w[1] - a[1], w[2] - a[2]];
    let r = rotate(&[rel], axis, angle, a);
    r[0]
}

#[test]
fn a_single_folded_hinge_has_the_double_well_energy_of_its_sine() {
    // Fold hinge (0, 0) by moving its two wing vertices outward about the hinge axis, by
    // α/2 each; the dihedral is then α and s = −sin α (docs/model.md: a dimer whose ends move
    // outward is curved, s < 0). With the zigzag split its wings are (0,0) and (2,0); with
    // the uniform split (0,0) and (2,1). No other hinge has these as wings.
    for (d, wings) in [
        (Diagonals::Zigzag, [(0, 0), (2, 0)]),
        (Diagonals::Uniform, [(0, 0), (2, 1)]),
    ] {
        let mp = params(13, 1, d);
        let ff = ForceField::new(&mp).unwrap().with_terms(&[Term::Hinge]);
        let lat = ff.lattice();
        for alpha in [0.1f64, 0.3, 0.63, 1.0] {
            let mut x = lat.reference.clone();
            let u = x[lat.vertex(1, 0)];
            let v = x[lat.vertex(1, 1)];
            let axis = [v[0] - u[0], v[1] - u[1], v[2] - u[2]];
            // Outward is the sense that moves the lower wing away from the axis of the
            // tube; the upper wing turns the opposite way about the same hinge line.
            let (lo, hi) = (
                lat.vertex(wings[0].0, wings[0].1),
                lat.vertex(wings[1].0, wings[1].1),
            );
            let mut best = None;
            for sense in [1.0, -1.0] {
                let w = rotate_about(x[lo], u, axis, sense * alpha / 2.0);
                let rho = (w[0] * w[0] + w[1] * w[1]).sqrt();
                if best.is_none_or(|(_, r)| rho > r) {
                    best = Some((sense, rho));
                }
            }
            let sense = best.unwrap().0;
            x[lo] = rotate_about(x[lo], u, axis, sense * alpha / 2.0);
            x[hi] = rotate_about(x[hi], u, axis, -sense * alpha / 2.0);
            let s = -alpha.sin();
            let want = laws::Hinge::new(mp.a, mp.b, mp.c).energy(s);
            let got = ff.energy(&x).hinge();
            assert!(
                (got - want).abs() < 1e-10 * want.abs(),
                "{d:?} α={alpha}: {got} vs {want}"
            );
            let hs = ff.hinge_sines(&x);
            assert!((hs[0] - s).abs() < 1e-12, "{d:?} α={alpha}: s = {}", hs[0]);
            assert!(hs[1..].iter().all(|t| t.abs() < 1e-12));
        }
    }
}

#[test]
fn the_lateral_coupling_sums_every_pair_of_a_ring_once_per_mesh() {
    // μl Σ_mesh Σ_n Σ_j (s2(n, j) − s2(n, j+1 mod P))², each mesh with its own sines.
    for d in SPLITS {
        let (p, n) = (7, 3);
        let ff = ForceField::new(&params(p, n, d))
            .unwrap()
            .with_terms(&[Term::Lateral]);
        let x = partly_folded(ff.lattice(), 0.25, 0.03, 5);
        let b2 = &ff.sines(&x)[1];
        let mut want = 0.0;
        for mesh in b2.chunks(n * p) {
            for ring in mesh.chunks(p) {
                for j in 0..p {
                    let ds = ring[j] - ring[(j + 1) % p];
                    want += 40.0 * ds * ds;
                }
            }
        }
        let e = ff.energy(&x);
        assert!(want > 1e-3, "{d:?}: {want}");
        assert!(
            (e.lateral() - want).abs() < 1e-12 * want,
            "{d:?}: {} vs {want}",
            e.lateral()
        );
        assert_eq!(e.total, e.lateral());
    }
}
