//! `analyze` of an S-start run estimates V(φ) over the whole turn: on a synthetic run
//! directory whose φ samples exp(−V/kT) for a known V with P wells of different depths,
//! the wells and saddles of `barrier_turn` lie within 4 of their bootstrap SEs of the
//! exact ones; a symmetric lattice's report has no `barrier_turn`.

use polytube_analysis::testing::{assert_extremes_match, exact_turn_extremes};
use polytube_core::seeding::{RngCore, SeedableRng, SplitMix64};
use polytube_io::config::RunConfig;
use polytube_runs::analysis::{self, AnalysisOptions};
use std::f64::consts::TAU;
use std::path::Path;

const P: usize = 13;
const KT: f64 = 3.0;

/// V/kT: P wells, made unequal by the b cos(φ − 0.3) term.
fn v_kt(phi: f64) -> f64 {
    (phi - 0.3).cos() - (P as f64 * phi).cos()
}

fn uniform(g: &mut SplitMix64) -> f64 {
    (g.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// A run directory (time series only) of `rows` independent samples of exp(−V/kT).
fn synthetic_run(dir: &Path, start: usize, rows: usize) {
    let mut cfg = RunConfig::default();
    cfg.model.p = P;
    cfg.model.n = 5;
    cfg.model.start = start;
    cfg.dynamics.t = KT;
    cfg.dynamics.steps = rows as u64 * 10;
    cfg.output.timeseries_every = 10;
    cfg.output.trajectory_every = 0;
    std::fs::write(dir.join("config.toml"), cfg.to_toml_string().unwrap()).unwrap();
    let mut ts = polytube_io::run_files::timeseries_header(&cfg.model);
    let energies = ts.trim_end().split(',').count() - 8;
    let zeros = vec!["0"; energies].join(",");
    let mut g = SplitMix64::seed_from_u64(77);
    let mut n = 0;
    while n < rows {
        let u = TAU * uniform(&mut g);
        if uniform(&mut g) < (-(v_kt(u) + 2.0)).exp() {
            let step = n as u64 * 10;
            let (s, c) = u.sin_cos();
            ts.push_str(&format!(
                "{step},{},{zeros},3.0,{},{},9.0,{u},1.0\n",
                step as f64 * cfg.dynamics.dt,
                c,
                s
            ));
            n += 1;
        }
    }
    std::fs::write(dir.join("timeseries.csv"), ts).unwrap();
}

#[test]
fn an_s_start_run_gets_its_wells_over_the_turn() {
    let dir = tempfile::tempdir().unwrap();
    synthetic_run(dir.path(), 3, 300_000);
    let set = analysis::discover(&[dir.path().to_path_buf()]).unwrap();
    let opts = AnalysisOptions {
        skip: Some(0),
        bins: 20,
        ..AnalysisOptions::default()
    };
    let a = analysis::analyze(&set, &opts).unwrap();
    let t = a.report.barrier_turn.as_ref().unwrap_or_else(|| {
        panic!("no barrier_turn: {:?}", a.report.unavailable);
    });
    assert_eq!(
        (t.bins, t.v_kt.len(), t.bin_centres.len()),
        (20, P * 20, P * 20)
    );
    let (wells, saddles) = exact_turn_extremes(|x| KT * v_kt(x), P, 100_000);
    let h = TAU / (P * 20) as f64;
    assert_extremes_match(&t.wells, &wells, 1.0, h);
    assert_extremes_match(&t.saddles, &saddles, 1.0, h);
    // The folded estimate is still there, and the summary lists the wells.
    assert!(a.report.barrier.is_some());
    let text = analysis::summary_text(&a.report);
    eprintln!("{text}");
    assert!(text.contains("barrier over the turn: Delta E = "), "{text}");
    assert!(text.contains("  wells (V above the lowest): "), "{text}");
    assert_eq!(
        text.lines()
            .find(|l| l.starts_with("  saddles: "))
            .unwrap()
            .matches(" rad")
            .count(),
        P
    );
    let json = serde_json::to_value(&a.report).unwrap();
    assert_eq!(json["barrier_turn"]["wells"].as_array().unwrap().len(), P);

    // A symmetric lattice: no estimate over the turn, no key, no summary line.
    let sym = tempfile::tempdir().unwrap();
    synthetic_run(sym.path(), 0, 20_000);
    let set = analysis::discover(&[sym.path().to_path_buf()]).unwrap();
    let a = analysis::analyze(&set, &opts).unwrap();
    assert!(a.report.barrier_turn.is_none());
    assert!(serde_json::to_value(&a.report)
        .unwrap()
        .get("barrier_turn")
        .is_none());
    assert!(!analysis::summary_text(&a.report).contains("over the turn"));
}
