//! The integrators sample what they should: energy conservation without friction and
//! noise, equipartition and diffusion of free beads, kinetic and configurational
//! temperature of a clamped tube; clamping, determinism and bit-exact restarts.
//!
//! Every statistical tolerance is 4 standard errors from block averages (fixed seeds),
//! plus, where a scheme has one, its discretisation bias, derived in the test's comment.

mod common;

use polytube_core::dynamics::Simulation;
use polytube_core::energy::ForceField;
use polytube_core::thermo::{grad2, hessian_vector, laplacian_hutchinson};
use polytube_core::vec3::norm2;
use polytube_core::{DynamicsParams, IntegratorKind, ModelParams, Precision};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

const ALL: [IntegratorKind; 3] = [
    IntegratorKind::Bbk,
    IntegratorKind::Baoab,
    IntegratorKind::Gjf,
];

/// Mean and standard error of the mean from `blocks` consecutive blocks.
fn block_mean(xs: &[f64], blocks: usize) -> (f64, f64) {
    let len = xs.len() / blocks;
    let means: Vec<f64> = (0..blocks)
        .map(|b| xs[b * len..(b + 1) * len].iter().sum::<f64>() / len as f64)
        .collect();
    let m = means.iter().sum::<f64>() / blocks as f64;
    let var = means.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (blocks - 1) as f64;
    (m, (var / blocks as f64).sqrt())
}

/// Largest eigenvalue of the Hessian at `x` by power iteration on finite differences of
/// the forces (unit masses: this is ω_max²).
fn omega_max2(ff: &ForceField, x: &[[f64; 3]], free: usize) -> f64 {
    let nv = x.len();
    let mut z = vec![[0.0; 3]; nv];
    for (i, zi) in z.iter_mut().enumerate().skip(free) {
        *zi = [((i * 7) % 5) as f64 - 2.0, ((i * 3) % 7) as f64 - 3.0, 1.0];
    }
    let mut lambda = 0.0;
    for _ in 0..200 {
        let nz = z.iter().map(|v| norm2(*v)).sum::<f64>().sqrt();
        z.iter_mut()
            .for_each(|v| v.iter_mut().for_each(|c| *c /= nz));
        let hz = hessian_vector(ff, x, &z, free, 1e-6);
        lambda = hz
            .iter()
            .zip(&z)
            .map(|(a, b)| a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
            .sum();
        z = hz;
    }
    lambda
}

#[test]
fn energy_is_conserved_without_friction_and_noise() {
    conserves(Precision::F64);
}

#[test]
fn energy_is_conserved_in_mixed_precision_within_the_work_of_its_force_error() {
    conserves(Precision::Mixed);
}

/// Velocity Verlet (bbk with γ = 0) conserves, for each harmonic mode of frequency ω,
/// the shadow energy H̃ = ½p² + ½ω²q²(1 − ω²Δt²/4); so H(t) stays within
/// [H̃, H̃/(1 − r)], r = ω²Δt²/4, and |H(t) − H(0)| ≤ H(0)·r_max/(1 − r_max) with
/// r_max from the largest Hessian eigenvalue. Started near the minimum, the tube is
/// harmonic to O(amplitude): the bound holds up to that, and there is no drift.
///
/// In mixed precision the force is F + δF, δF the single-precision error, which is not a
/// gradient: it does the work Σ Δt v·δF on the beads, so the energy (evaluated in double)
/// stays within the bound above plus W = Σ Δt |v·δF| over the steps, and its drift within
/// a tenth of the bound plus |Σ Δt v·δF|. δF is measured at every step against the
/// double-precision forces at the same positions.
fn conserves(precision: Precision) {
    let model = ModelParams {
        n: 2,
        mu_l: 100.0,
        ..ModelParams::default()
    };
    let dynamics = DynamicsParams {
        t: 0.0,
        gamma: 0.0,
        integrator: IntegratorKind::Bbk,
        precision,
        ..DynamicsParams::default()
    };
    let ff = ForceField::new(&model).unwrap();
    let x0 = common::perturbed(ff.lattice(), 0.01, 3);
    let w2 = omega_max2(&ff, &x0, 0);
    let r = w2 * dynamics.dt * dynamics.dt / 4.0;
    let mut sim = Simulation::new(&model, &dynamics, 0, Some(x0)).unwrap();
    let e0 = ff.energy(sim.positions()).total;
    let bound = e0 * r / (1.0 - r);
    let (mut es, mut work_abs, mut work) = (Vec::new(), 0.0, 0.0);
    let mut largest_df = 0.0f64;
    for _ in 0..1000 {
        for _ in 0..100 {
            let (_, f) = ff.energy_forces(sim.positions());
            let dw: Vec<f64> = sim
                .forces()
                .iter()
                .zip(&f)
                .zip(sim.velocities())
                .map(|((fm, fd), v)| {
                    (0..3)
                        .map(|c| {
                            largest_df = largest_df.max((fm[c] - fd[c]).abs());
                            v[c] * (fm[c] - fd[c])
                        })
                        .sum()
                })
                .collect();
            work += dynamics.dt * dw.iter().sum::<f64>();
            work_abs += dynamics.dt * dw.iter().map(|w| w.abs()).sum::<f64>();
            sim.step().unwrap();
        }
        let kin: f64 = sim.velocities().iter().map(|v| 0.5 * norm2(*v)).sum();
        es.push(ff.energy(sim.positions()).total + kin);
    }
    let worst = es.iter().fold(0.0f64, |m, e| m.max((e - e0).abs()));
    let first = es[..100].iter().sum::<f64>() / 100.0;
    let last = es[900..].iter().sum::<f64>() / 100.0;
    println!(
        "{precision:?}: E0 = {e0:.4}, ω_max = {:.1}, bound {bound:.3e}, worst {worst:.3e}, drift {:.3e}, |δF| ≤ {largest_df:.2e}, W = {work_abs:.3e}, ΣΔt v·δF = {work:.3e}",
        w2.sqrt(),
        last - first
    );
    // The error of rounding the positions (|δx| ≤ ε₃₂·R per coordinate, R the largest
    // coordinate about the centroid, ε₃₂ = 2⁻²⁴) moves the forces by H δx, at most
    // ω²_max √(3 nv) ε₃₂ R; the single-precision arithmetic adds a few ε₃₂ of each
    // spring's force, far below it here.
    let nv = sim.positions().len();
    let c = ff
        .lattice()
        .reference
        .iter()
        .fold([0.0; 3], |c, p| [c[0] + p[0], c[1] + p[1], c[2] + p[2]]);
    let radius = sim
        .positions()
        .iter()
        .flat_map(|p| (0..3).map(move |k| (p[k] - c[k] / nv as f64).abs()))
        .fold(0.0f64, f64::max);
    let df_bound = w2 * ((3 * nv) as f64).sqrt() * f64::from(f32::EPSILON / 2.0) * radius;
    println!("|δF| bound from the rounded positions: {df_bound:.2e}");
    match precision {
        Precision::F64 => assert_eq!(largest_df, 0.0, "the double kernel is the double kernel"),
        Precision::Mixed => assert!(
            largest_df > 0.0 && largest_df <= df_bound,
            "the mixed kernel's force error {largest_df:e}, bound {df_bound:e}"
        ),
    }
    assert!(
        worst <= bound + work_abs,
        "energy error {worst:e} > bound {bound:e} + W {work_abs:e}"
    );
    assert!(
        (last - first).abs() <= 0.1 * bound + work.abs(),
        "drift {} over 10⁵ steps",
        last - first
    );
}

fn free_beads() -> ModelParams {
    ModelParams {
        p: 5,
        n: 20,
        mu_s: 0.0,
        mu_s4: 0.0,
        mu_b1: 0.0,
        mu_b3: 0.0,
        mu_b4: 0.0,
        a: 0.0,
        b: 0.0,
        c: 0.0,
        mu_c: 0.0,
        ..ModelParams::default()
    }
}

#[test]
fn free_beads_have_equipartition_and_diffusion() {
    // Force-free beads at Δt = 0.05 (γΔt = 0.05, so that the schemes' biases are visible):
    // ⟨m v²⟩ = kT/(1 + γΔt/2) per component for bbk (docs/model.md), kT for baoab and gjf
    // (whose O step and velocity update are exact for a free particle). The long-time
    // diffusion is exact for bbk and gjf (the half-step velocity is an AR(1) process whose
    // sum gives 2kT/(mγ) per unit time) and (γΔt/2)coth(γΔt/2) = 1 + 2·10⁻⁴ times it for
    // baoab. MSD over windows τw = 50 from equilibrium: 2D(τw − (1 − e^{−γτw})/γ).
    let model = free_beads();
    for integ in ALL {
        let dynamics = DynamicsParams {
            t: 3.0,
            gamma: 1.0,
            dt: 0.05,
            integrator: integ,
            seed: 7,
            ..DynamicsParams::default()
        };
        let mut sim = Simulation::new(&model, &dynamics, 0, None).unwrap();
        sim.run(2000).unwrap();
        let x = 0.5 * dynamics.gamma * dynamics.dt;
        let (want_v2, d_factor) = match integ {
            IntegratorKind::Bbk => (dynamics.t / (1.0 + x), 1.0),
            IntegratorKind::Baoab => (dynamics.t, x / x.tanh()),
            IntegratorKind::Gjf => (dynamics.t, 1.0),
        };
        let mut v2 = Vec::new();
        let mut disp = Vec::new();
        let window = 1000;
        for _ in 0..200 {
            let start = sim.positions().to_vec();
            for _ in 0..window / 20 {
                sim.run(20).unwrap();
                v2.push(
                    sim.velocities().iter().map(|v| norm2(*v)).sum::<f64>()
                        / (3.0 * start.len() as f64),
                );
            }
            let d2 = sim
                .positions()
                .iter()
                .zip(&start)
                .map(|(a, b)| norm2([a[0] - b[0], a[1] - b[1], a[2] - b[2]]))
                .sum::<f64>()
                / (3.0 * start.len() as f64);
            disp.push(d2);
        }
        let (mv2, se_v2) = block_mean(&v2, 20);
        let tw = window as f64 * dynamics.dt;
        let d = dynamics.t / (dynamics.m * dynamics.gamma) * d_factor;
        let want_msd = 2.0 * d * (tw - (1.0 - (-dynamics.gamma * tw).exp()) / dynamics.gamma);
        let (msd, se_msd) = block_mean(&disp, 20);
        println!("{integ:?}: m⟨v²⟩ = {mv2:.5} ± {se_v2:.5} (want {want_v2:.5}); MSD = {msd:.3} ± {se_msd:.3} (want {want_msd:.3})");
        assert!(
            (mv2 - want_v2).abs() < 4.0 * se_v2,
            "{integ:?}: ⟨v²⟩ {mv2} ± {se_v2}, want {want_v2}"
        );
        assert!(
            (msd - want_msd).abs() < 4.0 * se_msd,
            "{integ:?}: MSD {msd} ± {se_msd}, want {want_msd}"
        );
    }
}

/// Hutchinson estimates of tr H and tr H² over the free coordinates at `x`.
fn hessian_traces(ff: &ForceField, x: &[[f64; 3]], free: usize, probes: usize) -> (f64, f64) {
    let nv = x.len();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(99);
    let (mut t1, mut t2) = (0.0, 0.0);
    for _ in 0..probes {
        let z: Vec<[f64; 3]> = (0..nv)
            .map(|i| {
                if i < free {
                    [0.0; 3]
                } else {
                    [0, 1, 2].map(|_| {
                        if rand::Rng::gen::<bool>(&mut rng) {
                            1.0
                        } else {
                            -1.0
                        }
                    })
                }
            })
            .collect();
        let hz = hessian_vector(ff, x, &z, free, 1e-6);
        for i in free..nv {
            for c in 0..3 {
                t1 += z[i][c] * hz[i][c];
                t2 += hz[i][c] * hz[i][c];
            }
        }
    }
    (t1 / probes as f64, t2 / probes as f64)
}

#[test]
fn clamped_tube_has_the_temperature_it_is_run_at() {
    // Besides bbk's exact 1/(1 + γΔt/2) on velocities (docs/model.md), every scheme here has a
    // harmonic discretisation bias: a mode of frequency ω has its ⟨q²⟩ or ⟨v²⟩ off by a
    // relative O(r), r = ω²Δt²/4 (bbk positions 1/(1 − r); gjf on-site velocities 1 − r;
    // baoab velocities O(r)), while baoab and gjf positions are exact for harmonic modes.
    // Over the modes, the kinetic temperature averages r with equal weights,
    // ⟨r⟩ = Δt² tr H /(4 n), and the configurational one with weights ω²,
    // ⟨r⟩_ω² = Δt² tr H² /(4 tr H): these are the allowances, beside 4 standard errors.
    let model = ModelParams {
        n: 3,
        ..ModelParams::default()
    };
    let ff = ForceField::new(&model).unwrap();
    let free = 2 * model.p;
    let (tr1, tr2) = hessian_traces(&ff, &ff.lattice().reference, free, 64);
    let ndof = 3.0 * (ff.lattice().vertex_count() - free) as f64;
    // Every integrator in double precision, and the default one in mixed (its force
    // error, ~10⁻⁷ of the forces, is far below these statistics).
    let cases = ALL
        .map(|i| (i, Precision::F64))
        .into_iter()
        .chain([(IntegratorKind::Bbk, Precision::Mixed)]);
    for (integ, precision) in cases {
        let dynamics = DynamicsParams {
            t: 3.0,
            integrator: integ,
            precision,
            clamp_rings: 2,
            seed: 11,
            ..DynamicsParams::default()
        };
        let dt2 = dynamics.dt * dynamics.dt;
        let (r_kin, r_conf) = (dt2 * tr1 / (4.0 * ndof), dt2 * tr2 / (4.0 * tr1));
        let mut sim = Simulation::new(&model, &dynamics, 0, None).unwrap();
        let clamped = sim.positions()[..sim.free_start()].to_vec();
        sim.run(20_000).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let (mut kin, mut g2, mut lap) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..4000 {
            sim.run(100).unwrap();
            kin.push(sim.kinetic_temperature());
            g2.push(grad2(sim.forces(), sim.free_start()));
            lap.push(laplacian_hutchinson(
                sim.force_field(),
                sim.positions(),
                sim.free_start(),
                1,
                1e-5,
                &mut rng,
            ));
        }
        assert_eq!(
            &sim.positions()[..sim.free_start()],
            &clamped[..],
            "clamped vertices moved"
        );
        let (tk, se_k) = block_mean(&kin, 20);
        let blocks = 20;
        let len = g2.len() / blocks;
        let tc: Vec<f64> = (0..blocks)
            .map(|b| {
                let s = b * len..(b + 1) * len;
                g2[s.clone()].iter().sum::<f64>() / lap[s].iter().sum::<f64>()
            })
            .collect();
        let (tconf, se_c) = block_mean(&tc, blocks);
        let t = dynamics.t;
        let want_k = match integ {
            IntegratorKind::Bbk => t / (1.0 + 0.5 * dynamics.gamma * dynamics.dt),
            _ => t,
        };
        println!(
            "{integ:?} {precision:?}: T_kin = {tk:.4} ± {se_k:.4} (exact part {want_k:.4}, allowance {:.4}), T_conf = {tconf:.4} ± {se_c:.4} (allowance {:.4})",
            t * r_kin,
            t * r_conf
        );
        assert!(
            (tk - want_k).abs() < 4.0 * se_k + t * r_kin,
            "{integ:?}: T_kin {tk} ± {se_k}"
        );
        let conf_allow = if integ == IntegratorKind::Bbk {
            t * r_conf
        } else {
            0.0
        };
        assert!(
            (tconf - t).abs() < 4.0 * se_c + conf_allow,
            "{integ:?}: T_conf {tconf} ± {se_c}"
        );
    }
}

#[test]
fn runs_are_reproducible_and_restarts_are_bit_exact() {
    let model = ModelParams {
        n: 2,
        ..ModelParams::default()
    };
    for integ in ALL {
        let dynamics = DynamicsParams {
            t: 3.0,
            integrator: integ,
            clamp_rings: 2,
            seed: 42,
            ..DynamicsParams::default()
        };
        let mut a = Simulation::new(&model, &dynamics, 0, None).unwrap();
        let mut b = Simulation::new(&model, &dynamics, 0, None).unwrap();
        a.run(3000).unwrap();
        b.run(1234).unwrap();
        let cp = b.checkpoint();
        let mut c = Simulation::from_checkpoint(cp).unwrap();
        c.run(3000 - 1234).unwrap();
        assert_eq!(a.positions(), c.positions(), "{integ:?}: restart differs");
        assert_eq!(a.velocities(), c.velocities(), "{integ:?}: restart differs");
        assert_eq!(c.steps_done(), 3000);
        let mut other = Simulation::new(&model, &dynamics, 1, None).unwrap();
        other.run(3000).unwrap();
        assert_ne!(
            a.positions(),
            other.positions(),
            "{integ:?}: replicas share noise"
        );
    }
}

#[test]
fn zero_temperature_runs_are_deterministic_and_draw_no_noise() {
    let model = ModelParams {
        n: 2,
        ..ModelParams::default()
    };
    let ff = ForceField::new(&model).unwrap();
    let x0 = common::perturbed(ff.lattice(), 0.02, 1);
    for integ in ALL {
        let run = |seed| {
            let dynamics = DynamicsParams {
                t: 0.0,
                integrator: integ,
                seed,
                ..DynamicsParams::default()
            };
            let mut s = Simulation::new(&model, &dynamics, 0, Some(x0.clone())).unwrap();
            s.run(500).unwrap();
            s.positions().to_vec()
        };
        assert_eq!(run(1), run(2), "{integ:?}: T = 0 depends on the seed");
    }
}

#[test]
fn a_blow_up_is_reported_with_its_step() {
    // A time step far beyond stability (ω_max Δt ≫ 2) must stop with an error, not NaNs.
    let model = ModelParams {
        n: 2,
        ..ModelParams::default()
    };
    let dynamics = DynamicsParams {
        dt: 0.05,
        t: 3.0,
        ..DynamicsParams::default()
    };
    let mut s = Simulation::new(&model, &dynamics, 0, None).unwrap();
    let err = s.run(100_000).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("blew up at step"), "{msg}");
}
