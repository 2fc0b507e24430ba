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
    let csv = std::fs::read_to_string(dir.join("mixed_precision.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 7, "{csv}");
    for name in ["D_phi", "delta_E_V"] {
        let r = rows.iter().find(|r| r[0] == name).expect(name);
        let z: f64 = r[5].parse().unwrap();
        assert!(z.is_finite() && r[1] != r[3], "{name}: {r:?}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["results"]["steps_reached"]["mixed"], 4000);
    // Done figures are not recomputed.
    let o = polytube(&["reproduce", "all", "--quick", "--out", &out_s]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("done already").count(), ids.len(), "{err}");
    // An unknown figure is bad input.
    let o = polytube(&["reproduce", "fig99", "--quick", "--out", &out_s]);
    assert_eq!(o.status.code(), Some(2));
}
