//! `polytube minimize`: a default that ends in seconds with a message saying what to try,
//! no frame written that did not converge (unless asked, under another name), and a
//! converged frame written where --out says.

mod common;
use common::{ok, polytube, stderr};

#[test]
fn unconverged_minimisation_writes_nothing_unless_asked_and_says_what_to_try() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let r = run.to_string_lossy().into_owned();
    ok(&polytube(&[
        "run",
        "--set",
        "model.N=4",
        "--set",
        "dynamics.steps=2000",
        "--set",
        "output.progress=false",
        "--out",
        &r,
    ]));
    let frame = run.join("final.xyz").to_string_lossy().into_owned();
    let out = tmp.path().join("min.xyz");
    let o = out.to_string_lossy().into_owned();
    // A thermal frame, 200 iterations: far from converged.
    let minimize_200 = |extra: &[&str]| {
        let args = [
            "minimize",
            "--xyz",
            &frame,
            "--max-steps",
            "200",
            "--out",
            &o,
        ];
        polytube(&[&args[..], extra].concat())
    };
    let res = minimize_200(&[]);
    assert!(!res.status.success());
    let err = stderr(&res);
    assert!(
        err.contains("not converged after 200 iterations")
            && err.contains("try --max-steps 2000 or a looser --ftol"),
        "{err}"
    );
    assert!(err.contains("not written"), "{err}");
    assert!(!out.exists());
    assert!(!tmp.path().join("min.unconverged.xyz").exists());
    // Asked: the last frame goes to min.unconverged.xyz, never to min.xyz.
    let res = minimize_200(&["--write-unconverged"]);
    assert!(!res.status.success());
    assert!(stderr(&res).contains("min.unconverged.xyz"));
    assert!(!out.exists());
    let text = std::fs::read_to_string(tmp.path().join("min.unconverged.xyz")).unwrap();
    assert!(!text.contains("NaN") && !text.contains("nan"));
    // Converged (a loose tolerance): written to --out.
    let res = polytube(&["minimize", "--xyz", &frame, "--ftol", "10", "--out", &o]);
    ok(&res);
    assert!(out.exists());
}

#[test]
fn the_default_iteration_limit_is_a_few_seconds() {
    let help = ok(&polytube(&["minimize", "--help"]));
    assert!(help.contains("[default: 50000]"), "{help}");
}
