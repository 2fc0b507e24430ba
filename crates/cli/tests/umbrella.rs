//! `polytube umbrella` end to end on a tiny plan; a bad plan is one line of bad input;
//! a `[bias]` run writes a `bias` column and `polytube energy --config` reports the bias
//! as its own term (and an unbiased one does neither).

mod common;
use common::{assert_input_error, ok, polytube};

const PLAN: &str = r#"
name = "tiny"
base = "wobble"
windows = 4
k = 500.0
steps = 400
bins = 8
[set]
"model.N" = 3
"output.trajectory_every" = 0
"output.timeseries_every" = 10
"output.progress" = false
"#;

#[test]
fn a_tiny_plan_runs_and_is_joined() {
    let d = tempfile::tempdir().unwrap();
    let plan = d.path().join("tiny.toml");
    std::fs::write(&plan, PLAN).unwrap();
    let out = d.path().join("u");
    let (p, o) = (plan.to_str().unwrap(), out.to_str().unwrap());
    let text = ok(&polytube(&["umbrella", p, "--out", o]));
    assert!(text.contains("ΔE = "), "{text}");
    for f in [
        "umbrella.json",
        "umbrella.png",
        "umbrella.svg",
        "umbrella.csv",
        "plan.toml",
        "umbrella.toml",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("umbrella.json")).unwrap()).unwrap();
    assert_eq!(j["windows"].as_array().unwrap().len(), 4);
    assert_eq!(j["steps_total"], 1600);
    assert!(j["delta_e"].as_f64().unwrap().is_finite());
    // The windows are ordinary run directories with a [bias] and a bias column.
    let w0 = std::fs::read_dir(out.join("points"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let cfg = std::fs::read_to_string(w0.join("config.toml")).unwrap();
    assert!(
        cfg.contains("[bias]") && cfg.contains("kind = \"umbrella\""),
        "{cfg}"
    );
    let ts = std::fs::read_to_string(w0.join("timeseries.csv")).unwrap();
    assert!(ts.lines().next().unwrap().ends_with(",phi,rho,bias"));
    // Joining again without running gives the same numbers.
    let again = ok(&polytube(&["umbrella", p, "--out", o, "--analyze-only"]));
    assert_eq!(again, text);
}

/// Windows that blow up together in one lane group (a time step far too large) are named
/// once with their one message, which names each window's folder once.
#[test]
fn windows_failing_together_are_reported_once() {
    let d = tempfile::tempdir().unwrap();
    let plan = d.path().join("tiny.toml");
    // Six windows: enough to share lanes on every instruction set (`lanes_pay_off`).
    let text = PLAN
        .replace("\"model.N\" = 3", "\"model.N\" = 8")
        .replace("windows = 4", "windows = 6");
    std::fs::write(&plan, format!("{text}\"dynamics.dt\" = 0.5\n")).unwrap();
    let out = d.path().join("u");
    let o = polytube(&[
        "umbrella",
        plan.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "1",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    let last = err.lines().last().unwrap_or("");
    assert!(
        last.contains("6 of 6 windows failed (windows 0, 1, 2, 3, 4, 5: "),
        "{last}"
    );
    assert_eq!(last.matches("blew up").count(), 1, "{last}");
    assert_eq!(last.matches("000-phi0").count(), 1, "{last}");
}

#[test]
fn bad_plans_are_one_line_input_errors() {
    let d = tempfile::tempdir().unwrap();
    for (body, needle) in [
        ("windows = 1\nk = 5.0\n", "windows = 1"),
        ("windows = 4\nk = -5.0\n", "k = -5"),
        ("windows = 4\nk = 5.0\nrange = \"half\"\n", "range"),
        ("windows = 4\nk = 5.0\nwidth = 3\n", "unknown plan key"),
        (
            "windows = 4\nk = 5.0\n[set]\n\"bias.k\" = 3.0\n",
            "[set] bias.k",
        ),
        ("windows = 4\nk = 5.0\n[set]\n\"model.N\" = 0\n", "model.N"),
    ] {
        let plan = d.path().join("bad.toml");
        std::fs::write(&plan, body).unwrap();
        assert_input_error(&polytube(&["umbrella", plan.to_str().unwrap()]), needle);
    }
}

#[test]
fn energy_reports_the_bias_of_its_config_as_a_term_of_its_own() {
    let d = tempfile::tempdir().unwrap();
    let run = d.path().join("r");
    common::biased_run(&run);
    let cfg = run.join("config.toml");
    let fin = run.join("final.xyz");
    let (c, f) = (cfg.to_str().unwrap(), fin.to_str().unwrap());
    let with: serde_json::Value =
        serde_json::from_str(&ok(&polytube(&["energy", "--xyz", f, "--config", c]))).unwrap();
    let b = with["bias"].as_f64().unwrap();
    assert!(b >= 0.0 && b.is_finite());
    // The last time-series row holds the same bias energy, and `total` excludes it.
    let ts = std::fs::read_to_string(run.join("timeseries.csv")).unwrap();
    let last: Vec<f64> = ts
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(
        (last[last.len() - 1] - b).abs() <= 1e-9 * b.max(1.0),
        "{} vs {b}",
        last[last.len() - 1]
    );
    assert!((last[11] - with["total"].as_f64().unwrap()).abs() < 1e-6 * last[11].abs());
    // Without a [bias] there is no bias key (a frame outside the run directory, whose
    // config.toml `energy` would read).
    let lone = d.path().join("lone.xyz");
    std::fs::copy(&fin, &lone).unwrap();
    let plain: serde_json::Value = serde_json::from_str(&ok(&polytube(&[
        "energy",
        "--xyz",
        lone.to_str().unwrap(),
        "--set",
        "model.N=3",
    ])))
    .unwrap();
    assert!(plain.get("bias").is_none(), "{plain}");
    assert_eq!(plain["total"], with["total"]);
}

#[test]
fn a_plan_on_a_base_config_file_is_joined_from_its_folder_alone() {
    let d = tempfile::tempdir().unwrap();
    let plans = d.path().join("plans");
    std::fs::create_dir(&plans).unwrap();
    std::fs::write(
        plans.join("base.toml"),
        "preset = \"wobble\"\n[model]\nN = 3\n[output]\ntrajectory_every = 0\ntimeseries_every = 10\nprogress = false\n",
    )
    .unwrap();
    let plan = plans.join("p.toml");
    std::fs::write(
        &plan,
        "base_config = \"base.toml\"\nwindows = 3\nk = 400.0\nsteps = 300\nbins = 7\n",
    )
    .unwrap();
    let out = d.path().join("elsewhere");
    let (p, o) = (plan.to_str().unwrap(), out.to_str().unwrap());
    ok(&polytube(&["umbrella", p, "--out", o, "--setup-only"]));
    // The windows run from the folder's own sweep plan, as a cluster task would.
    let sweep_plan = out.join("plan.toml");
    ok(&polytube(&[
        "sweep",
        sweep_plan.to_str().unwrap(),
        "--out",
        o,
    ]));
    let text = ok(&polytube(&["umbrella", p, "--out", o, "--analyze-only"]));
    assert!(text.contains("3 windows, 900 steps"), "{text}");
}

#[test]
fn the_example_umbrella_plan_is_valid() {
    let plan =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/umbrella/N8.toml");
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("u");
    let text = ok(&polytube(&[
        "umbrella",
        plan.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--setup-only",
    ]));
    assert!(text.starts_with("8 windows set up"), "{text}");
}

/// A plan over the whole turn on a 13_3 tube: the figure spans the turn, the wells and
/// saddles are printed, in `umbrella.json` and in `umbrella_extremes.csv`.
#[test]
fn a_turn_plan_marks_its_wells() {
    let d = tempfile::tempdir().unwrap();
    let plan = d.path().join("turn.toml");
    let text = "name = \"turn\"\nbase = \"microtubule-13-3\"\nwindows = 24\nrange = \"turn\"\n\
                k = 30.0\nsteps = 10000\nbins = 7\nseed = 5\n[set]\n\"model.N\" = 6\n\
                \"output.trajectory_every\" = 0\n\"output.timeseries_every\" = 10\n\
                \"output.progress\" = false\n";
    std::fs::write(&plan, text).unwrap();
    let out = d.path().join("u");
    let (p, o) = (plan.to_str().unwrap(), out.to_str().unwrap());
    let printed = ok(&polytube(&["umbrella", p, "--out", o]));
    assert!(printed.contains("wells over the turn"), "{printed}");
    assert_eq!(
        printed
            .lines()
            .find(|l| l.starts_with("saddles: "))
            .unwrap()
            .matches(" at ")
            .count(),
        13
    );
    for f in [
        "umbrella.png",
        "umbrella.svg",
        "umbrella.csv",
        "umbrella_extremes.csv",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let csv = std::fs::read_to_string(out.join("umbrella.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 13 * 7);
    let extremes = std::fs::read_to_string(out.join("umbrella_extremes.csv")).unwrap();
    assert_eq!(extremes.lines().next(), Some("kind,m,phi,phi_se,v,v_se"));
    assert_eq!(
        extremes.lines().filter(|l| l.starts_with("well,")).count(),
        13
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("umbrella.json")).unwrap()).unwrap();
    assert_eq!(j["wham"]["wells"].as_array().unwrap().len(), 13);
}
