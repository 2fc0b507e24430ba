//! `polytube presets --show NAME` prints TOML with every key's unit and meaning as a
//! comment, and `polytube run` accepts it as a configuration file, giving the preset's
//! configuration.

mod common;
use common::ok;
use common::polytube;

#[test]
fn the_shown_preset_is_commented_and_runs() {
    let d = tempfile::tempdir().unwrap();
    let text = ok(&polytube(&["presets", "--show", "wobble"]));
    assert!(
        text.contains("# μs, stretching rigidity of B1–B3 edges, kB·T0/d²"),
        "{text}"
    );
    let cfg = d.path().join("wobble.toml");
    std::fs::write(&cfg, &text).unwrap();
    let run = d.path().join("run");
    ok(&polytube(&[
        "run",
        &cfg.to_string_lossy(),
        "--set",
        "dynamics.steps=20",
        "--set",
        "output.progress=false",
        "--out",
        &run.to_string_lossy(),
    ]));
    let written = polytube_io::config::RunConfig::from_file(run.join("config.toml")).unwrap();
    let mut expected = polytube_io::presets::preset("wobble").unwrap();
    expected.dynamics.steps = 20;
    expected.output.progress = false;
    assert_eq!(written, expected);
}
