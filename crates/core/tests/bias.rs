//! The umbrella bias on the end's azimuth φ: its forces are the exact negative gradient of
//! ½ k (wrap(φ − φ₀))² (central differences), it pulls φ towards φ₀, it is an error on the
//! axis, a run with `k = 0` is the unbiased run bit for bit (forces and all), and an
//! ensemble whose lanes carry different restraints reproduces each biased `Simulation`
//! bit for bit.

mod common;

use common::{partly_folded, perturbed, worst_force_error};
use polytube_core::bias::{BiasError, BiasParams, Umbrella};
use polytube_core::dynamics::DynamicsError;
use polytube_core::{
    Diagonals, DynamicsParams, Ensemble, ForceField, InitialShape, IntegratorKind, ModelParams,
    Simulation,
};

fn model(n: usize) -> ModelParams {
    ModelParams {
        n,
        ..ModelParams::default()
    }
}

/// A configuration whose end point is well off the axis: the reference, bent so that the
/// end point sits at azimuth `phi` and ρ ≈ 0.3 k²/(2N)² d, plus noise.
fn bent(ff: &ForceField, phi: f64, seed: u64) -> Vec<[f64; 3]> {
    let lat = ff.lattice();
    let mut x = perturbed(lat, 0.02, seed);
    let kmax = (2 * lat.n) as f64;
    for (i, v) in x.iter_mut().enumerate() {
        let k = (i / lat.p) as f64;
        let d = 0.6 * (k / kmax).powi(2);
        v[0] += d * phi.cos();
        v[1] += d * phi.sin();
    }
    x
}

/// max |F_numeric − F_analytic| over every coordinate, by Richardson-extrapolated central
/// differences of the bias energy (error O(h⁴)), and max |F|.
fn bias_force_error(u: &Umbrella, x: &[[f64; 3]]) -> (f64, f64) {
    let mut f = vec![[0.0; 3]; x.len()];
    u.apply(x, &mut f).unwrap();
    let fmax = f.iter().flatten().fold(0.0f64, |m, c| m.max(c.abs()));
    let worst = worst_force_error(x, &f, |y| u.energy(y).unwrap());
    (worst, fmax)
}

#[test]
fn bias_forces_match_central_differences() {
    for (p, n, d) in [(13, 3, Diagonals::Crossed), (5, 2, Diagonals::Zigzag)] {
        let ff = ForceField::new(&ModelParams {
            p,
            n,
            diagonals: d,
            ..ModelParams::default()
        })
        .unwrap();
        for (phi, phi0, k) in [
            (0.4, 0.1, 50.0),
            (-2.9, 3.0, 200.0),
            (1.0, 1.0 + 2.0 * std::f64::consts::TAU, 7.0),
        ] {
            let x = bent(&ff, phi, 5);
            let u = Umbrella::new(&BiasParams::umbrella(k, phi0), ff.lattice())
                .unwrap()
                .unwrap();
            let (err, fmax) = bias_force_error(&u, &x);
            assert!(fmax > 1e-3, "a force to test ({fmax})");
            assert!(
                err < 1e-7 * fmax.max(1.0),
                "P={p} φ={phi} φ0={phi0}: {err} of {fmax}"
            );
            // Only the P end vertices feel it, and the force has no axial part.
            let mut f = vec![[0.0; 3]; x.len()];
            let e = u.apply(&x, &mut f).unwrap();
            assert!(e > 0.0);
            for (i, v) in f.iter().enumerate() {
                assert_eq!(v[2], 0.0);
                if !u.vertices().contains(&i) {
                    assert_eq!(*v, [0.0; 3]);
                }
            }
        }
        // Folded shapes too (a ring of curved hinges moves the end point).
        let x = partly_folded(ff.lattice(), 0.3, 0.03, 9);
        let u = Umbrella::new(&BiasParams::umbrella(30.0, 2.0), ff.lattice())
            .unwrap()
            .unwrap();
        if u.eval(&x).map(|b| b.rho > 1e-3).unwrap_or(false) {
            let (err, fmax) = bias_force_error(&u, &x);
            assert!(err < 1e-6 * fmax.max(1.0), "{err} of {fmax}");
        }
    }
}

#[test]
fn the_bias_energy_is_harmonic_in_the_wrapped_angle() {
    let ff = ForceField::new(&model(3)).unwrap();
    let x = bent(&ff, 0.5, 1);
    let u = Umbrella::new(&BiasParams::umbrella(10.0, 0.0), ff.lattice())
        .unwrap()
        .unwrap();
    let b = u.eval(&x).unwrap();
    assert!((b.energy - 5.0 * b.phi * b.phi).abs() < 1e-12);
    // φ₀ and φ₀ + 2π are the same restraint; φ₀ opposite gives ½ k (π − |φ|)².
    let v = u.with_phi0(2.0 * std::f64::consts::TAU).eval(&x).unwrap();
    assert!((v.energy - b.energy).abs() < 1e-9);
    let o = u
        .with_phi0(b.phi + std::f64::consts::PI + 0.1)
        .eval(&x)
        .unwrap();
    assert!((o.energy - 5.0 * (std::f64::consts::PI - 0.1).powi(2)).abs() < 1e-9);
}

fn dynamics(integrator: IntegratorKind, t: f64, seed: u64) -> DynamicsParams {
    DynamicsParams {
        t,
        integrator,
        clamp_rings: 2,
        seed,
        initial: InitialShape::Arc,
        ..DynamicsParams::default()
    }
}

#[test]
fn a_zero_stiffness_bias_is_the_unbiased_run_and_a_stiff_one_holds_phi() {
    let m = model(4);
    let d = dynamics(IntegratorKind::Bbk, 3.0, 4);
    let plain = Simulation::new(&m, &d, 0, None).unwrap();
    let lat = plain.force_field().lattice().clone();
    let u = Umbrella::new(&BiasParams::umbrella(0.0, 1.0), &lat).unwrap();
    // The start shape is on the axis: bend it as a biased run does, for both runs.
    let mut x = plain.positions().to_vec();
    polytube_core::bias::bend_towards(&mut x, &lat, d.clamp_rings, 1.0);
    let mut plain = Simulation::new(&m, &d, 0, Some(x.clone())).unwrap();
    let mut zero = Simulation::new(&m, &d, 0, Some(x))
        .unwrap()
        .with_bias(u)
        .unwrap();
    plain.run(300).unwrap();
    zero.run(300).unwrap();
    assert_eq!(plain.positions(), zero.positions());
    assert_eq!(plain.forces(), zero.forces());
    assert_eq!(plain.energy(), zero.energy());
    assert_eq!(zero.bias_energy(), Some(0.0));
    assert_eq!(plain.bias_energy(), None);

    // A stiff restraint pulls the end from 0.6 rad away to φ₀ and holds it there.
    let phi = |s: &Simulation| {
        let e = polytube_core::bias::end_point(s.positions(), 2 * lat.n * lat.p, lat.p);
        e[1].atan2(e[0])
    };
    let target = 1.0;
    let mut x = Simulation::new(&m, &d, 1, None)
        .unwrap()
        .positions()
        .to_vec();
    polytube_core::bias::bend_towards(&mut x, &lat, d.clamp_rings, target + 0.6);
    let stiff = Umbrella::new(&BiasParams::umbrella(300.0, target), &lat).unwrap();
    let mut held = Simulation::new(&m, &d, 1, Some(x))
        .unwrap()
        .with_bias(stiff)
        .unwrap();
    assert!((phi(&held) - target - 0.6).abs() < 1e-9);
    held.run(2000).unwrap();
    let mut mean = 0.0;
    for _ in 0..200 {
        held.run(10).unwrap();
        mean += polytube_core::bias::wrap_pi(phi(&held) - target) / 200.0;
    }
    // σ of φ in the restraint is √(T/k) = 0.1 rad.
    assert!(mean.abs() < 0.15, "⟨φ − φ₀⟩ = {mean}");
}

#[test]
fn on_the_axis_the_bias_is_an_error() {
    let m = model(3);
    let d = DynamicsParams {
        initial: InitialShape::Cylinder,
        ..dynamics(IntegratorKind::Bbk, 0.0, 1)
    };
    let lat = polytube_core::Lattice::new(13, 3, Diagonals::Crossed);
    let u = Umbrella::new(&BiasParams::umbrella(5.0, 0.0), &lat).unwrap();
    let e = Simulation::new(&m, &d, 0, None)
        .unwrap()
        .with_bias(u)
        .unwrap_err();
    assert!(
        matches!(
            e,
            DynamicsError::Bias {
                source: BiasError::OnAxis { .. },
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("undefined"), "{e}");
}

#[test]
fn lanes_with_different_restraints_reproduce_their_simulations() {
    let m = model(3);
    let lat = polytube_core::Lattice::new(13, 3, Diagonals::Crossed);
    for integ in [IntegratorKind::Bbk, IntegratorKind::Baoab] {
        // Ten runs (a full group and a partial one): windows at several φ₀, one unbiased.
        let runs: Vec<(DynamicsParams, u64, Option<Umbrella>)> = (0..10)
            .map(|r| {
                let b = (r != 3).then(|| {
                    Umbrella::new(
                        &BiasParams::umbrella(100.0 + r as f64, 0.2 * r as f64),
                        &lat,
                    )
                    .unwrap()
                    .unwrap()
                });
                (dynamics(integ, 3.0, 11 + r), r, b)
            })
            .collect();
        let mut ens = Ensemble::from_biased_runs(&m, &runs).unwrap();
        let mut sims: Vec<Simulation> = runs
            .iter()
            .map(|(d, r, b)| Simulation::new_biased(&m, d, *r, *b).unwrap())
            .collect();
        ens.run(200).unwrap();
        for (r, s) in sims.iter_mut().enumerate() {
            s.run(200).unwrap();
            assert_eq!(ens.positions(r), s.positions(), "replica {r}");
            assert_eq!(ens.forces(r), s.forces(), "replica {r}");
            assert_eq!(&ens.energy(r), s.energy(), "replica {r}");
            assert_eq!(ens.bias_energy(r), s.bias_energy(), "replica {r}");
            assert_eq!(ens.checkpoint(r), s.checkpoint(), "replica {r}");
        }
        assert_eq!(ens.bias_energy(3), None);
        assert!(ens.bias_energy(4).unwrap() > 0.0);
    }
}
