//! `polytube sweep` end to end: a tiny plan run locally in one process and as separate
//! `--task` processes in reverse order collects to identical files; `--list-tasks` and
//! `--emit-slurm` say what they should; seeds follow the parameter values; bad plans are
//! one line with exit status 2.

mod common;
use common::{ok, polytube, s, wobble_plan};

use std::path::Path;

/// Two points of two replicas, 300 steps each.
fn plan_text() -> String {
    wobble_plan("tiny", 2, 7, 300, &[r#""model.N" = [2, 3]"#])
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn local_and_task_runs_collect_identically() {
    let d = tempfile::tempdir().unwrap();
    let plan = d.path().join("plan.toml");
    std::fs::write(&plan, plan_text()).unwrap();
    let (a, b) = (d.path().join("a"), d.path().join("b"));

    // (a) everything in one process, two threads.
    let out = ok(&polytube(&[
        "sweep",
        &s(&plan),
        "--out",
        &s(&a),
        "--threads",
        "2",
    ]));
    assert!(out.contains("collected 2 points"), "{out}");

    // (b) one process per task, in reverse order, then collect.
    for task in ["1", "0"] {
        ok(&polytube(&[
            "sweep",
            &s(&plan),
            "--task",
            task,
            "--out",
            &s(&b),
        ]));
    }
    // Every task has run: collect succeeds.
    ok(&polytube(&["sweep", "collect", &s(&b)]));

    let ca = std::fs::read(a.join("collected.json")).unwrap();
    let cb = std::fs::read(b.join("collected.json")).unwrap();
    assert_eq!(ca, cb, "collected.json differs between local and task runs");

    let c = json(&a.join("collected.json"));
    let points = c["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    assert_eq!(points[0]["parameters"]["model.N"], 2);
    assert_eq!(points[1]["parameters"]["model.N"], 3);
    assert_ne!(points[0]["seed"], points[1]["seed"]);
    for p in points {
        let reps = p["replicas"].as_array().unwrap();
        assert_eq!(reps.len(), 2);
        for r in reps {
            assert_eq!(r["steps"], 300);
            assert!(r["energy"]["total"].as_f64().unwrap().is_finite());
            assert!(r["mean_kinetic_temperature"].as_f64().unwrap() > 0.0);
            assert!(r.get("wall_seconds").is_none());
        }
        // Replicas have their own noise streams.
        assert_ne!(reps[0]["energy"], reps[1]["energy"]);
        let dir = p["dir"].as_str().unwrap();
        for r in ["replica-000", "replica-001"] {
            let fa = std::fs::read(a.join(dir).join(r).join("final.xyz")).unwrap();
            let fb = std::fs::read(b.join(dir).join(r).join("final.xyz")).unwrap();
            assert_eq!(fa, fb, "{dir}/{r}/final.xyz differs");
        }
        // A point folder is a run directory with the resolved configuration.
        let cfg = std::fs::read_to_string(a.join(dir).join("config.toml")).unwrap();
        assert!(cfg.contains(&format!("seed = {}", p["seed"])), "{cfg}");
    }
    assert_eq!(
        std::fs::read_to_string(a.join("plan.toml")).unwrap(),
        plan_text()
    );
    let index = json(&a.join("index.json"));
    for p in index["points"].as_array().unwrap() {
        assert_eq!(p["status"], "done");
    }

    // Running a finished sweep again only collects, to the same file.
    let again = polytube(&["sweep", &s(&plan), "--out", &s(&a)]);
    ok(&again);
    assert!(String::from_utf8_lossy(&again.stderr).contains("2 of 2 points already done"));
    assert_eq!(std::fs::read(a.join("collected.json")).unwrap(), ca);

    // A different plan into the same folder is refused.
    let other = d.path().join("other.toml");
    std::fs::write(&other, plan_text().replace("seed = 7", "seed = 8")).unwrap();
    let o = polytube(&["sweep", &s(&other), "--out", &s(&a)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("different sweep"));

    // Seeds follow the values: a plan with one more N gives N = 2 and 3 the same seeds.
    let wider = d.path().join("wider.toml");
    std::fs::write(
        &wider,
        plan_text()
            .replace("[2, 3]", "[4, 3, 2]")
            .replace("tiny", "wider"),
    )
    .unwrap();
    let w = d.path().join("w");
    ok(&polytube(&[
        "sweep",
        &s(&wider),
        "--out",
        &s(&w),
        "--task",
        "0",
    ]));
    let wi = json(&w.join("index.json"));
    let seed_of = |doc: &serde_json::Value, n: i64| {
        doc["points"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["parameters"]["model.N"] == n)
            .map(|p| p["seed"].clone())
            .unwrap()
    };
    assert_eq!(seed_of(&wi, 2), seed_of(&c, 2));
    assert_eq!(seed_of(&wi, 3), seed_of(&c, 3));
}

#[test]
fn collect_refuses_unfinished_tasks() {
    let d = tempfile::tempdir().unwrap();
    let plan = d.path().join("plan.toml");
    std::fs::write(&plan, plan_text()).unwrap();
    let b = d.path().join("b");
    ok(&polytube(&[
        "sweep",
        &s(&plan),
        "--task",
        "1",
        "--out",
        &s(&b),
    ]));
    let o = polytube(&["sweep", "collect", &s(&b)]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("1 of 2 tasks not finished: 0 (pending)"),
        "{err}"
    );
    assert!(!b.join("collected.json").exists());
    let o = polytube(&["sweep", &s(&plan), "--task", "2", "--out", &s(&b)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--task 2"));
}

#[test]
fn list_tasks_and_emit_slurm() {
    let d = tempfile::tempdir().unwrap();
    let plan = d.path().join("plan.toml");
    std::fs::write(&plan, plan_text()).unwrap();
    let out_dir = d.path().join("o");
    let list = ok(&polytube(&[
        "sweep",
        &s(&plan),
        "--list-tasks",
        "--out",
        &s(&out_dir),
    ]));
    let lines: Vec<&str> = list.lines().collect();
    assert_eq!(lines.len(), 2, "{list}");
    let f: Vec<&str> = lines[1].split('\t').collect();
    assert_eq!(f[0], "1");
    assert_eq!(f[1], "model.N=3");
    assert_eq!(f[2], s(&out_dir.join("points").join("001-N3")));
    assert!(!out_dir.exists(), "--list-tasks writes nothing");

    let o = polytube(&[
        "sweep",
        &s(&plan),
        "--out",
        &s(&out_dir),
        "--emit-slurm",
        "--partition",
        "short",
        "--account",
        "lab",
        "--time",
        "01:30:00",
        "--mem",
        "2G",
        "--cpus",
        "4",
        "--throttle",
        "3",
    ]);
    let script = ok(&o);
    let notes = String::from_utf8_lossy(&o.stderr);
    assert!(script.starts_with("#!/bin/bash\n"), "{script}");
    for needle in [
        "#SBATCH --array=0-1%3\n",
        "#SBATCH --partition=short\n",
        "#SBATCH --account=lab\n",
        "#SBATCH --time=01:30:00\n",
        "#SBATCH --mem=2G\n",
        "#SBATCH --cpus-per-task=4\n",
        "#SBATCH --open-mode=append\n",
        "--array-task \"$SLURM_ARRAY_TASK_ID\"",
        "--dependency=afterok:",
        "sweep collect",
    ] {
        assert!(script.contains(needle), "`{needle}` not in:\n{script}");
    }
    assert!(script.contains(&format!("'{}'", s(&plan))), "{script}");
    assert!(
        script.contains(&format!("--out '{}'", s(&out_dir))),
        "{script}"
    );
    assert_eq!(
        std::fs::read_to_string(out_dir.join("slurm.sh")).unwrap(),
        script,
        "the script printed is the one written"
    );
    assert!(
        out_dir.join("slurm").is_dir() && out_dir.join("plan.toml").exists(),
        "--emit-slurm sets the folder up, with the log folder Slurm writes to"
    );
    assert!(
        notes.contains("estimated time per task: ") && notes.contains("ns per lane-step"),
        "{notes}"
    );
    // One task per lane group: two points of two replicas (too few for lanes, so a CPU
    // each), then the same plan at 20 replicas: groups of 8, 8 and 4 per point.
    let tasks = ok(&polytube(&[
        "sweep",
        &s(&plan),
        "--out",
        &s(&out_dir),
        "--list-array",
    ]));
    assert_eq!(tasks.lines().count(), 2, "{tasks}");
    let plan20 = d.path().join("plan20.toml");
    std::fs::write(
        &plan20,
        plan_text().replace("replicas = 2", "replicas = 20"),
    )
    .unwrap();
    let tasks = ok(&polytube(&[
        "sweep",
        &s(&plan20),
        "--out",
        &s(&d.path().join("o20")),
        "--list-array",
    ]));
    let ranges: Vec<&str> = tasks
        .lines()
        .map(|l| l.split('\t').nth(2).unwrap())
        .collect();
    assert_eq!(
        ranges,
        ["0-7", "8-15", "16-19", "0-7", "8-15", "16-19"],
        "{tasks}"
    );

    let o = polytube(&[
        "sweep",
        &s(&plan),
        "--out",
        &s(&out_dir),
        "--emit-slurm",
        "--time",
        "90 minutes",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--time"));
}

#[test]
fn bad_plans_are_one_line_and_exit_status_2() {
    let d = tempfile::tempdir().unwrap();
    let cases = [
        ("[grid]\n\"model.Q\" = [1]\n", "model.Q"),
        ("[grid]\n\"model.N\" = []\n", "model.N"),
        ("[grid]\n\"dynamics.T\" = [\"hot\"]\n", "dynamics.T"),
        ("[grid]\n\"model.N\" = [2, 0]\n", "model.N = 0"),
        ("[set]\n\"dynamics.seed\" = 3\n", "dynamics.seed"),
        ("replicas = \"two\"\n", "replicas"),
        ("wobble = 1\n", "wobble"),
        ("base = \"no-such-preset\"\n", "no-such-preset"),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let name = format!("bad{i}.toml");
        let plan = d.path().join(&name);
        std::fs::write(&plan, text).unwrap();
        let out_dir = d.path().join(format!("o{i}"));
        let o = polytube(&["sweep", &s(&plan), "--out", &s(&out_dir)]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{text}: {err}");
        assert_eq!(err.lines().count(), 1, "{text}: {err}");
        assert!(err.contains(&name), "plan name not in: {err}");
        assert!(err.contains(needle), "`{needle}` not in: {err}");
        assert!(!err.contains("panicked"));
        assert!(!out_dir.exists(), "a bad plan writes nothing");
    }
}

#[test]
fn the_example_plan_is_valid() {
    let plan = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/sweep-wobble.toml");
    let d = tempfile::tempdir().unwrap();
    let list = ok(&polytube(&[
        "sweep",
        &s(&plan),
        "--list-tasks",
        "--out",
        &s(d.path()),
    ]));
    assert_eq!(list.lines().count(), 6, "{list}");
    assert!(list.starts_with("0\tmodel.N=10 dynamics.T=3.0\t"), "{list}");
    // Every other plan under examples/ is valid too.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let out = tempfile::tempdir().unwrap();
            ok(&polytube(&[
                "sweep",
                &s(&path),
                "--list-tasks",
                "--out",
                &s(out.path()),
            ]));
        }
    }
}

/// Fresh replicas share SIMD lanes, those of one point and those of points that differ
/// only in T (here 2 points × 4 replicas in one group of 8): every file of every replica
/// is byte for byte what `polytube run --replicas 4` writes with one replica per thread
/// (one by one, no lanes) from each point's own configuration.
#[test]
fn replicas_in_lanes_write_what_single_runs_write() {
    let d = tempfile::tempdir().unwrap();
    let plan = d.path().join("plan.toml");
    std::fs::write(
        &plan,
        plan_text().replace("replicas = 2", "replicas = 4").replace(
            "\"model.N\" = [2, 3]",
            "\"model.N\" = [2]\n\"dynamics.T\" = [3.0, 6.0]",
        ),
    )
    .unwrap();
    let a = d.path().join("a");
    ok(&polytube(&[
        "sweep",
        &s(&plan),
        "--out",
        &s(&a),
        "--threads",
        "1",
    ]));
    let c = json(&a.join("collected.json"));
    let points = c["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    for (i, p) in points.iter().enumerate() {
        let dir = a.join(p["dir"].as_str().unwrap());
        let single = d.path().join(format!("single-{i}"));
        ok(&polytube(&[
            "run",
            &s(&dir.join("config.toml")),
            "--replicas",
            "4",
            "--threads",
            "4",
            "--out",
            &s(&single),
        ]));
        for r in 0..4 {
            let rep = format!("replica-{r:03}");
            for f in [
                "final.xyz",
                "trajectory.xyz",
                "timeseries.csv",
                "checkpoint.bin",
            ] {
                let x = std::fs::read(dir.join(&rep).join(f)).unwrap();
                let y = std::fs::read(single.join(&rep).join(f)).unwrap();
                assert_eq!(x, y, "point {i} {rep}/{f}");
            }
        }
    }
}
