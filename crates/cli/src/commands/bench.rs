//! `polytube bench`: steps per second of the default preset, the N scan and the replicas,
//! with the GFlop/s they mean (the step's operations counted by `polytube_core::flops`)
//! and, given the core's peak, their share of it.

use anyhow::Result;
use clap::Args;
use polytube_core::dynamics::Simulation;
use polytube_core::ensemble::lanes_for;
use polytube_core::flops::step_flops;
use polytube_core::{Diagonals, DynamicsParams, Ensemble, ModelParams, Precision, Simd};
use polytube_io::error::InputError;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// Arguments of `polytube bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Measured steps per point (after a warm-up of a tenth of it).
    #[arg(long, default_value_t = 20_000)]
    pub steps: u64,
    /// Sections N of the scan.
    #[arg(long, value_delimiter = ',', default_value = "5,10,20,40,80,160")]
    pub scan: Vec<usize>,
    /// Skip the N scan and the replica measurement.
    #[arg(long)]
    pub quick: bool,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// The peak double-precision GFlop/s of one core of this machine (its clock × FMA
    /// units × lanes × 2), to report each case's share of it (mixed-precision cases
    /// against twice it, the single-precision peak).
    #[arg(long)]
    pub peak: Option<f64>,
}

/// One measurement.
#[derive(Debug, Clone, Serialize)]
pub struct Point {
    /// What was measured.
    pub case: String,
    /// Sections.
    pub n: usize,
    /// Replicas advanced.
    pub replicas: usize,
    /// Threads used.
    pub threads: usize,
    /// The force kernel's arithmetic: `f64` or `mixed`.
    pub precision: &'static str,
    /// Steps per second (replica-steps per second when replicas > 1).
    pub steps_per_second: f64,
    /// Microseconds per step of one replica on one thread.
    pub us_per_step: f64,
    /// Floating-point operations of one replica-step (forces and integrator, counted by
    /// `polytube_core::flops`).
    pub flops_per_step: u64,
    /// GFlop/s per thread: `flops_per_step` × steps/s / threads.
    pub gflops_per_thread: f64,
    /// `gflops_per_thread` over `--peak` (twice it for mixed precision), when given.
    pub share_of_peak: Option<f64>,
}

fn model(n: usize, d: Diagonals) -> ModelParams {
    ModelParams {
        n,
        diagonals: d,
        ..ModelParams::default()
    }
}

fn dynamics() -> DynamicsParams {
    DynamicsParams {
        clamp_rings: 2,
        ..DynamicsParams::default()
    }
}

/// Steps per second of one replica on this thread, its kernel in `precision`.
pub fn measure(model: &ModelParams, steps: u64, replica: u64, precision: Precision) -> Result<f64> {
    let d = DynamicsParams {
        precision,
        ..dynamics()
    };
    let mut sim = Simulation::new(model, &d, replica, None)?;
    sim.run(steps / 10 + 1)?;
    let t = Instant::now();
    sim.run(steps)?;
    Ok(steps as f64 / t.elapsed().as_secs_f64())
}

/// Runs `polytube bench`.
pub fn bench(args: &BenchArgs) -> Result<()> {
    if args.steps == 0 {
        return Err(InputError::new("--steps must be at least 1").into());
    }
    if let Some(n) = args.scan.iter().find(|&&n| n == 0) {
        return Err(InputError::new(format!("--scan {n}: N must be at least 1")).into());
    }
    if let Some(p) = args.peak.filter(|p| !(p.is_finite() && *p > 0.0)) {
        return Err(InputError::new(format!("--peak {p}: must be a positive GFlop/s")).into());
    }
    let mut points = Vec::new();
    let mut push = |case: &str,
                    precision: Precision,
                    m: &ModelParams,
                    replicas: usize,
                    threads: usize,
                    sps: f64| {
        let flops = step_flops(m, &dynamics())?.total();
        let gflops = flops as f64 * sps / threads as f64 / 1e9;
        // Single precision has twice the lanes, so twice the peak of double.
        let peak = args.peak.map(|p| match precision {
            Precision::F64 => p,
            Precision::Mixed => 2.0 * p,
        });
        let p = Point {
            case: case.to_string(),
            n: m.n,
            replicas,
            threads,
            precision: precision.name(),
            steps_per_second: sps,
            us_per_step: 1e6 * threads as f64 / sps,
            flops_per_step: flops,
            gflops_per_thread: gflops,
            share_of_peak: peak.map(|peak| gflops / peak),
        };
        if !args.json {
            let share = p
                .share_of_peak
                .map_or(String::new(), |s| format!(" ({:.1} % of peak)", 100.0 * s));
            println!(
                "{:<42} N = {:>3}  {:>10.0} steps/s  {:>8.2} µs/step  steps/s × N = {:.3e}  {:>6.2} GFlop/s{share}",
                p.case,
                m.n,
                sps,
                p.us_per_step,
                sps * m.n as f64,
                gflops
            );
        }
        points.push(p);
        Ok::<(), anyhow::Error>(())
    };
    for precision in [Precision::F64, Precision::Mixed] {
        for d in [Diagonals::Zigzag, Diagonals::Crossed] {
            let m = model(20, d);
            let sps = measure(&m, args.steps, 0, precision)?;
            let case = format!("default preset, {}, {}", d.name(), precision.name());
            push(&case, precision, &m, 1, 1, sps)?;
        }
    }
    if !args.quick {
        for &n in &args.scan {
            let steps = (args.steps * 20 / n as u64).max(100);
            let m = model(n, Diagonals::Zigzag);
            let sps = measure(&m, steps, 0, Precision::F64)?;
            push("N scan, zigzag", Precision::F64, &m, 1, 1, sps)?;
        }
        let lanes = polytube_core::ensemble::LANES;
        for d in [Diagonals::Zigzag, Diagonals::Crossed] {
            for precision in [Precision::F64, Precision::Mixed] {
                let width = lanes_for(precision);
                let dyn_p = DynamicsParams {
                    precision,
                    ..dynamics()
                };
                for simd in Simd::ALL.into_iter().filter(|s| s.available()) {
                    let reps: Vec<u64> = (0..width as u64).collect();
                    let mut ens = Ensemble::new(&model(20, d), &dyn_p, &reps, None)?;
                    ens.set_simd(simd)?;
                    ens.run(args.steps / 10 + 1)?;
                    let t = Instant::now();
                    ens.run(args.steps)?;
                    let sps = (reps.len() as u64 * args.steps) as f64 / t.elapsed().as_secs_f64();
                    push(
                        &format!(
                            "{width} replicas in {} lanes, {}, {}",
                            simd.name(),
                            d.name(),
                            precision.name()
                        ),
                        precision,
                        &model(20, d),
                        reps.len(),
                        1,
                        sps,
                    )?;
                }
            }
        }
        let threads = rayon::current_num_threads();
        let zigzag = model(20, Diagonals::Zigzag);
        let t = Instant::now();
        let reps = 2 * threads;
        (0..reps)
            .into_par_iter()
            .map(|r| {
                let mut sim = Simulation::new(&zigzag, &dynamics(), r as u64, None)?;
                sim.run(args.steps)?;
                Ok(())
            })
            .collect::<Result<Vec<()>>>()?;
        let sps = (reps as u64 * args.steps) as f64 / t.elapsed().as_secs_f64();
        push(
            &format!("{reps} replicas on {threads} threads"),
            Precision::F64,
            &zigzag,
            reps,
            threads,
            sps,
        )?;
        let t = Instant::now();
        let reps = lanes * threads;
        (0..threads)
            .into_par_iter()
            .map(|k| {
                let ids: Vec<u64> = (0..lanes).map(|l| (k * lanes + l) as u64).collect();
                let mut ens = Ensemble::new(&zigzag, &dynamics(), &ids, None)?;
                ens.run(args.steps)?;
                Ok(())
            })
            .collect::<Result<Vec<()>>>()?;
        let sps = (reps as u64 * args.steps) as f64 / t.elapsed().as_secs_f64();
        push(
            &format!(
                "{reps} replicas in {} lanes on {threads} threads",
                Simd::detect().name()
            ),
            Precision::F64,
            &zigzag,
            reps,
            threads,
            sps,
        )?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&points)?);
    }
    Ok(())
}
