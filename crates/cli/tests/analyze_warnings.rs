//! `polytube analyze` warns, in its printout and in analysis.json's `warnings`, when a
//! number cannot be trusted; the numbers themselves stay as they are. End to end on short
//! runs: a tube whose rings all stay cylinders (no confostack), two replicas in different
//! conformational states pooled, and a run far too short for V(φ) and D_φ.

mod common;
use common::{polytube, stderr};

use serde_json::Value;
use std::path::Path;

fn run(dir: &Path, extra: &[&str]) {
    let mut args = vec![
        "run",
        "--set",
        "model.N=4",
        "--set",
        "model.P=11",
        "--set",
        "dynamics.steps=6000",
        "--set",
        "output.trajectory_every=100",
        "--set",
        "output.timeseries_every=10",
        "--set",
        "output.progress=false",
        "--out",
    ];
    let d = dir.to_string_lossy().into_owned();
    args.push(&d);
    args.extend_from_slice(extra);
    let o = polytube(&args);
    assert!(o.status.success(), "{}", stderr(&o));
}

fn analyze(dirs: &[&Path], out: &Path) -> (Value, String) {
    let mut args = vec!["analyze".to_string()];
    args.extend(dirs.iter().map(|d| d.to_string_lossy().into_owned()));
    args.extend(["--out".into(), out.to_string_lossy().into_owned()]);
    let a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    let o = polytube(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("analysis.json")).unwrap();
    let printed = String::from_utf8_lossy(&o.stdout).into_owned() + &stderr(&o);
    (serde_json::from_str(&text).unwrap(), printed)
}

fn warnings(v: &Value) -> Vec<String> {
    v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn cylinders_mixed_states_and_short_runs_are_flagged() {
    let tmp = tempfile::tempdir().unwrap();
    let cyl = tmp.path().join("cyl");
    let arc = tmp.path().join("arc");
    run(&cyl, &["--set", "dynamics.initial=cylinder"]);
    run(&arc, &["--set", "dynamics.initial=full"]);

    // P = 11 from a cylinder: every ring stays a cylinder, no confostack.
    let (v, printed) = analyze(&[&cyl], &tmp.path().join("a-cyl"));
    let w = warnings(&v);
    assert!(w.iter().any(|w| w.contains("no confostack")), "{w:?}");
    assert!(printed.contains("warning: no confostack"), "{printed}");
    // The numbers are still there.
    assert!(v["barrier"]["delta_e"]["value"].is_number());
    assert!(!w
        .iter()
        .any(|w| w.contains("different conformational states")));
    // The default skip leaves out step 0, the cylinder at rest with its end on the axis;
    // --skip 0 takes it in, where φ is undefined, and says so.
    assert!(!w.iter().any(|w| w.contains("on the axis")), "{w:?}");
    let out = tmp.path().join("a-cyl-0");
    let o = polytube(&[
        "analyze",
        cyl.to_str().unwrap(),
        "--skip",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    let w = warnings(&v);
    assert!(
        w.iter().any(
            |w| w.contains("1 of 601 rows used have the end on the axis")
                && w.contains("--skip 10 leaves them out")
        ),
        "{w:?}"
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("have the end on the axis"));

    // A full confoplex start pooled with a cylinder: different states (the second's
    // configuration is made the first's so that they pool, as replicas would).
    std::fs::copy(cyl.join("config.toml"), arc.join("config.toml")).unwrap();
    let (v, printed) = analyze(&[&cyl, &arc], &tmp.path().join("a-mixed"));
    let w = warnings(&v);
    assert!(
        w.iter()
            .any(|w| w.contains("different conformational states")),
        "{w:?}"
    );
    assert!(printed.contains("different conformational states"));
}

#[test]
fn too_short_a_run_for_the_barrier_and_a_drifting_energy_are_flagged() {
    // The default tube (N = 20) from a cylinder for 10 τ: the confostack is still forming
    // (the energy falls) and φ has crossed between minima of V only a few times.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let d = dir.to_string_lossy().into_owned();
    let o = polytube(&[
        "run",
        "--set",
        "dynamics.steps=10000",
        "--set",
        "output.trajectory_every=200",
        "--set",
        "output.timeseries_every=10",
        "--set",
        "output.progress=false",
        "--out",
        &d,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (v, printed) = analyze(&[&dir], &tmp.path().join("a"));
    let w = warnings(&v);
    assert!(w.iter().any(|w| w.contains("crossing(s) of phi")), "{w:?}");
    assert!(w.iter().any(|w| w.contains("still drifts")), "{w:?}");
    assert!(printed.contains("warning: V(phi) and Delta E rest on"));
    assert!(v["barrier"]["delta_e"]["value"].is_number());
}
