//! The files of a run directory are safe: `--resume` refuses an edited `[bias]` as it
//! refuses every model, dynamics and output key; `--force` never follows a symbolic link
//! and never replaces a file polytube did not write; a finished run leaves no lock file;
//! an inherited "ignore SIGHUP" (`nohup`) is kept; configuration files are read only up
//! to a size limit.

mod common;
use common::{assert_input_error, ok, polytube, s};

use std::path::{Path, PathBuf};

/// A run of N = 2 with `extra` settings, stopped after 200 of 300 steps (its
/// `config.toml` asks for 300, its summary removed), as a stopped run looks.
fn stopped(root: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let dir = root.join(name);
    let mut sets = vec!["output.progress=false"];
    sets.extend_from_slice(extra);
    ok(&common::small_run_with(&dir, 200, &sets));
    let cfg = dir.join("config.toml");
    let text = std::fs::read_to_string(&cfg).unwrap();
    std::fs::write(&cfg, text.replace("steps = 200", "steps = 300")).unwrap();
    std::fs::remove_file(dir.join("summary.json")).unwrap();
    dir
}

/// `config.toml` of `dir` with its `[bias]` table replaced by `table` (empty: removed).
fn with_bias(dir: &Path, table: &str) {
    let cfg = dir.join("config.toml");
    let text = std::fs::read_to_string(&cfg).unwrap();
    let edited = match text.find("[bias]") {
        Some(start) => {
            let end = text[start + 1..]
                .find("\n[")
                .map_or(text.len(), |i| start + i + 2);
            format!("{}{table}{}", &text[..start], &text[end..])
        }
        None => format!("{text}{table}"),
    };
    std::fs::write(cfg, edited).unwrap();
}

#[test]
fn resume_refuses_a_changed_bias_and_resumes_an_unchanged_one() {
    let d = tempfile::tempdir().unwrap();
    let bias = ["bias.k=40", "bias.phi0=0.5"];
    let cases = [
        (
            "k",
            "[bias]\nkind = \"umbrella\"\nk = 41.0\nphi0 = 0.5\n",
            "bias.k = 41.0",
        ),
        (
            "phi0",
            "[bias]\nkind = \"umbrella\"\nk = 40.0\nphi0 = 0.6\n",
            "bias.phi0 = 0.6",
        ),
        ("removed", "", "gives no bias"),
        ("none", "[bias]\nkind = \"none\"\n", "gives no bias"),
    ];
    for (name, table, needle) in cases {
        let dir = stopped(d.path(), name, &bias);
        with_bias(&dir, table);
        let before = std::fs::read(dir.join("timeseries.csv")).unwrap();
        let o = polytube(&["run", "--resume", &s(&dir)]);
        assert_input_error(&o, needle);
        assert!(
            common::stderr(&o).contains("kind = \"umbrella\", k = 40.0, phi0 = 0.5")
                || name == "k"
                || name == "phi0",
            "{name}: {}",
            common::stderr(&o)
        );
        assert_eq!(
            std::fs::read(dir.join("timeseries.csv")).unwrap(),
            before,
            "{name}: the time series is untouched"
        );
    }
    // A bias added to an unbiased run is refused too.
    let dir = stopped(d.path(), "added", &[]);
    with_bias(&dir, "[bias]\nkind = \"umbrella\"\nk = 40.0\nphi0 = 0.5\n");
    assert_input_error(
        &polytube(&["run", "--resume", &s(&dir)]),
        "but the run was made with no bias",
    );
    // Unchanged, a biased run resumes, and every row has the bias column.
    let dir = stopped(d.path(), "same", &bias);
    ok(&polytube(&["run", "--resume", &s(&dir)]));
    let ts = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let widths: std::collections::BTreeSet<usize> =
        ts.lines().map(|l| l.split(',').count()).collect();
    assert_eq!(widths.len(), 1, "{widths:?}");
    assert!(ts.lines().next().unwrap().ends_with(",bias"));
}

/// `run --force` into `dir`, 50 steps of N = 2.
fn forced(dir: &Path) -> std::process::Output {
    polytube(&[
        "run",
        "--set",
        "model.N=2",
        "--set",
        "dynamics.steps=50",
        "--set",
        "output.progress=false",
        "--out",
        &s(dir),
        "--force",
    ])
}

#[test]
fn force_never_writes_through_a_symlink() {
    let d = tempfile::tempdir().unwrap();
    for name in [
        "trajectory.xyz",
        "timeseries.csv",
        ".polytube.lock",
        "final.xyz",
    ] {
        let dir = d.path().join(format!("r{}", name.replace('.', "_")));
        let target = d.path().join(format!("precious-{name}"));
        std::fs::write(&target, "mine\n").unwrap();
        ok(&forced(&dir));
        let link = dir.join(name);
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let o = forced(&dir);
        assert_input_error(&o, "symbolic link");
        assert_eq!(
            std::fs::read_to_string(&target).unwrap(),
            "mine\n",
            "{name}: the link's target is untouched"
        );
        assert!(
            std::fs::symlink_metadata(&link).unwrap().is_symlink(),
            "{name}"
        );
    }
}

#[test]
fn force_keeps_run_files_that_polytube_did_not_write() {
    let d = tempfile::tempdir().unwrap();
    for name in [
        "timeseries.csv",
        "summary.json",
        "final.xyz",
        "checkpoint.bin",
    ] {
        let dir = d.path().join(format!("r{}", name.replace('.', "_")));
        ok(&forced(&dir));
        std::fs::write(dir.join(name), "my own data\n").unwrap();
        assert_input_error(&forced(&dir), "was not written by polytube");
        assert_eq!(
            std::fs::read_to_string(dir.join(name)).unwrap(),
            "my own data\n",
            "{name}"
        );
        // Nothing else was removed either.
        assert!(dir.join("config.toml").exists(), "{name}");
    }
    // A folder of the user's files under run-file names, with no run in it.
    let user = d.path().join("u");
    std::fs::create_dir(&user).unwrap();
    std::fs::write(user.join("final.xyz"), "3\nmine\nC 0 0 0\n").unwrap();
    assert_input_error(&forced(&user), "final.xyz` was not written by polytube");
    // Polytube's own files are replaced, as before.
    let dir = d.path().join("own");
    ok(&forced(&dir));
    ok(&forced(&dir));
}

#[test]
fn a_finished_run_leaves_no_lock_file() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("r");
    ok(&forced(&dir));
    assert!(!dir.join(".polytube.lock").exists());
    let reps = d.path().join("reps");
    ok(&polytube(&[
        "run",
        "--set",
        "model.N=2",
        "--set",
        "dynamics.steps=20",
        "--set",
        "output.progress=false",
        "--replicas",
        "2",
        "--out",
        &s(&reps),
    ]));
    for f in [
        reps.join(".polytube.lock"),
        reps.join("replica-000/.polytube.lock"),
        reps.join("replica-001/.polytube.lock"),
    ] {
        assert!(!f.exists(), "{}", f.display());
    }
}

#[test]
fn nohup_keeps_a_run_alive_through_a_hangup() {
    use std::process::{Command, Stdio};
    use std::time::Duration;
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("r");
    let mut child = Command::new("nohup")
        .arg(env!("CARGO_BIN_EXE_polytube"))
        .args([
            "run",
            "--set",
            "model.N=2",
            "--set",
            "dynamics.steps=1000000000",
            "--set",
            "output.progress=false",
            "--out",
            &s(&dir),
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("nohup starts");
    let pid = child.id().to_string();
    let kill = |sig: &str| {
        assert!(Command::new("kill")
            .args([sig, &pid])
            .status()
            .unwrap()
            .success());
    };
    // nohup execs the binary in its place (the same pid); wait for the run to start.
    let t = std::time::Instant::now();
    while !dir.join("timeseries.csv").exists() && t.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(50));
    }
    kill("-HUP");
    std::thread::sleep(Duration::from_millis(800));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended on SIGHUP under nohup"
    );
    kill("-TERM");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143), "{}", common::stderr(&o));
    assert!(dir.join("checkpoint.bin").exists());
}

#[test]
fn configuration_and_plan_files_are_read_up_to_a_size_limit() {
    let d = tempfile::tempdir().unwrap();
    let t = std::time::Instant::now();
    let out = s(&d.path().join("r"));
    assert_input_error(
        &polytube(&["run", "/dev/zero", "--out", &out]),
        "`/dev/zero`: larger than 4 MiB, the most this file may have",
    );
    let big = d.path().join("big.toml");
    let mut text = String::from("[model]\nN = 2\n");
    while text.len() <= 4 << 20 {
        text.push_str("# a comment line of a long configuration file\n");
    }
    std::fs::write(&big, &text).unwrap();
    assert_input_error(
        &polytube(&["run", &s(&big), "--out", &out]),
        "larger than 4 MiB",
    );
    assert_input_error(
        &polytube(&["sweep", "/dev/zero", "--out", &out]),
        "larger than 4 MiB",
    );
    assert!(
        t.elapsed() < std::time::Duration::from_secs(10),
        "{:?}",
        t.elapsed()
    );
    assert!(!d.path().join("r").join("config.toml").exists());
}
