//! Resumed replicas share SIMD lanes: a study extended with more steps continues in one
//! ensemble, and every file it writes is the same, byte for byte, as when each replica is
//! resumed alone. And a run planned as fresh never overwrites one that another process ran
//! in its directory after the plan was made.

use polytube_io::config::RunConfig;
use polytube_runs::progress::{Progress, ProgressFactory, Silent};
use polytube_runs::rundir::{lanes_pay_off, run_replica};
use polytube_runs::schedule::{run_jobs, units, Job};
use std::path::{Path, PathBuf};

const REPLICAS: u64 = 6;

fn config(steps: u64) -> RunConfig {
    let mut c = RunConfig::resolve_text(
        None,
        Some("wobble"),
        &[
            "model.N=5".to_string(),
            format!("dynamics.steps={steps}"),
            "output.trajectory_every=100".to_string(),
            "output.timeseries_every=10".to_string(),
            "output.checkpoint_seconds=0".to_string(),
        ],
    )
    .unwrap();
    c.output.progress = false;
    c
}

fn jobs<'a>(root: &Path, c: &'a RunConfig, resume: bool) -> Vec<Job<'a>> {
    (0..REPLICAS)
        .map(|r| {
            let dir = root.join(format!("replica-{r:03}"));
            std::fs::create_dir_all(&dir).unwrap();
            Job {
                dir,
                replica: r,
                config: c,
                resume,
            }
        })
        .collect()
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let name = e.file_name();
        if name.to_string_lossy().starts_with('.') {
            continue;
        }
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to.join(&name));
        } else {
            std::fs::copy(e.path(), to.join(&name)).unwrap();
        }
    }
}

fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    for name in [
        "final.xyz",
        "trajectory.xyz",
        "timeseries.csv",
        "checkpoint.bin",
    ] {
        out.push((dir.join(name), std::fs::read(dir.join(name)).unwrap()));
    }
    out
}

#[test]
fn resumed_replicas_continue_in_lanes_byte_for_byte_as_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let first = config(600);
    let progress = Silent.start(0, 0, false);
    let p: &dyn Progress = progress.as_ref();
    let a = tmp.path().join("a");
    for r in run_jobs(&jobs(&a, &first, false), Some(1), p, &|_, _| {}).unwrap() {
        r.unwrap();
    }
    let b = tmp.path().join("b");
    copy_dir(&a, &b);

    // Extended to 1500 steps: all six together (in lanes where lanes pay off) …
    let longer = config(1500);
    let resumed = jobs(&a, &longer, true);
    let grouped = units(&resumed);
    if lanes_pay_off(REPLICAS as usize, polytube_core::Precision::F64) {
        assert_eq!(grouped, vec![(0..REPLICAS as usize).collect::<Vec<_>>()]);
    }
    for r in run_jobs(&resumed, Some(1), p, &|_, _| {}).unwrap() {
        assert_eq!(r.unwrap().steps, 1500);
    }
    // … and each alone.
    for r in 0..REPLICAS {
        let dir = b.join(format!("replica-{r:03}"));
        let s = run_replica(&longer, &dir, r, true, &|_| {}).unwrap();
        assert_eq!(s.steps, 1500);
    }
    for r in 0..REPLICAS {
        let name = format!("replica-{r:03}");
        for ((pa, fa), (pb, fb)) in files(&a.join(&name)).into_iter().zip(files(&b.join(&name))) {
            assert!(fa == fb, "{} differs from {}", pa.display(), pb.display());
        }
    }
}

#[test]
fn checkpoints_at_different_steps_run_apart() {
    let tmp = tempfile::tempdir().unwrap();
    let progress = Silent.start(0, 0, false);
    let p: &dyn Progress = progress.as_ref();
    let (short, long) = (config(300), config(600));
    let root = tmp.path().join("mixed");
    let mut all = jobs(&root, &short, false);
    all.truncate(3);
    for r in run_jobs(&all, Some(1), p, &|_, _| {}).unwrap() {
        r.unwrap();
    }
    let rest: Vec<Job> = jobs(&root, &long, false).into_iter().skip(3).collect();
    for r in run_jobs(&rest, Some(1), p, &|_, _| {}).unwrap() {
        r.unwrap();
    }
    // Three checkpoints at step 300, three at 600: two families.
    let longer = config(900);
    let resumed = jobs(&root, &longer, true);
    let grouped = units(&resumed);
    assert!(grouped
        .iter()
        .all(|u| u.iter().all(|&i| i < 3) || u.iter().all(|&i| i >= 3)));
    for r in run_jobs(&resumed, Some(1), p, &|_, _| {}).unwrap() {
        assert_eq!(r.unwrap().steps, 900);
    }
}

#[test]
fn a_run_planned_fresh_leaves_a_run_made_since_as_it_is() {
    let tmp = tempfile::tempdir().unwrap();
    let progress = Silent.start(0, 0, false);
    let p: &dyn Progress = progress.as_ref();
    let c = config(300);
    let root = tmp.path().join("done");
    for r in run_jobs(&jobs(&root, &c, false), Some(1), p, &|_, _| {}).unwrap() {
        r.unwrap();
    }
    let before: Vec<_> = (0..REPLICAS)
        .flat_map(|r| files(&root.join(format!("replica-{r:03}"))))
        .collect();
    // Planned fresh by a second process before the first one ran them: in lanes and alone.
    for r in run_jobs(&jobs(&root, &c, false), Some(1), p, &|_, _| {}).unwrap() {
        let e = r.unwrap_err().to_string();
        assert!(e.contains("started by another process"), "{e}");
    }
    let dir = root.join("replica-000");
    let e = run_replica(&c, &dir, 0, false, &|_| {}).unwrap_err();
    assert!(e.to_string().contains("nothing was overwritten"), "{e}");
    let after: Vec<_> = (0..REPLICAS)
        .flat_map(|r| files(&root.join(format!("replica-{r:03}"))))
        .collect();
    assert!(before == after, "a finished run was changed");
}

/// `ensure_runs` of directories whose configurations differ only in the seed runs them
/// together, byte for byte as `ensure_run` of each alone; run again it leaves
/// them, and given more steps it extends them.
#[test]
fn ensured_runs_of_many_seeds_match_each_run_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let seeded = |seed: u64, steps: u64| {
        let mut c = config(steps);
        c.dynamics.seed = seed;
        c
    };
    let runs: Vec<(PathBuf, RunConfig)> = (0..3)
        .map(|s| (tmp.path().join(format!("many/s{s}")), seeded(40 + s, 300)))
        .collect();
    polytube_runs::launch::ensure_runs(&runs, Some(1), &Silent).unwrap();
    for (dir, cfg) in &runs {
        let alone = tmp.path().join("alone").join(dir.file_name().unwrap());
        polytube_runs::launch::ensure_run(&alone, cfg, 1, Some(1), &Silent).unwrap();
        for ((_, a), (_, b)) in files(dir).into_iter().zip(files(&alone)) {
            assert!(a == b, "{} differs from its run alone", dir.display());
        }
    }
    // Done: nothing is run again.
    let before = files(&runs[0].0);
    let stamp = std::fs::metadata(runs[0].0.join("final.xyz"))
        .unwrap()
        .modified()
        .unwrap();
    polytube_runs::launch::ensure_runs(&runs, Some(1), &Silent).unwrap();
    let after = std::fs::metadata(runs[0].0.join("final.xyz"))
        .unwrap()
        .modified()
        .unwrap();
    assert_eq!(stamp, after);
    assert!(before == files(&runs[0].0));
    // More steps: extended from the checkpoint.
    let longer: Vec<(PathBuf, RunConfig)> = runs
        .iter()
        .map(|(d, c)| (d.clone(), seeded(c.dynamics.seed, 500)))
        .collect();
    polytube_runs::launch::ensure_runs(&longer, Some(1), &Silent).unwrap();
    let state = polytube_io::run_files::RunState::read(&runs[0].0.join("checkpoint.bin")).unwrap();
    assert_eq!(state.sim.step, 500);
}
