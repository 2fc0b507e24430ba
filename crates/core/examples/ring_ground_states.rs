//! Ground states of a single ring (N = 1) at the paper's three μs (Fig. 2):
//! `cargo run --release -p polytube-core --example ring_ground_states`.

use polytube_core::ground_state::{search, SearchOptions};
use polytube_core::{Diagonals, ModelParams};

fn main() {
    for diagonals in [Diagonals::Crossed, Diagonals::Zigzag] {
        for mu_s in [1e5, 4e4, 2e4] {
            let model = ModelParams {
                n: 1,
                mu_s,
                mu_c: 0.0,
                diagonals,
                ..ModelParams::default()
            };
            let t = std::time::Instant::now();
            let gs = search(&model, &SearchOptions::default()).expect("valid parameters");
            println!(
                "{} mu_s = {mu_s:e}  ({:.2} s)",
                diagonals.name(),
                t.elapsed().as_secs_f64()
            );
            for (i, c) in gs.candidates.iter().enumerate() {
                println!(
                    "  {} {:>14} E = {:>12.4} {:?} {} conv={} steps={} fmax={:.1e}",
                    if i == gs.best { "*" } else { " " },
                    c.start,
                    c.energy.total,
                    c.rings,
                    c.pattern.join("|"),
                    c.minimize.converged,
                    c.minimize.steps,
                    c.minimize.max_force
                );
            }
        }
    }
}
