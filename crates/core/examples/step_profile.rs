//! Where a step's time goes: `cargo run --release -p polytube-core --example step_profile
//! [zigzag|crossed] [N]`. Times the energy kernel with subsets of the terms (each subset
//! adds one group), the noise draw and the integrator's loops, median of 7 repeats.
use polytube_core::energy::{ForceField, Scratch, Term};
use polytube_core::ensemble::lanes_for;
use polytube_core::{DynamicsParams, Ensemble, Precision, Simd, Simulation};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use std::hint::black_box;
use std::time::Instant;

mod preset;

fn median_us(mut f: impl FnMut(), reps: usize) -> f64 {
    let mut t: Vec<f64> = (0..7)
        .map(|_| {
            let s = Instant::now();
            for _ in 0..reps {
                f();
            }
            1e6 * s.elapsed().as_secs_f64() / reps as f64
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[3]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let diagonals = preset::split_arg(args.get(1).map(String::as_str));
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let (model, dynamics) = preset::preset(n, diagonals);
    let mut sim = Simulation::new(&model, &dynamics, 0, None).unwrap();
    sim.run(2000).unwrap();
    let x = sim.positions().to_vec();
    let reps = 4000;
    let step = median_us(|| sim.step().unwrap(), reps);
    let base = ForceField::new(&model).unwrap();
    let mut f = vec![[0.0; 3]; x.len()];
    let mut s = Scratch::default();
    let mut time = |terms: &[Term]| {
        let ff = base.clone().with_terms(terms);
        median_us(
            || {
                black_box(ff.compute(black_box(&x), &mut f, &mut s));
            },
            reps,
        )
    };
    use Term::*;
    let stretch = [StretchB1, StretchB2, StretchB3, StretchB4];
    let t_geom = time(&[]);
    let t_stretch = time(&stretch);
    let mut bend = stretch.to_vec();
    bend.extend([BendB3, BendB4]);
    let t_bend = time(&bend);
    let mut all = bend.clone();
    all.extend([Hinge, Coop]);
    let t_all = time(&all);
    let nfree = 3 * (x.len() - 2 * model.p);
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    let mut buf = vec![0.0f64; nfree];
    let t_noise = median_us(
        || {
            for c in buf.iter_mut() {
                let z: f64 = rng.sample(StandardNormal);
                *c = 1.5 * z;
            }
            black_box(&buf);
        },
        reps,
    );
    println!("{} N={n}: step {step:.2} µs", diagonals.name());
    println!("  lengths+normals+hinge sines (no terms) {t_geom:.2} µs");
    println!(
        "  + stretching forces                    {:.2} µs",
        t_stretch - t_geom
    );
    println!(
        "  + bending B3, B4                       {:.2} µs",
        t_bend - t_stretch
    );
    println!(
        "  + hinges and cooperativity             {:.2} µs",
        t_all - t_bend
    );
    println!("  = kernel, default terms                {t_all:.2} µs");
    println!("  noise ({nfree} normals)                {t_noise:.2} µs");
    println!(
        "  integrator loops (rest)                {:.2} µs",
        step - t_all - t_noise
    );
    // The ensemble: the same step at T = 0 draws no noise, so the difference is its cost.
    for precision in [Precision::F64, Precision::Mixed] {
        let width = lanes_for(precision);
        let replicas: Vec<u64> = (0..width as u64).collect();
        for simd in Simd::ALL.into_iter().filter(|s| s.available()) {
            let per_replica = |t: f64| {
                let dy = DynamicsParams {
                    t,
                    precision,
                    ..dynamics.clone()
                };
                let mut e = Ensemble::new(&model, &dy, &replicas, Some(x.clone())).unwrap();
                e.set_simd(simd).unwrap();
                median_us(|| e.step().unwrap(), reps / width) / width as f64
            };
            let (hot, cold) = (per_replica(3.0), per_replica(0.0));
            println!(
                "ensemble of {width:2}, {:5}, {:8}: {hot:.2} µs per replica-step ({:.0} replica-steps/s), of which noise {:.2} µs",
                precision.name(),
                simd.name(),
                1e6 / hot,
                hot - cold
            );
        }
    }
}
