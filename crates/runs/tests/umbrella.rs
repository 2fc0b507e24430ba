//! Umbrella sampling on the lattice at a small, cheap point (N = 4, T = 3): the windows'
//! restraint acts on the φ the time series records, and WHAM's V(φ) agrees with the plain
//! histogram of an unbiased run within their bootstrap errors. Fixed seeds.

use polytube_analysis::observables::wham::{wham, UmbrellaWindow, WhamOptions, WhamRange};
use polytube_io::config::RunConfig;
use polytube_runs::launch::ensure_run;
use polytube_runs::progress::Silent;
use polytube_runs::umbrella::{self, UmbrellaPlan};

const PLAN: &str = r#"
name = "u4"
base = "wobble"
windows = 8
k = 800.0
steps = 8000
bins = 10
seed = 3
[set]
"model.N" = 4
"dynamics.T" = 3.0
"output.trajectory_every" = 0
"output.timeseries_every" = 10
"output.checkpoint_seconds" = 0
"#;

#[test]
fn umbrella_windows_and_the_plain_histogram_agree_on_a_small_tube() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = UmbrellaPlan::from_text(PLAN, "u4.toml", tmp.path(), "u4").unwrap();
    let out = tmp.path().join("u4");
    let sweep = umbrella::setup(&plan, Some(&out)).unwrap();
    let report = umbrella::run_windows(&sweep, None, &Silent).unwrap();
    assert!(report.failed.is_empty(), "{:?}", report.failed);

    // The plain run: as many steps as all windows together.
    let mut cfg = RunConfig::resolve_text(
        None,
        Some("wobble"),
        &[
            "model.N=4",
            "dynamics.T=3.0",
            "dynamics.steps=64000",
            "dynamics.seed=9",
            "output.trajectory_every=0",
            "output.timeseries_every=10",
            "output.checkpoint_seconds=0",
        ],
    )
    .unwrap();
    cfg.output.progress = false;
    let plain = tmp.path().join("plain");
    ensure_run(&plain, &cfg, 1, None, &Silent).unwrap();

    let r = umbrella::analyze(&out, std::slice::from_ref(&plain)).unwrap();
    assert_eq!(r.windows.len(), 8);
    assert_eq!(r.steps_total, 64_000);
    // The restraint holds each window's recorded φ near its φ0: within the window's
    // spacing (σ = √(T/k) = 0.06 rad is about the spacing 0.06 rad).
    let spacing = std::f64::consts::TAU / 13.0 / 8.0;
    for w in &r.windows {
        let (phi, _) = umbrella::read_phi(&w.dir.join("timeseries.csv")).unwrap();
        let mean = phi[phi.len() / 10..]
            .iter()
            .map(|p| polytube_core::bias::wrap_pi(p - w.phi0))
            .sum::<f64>()
            / (phi.len() - phi.len() / 10) as f64;
        assert!(
            mean.abs() < spacing,
            "window at {}: ⟨φ − φ0⟩ = {mean}",
            w.phi0
        );
    }
    let p = r.plain.as_ref().unwrap();
    let e = p
        .estimate
        .as_ref()
        .expect("the plain histogram fills every bin here");
    // ΔE agrees within three combined SEs.
    let se = (r.delta_e.se.unwrap().powi(2) + e.delta_e.se.unwrap().powi(2)).sqrt();
    assert!(se > 0.0 && se < 1.0, "SE {se}");
    assert!(
        (r.delta_e.value - e.delta_e.value).abs() < 3.0 * se,
        "umbrella ΔE = {} ± {}, plain {} ± {}",
        r.delta_e.value,
        r.delta_e.se.unwrap(),
        e.delta_e.value,
        e.delta_e.se.unwrap()
    );
    // And so does the profile, bin by bin (χ² per degree of freedom after the best
    // offset; the plain V's SE per bin is ≈ kT/√count).
    let kt = r.t;
    let total: u64 = e.counts.iter().sum();
    let plain_v: Vec<f64> = e.v_kt.iter().map(|v| v * kt).collect();
    let plain_se: Vec<f64> = e
        .counts
        .iter()
        .map(|&c| kt * (1.0 / c as f64 - 1.0 / total as f64).max(0.0).sqrt())
        .collect();
    // Block correlation inflates the plain variance by the block length over the
    // integrated correlation time; use the block bootstrap's ratio for ΔE as that factor.
    let naive_de = kt * (2.0 / e.counts.iter().copied().min().unwrap() as f64).sqrt();
    let inflation = (e.delta_e.se.unwrap() / naive_de).max(1.0);
    let chi2_per_dof = |v: &[f64], v_se: &[f64]| {
        let w: Vec<f64> = v_se
            .iter()
            .zip(&plain_se)
            .map(|(a, b)| 1.0 / (a * a + (inflation * b).powi(2)))
            .collect();
        let diff: Vec<f64> = v.iter().zip(&plain_v).map(|(a, b)| a - b).collect();
        let c = diff.iter().zip(&w).map(|(d, w)| d * w).sum::<f64>() / w.iter().sum::<f64>();
        let chi2: f64 = diff.iter().zip(&w).map(|(d, w)| w * (d - c).powi(2)).sum();
        chi2 / (diff.len() - 1) as f64
    };
    let chi = chi2_per_dof(&r.wham.v, &r.wham.v_se);
    // The check can fail: the same windows pooled without WHAM's reweighting (as if
    // k = 0) give a profile the plain histogram rejects. (The barrier here is small,
    // ΔE ≈ 0.1–0.4 kB·T0 ≪ kT, so subtler errors are left to the ring-model tests of
    // polytube-analysis and to the bias's force test.)
    let wrong: Vec<UmbrellaWindow> = r
        .windows
        .iter()
        .map(|w| {
            let (phi, _) = umbrella::read_phi(&w.dir.join("timeseries.csv")).unwrap();
            UmbrellaWindow {
                phi0: w.phi0,
                k: 0.0,
                samples: phi[phi.len() / 10..].to_vec(),
            }
        })
        .collect();
    let mut opts = WhamOptions::new(13, kt, WhamRange::Period { start: 0.0 });
    opts.bins_per_period = 10;
    let bad = wham(&wrong, &opts).unwrap();
    let chi_bad = chi2_per_dof(&bad.v, &bad.v_se);
    eprintln!(
        "umbrella ΔE = {:.3} ± {:.3}, plain {:.3} ± {:.3}; χ²/dof = {chi:.2} (pooled without reweighting: {chi_bad:.2})",
        r.delta_e.value, r.delta_e.se.unwrap(), e.delta_e.value, e.delta_e.se.unwrap()
    );
    assert!(chi < 3.0, "χ²/dof = {chi}");
    assert!(
        chi_bad > 3.0,
        "χ²/dof pooled without reweighting = {chi_bad}"
    );
}

const TURN_PLAN: &str = r#"
name = "t2"
base = "microtubule-13-3"
windows = 24
range = "turn"
k = 30.0
steps = 10000
bins = 7
seed = 5
[set]
"model.N" = 6
"dynamics.T" = 3.0
"output.trajectory_every" = 0
"output.timeseries_every" = 10
"output.checkpoint_seconds" = 0
"#;

/// Windows around the whole circle of a 13_3 tube, joined over the turn: V on all P·B bins
/// of [0, 2π) and the P wells and saddles, written into `umbrella.json`. (The seam gives
/// this short tube one preferred bending direction, tens of kB·T0 deep: its "wells" are
/// mostly the lowest points of their periods, not minima of V.)
#[test]
fn a_turn_plan_on_a_seamed_lattice_writes_its_wells() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = UmbrellaPlan::from_text(TURN_PLAN, "t2.toml", tmp.path(), "t2").unwrap();
    assert_eq!(plan.range, WhamRange::Turn);
    let out = tmp.path().join("t2");
    let sweep = umbrella::setup(&plan, Some(&out)).unwrap();
    let report = umbrella::run_windows(&sweep, None, &Silent).unwrap();
    assert!(report.failed.is_empty(), "{:?}", report.failed);
    let r = umbrella::analyze(&out, &[]).unwrap();
    let w = &r.wham;
    assert_eq!((r.p, w.v.len(), w.bin_centres.len()), (13, 13 * 7, 13 * 7));
    assert_eq!((w.wells.len(), w.saddles.len()), (13, 13));
    let tau = std::f64::consts::TAU;
    for (m, (well, saddle)) in w.wells.iter().zip(&w.saddles).enumerate() {
        assert!((0.0..tau).contains(&well.phase.value), "{m}: {well:?}");
        assert!(well.v.value >= 0.0 && well.v.se.unwrap().is_finite());
        // Each saddle is above the wells beside it.
        let next = &w.wells[(m + 1) % 13];
        assert!(
            saddle.v.value >= well.v.value.max(next.v.value),
            "{m}: {w:?}"
        );
    }
    assert_eq!(
        w.wells
            .iter()
            .map(|x| x.v.value)
            .fold(f64::INFINITY, f64::min),
        0.0
    );
    let path = umbrella::write_report(&out, &r).unwrap();
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(j["wham"]["wells"].as_array().unwrap().len(), 13);
    assert_eq!(j["wham"]["saddles"].as_array().unwrap().len(), 13);
    assert!(j["wham"]["wells"][0]["v"]["se"].as_f64().is_some());
}

#[test]
fn the_plan_range_is_period_circle_or_turn() {
    let tmp = tempfile::tempdir().unwrap();
    let parse = |body: &str| UmbrellaPlan::from_text(body, "r.toml", tmp.path(), "r");
    let base = "windows = 4\nk = 5.0\n";
    for (range, want) in [
        ("period", WhamRange::Period { start: 0.0 }),
        ("circle", WhamRange::Circle),
        ("turn", WhamRange::Turn),
    ] {
        let p = parse(&format!("{base}range = \"{range}\"\n")).unwrap();
        assert_eq!(p.range, want);
    }
    for (body, needle) in [
        (
            "range = \"turns\"\n",
            "range = \"turns\": expected \"period\", \"circle\" or \"turn\"",
        ),
        (
            "range = \"turn\"\nstart = 1.0\n",
            "start: only with range = \"period\"",
        ),
    ] {
        let e = parse(&format!("{base}{body}")).unwrap_err().to_string();
        assert!(e.contains(needle) && !e.contains('\n'), "{e}");
    }
}
