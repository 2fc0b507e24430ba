//! Helpers shared by the tests that drive the `polytube` binary.
#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output, Stdio};

/// Runs the binary with `args`, no standard input.
pub fn polytube(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_polytube"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs")
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts success; returns standard output.
pub fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "status {:?}\nstdout: {}\nstderr: {}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        stderr(o)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Asserts a failure with exit status 2 and a single error line containing `needle`.
pub fn assert_input_error(o: &Output, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "status {:?}: {err}", o.status);
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "more than one line: {err}");
    assert!(err.contains(needle), "`{needle}` not in: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// A path as a string argument.
pub fn s(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// A sweep plan of the wobble preset: `replicas` per point, the plan's `seed`, `steps`
/// per run with frames and checkpoints every 100 steps and time-series rows every 10,
/// and the `[grid]` lines `grid` (`"model.N" = [2, 3]`).
pub fn wobble_plan(name: &str, replicas: usize, seed: u64, steps: u64, grid: &[&str]) -> String {
    format!(
        "version = 1\nname = \"{name}\"\nbase = \"wobble\"\nreplicas = {replicas}\nseed = {seed}\n\
         [set]\n\"dynamics.steps\" = {steps}\noutput.trajectory_every = 100\n\
         output.timeseries_every = 10\noutput.checkpoint_every = 100\n[grid]\n{}\n",
        grid.join("\n")
    )
}

/// `polytube run` of the default preset with N = 2 into `dir`: `steps` steps, a checkpoint
/// every 100, a time-series row every 10 and a frame every 50 steps, and the `--set`
/// assignments `extra`.
pub fn small_run_with(dir: &Path, steps: u64, extra: &[&str]) -> Output {
    let steps = format!("dynamics.steps={steps}");
    let mut args = vec![
        "run",
        "--set",
        "model.N=2",
        "--set",
        &steps,
        "--set",
        "output.checkpoint_every=100",
        "--set",
        "output.timeseries_every=10",
        "--set",
        "output.trajectory_every=50",
    ];
    for e in extra {
        args.extend(["--set", e]);
    }
    let out = s(dir);
    args.extend(["--out", &out]);
    polytube(&args)
}

/// A run of the default preset with N = 3 under the umbrella bias k = 40, φ0 = 0.5, 200
/// steps, into `dir` (asserted to succeed).
pub fn biased_run(dir: &Path) {
    ok(&polytube(&[
        "run",
        "--set",
        "model.N=3",
        "--set",
        "dynamics.steps=200",
        "--set",
        "output.progress=false",
        "--set",
        "bias.k=40",
        "--set",
        "bias.phi0=0.5",
        "--out",
        &s(dir),
    ]));
}
