//! Robustness end to end: processes started together never mix their files (parallel
//! sweep tasks, runs without `--out`, a second writer into a live directory); a run stopped
//! by a signal (or kill -9) at any moment resumes to the bytes of an uninterrupted run;
//! `--resume` refuses an edited `config.toml` and a tampered checkpoint, naming the key;
//! `--force` keeps what polytube did not write; oversized inputs are refused at once.

mod common;
use common::{assert_input_error, ok, polytube, s, stderr, wobble_plan};

use polytube_io::run_files::RunState;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn spawn(args: &[&str], cwd: Option<&Path>) -> Child {
    let mut c = Command::new(env!("CARGO_BIN_EXE_polytube"));
    c.args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if let Some(d) = cwd {
        c.current_dir(d);
    }
    c.spawn().expect("the binary starts")
}

fn signal(child: &Child, sig: &str) {
    let st = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
}

const RUN_FILES: [&str; 5] = [
    "final.xyz",
    "trajectory.xyz",
    "timeseries.csv",
    "checkpoint.bin",
    "config.toml",
];

fn same_files(a: &Path, b: &Path, what: &str) {
    for f in RUN_FILES {
        let (x, y) = (std::fs::read(a.join(f)), std::fs::read(b.join(f)));
        assert!(
            x.is_ok() && x.ok() == y.ok(),
            "{what}: {f} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

/// Four points of one replica, 200 steps each.
fn plan_text() -> String {
    wobble_plan(
        "par",
        1,
        3,
        200,
        &[r#""model.N" = [2, 3]"#, r#""dynamics.T" = [1.0, 2.0]"#],
    )
}

#[test]
fn parallel_sweep_tasks_all_succeed_and_collect_like_a_serial_sweep() {
    let d = tempfile::tempdir().unwrap();
    let plan = d.path().join("plan.toml");
    std::fs::write(&plan, plan_text()).unwrap();
    let serial = d.path().join("serial");
    ok(&polytube(&["sweep", &s(&plan), "--out", &s(&serial)]));
    let want = std::fs::read(serial.join("collected.json")).unwrap();
    for round in 0..4 {
        let out = d.path().join(format!("par-{round}"));
        let kids: Vec<Child> = (0..4)
            .map(|t| {
                spawn(
                    &[
                        "sweep",
                        &s(&plan),
                        "--task",
                        &t.to_string(),
                        "--out",
                        &s(&out),
                    ],
                    None,
                )
            })
            .collect();
        for (t, k) in kids.into_iter().enumerate() {
            let o = k.wait_with_output().unwrap();
            assert!(
                o.status.success(),
                "round {round}, task {t}: {}",
                stderr(&o)
            );
        }
        ok(&polytube(&["sweep", "collect", &s(&out)]));
        assert_eq!(
            std::fs::read(out.join("collected.json")).unwrap(),
            want,
            "round {round}: collected.json differs from the serial sweep"
        );
        let stray: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect();
        assert!(stray.is_empty(), "temporaries left: {stray:?}");
    }
}

#[test]
fn a_task_out_of_range_creates_nothing() {
    let d = tempfile::tempdir().unwrap();
    let plan = d.path().join("plan.toml");
    std::fs::write(&plan, plan_text()).unwrap();
    let out = d.path().join("s");
    let o = polytube(&["sweep", &s(&plan), "--task", "9", "--out", &s(&out)]);
    assert_input_error(&o, "--task 9");
    assert!(!out.exists());
}

#[test]
fn runs_started_together_without_out_get_their_own_directories() {
    let d = tempfile::tempdir().unwrap();
    let kids: Vec<Child> = (1..=6)
        .map(|i| {
            spawn(
                &[
                    "run",
                    "--set",
                    &format!("dynamics.T={i}"),
                    "--set",
                    "model.N=2",
                    "--set",
                    "dynamics.steps=100",
                ],
                Some(d.path()),
            )
        })
        .collect();
    for k in kids {
        let o = k.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let mut temps: Vec<String> = std::fs::read_dir(d.path().join("runs"))
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            assert!(
                p.join("summary.json").exists(),
                "{} unfinished",
                p.display()
            );
            let cfg = std::fs::read_to_string(p.join("config.toml")).unwrap();
            let line = cfg
                .lines()
                .find(|l| l.starts_with("T = "))
                .unwrap()
                .to_string();
            line
        })
        .collect();
    temps.sort();
    let want: Vec<String> = (1..=6).map(|i| format!("T = {i}.0")).collect();
    assert_eq!(temps, want, "six directories, one per run");
}

fn long_run(dir: &Path) -> Vec<String> {
    [
        "run",
        "--set",
        "model.N=4",
        "--set",
        "dynamics.steps=100000000",
        "--set",
        "output.trajectory_every=100",
        "--set",
        "output.timeseries_every=10",
        "--out",
        &s(dir),
    ]
    .map(String::from)
    .to_vec()
}

fn args(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn a_run_stopped_by_a_signal_resumes_to_the_bytes_of_an_uninterrupted_run() {
    let d = tempfile::tempdir().unwrap();
    let cases = [
        ("-INT", 200u64, 130),
        ("-TERM", 200, 143),
        ("-INT", 2000, 130),
        ("-TERM", 2000, 143),
        ("-HUP", 200, 129),
        ("-KILL", 200, -9),
    ];
    for (k, (sig, ms, code)) in cases.into_iter().enumerate() {
        let dir = d.path().join(format!("stopped-{k}"));
        let a = long_run(&dir);
        let child = spawn(&args(&a), None);
        std::thread::sleep(Duration::from_millis(ms));
        signal(&child, sig);
        let o = child.wait_with_output().unwrap();
        let what = format!("{sig} after {ms} ms");
        if code > 0 {
            assert_eq!(o.status.code(), Some(code), "{what}: {}", stderr(&o));
            let err = stderr(&o);
            assert!(err.contains("stopped at step"), "{what}: {err}");
            assert!(
                err.contains(&format!("polytube run --resume {}", dir.display())),
                "{what}: {err}"
            );
        } else {
            assert_eq!(o.status.code(), None, "{what}: killed");
        }
        // The signal arrived while the run was going: a checkpoint short of the end.
        let state = RunState::read(&dir.join("checkpoint.bin")).expect("a checkpoint");
        let step = state.sim.step;
        assert!(step < 100_000_000, "{what}: step {step}");
        let end = (step + 250).to_string();
        let set = format!("dynamics.steps={end}");
        let o = polytube(&["run", "--resume", &s(&dir), "--set", &set]);
        assert!(o.status.success(), "{what}: resume: {}", stderr(&o));
        let whole = d.path().join(format!("whole-{k}"));
        let mut w = long_run(&whole);
        w[4] = set.clone();
        ok(&polytube(&args(&w)));
        same_files(&whole, &dir, &what);
    }
}

#[test]
fn a_second_writer_of_a_live_directory_is_refused_naming_the_holder() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("live");
    let a = long_run(&dir);
    let child = spawn(&args(&a), None);
    let t = Instant::now();
    while !dir.join("checkpoint.bin").exists() && t.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = child.id().to_string();
    let o = polytube(&["run", "--set", "model.N=3", "--out", &s(&dir), "--force"]);
    assert_input_error(&o, &format!("polytube process {pid}"));
    let o = polytube(&["run", "--resume", &s(&dir)]);
    assert_input_error(&o, &format!("polytube process {pid}"));
    signal(&child, "-INT");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    // Its files are its own: N = 4 throughout.
    let cfg = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(cfg.contains("N = 4"), "{cfg}");
}

fn small_run(dir: &Path, steps: u64) -> Output {
    common::small_run_with(dir, steps, &[])
}

/// A run of 300 steps stopped at its checkpoint of step 200 (summary removed), as after a
/// kill.
fn stopped_run(root: &Path, name: &str) -> PathBuf {
    let dir = root.join(name);
    ok(&small_run(&dir, 200));
    let cfg = dir.join("config.toml");
    let text = std::fs::read_to_string(&cfg).unwrap();
    std::fs::write(&cfg, text.replace("steps = 200", "steps = 300")).unwrap();
    std::fs::remove_file(dir.join("summary.json")).unwrap();
    dir
}

#[test]
fn resume_refuses_an_edited_config_naming_the_key() {
    let d = tempfile::tempdir().unwrap();
    let edits = [
        ("T = 3.0", "T = 4.0", "dynamics.T"),
        ("dt = 0.001", "dt = 0.002", "dynamics.dt"),
        ("seed = ", "seed = 9", "dynamics.seed"),
        (
            "integrator = \"bbk\"",
            "integrator = \"gjf\"",
            "dynamics.integrator",
        ),
        ("clamp_rings = 2", "clamp_rings = 1", "dynamics.clamp_rings"),
        ("gamma = ", "gamma = 2.5", "dynamics.gamma"),
        (
            "timeseries_every = 10",
            "timeseries_every = 20",
            "output.timeseries_every",
        ),
        (
            "trajectory_every = 50",
            "trajectory_every = 25",
            "output.trajectory_every",
        ),
        ("mu_c = ", "mu_c = 1.0", "model.mu_c"),
    ];
    for (k, (from, to, key)) in edits.into_iter().enumerate() {
        let dir = stopped_run(d.path(), &format!("e{k}"));
        let cfg = dir.join("config.toml");
        let text = std::fs::read_to_string(&cfg).unwrap();
        let edited: String = text
            .lines()
            .map(|l| {
                if l.starts_with(from) {
                    to.to_string()
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n";
        assert_ne!(edited, text, "{from} not found");
        std::fs::write(&cfg, &edited).unwrap();
        let o = polytube(&["run", "--resume", &s(&dir)]);
        assert_input_error(&o, key);
        assert_eq!(
            std::fs::read_to_string(&cfg).unwrap(),
            edited,
            "{key}: config.toml kept"
        );
    }
    // Fewer steps than done: refused, and config.toml is not rewritten.
    let dir = stopped_run(d.path(), "short");
    let before = std::fs::read(dir.join("config.toml")).unwrap();
    let o = polytube(&["run", "--resume", &s(&dir), "--set", "dynamics.steps=100"]);
    assert_input_error(&o, "has done 200 steps");
    assert_eq!(std::fs::read(dir.join("config.toml")).unwrap(), before);
    // Unchanged, it resumes.
    ok(&polytube(&["run", "--resume", &s(&dir)]));
}

#[test]
fn a_tampered_checkpoint_is_refused_without_a_panic() {
    let d = tempfile::tempdir().unwrap();
    type Edit = fn(&mut RunState);
    let edits: [(&str, Edit, &str); 7] = [
        ("empty pending", |s| s.sim.pending.clear(), "pending noise"),
        (
            "zero rng",
            |s| s.sim.rng = bincode::deserialize(&[0u8; 32]).unwrap(),
            "all-zero",
        ),
        ("other T", |s| s.sim.dynamics.t = 9.0, "dynamics.T"),
        (
            "other clamp",
            |s| s.sim.dynamics.clamp_rings = 0,
            "dynamics.clamp_rings",
        ),
        (
            "short x",
            |s| {
                s.sim.x.pop();
            },
            "x has",
        ),
        ("NaN v", |s| s.sim.v[7][1] = f64::NAN, "v[7]"),
        ("past the end", |s| s.sim.step = 400, "has done 400 steps"),
    ];
    for (k, (what, edit, needle)) in edits.into_iter().enumerate() {
        let dir = stopped_run(d.path(), &format!("t{k}"));
        let cp = dir.join("checkpoint.bin");
        let mut st = RunState::read(&cp).unwrap();
        edit(&mut st);
        std::fs::write(&cp, st.encode().unwrap()).unwrap();
        let o = polytube(&["run", "--resume", &s(&dir)]);
        assert!(!stderr(&o).contains("panicked"), "{what}: {}", stderr(&o));
        assert_input_error(&o, needle);
    }
}

#[test]
fn force_removes_only_what_polytube_wrote() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("r");
    ok(&small_run(&dir, 100));
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    std::fs::write(dir.join("draft.tmp"), "mine").unwrap();
    std::fs::create_dir(dir.join("replica-007")).unwrap();
    std::fs::write(dir.join("replica-007/notes.txt"), "mine").unwrap();
    std::fs::write(dir.join(".config.toml.1.2.tmp"), "stale").unwrap();
    let mut o = small_run(&dir, 100);
    assert_input_error(&o, "not empty");
    o = polytube(&[
        "run",
        "--set",
        "model.N=2",
        "--set",
        "dynamics.steps=50",
        "--out",
        &s(&dir),
        "--force",
    ]);
    ok(&o);
    for f in ["notes.txt", "draft.tmp", "replica-007/notes.txt"] {
        assert_eq!(std::fs::read_to_string(dir.join(f)).unwrap(), "mine", "{f}");
    }
    assert!(!dir.join(".config.toml.1.2.tmp").exists());
    // A config.toml polytube did not write is kept, and the run refused.
    let user = d.path().join("u");
    std::fs::create_dir(&user).unwrap();
    std::fs::write(user.join("config.toml"), "[model]\nN = 2\n").unwrap();
    let o = polytube(&["run", "--out", &s(&user), "--force"]);
    assert_input_error(&o, "was not written by polytube");
    assert_eq!(
        std::fs::read_to_string(user.join("config.toml")).unwrap(),
        "[model]\nN = 2\n"
    );
}

#[test]
fn oversized_and_non_finite_inputs_are_refused_at_once() {
    let d = tempfile::tempdir().unwrap();
    let out = s(&d.path().join("big"));
    let t = Instant::now();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "run",
                "--set",
                "model.N=100000",
                "--set",
                "model.P=1000",
                "--out",
                &out,
            ],
            "at most 2000000 vertices",
        ),
        (
            vec![
                "theory",
                "rotor",
                "--from-arc",
                "--kappa=0.01",
                "--temperature=3",
                "--sections=100000000",
            ],
            "at most 2000000",
        ),
        (
            vec![
                "theory",
                "kink-deflection",
                "--kappa=0.01",
                "--sections=100000",
            ],
            "evaluations",
        ),
        (
            vec!["run", "--threads", "100000", "--out", &out],
            "--threads 100000: at most",
        ),
        (
            vec![
                "run",
                "--set",
                "dynamics.steps=18446744073709551615",
                "--out",
                &out,
            ],
            "from 0 to 9223372036854775807",
        ),
        (
            vec!["run", "--set", "model.P=-1", "--out", &out],
            "an integer from 5 to 1000",
        ),
    ];
    for (a, needle) in cases {
        let o = polytube(&a);
        assert_input_error(&o, needle);
    }
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
    assert!(!Path::new(&out).join("config.toml").exists());
    // A frame whose energy is not finite.
    let frame = d.path().join("frame.xyz");
    let run = d.path().join("r");
    ok(&small_run(&run, 10));
    let text = std::fs::read_to_string(run.join("final.xyz")).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut f: Vec<String> = lines[30].split_whitespace().map(String::from).collect();
    f[1] = "1e308".into();
    lines[30] = f.join(" ");
    std::fs::write(&frame, lines.join("\n") + "\n").unwrap();
    let o = polytube(&["energy", "--xyz", &s(&frame), "--set", "model.N=2"]);
    assert_input_error(&o, "no finite energy");
}
