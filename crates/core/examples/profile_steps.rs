//! A fixed number of steps of one configuration, for `valgrind --tool=callgrind`:
//! `profile_steps zigzag 20 1000`.
use polytube_core::{Diagonals, DynamicsParams, ModelParams, Simulation};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let diagonals = match args.get(1).map(String::as_str) {
        Some("crossed") => Diagonals::Crossed,
        _ => Diagonals::Zigzag,
    };
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let steps: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let model = ModelParams {
        n,
        diagonals,
        ..ModelParams::default()
    };
    let dynamics = DynamicsParams {
        clamp_rings: 2,
        ..DynamicsParams::default()
    };
    let mut sim = Simulation::new(&model, &dynamics, 0, None).unwrap();
    sim.run(steps).unwrap();
    println!("{}", sim.energy().total);
}
