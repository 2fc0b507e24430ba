//! WHAM on a system whose answer is known: one particle on a ring in the periodic
//! potential V(φ) = (ΔE/2) cos(Pφ), moved by overdamped Langevin dynamics in φ (Euler
//! proposals with a Metropolis correction, so that the windows sample exactly
//! exp(−(V + U_i)/kT) and the test checks WHAM, not the integrator), each window
//! restrained by ½ k (wrap(φ − φ0))², simulated here with fixed seeds; and over the whole
//! turn, V(φ) = −a cos(Pφ) + b cos(φ − 0.3), whose P wells differ when b ≠ 0. The
//! tolerances are multiples of the estimator's own bootstrap errors.

use polytube_analysis::observables::barrier::Well;
use polytube_analysis::observables::wham::{
    wham, window_centres, UmbrellaWindow, WhamEstimate, WhamOptions, WhamRange,
};
use polytube_analysis::testing::{assert_extremes_match, exact_turn_extremes};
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
    window_in(v, dv, K, phi0, n, every, seed)
}

/// `n` samples, one every `every` steps, of a window of stiffness `k` restrained about
/// `phi0` in the potential `v` (derivative `dv`).
fn window_in(
    v: impl Fn(f64) -> f64,
    dv: impl Fn(f64) -> f64,
    k: f64,
    phi0: f64,
    n: usize,
    every: usize,
    seed: u64,
) -> UmbrellaWindow {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let (d, dt) = (1.0, 1e-4);
    let u = |x: f64| 0.5 * k * wrap_pi(x - phi0).powi(2);
    let du = |x: f64| k * wrap_pi(x - phi0);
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
        k,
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

const PT: usize = 5;

/// The options of WHAM over the turn (or the circle): 25 bins per period, 60 replicates.
fn turn_options(range: WhamRange) -> WhamOptions {
    WhamOptions {
        bins_per_period: 25,
        bootstrap: 60,
        ..WhamOptions::new(PT, KT, range)
    }
}

/// WHAM over the turn of 24 windows (stiffness 40) in V = −a cos(Pφ) + b cos(φ − 0.3).
fn turn_estimate(a: f64, b: f64, seed: u64) -> WhamEstimate {
    let v = move |x: f64| -a * (PT as f64 * x).cos() + b * (x - 0.3).cos();
    let dv = move |x: f64| a * PT as f64 * (PT as f64 * x).sin() - b * (x - 0.3).sin();
    let ws: Vec<UmbrellaWindow> = window_centres(24, PT, WhamRange::Turn)
        .into_iter()
        .enumerate()
        .map(|(i, c)| window_in(v, dv, 40.0, c, 12_000, 10, seed + i as u64))
        .collect();
    let t = std::time::Instant::now();
    let est = wham(&ws, &turn_options(WhamRange::Turn)).unwrap();
    eprintln!(
        "WHAM over the turn: {} iterations, {:.1} s",
        est.iterations,
        t.elapsed().as_secs_f64()
    );
    est
}

#[test]
fn turn_windows_recover_wells_of_different_depths() {
    let (a, b) = (2.0, 1.5);
    let est = turn_estimate(a, b, 1000);
    let h = TAU / (PT * 25) as f64;
    let (wells, saddles) = exact_turn_extremes(
        |x| -a * (PT as f64 * x).cos() + b * (x - 0.3).cos(),
        PT,
        200_000,
    );
    eprintln!("WHAM over the turn: wells");
    assert_extremes_match(&est.wells, &wells, 1.0, h);
    eprintln!("saddles");
    assert_extremes_match(&est.saddles, &saddles, 1.0, h);
    // The profile is not folded: all P·B bins, absolute φ in [0, 2π).
    assert_eq!(est.v.len(), PT * 25);
    assert_eq!(est.v_se.len(), PT * 25);
    assert_eq!(est.counts.len(), PT * 25);
    assert!((est.bin_centres[PT * 25 - 1] - (TAU - 0.5 * h)).abs() < 1e-12);
    assert_eq!(est.counts.iter().sum::<u64>(), est.samples);
    // ΔE = the highest saddle above the lowest well.
    let top = est.saddles.iter().map(|s| s.v.value).fold(0.0, f64::max);
    assert!((est.delta_e.value - top).abs() < 1e-9 * top);
    // The wells differ by more than their errors: the check has teeth.
    let (w0, w3) = (est.wells[0].v, est.wells[3].v);
    let se = (w0.se.unwrap().powi(2) + w3.se.unwrap().powi(2)).sqrt();
    eprintln!("well 0 − well 3 = {:.4} ± {se:.4}", w0.value - w3.value);
    assert!(w0.value - w3.value > 5.0 * se);
}

#[test]
fn turn_windows_of_a_symmetric_potential_give_equal_wells() {
    let est = turn_estimate(2.0, 0.0, 2000);
    let period = TAU / PT as f64;
    let sd = |a: &Well, b: &Well| (a.v.se.unwrap().powi(2) + b.v.se.unwrap().powi(2)).sqrt();
    for (m, w) in est.wells.iter().enumerate() {
        for o in &est.wells {
            assert!(
                (w.v.value - o.v.value).abs() < 4.0 * sd(w, o),
                "{:?}",
                est.wells
            );
        }
        let dp = (w.phase.value - m as f64 * period + PI).rem_euclid(TAU) - PI;
        assert!(
            dp.abs() < 4.0 * w.phase.se.unwrap(),
            "well {m} at {}",
            w.phase.value
        );
    }
    // The same windows folded onto the circle give the period's profile and no wells.
    let circle = turn_options(WhamRange::Circle);
    let v = |x: f64| -2.0 * (PT as f64 * x).cos();
    let dv = |x: f64| 2.0 * PT as f64 * (PT as f64 * x).sin();
    let ws: Vec<UmbrellaWindow> = window_centres(24, PT, WhamRange::Circle)
        .into_iter()
        .enumerate()
        .map(|(i, c)| window_in(v, dv, 40.0, c, 12_000, 10, 2000 + i as u64))
        .collect();
    let folded = wham(&ws, &circle).unwrap();
    assert!(folded.wells.is_empty() && folded.saddles.is_empty());
    assert_eq!(folded.v.len(), 25);
    let json = serde_json::to_string(&folded).unwrap();
    assert!(!json.contains("wells") && !json.contains("saddles"));
}
