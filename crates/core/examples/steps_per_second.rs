//! Quick throughput probe: `cargo run --release -p polytube-core --example steps_per_second`.
use polytube_core::{Diagonals, DynamicsParams, ModelParams, Simulation};
use std::time::Instant;

fn main() {
    for d in [Diagonals::Zigzag, Diagonals::Crossed] {
        for n in [10usize, 20, 40] {
            let model = ModelParams {
                n,
                diagonals: d,
                ..ModelParams::default()
            };
            let dynamics = DynamicsParams {
                clamp_rings: 2,
                ..DynamicsParams::default()
            };
            let mut sim = Simulation::new(&model, &dynamics, 0, None).unwrap();
            sim.run(2000).unwrap();
            let steps = 20_000;
            let t = Instant::now();
            sim.run(steps).unwrap();
            let s = t.elapsed().as_secs_f64();
            println!(
                "{} N={n}: {:.0} steps/s ({:.1} µs/step)",
                d.name(),
                steps as f64 / s,
                1e6 * s / steps as f64
            );
        }
    }
}
