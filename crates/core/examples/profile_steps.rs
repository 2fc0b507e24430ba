//! A fixed number of steps of one configuration, for `valgrind --tool=callgrind`:
//! `profile_steps zigzag 20 1000 [replicas]` (with replicas, an `Ensemble` of them).
use polytube_core::{Ensemble, Simulation};

mod preset;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let diagonals = preset::split_arg(args.get(1).map(String::as_str));
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let steps: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let (model, dynamics) = preset::preset(n, diagonals);
    if let Some(r) = args.get(4).and_then(|s| s.parse::<u64>().ok()) {
        let replicas: Vec<u64> = (0..r).collect();
        let mut e = Ensemble::new(&model, &dynamics, &replicas, None).unwrap();
        e.run(steps).unwrap();
        println!("{}", e.energy(0).total);
        return;
    }
    let mut sim = Simulation::new(&model, &dynamics, 0, None).unwrap();
    sim.run(steps).unwrap();
    println!("{}", sim.energy().total);
}
