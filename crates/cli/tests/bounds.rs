//! Every count a user gives has a stated limit, checked before anything is allocated,
//! started or written: one line naming the flag and the limit, exit status 2, no panic.

mod common;
use common::{assert_input_error, polytube, s};

use std::time::{Duration, Instant};

#[test]
fn counts_that_make_folders_or_threads_are_bounded() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("r");
    let t = Instant::now();
    assert_input_error(
        &polytube(&["run", "--replicas", "100000000", "--out", &s(&out)]),
        "--replicas 100000000: expected an integer from 1 to 10000",
    );
    assert_input_error(
        &polytube(&["run", "--replicas", "0", "--out", &s(&out)]),
        "--replicas 0: expected an integer from 1 to 10000",
    );
    assert!(!out.exists(), "nothing was made");
    let plan = d.path().join("u.toml");
    std::fs::write(&plan, "windows = 3\nk = 40.0\nsteps = 100\n").unwrap();
    assert_input_error(
        &polytube(&[
            "umbrella",
            &s(&plan),
            "--out",
            &s(&d.path().join("u")),
            "--threads",
            "100000",
        ]),
        "--threads 100000: at most",
    );
    assert!(!d.path().join("u").exists());
    assert_input_error(
        &polytube(&[
            "reproduce",
            "--quick",
            "--out",
            &s(&d.path().join("q")),
            "--threads",
            "100000",
        ]),
        "--threads 100000: at most",
    );
    assert!(!d.path().join("q").exists());
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
}

#[test]
fn counts_that_size_arrays_or_loops_are_bounded() {
    let t = Instant::now();
    let cases: [(&[&str], &str); 4] = [
        (
            &["analyze", ".", "--bins", "4294967296"],
            "--bins must be an integer from 7 to 100000",
        ),
        (
            &[
                "theory",
                "kink",
                "--cp",
                "1",
                "--w",
                "1",
                "--length",
                "10",
                "--profile",
                "--points",
                "10000000000",
            ],
            "--points must be an integer from 2 to 1000000, got 10000000000",
        ),
        (
            &["theory", "three-circle", "--scan", "1:100000:1000000000"],
            "STEPS from 2 to 100000",
        ),
        (
            &[
                "theory",
                "kink-deflection",
                "--kappa=0.01",
                "--sections=10",
                "--points-per-d",
                "10000000000",
            ],
            "at most 10000000 points",
        ),
    ];
    for (args, needle) in cases {
        let o = polytube(args);
        assert_input_error(&o, needle);
    }
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
}
