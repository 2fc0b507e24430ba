//! `polytube reproduce --quick` computes every figure: each writes a summary.json of
//! finite numbers, PNG and SVG plots that are well formed, and CSV data with consistent
//! rows; a second call finds the figures done and recomputes nothing.

mod common;
use common::polytube;

use std::path::Path;

fn check_numbers(v: &serde_json::Value, path: &str, count: &mut usize) {
    match v {
        serde_json::Value::Number(n) => {
            let x = n.as_f64().unwrap();
            assert!(x.is_finite(), "{path} = {x}");
            *count += 1;
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                check_numbers(x, &format!("{path}[{i}]"), count);
            }
        }
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                check_numbers(x, &format!("{path}.{k}"), count);
            }
        }
        _ => {}
    }
}

fn check_files(dir: &Path) {
    let mut pngs = 0;
    let mut svgs = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            !name.contains(".tmp"),
            "temporary file left: {}",
            p.display()
        );
        match p.extension().and_then(|x| x.to_str()) {
            Some("png") => {
                let b = std::fs::read(&p).unwrap();
                assert!(
                    b.starts_with(b"\x89PNG\r\n\x1a\n") && b.len() > 1000,
                    "{}",
                    p.display()
                );
                pngs += 1;
            }
            Some("svg") => {
                let t = std::fs::read_to_string(&p).unwrap();
                assert!(
                    t.contains("<svg") && t.trim_end().ends_with("</svg>"),
                    "{}",
                    p.display()
                );
                // A --quick figure says in its title that it only checks the pipeline.
                assert!(
                    t.contains("pipeline check (--quick), not a result"),
                    "{}: no --quick note in the title",
                    p.display()
                );
                svgs += 1;
            }
            Some("csv") => {
                let t = std::fs::read_to_string(&p).unwrap();
                let mut lines = t.lines();
                let cols = lines.next().unwrap().split(',').count();
                let mut rows = 0;
                for l in lines {
                    assert_eq!(l.split(',').count(), cols, "{}: {l}", p.display());
                    rows += 1;
                }
                assert!(rows > 0, "{} has no rows", p.display());
            }
            _ => {}
        }
    }
    assert!(pngs > 0, "{}: no PNG", dir.display());
    assert!(svgs > 0, "{}: no SVG", dir.display());
}

/// A CSV file's text and its rows after the header, split at commas.
fn csv_rows(path: &Path) -> (String, Vec<Vec<String>>) {
    let csv = std::fs::read_to_string(path).unwrap();
    let rows = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (csv, rows)
}

#[test]
fn quick_reproduction_of_every_figure() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("repro");
    let out_s = out.to_string_lossy().into_owned();
    let o = polytube(&["reproduce", "all", "--quick", "--out", &out_s]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let list = polytube(&["reproduce", "--list"]);
    let ids: Vec<String> = String::from_utf8_lossy(&list.stdout)
        .lines()
        .map(|l| l.split_whitespace().next().unwrap().to_string())
        .collect();
    assert!(ids.len() >= 3);
    for id in &ids {
        let dir = out.join(id);
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["fidelity"], "quick");
        let mut count = 0;
        check_numbers(&summary["results"], id, &mut count);
        assert!(count > 0, "{id}: no numbers");
        check_files(&dir);
    }
    // The regime map: the screen's points at T = 3 and the confirmation's three
    // temperatures, each row with the steps it reached, and the twist of the confostacks.
    let csv = std::fs::read_to_string(out.join("regime").join("regime.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (t, steps, twist) = (col("T"), col("steps_reached"), col("twist_rad_per_ring"));
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    for temp in ["3.0", "6.0", "10.0"] {
        assert!(rows.iter().any(|r| r[t] == temp), "no row at T = {temp}");
    }
    for r in &rows {
        assert_eq!(r[steps], "4000", "{r:?}");
    }
    let twisted = rows
        .iter()
        .filter(|r| r[twist].parse::<f64>().is_ok_and(f64::is_finite));
    assert!(twisted.count() > 0, "no twist measured");
    assert!(out.join("regime").join("regime_collapse.png").is_file());
    // Mixed against double precision: each observable with both values and z, the
    // barrier and D_φ measured in both.
    let dir = out.join("mixed-precision");
    let (csv, rows) = csv_rows(&dir.join("mixed_precision.csv"));
    assert_eq!(rows.len(), 7, "{csv}");
    for name in ["D_phi", "delta_E_V"] {
        let r = rows.iter().find(|r| r[0] == name).expect(name);
        let z: f64 = r[5].parse().unwrap();
        assert!(z.is_finite() && r[1] != r[3], "{name}: {r:?}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["results"]["steps_reached"]["mixed"], 4000);
    // The N scan: a barrier by the windows at every N of the scan, the mobility measured
    // at the N of its unbiased replicas with a fit range past its crossing time, the
    // verdict on the regime and the screen's candidate.
    let dir = out.join("nscan");
    let (csv, rows) = csv_rows(&dir.join("nscan.csv"));
    assert_eq!(
        rows.iter().map(|r| r[0].as_str()).collect::<Vec<_>>(),
        ["4", "5", "6"],
        "{csv}"
    );
    for r in &rows {
        assert!(r[1].parse::<f64>().is_ok_and(f64::is_finite), "{r:?}");
    }
    for r in &rows[..2] {
        let (d, lo, hi): (f64, f64, f64) = (
            r[6].parse().unwrap(),
            r[14].parse().unwrap(),
            r[15].parse().unwrap(),
        );
        assert!(d > 0.0 && lo > 0.0 && hi > lo, "{r:?}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let res = &summary["results"];
    assert!(res["regime"].as_str().is_some_and(|s| !s.is_empty()));
    assert_eq!(res["search"].as_array().map(Vec::len), Some(1));
    assert_eq!(res["mobility"].as_array().map(Vec::len), Some(2));
    assert!(dir.join("nscan_barrier.png").is_file() && dir.join("nscan_search.png").is_file());
    // nscan holds Figs. 7 and 9 at its point too, the same as fig7's and fig9's sides.
    assert_eq!(res["fig7"]["N"], 5, "{}", res["fig7"]);
    assert!(dir.join("fig9b_deflection_wobble_barrier.png").is_file());
    // Figs. 7, 9 and 10 beside `wobble` at `wobble-barrier`, on the longest tube that the
    // scan and its unbiased replicas share (N = 5 at --quick): V(φ) by the windows and by
    // the replicas' histogram, the transition states' deflection, D̃ with ΔE(N).
    let results = |id: &str| -> serde_json::Value {
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(id).join("summary.json")).unwrap(),
        )
        .unwrap();
        s["results"]["wobble_barrier"].clone()
    };
    let f7 = results("fig7");
    assert_eq!(f7, res["fig7"]);
    for key in ["delta_e_umbrella", "delta_e_histogram"] {
        assert!(
            f7[key]["value"].as_f64().is_some_and(f64::is_finite),
            "{key}: {f7}"
        );
    }
    assert!(out
        .join("fig7")
        .join("fig7_barrier_wobble_barrier.png")
        .is_file());
    let f9 = results("fig9");
    assert_eq!(f9["N"], 5, "{f9}");
    assert_eq!(f9["steps_reached"], 4000, "{f9}");
    assert!(
        f9["max_rms_y_all"]["value"]
            .as_f64()
            .is_some_and(|x| x > 0.0),
        "{f9}"
    );
    assert!(out
        .join("fig9")
        .join("fig9b_deflection_wobble_barrier.png")
        .is_file());
    let f10 = results("fig10");
    let pts = f10["points"]
        .as_array()
        .expect("fig10 wobble_barrier points");
    assert_eq!(
        pts.iter()
            .map(|p| p["N"].as_u64().unwrap())
            .collect::<Vec<_>>(),
        [4, 5],
        "{f10}"
    );
    for p in pts {
        assert!(p["D_scaled"].as_f64().is_some_and(|x| x > 0.0), "{p}");
    }
    // The seam: 13_3 against 13_0 in every part, its files, the S = 3 model consistent
    // (a stress-free reference, forces the gradient of the energy), and the finite
    // numbers each part must have.
    let dir = out.join("seam");
    for f in [
        "seam_ground_states.csv",
        "seam_flip.csv",
        "seam_fold.csv",
        "seam_diffusion.csv",
        "seam_handedness.csv",
        "seam_flip.png",
        "seam_fold.png",
        "seam_diffusion.png",
        "seam_handedness.png",
    ] {
        assert!(dir.join(f).is_file(), "seam: no {f}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let res = &summary["results"];
    let finite = |v: &serde_json::Value| v.as_f64().is_some_and(f64::is_finite);
    let points = res["ground_states"]["points"].as_array().expect("points");
    assert_eq!(points.len(), 2, "{points:?}");
    for p in points {
        assert_eq!(p["N"], 2, "{p}");
        assert!(finite(&p["seam_minus_symmetric"]), "{p}");
        let s: Vec<u64> = p["cases"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["S"].as_u64().unwrap())
            .collect();
        assert_eq!(s, [0, 3], "{p}");
    }
    let flips = res["flip"]["cases"].as_array().expect("flip cases");
    assert_eq!(flips.len(), 4);
    for c in flips {
        let cols = c["columns"].as_array().unwrap();
        assert_eq!(cols.len(), 3, "{c}");
        for x in cols {
            assert!(finite(&x["path_barrier"]) && finite(&x["cost"]), "{x}");
        }
    }
    // S = 0 is symmetric: every column costs the same, to the minimiser's tolerance (a
    // part in 10⁶ of the barrier at --quick's force tolerance of 10⁻³).
    for c in flips.iter().filter(|c| c["S"] == 0) {
        let top = c["columns"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x["path_barrier"].as_f64().unwrap().abs())
            .fold(0.0, f64::max);
        assert!(c["spread"].as_f64().unwrap().abs() < 1e-6 * top, "{c}");
    }
    let cons = &res["fold"]["consistency"];
    assert!(
        cons["reference_energy"].as_f64().unwrap().abs() < 1e-12,
        "{cons}"
    );
    assert!(
        cons["reference_max_force"].as_f64().unwrap() < 1e-8,
        "{cons}"
    );
    assert!(
        cons["frame_force_relative_error"].as_f64().unwrap() < 1e-6,
        "{cons}"
    );
    for c in res["fold"]["cases"].as_array().unwrap() {
        assert_eq!(c["replicas"], 8, "{c}");
        assert!(finite(&c["energy_at_t3"][0]), "{c}");
    }
    assert!(
        finite(&res["diffusion"]["ratio_13_3_over_13_0"][0]),
        "{res}"
    );
    let hands = res["handedness"]["cases"].as_array().unwrap();
    assert_eq!(hands.len(), 6);
    for c in hands {
        let n = ["right", "left", "undetermined"]
            .iter()
            .map(|k| c[*k].as_u64().unwrap())
            .sum::<u64>();
        assert_eq!(n, 2, "{c}");
        let p = c["binomial_p_50_50"].as_f64().unwrap();
        assert!(p > 0.0 && p <= 1.0, "{c}");
    }
    // V(φ) over the turn: S = 0 and S = 3, each with P wells and P saddles.
    let turns = res["turn"]["cases"].as_array().unwrap();
    assert_eq!(turns.len(), 2);
    for c in turns {
        assert!(finite(&c["delta_e_turn"][0]), "{c}");
        assert_eq!(c["wells"].as_array().map(Vec::len), Some(13), "{c}");
        assert_eq!(c["saddles"].as_array().map(Vec::len), Some(13), "{c}");
    }
    assert!(dir.join("seam_turn.csv").is_file() && dir.join("seam_turn.png").is_file());
    // Done figures are not recomputed.
    let o = polytube(&["reproduce", "all", "--quick", "--out", &out_s]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("done already").count(), ids.len(), "{err}");
    // An unknown figure is bad input.
    let o = polytube(&["reproduce", "fig99", "--quick", "--out", &out_s]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn quick_reproduction_in_mixed_precision_and_for_a_cluster() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("repro");
    let out_s = out.to_string_lossy().into_owned();
    let o = polytube(&[
        "reproduce",
        "fig8",
        "--quick",
        "--precision",
        "mixed",
        "--out",
        &out_s,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("fig8").join("summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["fidelity"], "quick");
    assert_eq!(summary["precision"], "mixed");
    let mut count = 0;
    check_numbers(&summary["results"], "fig8", &mut count);
    assert!(count > 0, "fig8: no numbers");
    check_files(&out.join("fig8"));
    // Every run of the figure in mixed precision, apart from double precision's.
    let points = out.join("runs/quick-mixed/diffusion-sweep/points");
    let mut n = 0;
    for p in std::fs::read_dir(&points).unwrap() {
        let cfg = std::fs::read_to_string(p.unwrap().path().join("config.toml")).unwrap();
        assert!(cfg.contains("precision = \"mixed\""), "{cfg}");
        n += 1;
    }
    assert_eq!(n, 4, "the quick N × T grid");
    assert!(!out.join("runs/quick").exists());
    // The same figure in double precision does not take the mixed results for its own.
    let o = polytube(&["reproduce", "fig8", "--quick", "--out", &out_s]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("quick, mixed"), "{err}");

    // For a cluster: the figure's sweep written as a job array, nothing run or drawn.
    let out2 = d.path().join("cluster");
    let out2_s = out2.to_string_lossy().into_owned();
    let o = polytube(&[
        "reproduce",
        "fig8",
        "--quick",
        "--out",
        &out2_s,
        "--emit-slurm",
        "--time",
        "00:20:00",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let script = out2.join("runs/quick/diffusion-sweep/slurm.sh");
    assert!(err.contains(&format!("bash {}", script.display())), "{err}");
    let text = std::fs::read_to_string(&script).unwrap();
    assert!(text.contains("#SBATCH --array=0-3\n"), "{text}");
    assert!(text.contains("#SBATCH --time=00:20:00\n"), "{text}");
    assert!(!out2.join("fig8").join("summary.json").exists());
}
