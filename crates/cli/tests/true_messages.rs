//! What polytube prints says what it does: `energy`'s total and forces describe one
//! energy, integers may be written in e-notation, `model.N`'s range reads the same in
//! every message (and `model.start`'s names P and N), and `run`'s start line names the preset
//! and `clamp_rings`.

mod common;
use common::{assert_input_error, ok, polytube, s, stderr};

#[test]
fn energy_gives_each_energy_beside_its_own_forces() {
    let d = tempfile::tempdir().unwrap();
    let run = d.path().join("r");
    common::biased_run(&run);
    let fin = s(&run.join("final.xyz"));
    let cfg = s(&run.join("config.toml"));
    let json = |args: &[&str]| -> serde_json::Value {
        serde_json::from_str(&ok(&polytube(args))).unwrap()
    };
    let biased = json(&["energy", "--xyz", &fin, "--config", &cfg, "--forces"]);
    let lone = d.path().join("lone.xyz");
    std::fs::copy(run.join("final.xyz"), &lone).unwrap();
    let plain = json(&[
        "energy",
        "--xyz",
        &s(&lone),
        "--set",
        "model.N=3",
        "--forces",
    ]);
    // `forces` are −∇total, the same with or without a bias; the bias's are apart.
    assert_eq!(biased["total"], plain["total"]);
    assert_eq!(biased["forces"], plain["forces"]);
    let bf = biased["bias_forces"].as_array().unwrap();
    assert_eq!(bf.len(), plain["forces"].as_array().unwrap().len());
    let moved: Vec<usize> = (0..bf.len())
        .filter(|&i| {
            bf[i]
                .as_array()
                .unwrap()
                .iter()
                .any(|c| c.as_f64() != Some(0.0))
        })
        .collect();
    assert!(!moved.is_empty(), "the bias pulls on the end ring");
    assert!(moved.iter().all(|&i| i >= bf.len() - 13), "{moved:?}");
    assert!(plain.get("bias_forces").is_none());
}

#[test]
fn integers_may_be_written_in_e_notation() {
    let d = tempfile::tempdir().unwrap();
    let run = d.path().join("r");
    ok(&polytube(&[
        "run",
        "--set",
        "model.N=2",
        "--set",
        "dynamics.steps=2e1",
        "--set",
        "output.progress=false",
        "--out",
        &s(&run),
    ]));
    let cfg = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(cfg.contains("steps = 20\n"), "{cfg}");
    let file = d.path().join("c.toml");
    std::fs::write(&file, "[model]\nN = 2.0\n[dynamics]\nsteps = 1e1\n").unwrap();
    let out = d.path().join("f");
    ok(&polytube(&["run", &s(&file), "--out", &s(&out)]));
    assert_input_error(
        &polytube(&[
            "run",
            "--set",
            "dynamics.steps=1.55e1",
            "--out",
            &s(&d.path().join("x")),
        ]),
        "dynamics.steps = 15.5",
    );
}

#[test]
fn the_range_of_n_reads_the_same_everywhere() {
    let d = tempfile::tempdir().unwrap();
    let out = s(&d.path().join("x"));
    for n in ["0", "-1", "200000", "1.5"] {
        assert_input_error(
            &polytube(&["run", "--set", &format!("model.N={n}"), "--out", &out]),
            "expected an integer from 1 to 100000",
        );
    }
}

#[test]
fn the_start_line_names_the_preset_and_the_clamped_rings() {
    let d = tempfile::tempdir().unwrap();
    let args = |out: &str| {
        vec![
            "--set".to_string(),
            "model.N=2".into(),
            "--set".into(),
            "dynamics.steps=10".into(),
            "--set".into(),
            "output.progress=false".into(),
            "--out".into(),
            out.to_string(),
        ]
    };
    let run = |extra: &[String]| {
        let mut a = vec!["run".to_string()];
        a.extend_from_slice(extra);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let o = polytube(&a);
        ok(&o);
        stderr(&o)
    };
    let e = run(&args(&s(&d.path().join("a"))));
    assert!(
        e.contains("preset wobble, ") && e.contains("clamp_rings = 2,"),
        "{e}"
    );
    let file = d.path().join("free.toml");
    std::fs::write(&file, "[model]\nN = 2\n").unwrap();
    let mut a = vec![s(&file)];
    a.extend(args(&s(&d.path().join("b"))));
    let e = run(&a);
    assert!(
        e.contains("no preset (the built-in defaults)")
            && e.contains("clamp_rings = 0 (a free tube)"),
        "{e}"
    );
}

#[test]
fn the_range_of_the_start_number_names_p_and_n() {
    let d = tempfile::tempdir().unwrap();
    let out = s(&d.path().join("x"));
    assert_input_error(
        &polytube(&["run", "--set", "model.start=13", "--out", &out]),
        "model.start = 13: expected an integer from 0 to 12 (0 ≤ S < P = 13 and S ≤ 2N = 40)",
    );
    assert_input_error(
        &polytube(&[
            "run",
            "--set",
            "model.N=1",
            "--set",
            "model.start=3",
            "--out",
            &out,
        ]),
        "expected an integer from 0 to 2 (0 ≤ S < P = 13 and S ≤ 2N = 2)",
    );
    for bad in ["-1", "1.5", "x"] {
        assert_input_error(
            &polytube(&["run", "--set", &format!("model.start={bad}"), "--out", &out]),
            "expected an integer from 0 to P−1 and at most 2N",
        );
    }
    assert!(!d.path().join("x").exists());
}
