//! The binary end to end: bad input gets one line and exit status 2, runs resume bit for
//! bit (also after `kill -9`), existing run directories are protected, and the JSON of
//! `polytube energy` has the ten keys.

mod common;
use common::{assert_input_error, polytube, stderr};

use std::path::Path;
use std::process::{Command, Stdio};

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn bad_input_is_one_line_and_exit_status_2() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r").to_string_lossy().into_owned();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "run".into(),
                "/nonexistent/x.toml".into(),
                "--out".into(),
                out.clone(),
            ],
            "x.toml",
        ),
        (
            vec![
                "run".into(),
                write(d.path(), "a.toml", "[model]\nP = 4\n"),
                "--out".into(),
                out.clone(),
            ],
            "model.P",
        ),
        (
            vec![
                "run".into(),
                write(d.path(), "b.toml", "[model]\nmu_x = 1\n"),
                "--out".into(),
                out.clone(),
            ],
            "mu_x",
        ),
        (
            vec![
                "run".into(),
                write(d.path(), "c.toml", "[dynamics]\ndt = \"fast\"\n"),
                "--out".into(),
                out.clone(),
            ],
            "dt",
        ),
        (
            vec![
                "run".into(),
                "--preset".into(),
                "nosuch".into(),
                "--out".into(),
                out.clone(),
            ],
            "nosuch",
        ),
        (
            vec![
                "run".into(),
                "--set".into(),
                "dynamics.integrator=leapfrog".into(),
                "--out".into(),
                out.clone(),
            ],
            "leapfrog",
        ),
        (
            vec![
                "run".into(),
                "--set".into(),
                "dynamics.gamma=-1".into(),
                "--out".into(),
                out.clone(),
            ],
            "gamma",
        ),
        (
            vec![
                "run".into(),
                "--set".into(),
                "dynamics.clamp_rings=99".into(),
                "--out".into(),
                out.clone(),
            ],
            "clamp_rings",
        ),
        (
            vec![
                "run".into(),
                "--resume".into(),
                d.path().join("none").to_string_lossy().into_owned(),
            ],
            "not a run directory",
        ),
        (
            vec![
                "energy".into(),
                "--xyz".into(),
                write(d.path(), "short.xyz", "3\nc\nC 0 0 0\nC 1 0 0\nC 0 1 0\n"),
            ],
            "533",
        ),
        (
            vec![
                "energy".into(),
                "--xyz".into(),
                write(d.path(), "nan.xyz", "1\nc\nC 0 abc 0\n"),
            ],
            "nan.xyz",
        ),
        (
            vec!["energy".into(), "--xyz".into(), "/nonexistent/f.xyz".into()],
            "f.xyz",
        ),
    ];
    for (args, needle) in cases {
        let a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        let o = polytube(&a);
        assert_input_error(&o, needle);
    }
    // Nothing was created by the failed runs.
    assert!(!d.path().join("r").join("trajectory.xyz").exists());
}

fn quick_config(dir: &Path, steps: u64, checkpoint_every: u64) -> String {
    write(
        dir,
        "quick.toml",
        &format!(
            "[model]\nN = 3\n[dynamics]\nT = 3.0\nclamp_rings = 2\nsteps = {steps}\nseed = 5\n\
             [output]\ntrajectory_every = 100\ntimeseries_every = 10\ncheckpoint_every = {checkpoint_every}\nprogress = false\n"
        ),
    )
}

#[test]
fn an_existing_run_directory_is_not_overwritten_without_force() {
    let d = tempfile::tempdir().unwrap();
    let cfg = quick_config(d.path(), 200, 0);
    let out = d.path().join("run").to_string_lossy().into_owned();
    assert!(polytube(&["run", &cfg, "--out", &out]).status.success());
    let before = std::fs::read(d.path().join("run/final.xyz")).unwrap();
    let o = polytube(&["run", &cfg, "--out", &out]);
    assert_input_error(&o, "not empty");
    assert_eq!(
        std::fs::read(d.path().join("run/final.xyz")).unwrap(),
        before
    );
    assert!(polytube(&["run", &cfg, "--out", &out, "--force"])
        .status
        .success());
}

#[test]
fn resume_continues_bit_for_bit_and_extends() {
    let d = tempfile::tempdir().unwrap();
    let cfg = quick_config(d.path(), 1000, 0);
    let whole = d.path().join("whole").to_string_lossy().into_owned();
    assert!(
        polytube(&["run", &cfg, "--out", &whole, "--set", "dynamics.steps=2000"])
            .status
            .success()
    );
    let part = d.path().join("part").to_string_lossy().into_owned();
    assert!(polytube(&["run", &cfg, "--out", &part]).status.success());
    let o = polytube(&["run", "--resume", &part, "--set", "dynamics.steps=2000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["final.xyz", "trajectory.xyz", "timeseries.csv"] {
        let a = std::fs::read(Path::new(&whole).join(f)).unwrap();
        let b = std::fs::read(Path::new(&part).join(f)).unwrap();
        assert!(a == b, "{f} differs after resume");
    }
    // The summary covers the whole run, resumed or not (wall-clock figures aside).
    let summary = |d: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(Path::new(d).join("summary.json")).unwrap())
            .unwrap()
    };
    let (a, b) = (summary(&whole), summary(&part));
    for k in [
        "steps",
        "time",
        "energy",
        "mean_kinetic_temperature",
        "phi_change",
        "rings",
    ] {
        assert_eq!(a[k], b[k], "summary {k} differs after resume");
    }
    // A model change on resume is refused.
    let o = polytube(&["run", "--resume", &part, "--set", "model.mu_s=1"]);
    assert_input_error(&o, "only dynamics.steps");
    let o = polytube(&[
        "run",
        "--resume",
        &part,
        "--set",
        "output.timeseries_every=7",
    ]);
    assert_input_error(&o, "only dynamics.steps");
}

#[test]
fn a_run_killed_at_any_moment_resumes_to_the_uninterrupted_result() {
    let d = tempfile::tempdir().unwrap();
    let steps = 40_000;
    let cfg = quick_config(d.path(), steps, 500);
    let whole = d.path().join("whole").to_string_lossy().into_owned();
    assert!(polytube(&["run", &cfg, "--out", &whole]).status.success());
    for (k, wait_ms) in [150u64, 400, 700].into_iter().enumerate() {
        let dir = d.path().join(format!("killed-{k}"));
        let dir_s = dir.to_string_lossy().into_owned();
        let mut child = Command::new(env!("CARGO_BIN_EXE_polytube"))
            .args(["run", &cfg, "--out", &dir_s])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(wait_ms));
        child.kill().unwrap(); // SIGKILL
        let _ = child.wait();
        if !dir.join("checkpoint.bin").exists() {
            // Killed before the first checkpoint: start again, as a user would.
            assert!(polytube(&["run", &cfg, "--out", &dir_s, "--force"])
                .status
                .success());
        } else {
            let o = polytube(&["run", "--resume", &dir_s]);
            assert!(o.status.success(), "{}", stderr(&o));
        }
        for f in ["final.xyz", "trajectory.xyz", "timeseries.csv"] {
            let a = std::fs::read(Path::new(&whole).join(f)).unwrap();
            let b = std::fs::read(dir.join(f)).unwrap();
            assert!(a == b, "kill after {wait_ms} ms: {f} differs");
        }
    }
}

#[test]
fn energy_prints_the_ten_terms_and_forces() {
    let d = tempfile::tempdir().unwrap();
    let cfg = quick_config(d.path(), 100, 0);
    let out = d.path().join("run").to_string_lossy().into_owned();
    assert!(polytube(&["run", &cfg, "--out", &out]).status.success());
    let fin = d
        .path()
        .join("run/final.xyz")
        .to_string_lossy()
        .into_owned();
    let o = polytube(&["energy", "--config", &cfg, "--xyz", &fin, "--forces"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in polytube_core::EnergyTerms::KEYS {
        assert!(v[k].is_f64(), "{k} missing");
    }
    let f = v["forces"].as_array().unwrap();
    assert_eq!(f.len(), 7 * 13);
    // The energy of the final frame matches the time series' last row exactly.
    let ts = std::fs::read_to_string(d.path().join("run/timeseries.csv")).unwrap();
    let last: Vec<f64> = ts
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(v["total"].as_f64().unwrap(), last[11]);
}

#[test]
fn replicas_give_the_same_files_whatever_the_thread_count() {
    let d = tempfile::tempdir().unwrap();
    let cfg = quick_config(d.path(), 600, 0);
    let one = d.path().join("one").to_string_lossy().into_owned();
    let two = d.path().join("two").to_string_lossy().into_owned();
    assert!(polytube(&[
        "run",
        &cfg,
        "--out",
        &one,
        "--replicas",
        "3",
        "--threads",
        "1"
    ])
    .status
    .success());
    assert!(polytube(&[
        "run",
        &cfg,
        "--out",
        &two,
        "--replicas",
        "3",
        "--threads",
        "2"
    ])
    .status
    .success());
    for r in 0..3 {
        for f in ["final.xyz", "trajectory.xyz", "timeseries.csv"] {
            let rel = format!("replica-{r:03}/{f}");
            let a = std::fs::read(Path::new(&one).join(&rel)).unwrap();
            let b = std::fs::read(Path::new(&two).join(&rel)).unwrap();
            assert!(a == b, "{rel} depends on the thread count");
        }
    }
    let a = std::fs::read(Path::new(&one).join("replica-000/final.xyz")).unwrap();
    let b = std::fs::read(Path::new(&one).join("replica-001/final.xyz")).unwrap();
    assert!(a != b, "replicas share their noise");
}

#[test]
fn replicas_in_lanes_write_what_single_runs_write() {
    // `--replicas` runs new replicas in SIMD lanes; replica 0 must be the plain run.
    let d = tempfile::tempdir().unwrap();
    let cfg = quick_config(d.path(), 700, 300);
    let single = d.path().join("single").to_string_lossy().into_owned();
    let lanes = d.path().join("lanes").to_string_lossy().into_owned();
    assert!(polytube(&["run", &cfg, "--out", &single]).status.success());
    let o = polytube(&[
        "run",
        &cfg,
        "--out",
        &lanes,
        "--replicas",
        "3",
        "--threads",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "final.xyz",
        "trajectory.xyz",
        "timeseries.csv",
        "checkpoint.bin",
    ] {
        let a = std::fs::read(Path::new(&single).join(f)).unwrap();
        let b = std::fs::read(Path::new(&lanes).join("replica-000").join(f)).unwrap();
        assert!(a == b, "{f}: lanes differ from a single run");
    }
    // And a lane run resumes and extends like any other.
    let o = polytube(&["run", "--resume", &lanes, "--set", "dynamics.steps=900"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = polytube(&["run", "--resume", &single, "--set", "dynamics.steps=900"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let a = std::fs::read(Path::new(&single).join("final.xyz")).unwrap();
    let b = std::fs::read(Path::new(&lanes).join("replica-000/final.xyz")).unwrap();
    assert!(a == b, "resumed lanes differ");
}

#[test]
fn bench_reports_the_counted_flops_and_the_share_of_a_given_peak() {
    let o = polytube(&[
        "bench", "--quick", "--steps", "200", "--peak", "80", "--json",
    ]);
    let text = common::ok(&o);
    let points: serde_json::Value = serde_json::from_str(&text).unwrap();
    let points = points.as_array().expect("a list of points");
    // One replica of each split, in double and in mixed precision.
    assert_eq!(points.len(), 4, "{text}");
    let f = |p: &serde_json::Value, k: &str| p[k].as_f64().unwrap_or(f64::NAN);
    for (i, p) in points.iter().enumerate() {
        // The count of polytube_core::flops at N = 20: the crossed split costs more.
        assert!(f(p, "flops_per_step") > 1.5e5, "{p}");
        let g = f(p, "steps_per_second") * f(p, "flops_per_step") / 1e9;
        assert!((f(p, "gflops_per_thread") - g).abs() <= 1e-9 * g, "{p}");
        // Mixed precision against the single-precision peak, twice the given one.
        let (precision, peak) = if i < 2 {
            ("f64", 80.0)
        } else {
            ("mixed", 160.0)
        };
        assert_eq!(p["precision"], precision, "{p}");
        assert!((f(p, "share_of_peak") - g / peak).abs() <= 1e-9 * g, "{p}");
    }
    assert!(f(&points[1], "flops_per_step") > f(&points[0], "flops_per_step"));
    assert_eq!(
        f(&points[2], "flops_per_step"),
        f(&points[0], "flops_per_step")
    );
    assert_input_error(
        &polytube(&["bench", "--quick", "--steps", "10", "--peak", "0"]),
        "--peak",
    );
    // A value clap cannot parse is one line too, naming the flag.
    assert_input_error(&polytube(&["bench", "--quick", "--peak", "fast"]), "--peak");
    assert_input_error(&polytube(&["bench", "--no-such-flag"]), "--no-such-flag");
}
