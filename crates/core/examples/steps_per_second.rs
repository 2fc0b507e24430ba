//! Throughput probe: `cargo run --release -p polytube-core --example steps_per_second`.
//! The default preset (P = 13, clamp 2, T = 3, bbk) for both splits over an N scan, one
//! replica, then an ensemble of 8 replicas in lanes; median of 5 timings each.
use polytube_core::{Diagonals, Ensemble, Simulation};
use std::time::Instant;

mod preset;

fn median(mut f: impl FnMut() -> f64) -> f64 {
    let mut t: Vec<f64> = (0..5).map(|_| f()).collect();
    t.sort_by(f64::total_cmp);
    t[2]
}

fn main() {
    let ns: Vec<usize> = match std::env::args().nth(1) {
        Some(s) => s.split(',').filter_map(|x| x.parse().ok()).collect(),
        None => vec![5, 10, 20, 40, 80, 160],
    };
    println!(
        "split    N   steps/s   µs/step  steps/s×N  ensemble(8, {}) replica-steps/s",
        polytube_core::Simd::detect().name()
    );
    for d in [Diagonals::Zigzag, Diagonals::Crossed] {
        for &n in &ns {
            let (model, dynamics) = preset::preset(n, d);
            let steps = (400_000 / n).max(200) as u64;
            let mut sim = Simulation::new(&model, &dynamics, 0, None).unwrap();
            sim.run(steps / 10).unwrap();
            let sps = median(|| {
                let t = Instant::now();
                sim.run(steps).unwrap();
                steps as f64 / t.elapsed().as_secs_f64()
            });
            let replicas: Vec<u64> = (0..8).collect();
            let mut ens = Ensemble::new(&model, &dynamics, &replicas, None).unwrap();
            let esteps = (steps / 4).max(50);
            ens.run(esteps / 10).unwrap();
            let eps = median(|| {
                let t = Instant::now();
                ens.run(esteps).unwrap();
                (esteps * 8) as f64 / t.elapsed().as_secs_f64()
            });
            println!(
                "{:8} {n:3} {sps:9.0} {:9.2} {:10.0} {eps:12.0}",
                d.name(),
                1e6 / sps,
                sps * n as f64
            );
        }
    }
}
