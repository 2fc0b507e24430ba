//! An ensemble's replica r is the `Simulation` of replica r, bit for bit: positions,
//! velocities, forces, energies, hinge sines and checkpoints, for every integrator and
//! split, whatever the grouping into lanes (a full group and a partial one) and on every
//! instruction set this CPU runs.

use polytube_core::ensemble::lanes_for;
use polytube_core::{
    Diagonals, DynamicsParams, Ensemble, IntegratorKind, ModelParams, Precision, Simd, Simulation,
};

fn model(d: Diagonals) -> ModelParams {
    ModelParams {
        n: 3,
        diagonals: d,
        ..ModelParams::default()
    }
}

fn dynamics(integrator: IntegratorKind) -> DynamicsParams {
    DynamicsParams {
        t: 3.0,
        integrator,
        clamp_rings: 2,
        seed: 17,
        ..DynamicsParams::default()
    }
}

fn assert_same(e: &Ensemble, r: usize, s: &Simulation, what: &str) {
    assert_eq!(e.positions(r), s.positions(), "{what}: positions");
    assert_eq!(e.velocities(r), s.velocities(), "{what}: velocities");
    assert_eq!(e.forces(r), s.forces(), "{what}: forces");
    assert_eq!(&e.energy(r), s.energy(), "{what}: energy");
    assert_eq!(
        e.hinge_sines_per_mesh(r),
        s.hinge_sines_per_mesh(),
        "{what}: sines"
    );
    assert_eq!(e.hinge_sines(r), s.hinge_sines(), "{what}: mean sines");
    assert_eq!(
        e.kinetic_temperature(r),
        s.kinetic_temperature(),
        "{what}: T"
    );
    assert_eq!(e.checkpoint(r), s.checkpoint(), "{what}: checkpoint");
    assert_eq!(e.steps_done(), s.steps_done());
}

#[test]
fn every_lane_reproduces_its_simulation_bit_for_bit() {
    let levels: Vec<Simd> = Simd::ALL.into_iter().filter(|s| s.available()).collect();
    assert_eq!(levels.last(), Some(&Simd::detect()));
    let integrators = [
        IntegratorKind::Bbk,
        IntegratorKind::Baoab,
        IntegratorKind::Gjf,
    ];
    for precision in [Precision::F64, Precision::Mixed] {
        // One full group (8 lanes in double, 16 in mixed) and a group of 3 (with padded
        // lanes).
        let width = lanes_for(precision);
        let replicas: Vec<u64> = (0..width as u64 + 3).map(|r| 3 * r + 1).collect();
        for d in [Diagonals::Zigzag, Diagonals::Crossed] {
            for integ in integrators {
                lanes_match(&model(d), &replicas, precision, integ, &levels);
            }
        }
    }
}

#[test]
fn the_lateral_coupling_in_lanes_is_the_simulation_bit_for_bit() {
    let levels: Vec<Simd> = Simd::ALL.into_iter().filter(|s| s.available()).collect();
    for precision in [Precision::F64, Precision::Mixed] {
        let replicas: Vec<u64> = (0..lanes_for(precision) as u64 + 3).collect();
        for d in [Diagonals::Zigzag, Diagonals::Crossed] {
            let m = ModelParams {
                mu_l: 200.0,
                ..model(d)
            };
            lanes_match(&m, &replicas, precision, IntegratorKind::Bbk, &levels);
        }
    }
}

#[test]
fn the_13_3_lattice_in_lanes_is_the_simulation_bit_for_bit() {
    let levels: Vec<Simd> = Simd::ALL.into_iter().filter(|s| s.available()).collect();
    for precision in [Precision::F64, Precision::Mixed] {
        let replicas: Vec<u64> = (0..lanes_for(precision) as u64 + 3).collect();
        for d in [Diagonals::Zigzag, Diagonals::Crossed] {
            let m = ModelParams {
                start: 3,
                mu_l: 200.0,
                ..model(d)
            };
            for integ in [
                IntegratorKind::Bbk,
                IntegratorKind::Baoab,
                IntegratorKind::Gjf,
            ] {
                lanes_match(&m, &replicas, precision, integ, &levels);
            }
        }
    }
}

fn lanes_match(
    m: &ModelParams,
    replicas: &[u64],
    precision: Precision,
    integ: IntegratorKind,
    levels: &[Simd],
) {
    let d = m.diagonals;
    for &simd in levels {
        let m = m.clone();
        let dy = DynamicsParams {
            precision,
            ..dynamics(integ)
        };
        let mut e = Ensemble::new(&m, &dy, replicas, None).unwrap();
        assert_eq!(e.simd(), Simd::detect());
        e.set_simd(simd).unwrap();
        assert_eq!(e.len(), replicas.len());
        assert_eq!(e.lanes(), lanes_for(precision));
        let mut sims: Vec<Simulation> = replicas
            .iter()
            .map(|&r| Simulation::new(&m, &dy, r, None).unwrap())
            .collect();
        for (r, s) in sims.iter().enumerate() {
            assert_same(
                &e,
                r,
                s,
                &format!("{precision:?} {d:?} {integ:?} {simd:?} start, replica {r}"),
            );
        }
        e.run(400).unwrap();
        for s in &mut sims {
            s.run(400).unwrap();
        }
        for (r, s) in sims.iter().enumerate() {
            let what = format!("{precision:?} {d:?} {integ:?} {simd:?} replica {r}");
            assert_same(&e, r, s, &what);
        }
        // The replicas really differ (their own noise), and moved.
        assert_ne!(e.positions(0), e.positions(1));
        assert_ne!(e.positions(0), m_reference(&e));
    }
}

fn m_reference(e: &Ensemble) -> Vec<[f64; 3]> {
    e.force_field().lattice().reference.clone()
}

/// Runs at different temperatures (T = 0 among them, whose stream must not move) and
/// seeds share lanes, each still its own `Simulation` bit for bit.
#[test]
fn runs_at_different_temperatures_share_lanes() {
    let m = model(Diagonals::Zigzag);
    for integ in [
        IntegratorKind::Bbk,
        IntegratorKind::Baoab,
        IntegratorKind::Gjf,
    ] {
        let at = |t: f64, seed: u64| DynamicsParams {
            t,
            seed,
            ..dynamics(integ)
        };
        let runs = vec![
            (at(3.0, 17), 0),
            (at(6.0, 17), 0),
            (at(0.0, 17), 1),
            (at(10.0, 5), 2),
            (at(3.0, 5), 2),
        ];
        let mut e = Ensemble::from_runs(&m, &runs, None).unwrap();
        let mut sims: Vec<Simulation> = runs
            .iter()
            .map(|(d, r)| Simulation::new(&m, d, *r, None).unwrap())
            .collect();
        e.run(300).unwrap();
        for s in &mut sims {
            s.run(300).unwrap();
        }
        for (r, s) in sims.iter().enumerate() {
            assert_same(&e, r, s, &format!("{integ:?} run {r}"));
            assert_eq!(e.dynamics_of(r), s.dynamics());
        }
        assert_ne!(e.positions(0), e.positions(1), "T = 3 and 6 differ");
        assert_ne!(e.positions(3), e.positions(4), "T = 10 and 3 differ");
    }
    // Other dynamics than T, seed and steps cannot share lanes.
    let d = dynamics(IntegratorKind::Bbk);
    let other = DynamicsParams {
        gamma: 2.0,
        ..d.clone()
    };
    let err = Ensemble::from_runs(&m, &[(d.clone(), 0), (other, 1)], None).unwrap_err();
    assert!(err.to_string().contains("dynamics"), "{err}");
    let longer = DynamicsParams {
        steps: d.steps + 1,
        ..d.clone()
    };
    assert!(Ensemble::from_runs(&m, &[(d, 0), (longer, 1)], None).is_ok());
}

#[test]
fn checkpoints_continue_in_either_form() {
    let (m, dy) = (model(Diagonals::Zigzag), dynamics(IntegratorKind::Bbk));
    let replicas = [4u64, 9, 2];
    let mut whole = Ensemble::new(&m, &dy, &replicas, None).unwrap();
    whole.run(500).unwrap();
    let mut part = Ensemble::new(&m, &dy, &replicas, None).unwrap();
    part.run(200).unwrap();
    // Regrouped: the last two replicas first, as a new ensemble; the first as a Simulation.
    let cps = vec![part.checkpoint(2), part.checkpoint(1)];
    let mut regrouped = Ensemble::from_checkpoints(cps).unwrap();
    let mut single = Simulation::from_checkpoint(part.checkpoint(0)).unwrap();
    regrouped.run(300).unwrap();
    single.run(300).unwrap();
    assert_eq!(regrouped.replicas(), &[2, 9]);
    assert_eq!(regrouped.positions(0), whole.positions(2));
    assert_eq!(regrouped.velocities(1), whole.velocities(1));
    assert_eq!(single.positions(), &whole.positions(0)[..]);
    assert_eq!(regrouped.checkpoint(0), whole.checkpoint(2));
}

#[test]
fn mismatched_or_empty_inputs_are_errors() {
    let (m, dy) = (model(Diagonals::Zigzag), dynamics(IntegratorKind::Bbk));
    assert!(Ensemble::new(&m, &dy, &[], None).is_err());
    assert!(Ensemble::from_checkpoints(Vec::new()).is_err());
    let mut a = Simulation::new(&m, &dy, 0, None).unwrap();
    let b = Simulation::new(&m, &dy, 1, None).unwrap();
    a.run(3).unwrap();
    let err = Ensemble::from_checkpoints(vec![a.checkpoint(), b.checkpoint()]).unwrap_err();
    assert!(err.to_string().contains("checkpoints"), "{err}");
    let c = Simulation::new(&m, &dy, 2, None).unwrap();
    let err = Ensemble::from_simulations(&m, &[a, c]).unwrap_err();
    assert!(err.to_string().contains("different steps"), "{err}");
    let bad = ModelParams { p: 3, ..m };
    assert!(Ensemble::new(&bad, &dy, &[0], None).is_err());
    if let Some(missing) = Simd::ALL.into_iter().find(|s| !s.available()) {
        let mut e = Ensemble::new(&m, &dy, &[0], None).unwrap();
        let err = e.set_simd(missing).unwrap_err().to_string();
        assert!(
            err.contains("simd") && err.contains(missing.name()),
            "{err}"
        );
        assert_eq!(e.simd(), Simd::detect());
    }
}

#[test]
fn a_blow_up_names_its_replica() {
    let m = model(Diagonals::Zigzag);
    let dy = DynamicsParams {
        dt: 0.05,
        ..dynamics(IntegratorKind::Bbk)
    };
    let mut e = Ensemble::new(&m, &dy, &[5, 6], None).unwrap();
    let msg = e.run(100_000).unwrap_err().to_string();
    assert!(
        msg.contains("blew up at step") && msg.contains("replica"),
        "{msg}"
    );
}
