//! `polytube analyze` end to end: on the output of short `polytube run`s (one run, two
//! replicas), every key of analysis.json is present and finite or null with a reason, the
//! figures are valid PNG and SVG, bad inputs exit with status 2 and one line; and the
//! pipeline on a synthetic run directory (a Brownian φ of known D, rigid arcs of known κ)
//! recovers D and κ within their own error bars.

mod common;
use common::{assert_input_error, polytube, stderr};
use polytube_core::seeding::{RngCore, SeedableRng, SplitMix64};

use polytube_io::config::RunConfig;
use polytube_io::xyz::{format_frame, FrameOut, Precision, Species};
use polytube_runs::analysis::{self, AnalysisOptions};
use serde_json::Value;
use std::path::Path;
use std::process::Output;

fn assert_ok(o: &Output) {
    assert!(o.status.success(), "status {:?}: {}", o.status, stderr(o));
}

/// A short clamped run (the default preset, N sections) into `dir`.
fn short_run(dir: &Path, n: usize, steps: u64, extra: &[&str]) {
    let mut args: Vec<String> = vec![
        "run".into(),
        "--set".into(),
        format!("model.N={n}"),
        "--set".into(),
        format!("dynamics.steps={steps}"),
        "--set".into(),
        "output.trajectory_every=100".into(),
        "--set".into(),
        "output.timeseries_every=10".into(),
        "--set".into(),
        "output.progress=false".into(),
        "--out".into(),
        dir.to_string_lossy().into_owned(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    assert_ok(&polytube(&a));
}

fn get<'a>(v: &'a Value, path: &str) -> &'a Value {
    let mut cur = v;
    for k in path.split('.') {
        cur = cur
            .get(k)
            .unwrap_or_else(|| panic!("analysis.json has no key `{path}` (stops at `{k}`)"));
    }
    cur
}

fn num(v: &Value, path: &str) -> f64 {
    get(v, path)
        .as_f64()
        .unwrap_or_else(|| panic!("`{path}` is not a number: {}", get(v, path)))
}

/// Every null in the report has a reason in `unavailable` under its own path or a parent.
fn check_nulls(v: &Value, path: &str, reasons: &serde_json::Map<String, Value>) {
    match v {
        Value::Null => {
            let mut p = path.to_string();
            loop {
                if reasons.contains_key(&p) {
                    return;
                }
                match p.rfind('.') {
                    Some(i) => p.truncate(i),
                    None => panic!("`{path}` is null without a reason in `unavailable`"),
                }
            }
        }
        Value::Object(m) => {
            for (k, x) in m {
                let child = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                check_nulls(x, &child, reasons);
            }
        }
        // Arrays hold data (curves, counts): nulls there are bugs (NaN that serde turned
        // into null), so they count as reasonless.
        Value::Array(a) => {
            for x in a {
                assert!(!x.is_null(), "`{path}` holds a null entry");
                if x.is_object() {
                    check_nulls(x, path, reasons);
                }
            }
        }
        Value::Number(n) => assert!(n.as_f64().is_some_and(f64::is_finite), "`{path}`"),
        _ => {}
    }
}

/// The keys every analysis.json has (their value may be null with a reason).
const KEYS: &[&str] = &[
    "format",
    "inputs.replicas",
    "inputs.model",
    "inputs.dynamics",
    "inputs.sample_dt",
    "inputs.frame_dt",
    "inputs.options.bins",
    "samples.timeseries",
    "samples.frames",
    "end_point",
    "diffusion",
    "barrier",
    "transitions",
    "curvature",
    "deflection",
    "kink_density",
    "kinks",
    "conformation",
    "rotor",
    "scaled_mobility",
    "plots",
    "unavailable",
    "warnings",
];

/// Keys inside sections, checked when the section itself is not null.
const SECTION_KEYS: &[(&str, &[&str])] = &[
    ("end_point", &["rho", "z", "samples"]),
    (
        "diffusion",
        &[
            "d_phi",
            "mobility",
            "fit_t_min",
            "fit_t_max",
            "fit_lags",
            "blocks",
            "curve",
        ],
    ),
    (
        "barrier",
        &[
            "delta_e_kt",
            "delta_e",
            "phase_min",
            "phase_max",
            "v_kt",
            "counts",
            "block_len",
        ],
    ),
    ("transitions", &["half_width", "frames", "timeseries_rows"]),
    ("curvature", &["kappa", "kappa_quadratic", "frames"]),
    ("deflection", &["s", "all", "transition", "model"]),
    ("kink_density", &["p", "p1", "delta_e"]),
    (
        "kinks",
        &[
            "threshold",
            "all",
            "transition",
            "transition_to_all",
            "delta_e",
            "delta_e_kt",
            "per_ring",
            "per_ring_transition",
        ],
    ),
    (
        "conformation",
        &[
            "fractions",
            "curved_per_ring",
            "zigzag",
            "twist",
            "coherence_length",
            "correlation",
        ],
    ),
    ("rotor", &["d_phi0", "d_tilde0", "d_phi_with_barrier"]),
    ("scaled_mobility", &["d_tilde", "ratio_to_rotor"]),
];

const STEMS: &[&str] = &[
    "phi_t",
    "endpoint",
    "msd",
    "barrier",
    "deflection",
    "kymograph",
    "kinks",
];

/// Checks the keys, the nulls, the figures; returns the parsed report.
fn check_report(out: &Path) -> Value {
    let text = std::fs::read_to_string(out.join("analysis.json")).expect("analysis.json");
    let v: Value = serde_json::from_str(&text).expect("valid JSON");
    assert_eq!(get(&v, "format"), "polytube-analysis/1");
    for k in KEYS {
        get(&v, k);
    }
    for (section, keys) in SECTION_KEYS {
        if !get(&v, section).is_null() {
            for k in *keys {
                get(&v, &format!("{section}.{k}"));
            }
        }
    }
    let reasons = get(&v, "unavailable")
        .as_object()
        .expect("an object")
        .clone();
    assert!(reasons
        .values()
        .all(|r| r.as_str().is_some_and(|s| !s.is_empty())));
    check_nulls(&v, "", &reasons);
    let plots: Vec<&str> = get(&v, "plots")
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap())
        .collect();
    // The kink tracks need a kink in the window: drawn, or missing with the reason.
    assert!(
        plots.contains(&"kink_tracks.png") || reasons.contains_key("plots.kink_tracks"),
        "{plots:?}"
    );
    for stem in STEMS {
        let (png, svg) = (format!("{stem}.png"), format!("{stem}.svg"));
        assert!(
            plots.contains(&png.as_str()) && plots.contains(&svg.as_str()),
            "{stem}: {plots:?}"
        );
        let bytes = std::fs::read(out.join(&png)).unwrap();
        assert!(
            bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
            "{png} is not a PNG"
        );
        let s = std::fs::read_to_string(out.join(&svg)).unwrap();
        let s = s.trim_start();
        assert!(s.starts_with("<svg") || s.starts_with("<?xml"), "{svg}");
    }
    v
}

/// The figures and the report share one φ origin, [−π/P, π/P) with 0 on a protofilament;
/// labels write τ and φ; the kymograph says how its rows are laid out; `kinks` shows the
/// transition states when there are any.
fn check_figure_conventions(out: &Path, v: &Value) {
    let svg = |stem: &str| std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
    let p = num(v, "inputs.model.P");
    let half = std::f64::consts::PI / p;
    let centres: Vec<f64> = get(v, "barrier.bin_centres")
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(centres.windows(2).all(|w| w[0] < w[1]), "{centres:?}");
    assert!(
        centres.iter().all(|&c| (-half..half).contains(&c)),
        "{centres:?}"
    );
    for key in ["barrier.phase_min.value", "barrier.phase_max.value"] {
        assert!((-half..half).contains(&num(v, key)), "{key}");
    }
    assert!(svg("barrier").contains("[−π/P, π/P)"));
    let phi_t = svg("phi_t");
    assert!(
        phi_t.contains("φ(t)") && phi_t.contains("t (τ)"),
        "phi_t.svg"
    );
    for stem in ["phi_t", "msd", "kymograph", "kinks", "deflection"] {
        let s = svg(stem);
        assert!(
            !s.contains("tau") && !s.contains("phi"),
            "{stem}.svg writes tau or phi"
        );
    }
    assert!(svg("kymograph").contains("n·P + j"));
    let with_ts = !get(v, "kinks.transition").is_null();
    assert_eq!(get(v, "kinks.per_ring_transition").is_null(), !with_ts);
    assert_eq!(svg("kinks").contains("transition states"), with_ts);
}

#[test]
fn analyze_a_short_run_and_two_replicas() {
    let d = tempfile::tempdir().unwrap();
    let (n, steps) = (4usize, 30_000u64);
    let run = d.path().join("run");
    short_run(&run, n, steps, &[]);
    let o = polytube(&["analyze", run.to_str().unwrap(), "--json"]);
    assert_ok(&o);
    let printed: Value = serde_json::from_slice(&o.stdout).expect("--json prints JSON");
    let v = check_report(&run.join("analysis"));
    assert_eq!(printed, v, "--json prints what analysis.json holds");

    // The default skip is 10 % of the recorded steps; rows every 10 steps, frames every 100.
    let skip = steps / 10;
    let rep = &get(&v, "inputs.replicas").as_array().unwrap()[0];
    assert_eq!(rep["skip_steps"].as_u64(), Some(skip));
    let rows = ((steps - skip) / 10 + 1) as f64;
    let frames = ((steps - skip) / 100 + 1) as f64;
    assert_eq!(num(&v, "samples.timeseries"), rows);
    assert_eq!(num(&v, "samples.frames"), frames);
    assert_eq!(num(&v, "curvature.frames"), frames);
    assert_eq!(get(&v, "deflection.s").as_array().unwrap().len(), 2 * n + 1);
    assert_eq!(
        get(&v, "deflection.all.rms").as_array().unwrap().len(),
        2 * n + 1
    );
    // A thermal run moves: D_φ and κ are positive; ΔE ≥ 0; ring fractions sum to 1.
    assert!(num(&v, "diffusion.d_phi.value") > 0.0);
    assert!(num(&v, "curvature.kappa.value") > 0.0);
    assert!(num(&v, "barrier.delta_e_kt.value") >= 0.0);
    let sum: f64 = ["cylinder", "partial", "full"]
        .iter()
        .map(|k| num(&v, &format!("conformation.fractions.{k}.value")))
        .sum();
    assert!((sum - 1.0).abs() < 1e-9, "{sum}");
    let t_frames = num(&v, "transitions.frames");
    assert!(t_frames <= frames);
    check_figure_conventions(&run.join("analysis"), &v);
    // Counted kinks: per-ring counts add up to ⟨K⟩, P ≤ ⟨K⟩, P₁ ∈ [0, 1], and ΔE is the
    // two-state formula's.
    let mean_k = num(&v, "kinks.all.mean_kinks.value");
    let per_ring: f64 = get(&v, "kinks.per_ring")
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .sum();
    assert!((per_ring - mean_k).abs() < 1e-9, "{per_ring} vs {mean_k}");
    assert_eq!(get(&v, "kinks.per_ring").as_array().unwrap().len(), n);
    let p_any = num(&v, "kinks.all.p.value");
    assert!((0.0..=1.0).contains(&p_any) && p_any <= mean_k + 1e-12);
    assert_eq!(num(&v, "kinks.all.frames"), frames);
    if !get(&v, "kinks.delta_e").is_null() {
        let p1 = num(&v, "kinks.all.p1.value");
        let kt = num(&v, "inputs.dynamics.T");
        let de = num(&v, "kinks.delta_e.value");
        assert!((de - kt * ((1.0 - p1) / p1).ln()).abs() < 1e-9 * de.abs().max(1.0));
    }
    assert!((num(&v, "inputs.s_curved") + 0.5892).abs() < 1e-3);

    assert_eq!(get(&v, "kinks.orientation"), "classified");
    assert_eq!(num(&v, "kinks.threshold"), 0.75);
    // The weighted orientations and another threshold are what the report says it used.
    let o = polytube(&[
        "analyze",
        run.to_str().unwrap(),
        "--json",
        "--out",
        d.path().join("w").to_str().unwrap(),
        "--kink-orientation",
        "weighted",
        "--kink-threshold",
        "0.9",
    ]);
    assert_ok(&o);
    let w: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(get(&w, "kinks.orientation"), "weighted");
    assert_eq!(num(&w, "kinks.threshold"), 0.9);
    assert_eq!(num(&w, "kinks.all.frames"), frames);
    assert_eq!(
        get(&w, "diffusion"),
        get(&v, "diffusion"),
        "only the kinks change"
    );

    // The human summary: exit 0, a few lines, no JSON.
    let o = polytube(&[
        "analyze",
        run.to_str().unwrap(),
        "--out",
        d.path().join("h").to_str().unwrap(),
    ]);
    assert_ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("D_phi") && text.contains("kappa") && !text.trim_start().starts_with('{')
    );

    // Two replicas, by their parent directory and by naming both: the same pooled numbers.
    let reps = d.path().join("reps");
    short_run(&reps, n, 20_000, &["--replicas", "2"]);
    let out1 = d.path().join("a1");
    assert_ok(&polytube(&[
        "analyze",
        reps.to_str().unwrap(),
        "--out",
        out1.to_str().unwrap(),
    ]));
    let v1 = check_report(&out1);
    assert_eq!(get(&v1, "inputs.replicas").as_array().unwrap().len(), 2);
    assert_eq!(
        num(&v1, "samples.timeseries"),
        2.0 * (18_000 / 10 + 1) as f64
    );
    assert_eq!(num(&v1, "diffusion.blocks"), 20.0);
    let out2 = d.path().join("a2");
    let r0 = reps.join("replica-000");
    let r1 = reps.join("replica-001");
    assert_ok(&polytube(&[
        "analyze",
        r0.to_str().unwrap(),
        r1.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
    ]));
    let v2 = check_report(&out2);
    for k in ["diffusion.d_phi", "curvature.kappa", "samples.frames"] {
        assert_eq!(get(&v1, k), get(&v2, k), "{k}");
    }
    // A replica differs from the other: pooling is not a copy of one of them.
    let out3 = d.path().join("a3");
    assert_ok(&polytube(&[
        "analyze",
        r0.to_str().unwrap(),
        "--out",
        out3.to_str().unwrap(),
    ]));
    let v3 = check_report(&out3);
    assert_eq!(
        num(&v3, "samples.timeseries") * 2.0,
        num(&v1, "samples.timeseries")
    );
    assert_ne!(get(&v3, "diffusion.d_phi"), get(&v1, "diffusion.d_phi"));
}

#[test]
fn options_change_what_is_computed() {
    let d = tempfile::tempdir().unwrap();
    let run = d.path().join("run");
    short_run(&run, 3, 20_000, &[]);
    let out = d.path().join("o");
    let o = polytube(&[
        "analyze",
        run.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--skip",
        "0",
        "--bins",
        "13",
        "--t-min",
        "0.05",
        "--t-max",
        "0.5",
    ]);
    assert_ok(&o);
    let v = check_report(&out);
    assert_eq!(num(&v, "samples.timeseries"), 2001.0);
    assert_eq!(num(&v, "samples.frames"), 201.0);
    assert!((num(&v, "diffusion.fit_t_min") - 0.05).abs() < 1e-12);
    assert!((num(&v, "diffusion.fit_t_max") - 0.5).abs() < 1e-12);
    if !get(&v, "barrier").is_null() {
        assert_eq!(get(&v, "barrier.v_kt").as_array().unwrap().len(), 13);
    }
    // Without a trajectory, or at T = 0, what cannot be computed is null with a reason,
    // and the figures that have no data are listed as such; nothing fails.
    let notraj = d.path().join("notraj");
    short_run(&notraj, 3, 5000, &["--set", "output.trajectory_every=0"]);
    let o = polytube(&["analyze", notraj.to_str().unwrap(), "--json"]);
    assert_ok(&o);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let reasons = get(&v, "unavailable").as_object().unwrap().clone();
    check_nulls(&v, "", &reasons);
    for k in [
        "curvature",
        "deflection",
        "conformation",
        "rotor",
        "inputs.frame_dt",
    ] {
        assert!(get(&v, k).is_null(), "{k}");
    }
    assert!(reasons.contains_key("plots.kymograph") && reasons.contains_key("plots.deflection"));
    assert!(!get(&v, "diffusion").is_null());
    let cold = d.path().join("cold");
    short_run(&cold, 3, 3000, &["--set", "dynamics.T=0"]);
    let o = polytube(&["analyze", cold.to_str().unwrap(), "--json"]);
    assert_ok(&o);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let reasons = get(&v, "unavailable").as_object().unwrap().clone();
    check_nulls(&v, "", &reasons);
    for k in [
        "barrier",
        "transitions",
        "diffusion.mobility",
        "kink_density",
        "rotor",
    ] {
        assert!(get(&v, k).is_null(), "{k}");
    }
    assert!(reasons["barrier"].as_str().unwrap().contains("T = 0"));
    assert!(get(&v, "warnings").to_string().contains("on the axis"));

    // A replica that the skip empties adds nothing and says so; the other is analysed.
    let tiny = d.path().join("tiny");
    short_run(&tiny, 3, 3000, &[]);
    let o = polytube(&[
        "analyze",
        run.to_str().unwrap(),
        tiny.to_str().unwrap(),
        "--skip",
        "5000",
        "--json",
        "--out",
        d.path().join("o2").to_str().unwrap(),
    ]);
    assert_ok(&o);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    check_nulls(&v, "", get(&v, "unavailable").as_object().unwrap());
    assert!(get(&v, "warnings").to_string().contains("adds nothing"));
    assert_eq!(num(&v, "samples.timeseries"), 1501.0);
    assert!(!get(&v, "diffusion").is_null());

    // Skipping everything leaves nothing to analyse: a bad --skip is an input error.
    let o = polytube(&["analyze", run.to_str().unwrap(), "--skip", "10000000"]);
    assert_input_error(&o, "--skip");
}

#[test]
fn bad_inputs_exit_2_with_one_line() {
    let d = tempfile::tempdir().unwrap();
    let p = |x: &Path| x.to_string_lossy().into_owned();
    let missing = d.path().join("nope");
    assert_input_error(&polytube(&["analyze", &p(&missing)]), "no such directory");

    let empty = d.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    assert_input_error(&polytube(&["analyze", &p(&empty)]), "timeseries.csv");

    let a = d.path().join("a");
    let b = d.path().join("b");
    short_run(&a, 3, 2000, &[]);
    short_run(&b, 4, 2000, &[]);
    assert_input_error(&polytube(&["analyze", &p(&a), &p(&b)]), "model.N differs");
    assert_input_error(&polytube(&["analyze", &p(&a), &p(&a)]), "given twice");
    let c = d.path().join("c");
    short_run(&c, 3, 2000, &["--set", "dynamics.T=5"]);
    assert_input_error(
        &polytube(&["analyze", &p(&a), &p(&c)]),
        "dynamics.T differs",
    );

    assert_input_error(&polytube(&["analyze", &p(&a), "--bins", "3"]), "--bins");
    assert_eq!(
        polytube(&["analyze", &p(&a), "--kink-orientation", "sideways"])
            .status
            .code(),
        Some(2)
    );
    for t in ["0.5", "1.5", "NaN"] {
        assert_input_error(
            &polytube(&["analyze", &p(&a), "--kink-threshold", t]),
            "--kink-threshold",
        );
    }
    assert_input_error(
        &polytube(&["analyze", &p(&a), "--t-min", "2", "--t-max", "1"]),
        "--t-min",
    );
    // --t-min without --t-max is a usage error (clap's, several lines).
    assert_eq!(
        polytube(&["analyze", &p(&a), "--t-min", "1"]).status.code(),
        Some(2)
    );

    // A run directory without a config, and a time series with a bad row.
    let noconf = d.path().join("noconf");
    std::fs::create_dir(&noconf).unwrap();
    std::fs::copy(a.join("timeseries.csv"), noconf.join("timeseries.csv")).unwrap();
    assert_input_error(&polytube(&["analyze", &p(&noconf)]), "config.toml");
    let bad = d.path().join("bad");
    std::fs::create_dir(&bad).unwrap();
    std::fs::copy(a.join("config.toml"), bad.join("config.toml")).unwrap();
    let ts = std::fs::read_to_string(a.join("timeseries.csv")).unwrap();
    let mut lines: Vec<&str> = ts.lines().collect();
    lines[5] = "50,garbage";
    std::fs::write(bad.join("timeseries.csv"), lines.join("\n") + "\n").unwrap();
    assert_input_error(&polytube(&["analyze", &p(&bad)]), "timeseries.csv:6");
    // A gap in the steps.
    lines[5] = lines[6];
    std::fs::write(bad.join("timeseries.csv"), lines.join("\n") + "\n").unwrap();
    assert_input_error(&polytube(&["analyze", &p(&bad)]), "timeseries_every");
    // A header without phi.
    std::fs::write(bad.join("timeseries.csv"), "step,X,Y,Z\n0,0,0,0\n").unwrap();
    assert_input_error(&polytube(&["analyze", &p(&bad)]), "`phi`");
    // A trajectory with a wrong vertex count.
    std::fs::copy(a.join("timeseries.csv"), bad.join("timeseries.csv")).unwrap();
    std::fs::write(bad.join("trajectory.xyz"), "2\nStep=0\nC 0 0 0\nC 1 0 0\n").unwrap();
    let o = polytube(&["analyze", &p(&bad), "--skip", "0"]);
    assert_input_error(&o, "trajectory.xyz");
    // A trajectory broken in the middle is an error; one whose last frame a crash cut
    // short is analysed without that frame, with a warning.
    let traj = std::fs::read_to_string(a.join("trajectory.xyz")).unwrap();
    let tl: Vec<&str> = traj.lines().collect();
    // A frame's lines: the count, the comment and a line a vertex (the default model, N = 3).
    let model = polytube_core::ModelParams {
        n: 3,
        ..Default::default()
    };
    let per_frame = model.vertex_count() + 2;
    let mut broken = tl.clone();
    broken[per_frame + 5] = "C 1 2";
    std::fs::write(bad.join("trajectory.xyz"), broken.join("\n") + "\n").unwrap();
    let o = polytube(&["analyze", &p(&bad), "--skip", "0"]);
    assert_input_error(&o, &format!("trajectory.xyz:{}", per_frame + 6));
    let cut = &tl[..tl.len() - 10];
    std::fs::write(bad.join("trajectory.xyz"), cut.join("\n") + "\n").unwrap();
    let out = d.path().join("cut");
    let o = polytube(&[
        "analyze",
        &p(&bad),
        "--skip",
        "0",
        "--json",
        "--out",
        &p(&out),
    ]);
    assert_ok(&o);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(num(&v, "samples.frames"), (tl.len() / per_frame - 1) as f64);
    assert!(get(&v, "warnings").to_string().contains("incomplete"));
}

// ---------------------------------------------------------------------------------------
// The pipeline on a synthetic run directory with known answers.

/// SplitMix64 and Box–Muller: a tiny seeded normal generator (no extra dependency).
struct Rng(SplitMix64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let u = 1.0 - self.uniform();
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

#[test]
fn synthetic_run_recovers_d_and_kappa_within_their_errors() {
    let (p, n) = (13usize, 5usize);
    let (d_true, kappa0, kappa_rel_sd) = (0.5, 0.02, 0.1);
    let (ts_every, traj_every, rows) = (10u64, 200u64, 100_000usize);
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = RunConfig::default();
    cfg.model.p = p;
    cfg.model.n = n;
    cfg.dynamics.dt = 0.001;
    cfg.dynamics.clamp_rings = 2;
    cfg.dynamics.steps = rows as u64 * ts_every;
    cfg.output.timeseries_every = ts_every;
    cfg.output.trajectory_every = traj_every;
    std::fs::write(
        dir.path().join("config.toml"),
        cfg.to_toml_string().unwrap(),
    )
    .unwrap();
    let lattice = polytube_core::Lattice::of_model(&cfg.model);

    // φ: a Brownian walk of D_true sampled every ts_every·dt.
    let dt_s = ts_every as f64 * cfg.dynamics.dt;
    let mut rng = Rng(SplitMix64::seed_from_u64(20_240_601));
    let mut phi = Vec::with_capacity(rows);
    let mut x = 0.3;
    for _ in 0..rows {
        phi.push(x);
        x += (2.0 * d_true * dt_s).sqrt() * rng.normal();
    }
    let mut ts = polytube_io::run_files::timeseries_header(&polytube_core::ModelParams::default());
    let length = 2.0 * n as f64;
    let reach = (1.0 - (kappa0 * length).cos()) / kappa0;
    for (i, &f) in phi.iter().enumerate() {
        let step = i as u64 * ts_every;
        let (sx, cx) = f.sin_cos();
        ts.push_str(&format!(
            "{step},{},0,0,0,0,0,0,0,0,0,0,3.0,{},{},{},{f},{reach}\n",
            step as f64 * cfg.dynamics.dt,
            reach * cx,
            reach * sx,
            (kappa0 * length).sin() / kappa0
        ));
    }
    std::fs::write(dir.path().join("timeseries.csv"), ts).unwrap();

    // Frames: rigid exact arcs of curvature κ0 (1 + 0.1 g), turned to the frame's φ.
    let mut traj = String::new();
    let mut kappas = Vec::new();
    let zeros = vec![0.0; lattice.vertex_count()];
    for (i, &f) in phi.iter().enumerate() {
        let step = i as u64 * ts_every;
        if !step.is_multiple_of(traj_every) {
            continue;
        }
        let k = kappa0 * (1.0 + kappa_rel_sd * rng.normal());
        kappas.push(k);
        let arc = polytube_analysis::theory::rotor::arc_bead_positions(k, &lattice, 1.0).unwrap();
        let (s, c) = f.sin_cos();
        let turned: Vec<[f64; 3]> = arc
            .iter()
            .map(|&[x, y, z]| [c * x - s * y, s * x + c * y, z])
            .collect();
        let frame = FrameOut {
            positions: &turned,
            species: Species::All("C"),
            scalar: Some(("s2", &zeros)),
            time: step as f64 * cfg.dynamics.dt,
            step,
        };
        traj.push_str(&format_frame(&frame, Precision::Decimals(9)).unwrap());
    }
    std::fs::write(dir.path().join("trajectory.xyz"), traj).unwrap();

    let set = analysis::discover(&[dir.path().to_path_buf()]).unwrap();
    // A short fit range (1 to 20 samples) pins D of a pure random walk down best.
    let opts = AnalysisOptions {
        skip: Some(0),
        fit_range: Some((dt_s, 20.0 * dt_s)),
        ..AnalysisOptions::default()
    };
    let mut a = analysis::analyze(&set, &opts).unwrap();
    let r = &a.report;
    assert_eq!(r.samples.timeseries, rows);
    assert_eq!(r.samples.frames, kappas.len());

    let d = r.diffusion.as_ref().unwrap().d_phi.unwrap();
    let d_se = d.se.unwrap();
    eprintln!("synthetic D: truth {d_true}, {} ± {d_se}", d.value);
    assert!(
        (d.value - d_true).abs() < 4.0 * d_se,
        "D {} ± {d_se}",
        d.value
    );
    assert!(d_se < 0.05 * d_true, "SE {d_se} too large to test anything");
    let fit = r.diffusion.as_ref().unwrap();
    assert!((fit.fit_t_min - dt_s).abs() < 1e-12 && (fit.fit_t_max - 20.0 * dt_s).abs() < 1e-12);

    // The sample mean of the κ drawn is the estimate's target; its SE from independent
    // frames is sd/√n, which the block SE must match within the scatter of an SE estimate.
    let kap = r.curvature.as_ref().unwrap().kappa.unwrap();
    let k_se = kap.se.unwrap();
    let m = kappas.len() as f64;
    let k_mean = kappas.iter().sum::<f64>() / m;
    let k_sd = (kappas.iter().map(|k| (k - k_mean).powi(2)).sum::<f64>() / (m - 1.0)).sqrt();
    eprintln!(
        "synthetic kappa: truth {kappa0}, sample mean {k_mean}, {} ± {k_se} (iid SE {})",
        kap.value,
        k_sd / m.sqrt()
    );
    assert!(
        (kap.value - k_mean).abs() < 1e-6 * kappa0,
        "rigid arcs are fitted exactly"
    );
    assert!((kap.value - kappa0).abs() < 4.0 * k_se);
    let ratio = k_se / (k_sd / m.sqrt());
    assert!((0.4..2.5).contains(&ratio), "block SE / iid SE = {ratio}");

    // Exact arcs have no out-of-plane deflection; their end lies at the reach of the arc.
    let defl = r.deflection.as_ref().unwrap();
    assert!(defl.all.rms.iter().all(|&y| y < 1e-6), "{:?}", defl.all.rms);
    assert!(defl.model.is_some());
    let rho = r.end_point.as_ref().unwrap().rho.unwrap();
    assert!((rho.value - reach).abs() < 1e-9);
    // Every frame's φ from its own end point matches the time series, so the transition
    // frames are those whose time-series φ is within 0.05 rad of the maximum of V.
    let b = r.barrier.as_ref().unwrap();
    let expected = phi
        .iter()
        .step_by((traj_every / ts_every) as usize)
        .filter(|&&f| {
            let w = (f - b.phase_max.unwrap().value).rem_euclid(b.period);
            w.min(b.period - w) <= 0.05
        })
        .count();
    let got = r.transitions.as_ref().unwrap().frames;
    assert!(
        (got as i64 - expected as i64).abs() <= 1,
        "{got} vs {expected}"
    );

    let out = dir.path().join("analysis");
    polytube_viz::analysis_plots::write_outputs(&mut a, &out).unwrap();
    check_report(&out);
}
