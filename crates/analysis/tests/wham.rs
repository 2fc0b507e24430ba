//! WHAM on a system whose answer is known: one particle on a ring in the periodic
//! potential V(φ) = (ΔE/2) cos(Pφ), moved by overdamped Langevin dynamics in φ (Euler
//! proposals with a Metropolis correction, so that the windows sample exactly
//! exp(−(V + U_i)/kT) and the test checks WHAM, not the integrator), each window
//! restrained by ½ k (wrap(φ − φ0))², simulated here with fixed seeds. The tolerances are
//! multiples of the estimator's own bootstrap errors.

use polytube_analysis::observables::wham::{
    wham, window_centres, UmbrellaWindow, WhamOptions, WhamRange,
};
use polytube_core::bias::wrap_pi;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::{PI, TAU};

const P: usize = 13;
const KT: f64 = 1.0;
const DE: f64 = 3.0;
const K: f64 = 600.0;

fn v(phi: f64) -> f64 {
    0.5 * DE * (P as f64 * phi).cos()
}

fn dv(phi: f64) -> f64 {
    -0.5 * DE * P as f64 * (P as f64 * phi).sin()
}

/// `n` samples, one every `every` steps, of a window restrained about `phi0`.
fn window(phi0: f64, n: usize, every: usize, seed: u64) -> UmbrellaWindow {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let (d, dt) = (1.0, 1e-4);
    let u = |x: f64| 0.5 * K * wrap_pi(x - phi0).powi(2);
    let du = |x: f64| K * wrap_pi(x - phi0);
    let e = |x: f64| (v(x) + u(x)) / KT;
    let g = |x: f64| (dv(x) + du(x)) / KT;
    let drift = |x: f64| x - d * dt * g(x);
    let var = 2.0 * d * dt;
    let mut x = phi0;
    let mut out = Vec::with_capacity(n);
    // Burn-in: 20 relaxation times.
    for step in 0..(n * every + 2000) {
        let xi: f64 = rng.sample(StandardNormal);
        let y = drift(x) + var.sqrt() * xi;
        // Metropolis–Hastings for the Gaussian proposals q(y|x).
        let log_q = |to: f64, from: f64| -(to - drift(from)).powi(2) / (2.0 * var);
        let log_a = -e(y) + e(x) + log_q(x, y) - log_q(y, x);
        if log_a >= 0.0 || rng.gen::<f64>() < log_a.exp() {
            x = y;
        }
        if step >= 2000 && (step - 2000) % every == every - 1 {
            out.push(x);
        }
    }
    UmbrellaWindow {
        phi0,
        k: K,
        samples: out,
    }
}

fn windows(w: usize, samples_each: usize, seed: u64) -> Vec<UmbrellaWindow> {
    window_centres(w, P, WhamRange::Period { start: 0.0 })
        .into_iter()
        .enumerate()
        .map(|(i, c)| window(c, samples_each, 10, seed + i as u64))
        .collect()
}

fn options() -> WhamOptions {
    WhamOptions::new(P, KT, WhamRange::Period { start: 0.0 })
}

/// The exact V of each bin: −kT ln of the bin's mean Boltzmann factor, minimum 0.
fn exact_binned(centres: &[f64], h: f64) -> Vec<f64> {
    let raw: Vec<f64> = centres
        .iter()
        .map(|&c| {
            let m = 200;
            let z: f64 = (0..m)
                .map(|i| (-v(c - h / 2.0 + (i as f64 + 0.5) * h / m as f64) / KT).exp())
                .sum::<f64>()
                / m as f64;
            -KT * z.ln()
        })
        .collect();
    let lo = raw.iter().copied().fold(f64::INFINITY, f64::min);
    raw.iter().map(|x| x - lo).collect()
}

/// χ²/dof of a − b against the errors `se`, after removing the best constant offset.
fn chi2_per_dof(a: &[f64], b: &[f64], se: &[f64]) -> f64 {
    let w: Vec<f64> = se.iter().map(|s| 1.0 / (s * s).max(1e-12)).collect();
    let c = a
        .iter()
        .zip(b)
        .zip(&w)
        .map(|((x, y), w)| w * (x - y))
        .sum::<f64>()
        / w.iter().sum::<f64>();
    let chi2: f64 = a
        .iter()
        .zip(b)
        .zip(&w)
        .map(|((x, y), w)| w * (x - y - c).powi(2))
        .sum();
    chi2 / (a.len() - 1) as f64
}

#[test]
fn windows_recover_a_known_periodic_potential() {
    let ws = windows(8, 20_000, 100);
    let est = wham(&ws, &options()).unwrap();
    let h = TAU / P as f64 / est.v.len() as f64;
    // The error bar is informative, and the barrier lies within 3 of them.
    assert!(
        est.delta_e.se.unwrap() > 0.0 && est.delta_e.se.unwrap() < 0.15,
        "{est:?}"
    );
    assert!(
        (est.delta_e.value - DE).abs() < 3.0 * est.delta_e.se.unwrap(),
        "ΔE = {} ± {} (exact {DE})",
        est.delta_e.value,
        est.delta_e.se.unwrap()
    );
    // The maximum at φ = 0, the minimum at π/P (the period's edge), within 3 SE + a bin.
    let period = TAU / P as f64;
    let off = |a: f64, b: f64| {
        let d = (a - b).rem_euclid(period);
        d.min(period - d)
    };
    assert!(
        off(est.phase_max.value, 0.0) < 3.0 * est.phase_max.se.unwrap() + h,
        "{est:?}"
    );
    assert!(
        off(est.phase_min.value, PI / P as f64) < 3.0 * est.phase_min.se.unwrap() + h,
        "{est:?}"
    );
    // The whole profile: χ² per degree of freedom against the bootstrap errors.
    let exact = exact_binned(&est.bin_centres, h);
    let chi = chi2_per_dof(&est.v, &exact, &est.v_se);
    eprintln!(
        "ΔE = {:.4} ± {:.4} (exact {DE}); max at {:.4} ± {:.4}, min at {:.4} ± {:.4}; χ²/dof = {chi:.3}; {} iterations; τ_int = {:?}",
        est.delta_e.value, est.delta_e.se.unwrap(), est.phase_max.value, est.phase_max.se.unwrap(), est.phase_min.value, est.phase_min.se.unwrap(), est.iterations, est.tau_int
    );
    assert!(chi < 2.5, "χ²/dof = {chi}");
    // And the test can fail: a profile with a 20 % larger barrier is rejected.
    let wrong: Vec<f64> = exact.iter().map(|x| 1.2 * x).collect();
    assert!(chi2_per_dof(&est.v, &wrong, &est.v_se) > 2.5);
}

#[test]
fn the_number_of_windows_does_not_change_the_profile_beyond_errors() {
    let a = wham(&windows(8, 16_000, 200), &options()).unwrap();
    let b = wham(&windows(16, 8_000, 300), &options()).unwrap();
    let se = (a.delta_e.se.unwrap().powi(2) + b.delta_e.se.unwrap().powi(2)).sqrt();
    assert!(
        (a.delta_e.value - b.delta_e.value).abs() < 3.0 * se,
        "{} vs {} ± {se}",
        a.delta_e.value,
        b.delta_e.value
    );
    let se_v: Vec<f64> = a
        .v_se
        .iter()
        .zip(&b.v_se)
        .map(|(x, y)| (x * x + y * y).sqrt())
        .collect();
    let chi = chi2_per_dof(&a.v, &b.v, &se_v);
    eprintln!(
        "8 windows: ΔE = {:.4} ± {:.4}; 16: {:.4} ± {:.4}; χ²/dof = {chi:.3}",
        a.delta_e.value,
        a.delta_e.se.unwrap(),
        b.delta_e.value,
        b.delta_e.se.unwrap()
    );
    assert!(chi < 2.5, "χ²/dof = {chi}");
}
