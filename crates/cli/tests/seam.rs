//! A run on the S-start lattice (`model.start`): its configuration records S, its
//! checkpoint resumes it bit for bit, and a resume with another S is refused.

mod common;
use common::{assert_input_error, ok, polytube, s};

use std::path::Path;

#[test]
fn a_13_3_run_records_its_start_number_and_resumes_bit_for_bit() {
    let d = tempfile::tempdir().unwrap();
    let args = |out: &str, steps: &str| {
        vec![
            "run".to_string(),
            "--preset".into(),
            "microtubule-13-3".into(),
            "--set".into(),
            "model.N=3".into(),
            "--set".into(),
            format!("dynamics.steps={steps}"),
            "--set".into(),
            "output.trajectory_every=50".into(),
            "--set".into(),
            "output.progress=false".into(),
            "--out".into(),
            out.to_string(),
        ]
    };
    let run = |a: Vec<String>| polytube(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let whole = s(&d.path().join("whole"));
    let part = s(&d.path().join("part"));
    ok(&run(args(&whole, "400")));
    ok(&run(args(&part, "200")));
    let cfg = std::fs::read_to_string(Path::new(&part).join("config.toml")).unwrap();
    assert!(
        cfg.contains("\nstart = 3\n") && cfg.contains("\nP = 13\n"),
        "{cfg}"
    );
    // 7 rings of 13 vertices and column 0's 3 above them.
    let xyz = std::fs::read_to_string(Path::new(&part).join("final.xyz")).unwrap();
    assert_eq!(xyz.lines().next(), Some("94"));
    ok(&polytube(&[
        "run",
        "--resume",
        &part,
        "--set",
        "dynamics.steps=400",
    ]));
    for f in [
        "final.xyz",
        "trajectory.xyz",
        "timeseries.csv",
        "checkpoint.bin",
    ] {
        let a = std::fs::read(Path::new(&whole).join(f)).unwrap();
        let b = std::fs::read(Path::new(&part).join(f)).unwrap();
        assert!(a == b, "{f} differs after resume");
    }
    // The checkpoint records S: a configuration changed to another S is refused.
    let config = Path::new(&part).join("config.toml");
    std::fs::write(&config, cfg.replace("\nstart = 3\n", "\nstart = 1\n")).unwrap();
    assert_input_error(
        &polytube(&["run", "--resume", &part, "--set", "dynamics.steps=500"]),
        "gives model.start = 1, but the run was made with 3",
    );
    std::fs::write(&config, cfg.replace("\nstart = 3\n", "\n")).unwrap();
    assert_input_error(
        &polytube(&["run", "--resume", &part, "--set", "dynamics.steps=500"]),
        "gives model.start = nothing, but the run was made with 3",
    );
}
