//! Criterion benchmarks of the hot path: `cargo bench -p polytube-core --bench step`.
//! The default preset (P = 13, two rings clamped, T = 3, bbk) for both splits: energy and
//! forces alone, one full step of one replica, and one step of an ensemble of 8 replicas
//! in lanes on every instruction set the CPU runs (reported per ensemble step: divide by
//! 8 for a replica-step).
// criterion_group! generates an undocumented public function.
#![allow(missing_docs)]
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use polytube_core::energy::{ForceField, Scratch};
use polytube_core::{Diagonals, Ensemble, Simd, Simulation};
use std::hint::black_box;
use std::time::Duration;

#[path = "../examples/preset/mod.rs"]
mod preset;
use preset::{preset, thermal};

fn benches(c: &mut Criterion) {
    let splits = [Diagonals::Zigzag, Diagonals::Crossed];
    let mut g = c.benchmark_group("energy_forces");
    for d in splits {
        for n in [10, 20, 40] {
            let (model, dynamics) = preset(n, d);
            let ff = ForceField::new(&model).unwrap();
            let x = thermal(&model, &dynamics);
            let mut f = vec![[0.0; 3]; x.len()];
            let mut s = Scratch::default();
            g.bench_with_input(BenchmarkId::new(d.name(), n), &n, |b, _| {
                b.iter(|| black_box(ff.compute(black_box(&x), &mut f, &mut s)))
            });
        }
    }
    g.finish();

    let mut g = c.benchmark_group("step");
    for d in splits {
        for n in [10, 20, 40] {
            let (model, dynamics) = preset(n, d);
            let x = thermal(&model, &dynamics);
            let mut sim = Simulation::new(&model, &dynamics, 0, Some(x)).unwrap();
            g.bench_with_input(BenchmarkId::new(d.name(), n), &n, |b, _| {
                b.iter(|| sim.step().unwrap())
            });
        }
    }
    g.finish();

    let mut g = c.benchmark_group("ensemble_step_8");
    g.throughput(Throughput::Elements(8));
    for d in splits {
        for n in [10, 20] {
            let (model, dynamics) = preset(n, d);
            let x = thermal(&model, &dynamics);
            let replicas: Vec<u64> = (0..8).collect();
            for simd in Simd::ALL.into_iter().filter(|s| s.available()) {
                let mut e = Ensemble::new(&model, &dynamics, &replicas, Some(x.clone())).unwrap();
                e.set_simd(simd).unwrap();
                let id = BenchmarkId::new(format!("{}/{}", d.name(), simd.name()), n);
                g.bench_with_input(id, &n, |b, _| b.iter(|| e.step().unwrap()));
            }
        }
    }
    g.finish();
}

criterion_group! {
    name = step;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(20);
    targets = benches
}
criterion_main!(step);
