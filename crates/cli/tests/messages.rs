//! What the binary says when an output cannot be what was asked, or an input is odd: a
//! render to a name that is not `.png`, a preset name far too long to repeat, a write past
//! the file size limit (`ulimit -f`), a trajectory cut mid-frame given to `export-vtk` and
//! `movie`, a movie folder holding an earlier movie, and a movie cut short by `--count`.
//! Each gets one line naming the file, the key or the limit, and no panic; nothing is left
//! half-written.

mod common;
use common::{assert_input_error, ok, polytube, s, stderr};

use std::path::Path;
use std::process::Command;

/// A clamped run of the wobble preset at N = 3: 4 frames (steps 0 … 300), 91 vertices.
fn short_run(dir: &Path) {
    ok(&polytube(&[
        "run",
        "--set",
        "model.N=3",
        "--set",
        "dynamics.steps=300",
        "--set",
        "output.trajectory_every=100",
        "--set",
        "output.progress=false",
        "--out",
        &s(dir),
    ]));
}

/// The sorted names of the entries of `dir` (hidden ones included).
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn render_refuses_an_output_that_is_not_a_png() {
    let d = tempfile::tempdir().unwrap();
    let run = d.path().join("run");
    short_run(&run);
    let out = d.path().join("x.toml");
    let o = polytube(&["render", &s(&run.join("final.xyz")), "--out", &s(&out)]);
    assert_input_error(&o, "must end in .png");
    assert!(stderr(&o).contains("x.toml"), "{}", stderr(&o));
    assert!(!out.exists());
    // Any case of the extension is a PNG.
    let out = d.path().join("x.PNG");
    ok(&polytube(&[
        "render",
        &s(&run.join("final.xyz")),
        "--out",
        &s(&out),
        "--width",
        "60",
        "--height",
        "80",
    ]));
    assert!(out.exists());
}

#[test]
fn an_unknown_preset_name_is_cut_and_the_presets_listed() {
    let d = tempfile::tempdir().unwrap();
    let long = "p".repeat(100_000);
    let o = polytube(&["run", "--preset", &long, "--out", &s(&d.path().join("r"))]);
    assert_input_error(&o, &format!("unknown preset `{}…`", "p".repeat(40)));
    let err = stderr(&o);
    assert!(err.len() < 300, "{} bytes: {err}", err.len());
    assert!(err.contains("known presets: wobble, ring"), "{err}");
    assert!(!d.path().join("r").exists());
}

/// Runs the binary in `cwd` under `ulimit -f BLOCKS` (blocks of 512 B or 1 KiB, as the
/// shell counts them: a few kB at most).
fn limited(blocks: u32, args: &[&str], cwd: &Path) -> std::process::Output {
    let mut script = format!("ulimit -f {blocks} && exec \"$0\"");
    for i in 1..=args.len() {
        script.push_str(&format!(" \"${i}\""));
    }
    Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_polytube"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

#[test]
fn a_write_past_the_file_size_limit_names_the_file() {
    let d = tempfile::tempdir().unwrap();
    let run = d.path().join("run");
    short_run(&run);
    let cases: [(&[&str], &str); 4] = [
        (
            &["run", "--set", "model.N=3", "--out", "new-run"],
            "new-run/trajectory.xyz",
        ),
        (&["render", "run/final.xyz", "--out", "a.png"], "a.png"),
        (
            &["movie", "run/trajectory.xyz", "--out", "mv"],
            "mv/frame-0000",
        ),
        (&["analyze", "run", "--out", "an"], "an/analysis.json"),
    ];
    for (args, file) in cases {
        let o = limited(1, args, d.path());
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {:?} {err}", o.status);
        let lines: Vec<&str> = err
            .lines()
            .filter(|l| l.starts_with("polytube: error"))
            .collect();
        assert_eq!(lines.len(), 1, "{args:?}: {err}");
        assert!(
            lines[0].contains(&format!("cannot write `{file}"))
                && lines[0].contains("File too large"),
            "{args:?}: {err}"
        );
        assert!(
            !err.contains("panicked") && !err.contains("Custom {"),
            "{err}"
        );
    }
    // An export that cannot be written leaves nothing in its folder.
    let o = limited(1, &["export-vtk", "run", "--out", "vtk"], d.path());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("trajectory_000000.vtp`: File too large"),
        "{}",
        stderr(&o)
    );
    assert!(names(&d.path().join("vtk")).is_empty());
}

#[test]
fn export_vtk_of_a_cut_trajectory_leaves_no_partial_files() {
    let d = tempfile::tempdir().unwrap();
    let run = d.path().join("run");
    short_run(&run);
    let traj = run.join("trajectory.xyz");
    let whole = std::fs::read_to_string(&traj).unwrap();
    let out = d.path().join("vtk");
    // An earlier export of the whole trajectory, and a file of the user's.
    ok(&polytube(&["export-vtk", &s(&run), "--out", &s(&out)]));
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let earlier: Vec<Vec<u8>> = names(&out)
        .iter()
        .map(|n| std::fs::read(out.join(n)).unwrap())
        .collect();

    // Broken in the middle (frame 1 of 4): refused, the earlier export untouched.
    let frame = 93; // lines per frame: the count, the comment, 91 vertices
    let mut lines: Vec<&str> = whole.lines().collect();
    lines[frame + 5] = "C 1.0 2.0";
    std::fs::write(&traj, lines.join("\n") + "\n").unwrap();
    let o = polytube(&["export-vtk", &s(&run), "--out", &s(&out)]);
    assert_input_error(&o, "trajectory.xyz:");
    let now: Vec<Vec<u8>> = names(&out)
        .iter()
        .map(|n| std::fs::read(out.join(n)).unwrap())
        .collect();
    assert_eq!(now, earlier, "the earlier export changed");

    // Cut in the middle of its last frame (a run killed while writing it): the complete
    // frames are exported, with a warning, and nothing else is left.
    let cut = whole
        .lines()
        .take(3 * frame + 40)
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&traj, cut + "\n").unwrap();
    let o = polytube(&["export-vtk", &s(&run), "--out", &s(&out)]);
    let text = ok(&o);
    assert!(text.contains("3 frames"), "{text}");
    let err = stderr(&o);
    assert!(
        err.contains("frame 3, the last, is cut short") && err.lines().count() == 1,
        "{err}"
    );
    assert_eq!(
        names(&out),
        [
            "notes.txt",
            "trajectory.pvd",
            "trajectory_000000.vtp",
            "trajectory_000001.vtp",
            "trajectory_000002.vtp"
        ]
    );
    // Cut within the first frame: nothing to export, nothing written.
    std::fs::write(&traj, whole.lines().take(40).collect::<Vec<_>>().join("\n")).unwrap();
    let fresh = d.path().join("vtk2");
    let o = polytube(&["export-vtk", &s(&run), "--out", &s(&fresh)]);
    assert_input_error(&o, "trajectory.xyz:");
    assert!(names(&fresh).is_empty(), "{:?}", names(&fresh));
}

#[test]
fn movie_replaces_an_earlier_movie_and_says_when_count_leaves_frames_out() {
    let d = tempfile::tempdir().unwrap();
    let run = d.path().join("run");
    short_run(&run);
    let traj = s(&run.join("trajectory.xyz"));
    let out = d.path().join("mv");
    let small = ["--width", "60", "--height", "80"];
    let movie = |extra: &[&str]| {
        let mut a = vec!["movie", &traj, "--out"];
        let o = s(&out);
        a.push(&o);
        a.extend(small);
        a.extend(extra);
        ok(&polytube(&a))
    };
    let text = movie(&[]);
    assert!(!text.contains("--count"), "{text}");
    assert_eq!(names(&out).len(), 4);
    std::fs::write(out.join("frame-notes.txt"), "mine").unwrap();
    std::fs::write(out.join("frame-1.png.bak"), "mine").unwrap();
    // Two of the four, every frame from the first: the earlier movie's frames 2 and 3 go,
    // the user's files stay. (Without --every, two pictures spread over all four.)
    let text = movie(&["--count", "2", "--every", "1"]);
    assert!(
        text.contains("drew 2 of 4 frames; --count to draw more"),
        "{text}"
    );
    assert!(
        text.contains("removed the 4 frame-*.png of an earlier movie"),
        "{text}"
    );
    assert_eq!(
        names(&out),
        [
            "frame-00000.png",
            "frame-00001.png",
            "frame-1.png.bak",
            "frame-notes.txt"
        ]
    );
    // --every and --first count what they select: frames 1 and 3.
    let text = movie(&["--first", "1", "--every", "2", "--count", "1"]);
    assert!(text.contains("drew 1 of 2 frames"), "{text}");
    // A trajectory cut in its last frame: the complete ones are drawn, with a warning.
    let whole = std::fs::read_to_string(&traj).unwrap();
    let cut = whole
        .lines()
        .take(3 * 93 + 40)
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&traj, cut).unwrap();
    let mut a = vec!["movie", &traj, "--out"];
    let o = s(&out);
    a.push(&o);
    a.extend(small);
    let o = polytube(&a);
    let text = ok(&o);
    assert!(
        text.contains("3 pictures") && !text.contains("drew"),
        "{text}"
    );
    assert!(
        stderr(&o).contains("frame 3, the last, is cut short"),
        "{}",
        stderr(&o)
    );
}
