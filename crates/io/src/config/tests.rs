//! The configuration: keys against the structs, resolution order, located errors.

use super::keys::Table;
use super::*;
use crate::presets;
use polytube_core::params::{Diagonals, IntegratorKind};
use std::path::Path;

fn err(text: &str) -> String {
    match RunConfig::from_str(text, "config.toml") {
        Ok(c) => panic!("accepted {text:?} as {c:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn key_lists_match_the_structs() {
    // A later parameter at 0 is left out of the file: give it a value.
    let mut c = RunConfig::default();
    c.model.mu_l = 1.0;
    c.model.start = 1;
    let d = toml::Value::try_from(c).unwrap();
    for later in ["mu_l", "start"] {
        assert!(
            !toml::Value::try_from(RunConfig::default()).unwrap()["model"]
                .as_table()
                .unwrap()
                .contains_key(later)
        );
    }
    for t in TABLES {
        let table = Table::from_name(t).unwrap();
        let mut have: Vec<&str> = d[t]
            .as_table()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        let mut want = table.keys().to_vec();
        have.sort_unstable();
        want.sort_unstable();
        assert_eq!(have, want, "keys of [{t}]");
    }
}

#[test]
fn choices_match_the_enums() {
    for d in [Diagonals::Crossed, Diagonals::Zigzag, Diagonals::Uniform] {
        assert!(choices("model", "diagonals").unwrap().contains(&d.name()));
    }
    for i in [
        IntegratorKind::Bbk,
        IntegratorKind::Baoab,
        IntegratorKind::Gjf,
    ] {
        assert!(choices("dynamics", "integrator")
            .unwrap()
            .contains(&i.name()));
    }
    for name in choices("model", "diagonals").unwrap() {
        let c = RunConfig::from_str(&format!("[model]\ndiagonals = \"{name}\""), "x").unwrap();
        assert_eq!(c.model.diagonals.name(), *name);
    }
    for name in choices("dynamics", "integrator").unwrap() {
        let c = RunConfig::from_str(&format!("[dynamics]\nintegrator = \"{name}\""), "x").unwrap();
        assert_eq!(c.dynamics.integrator.name(), *name);
    }
    for name in choices("dynamics", "initial").unwrap() {
        let c = RunConfig::from_str(&format!("[dynamics]\ninitial = \"{name}\""), "x").unwrap();
        assert_eq!(c.dynamics.initial.name(), *name);
    }
}

#[test]
fn empty_file_gives_spec_defaults() {
    assert_eq!(RunConfig::from_str("", "x").unwrap(), RunConfig::default());
    let c = RunConfig::from_str("[model]\nN = 7\n", "x").unwrap();
    assert_eq!(c.model.n, 7);
    assert_eq!(c.dynamics, DynamicsParams::default());
}

#[test]
fn integers_are_accepted_for_numbers() {
    let c = RunConfig::from_str("[dynamics]\nT = 10\n[model]\nmu_s = 20000", "x").unwrap();
    assert_eq!((c.dynamics.t, c.model.mu_s), (10.0, 2.0e4));
}

#[test]
fn dotted_and_inline_tables_work() {
    let c = RunConfig::from_str("model.P = 7\ndynamics = { T = 1.5 }\n", "x").unwrap();
    assert_eq!((c.model.p, c.dynamics.t), (7, 1.5));
}

#[test]
fn errors_name_file_line_column_and_key() {
    let e = err("[model]\nP = 13\nmu_x = 3\n");
    assert!(
        e.starts_with(
            "config.toml:3:1: unknown key `mu_x` in [model]; expected one of P, N, start, diagonals"
        ),
        "{e}"
    );
    let e = err("[model]\nP = 4\n");
    assert!(
        e.starts_with("config.toml:2:1: model.P = 4: expected an integer from 5 to 1000"),
        "{e}"
    );
    let e = err("[model]\nmu_s = \"a\"\n");
    assert_eq!(e, "config.toml:2:1: model.mu_s = \"a\": expected a number");
    let e = err("[modl]\nP = 5\n");
    assert!(
        e.starts_with("config.toml:1:2: unknown table `modl`"),
        "{e}"
    );
    let e = err("foo = 5\n");
    assert!(
        e.starts_with("config.toml:1:1: unknown top-level key `foo`"),
        "{e}"
    );
    let e = err("model = 5\n");
    assert_eq!(e, "config.toml:1:9: model = 5: expected a table [model]");
    let e = err("[model]\nP.x = 5\n");
    assert!(
        e.contains("model.P = { x = 5 }: expected an integer"),
        "{e}"
    );
    let e = err("[model]\nP = \n");
    assert!(
        e.starts_with("config.toml:2:5: ") && !e.contains('\n'),
        "{e}"
    );
    let e = err("[dynamics]\nintegrator = \"rk4\"");
    assert!(
        e.contains("dynamics.integrator = \"rk4\": expected one of \"bbk\", \"baoab\", \"gjf\""),
        "{e}"
    );
}

#[test]
fn first_error_in_file_order_is_reported() {
    // `mu_c` sorts before `zz` and `P`, but `zz` comes first in the file.
    let e = err("[model]\nzz = 1\nP = \"x\"\nmu_c = \"y\"\n");
    assert!(e.contains("unknown key `zz`"), "{e}");
}

#[test]
fn columns_count_characters_not_bytes() {
    let e = err("# μ\n[model]\n\"é\" = 1\n");
    assert!(e.starts_with("config.toml:3:1: unknown key `é`"), "{e}");
}

#[test]
fn missing_file_is_one_line() {
    let e = RunConfig::from_file("/nonexistent/x.toml")
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "cannot read config `/nonexistent/x.toml`: No such file or directory"
    );
}

#[test]
fn version_is_checked() {
    assert_eq!(RunConfig::from_str("version = 1", "x").unwrap().version, 1);
    let e = err("version = 2\n");
    assert!(
        e.starts_with("config.toml:1:11: version = 2: expected 1"),
        "{e}"
    );
    let e = err("version = \"1\"\n");
    assert!(e.contains("version = \"1\": expected 1"), "{e}");
}

#[test]
fn preset_then_file_then_set() {
    let text = "preset = \"ring\"\n[dynamics]\nT = 0.5\n";
    let c = RunConfig::resolve_text(Some((text, "f")), None, &["dynamics.T=7", "model.mu_s=1e5"])
        .unwrap();
    assert_eq!(c.model.n, 1, "from the preset");
    assert_eq!(c.dynamics.t, 7.0, "--set beats the file");
    assert_eq!(c.model.mu_s, 1e5);
    let c = RunConfig::resolve_text(Some((text, "f")), None, &[] as &[&str]).unwrap();
    assert_eq!(c.dynamics.t, 0.5, "the file beats the preset");
    // The command line's preset beats the file's.
    let c = RunConfig::resolve_text(Some((text, "f")), Some("wobble"), &[] as &[&str]).unwrap();
    assert_eq!(
        (c.model.n, c.dynamics.clamp_rings, c.dynamics.t),
        (20, 2, 0.5)
    );
    // No file, no preset: the default preset.
    let c = RunConfig::resolve_text(None, None, &[] as &[&str]).unwrap();
    assert_eq!(c, presets::preset(presets::DEFAULT_PRESET).unwrap());
}

#[test]
fn unknown_preset_lists_known_ones() {
    let e = err("preset = \"wibble\"\n");
    assert!(
        e.starts_with("config.toml:1:10: unknown preset `wibble`; known presets: wobble, ring"),
        "{e}"
    );
    let e = RunConfig::resolve_text(None, Some("nope"), &[] as &[&str])
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("--preset: unknown preset `nope`"), "{e}");
}

#[test]
fn set_overrides() {
    let mut c = RunConfig::default();
    c.apply_set("dynamics.T=10").unwrap();
    assert_eq!(c.dynamics.t, 10.0);
    c.apply_set("model.diagonals=\"zigzag\"").unwrap();
    assert_eq!(c.model.diagonals, Diagonals::Zigzag);
    c.apply_set("model.diagonals=uniform").unwrap();
    assert_eq!(c.model.diagonals, Diagonals::Uniform);
    c.apply_set(" dynamics.integrator = baoab ").unwrap();
    assert_eq!(c.dynamics.integrator, IntegratorKind::Baoab);
    c.apply_set("output.progress=false").unwrap();
    assert!(!c.output.progress);
    c.apply_set("model.P=7").unwrap();
    assert_eq!(c.model.p, 7);
    c.validate().unwrap();

    let e = c.apply_set("model.mu_x=1").unwrap_err().to_string();
    assert_eq!(
        e,
        "--set model.mu_x=1: unknown key `mu_x` in [model]; expected one of P, N, start, diagonals, mu_s, mu_s4, mu_b1, mu_b3, mu_b4, A, B, C, mu_c, mu_l"
    );
    let e = c.apply_set("modl.P=1").unwrap_err().to_string();
    assert!(e.starts_with("--set modl.P=1: unknown table `modl`"), "{e}");
    let e = c.apply_set("model.P=abc").unwrap_err().to_string();
    assert!(
        e.starts_with("--set model.P=abc: model.P = \"abc\": expected an integer"),
        "{e}"
    );
    let e = c.apply_set("model.P=-3").unwrap_err().to_string();
    assert!(e.contains("model.P = -3: expected an integer"), "{e}");
    let e = c.apply_set("dynamics.steps").unwrap_err().to_string();
    assert!(e.contains("expected table.key=value (no `=`)"), "{e}");
    let e = c.apply_set("steps=3").unwrap_err().to_string();
    assert!(e.contains("no `.`"), "{e}");
    let e = c.apply_set("dynamics.steps=").unwrap_err().to_string();
    assert!(e.contains("no value"), "{e}");
    let e = c.apply_set("model.diagonals=zz").unwrap_err().to_string();
    assert!(e.contains("expected one of \"crossed\""), "{e}");
    assert_eq!(
        c.model.p, 7,
        "a failed --set leaves the configuration as it was"
    );
}

#[test]
fn set_ranges_are_checked_after_all_sets() {
    let sets = ["dynamics.clamp_rings=60", "model.N=40"];
    let c = RunConfig::resolve_text(None, None, &sets).unwrap();
    assert_eq!(c.dynamics.clamp_rings, 60);
    let e = RunConfig::resolve_text(None, None, &["model.P=4"])
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("--set model.P=4: model.P = 4: expected an integer from 5 to 1000"),
        "{e}"
    );
    // A range error on a key the user did not set names the file.
    let e = RunConfig::resolve_text(
        Some(("[model]\nN = 1\n", "c.toml")),
        Some("wobble"),
        &["dynamics.clamp_rings=4"],
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("--set dynamics.clamp_rings=4: dynamics.clamp_rings = 4: expected an integer ≤ 2N+1 = 3"), "{e}");
}

#[test]
fn the_start_number_has_one_line_errors_naming_its_range() {
    let c = RunConfig::from_str("[model]\nstart = 3\n", "c.toml").unwrap();
    assert_eq!(c.model.start, 3);
    assert!(c.to_toml_string().unwrap().contains("\nstart = 3\n"));
    assert!(!RunConfig::default()
        .to_toml_string()
        .unwrap()
        .contains("start"));
    let c = RunConfig::from_str("[model]\nstart = 2.0\n", "c.toml").unwrap();
    assert_eq!(c.model.start, 2);
    let e = err("[model]\nP = 13\nstart = 13\n");
    assert_eq!(
        e,
        "c.toml:3:1: model.start = 13: expected an integer from 0 to 12 (0 ≤ S < P = 13 and S ≤ 2N = 40)"
            .replace("c.toml", "config.toml")
    );
    let e = err("[model]\nN = 1\nstart = 3\n");
    assert!(
        e.contains(
            "model.start = 3: expected an integer from 0 to 2 (0 ≤ S < P = 13 and S ≤ 2N = 2)"
        ),
        "{e}"
    );
    for bad in ["-1", "1.5", "\"x\""] {
        let e = err(&format!("[model]\nstart = {bad}\n"));
        assert!(
            e.contains("expected an integer from 0 to P−1 and at most 2N"),
            "{e}"
        );
        assert!(!e.contains('\n'), "{e}");
    }
}

#[test]
fn resolved_config_round_trips() {
    let mut c = presets::preset("coop-helix-200").unwrap();
    c.model.mu_s = 1e-300;
    c.model.mu_c = 5e-324;
    c.model.a = f64::MAX;
    c.model.b = -0.0;
    c.model.c = 0.1 + 0.2;
    c.dynamics.seed = TOML_INT_MAX;
    c.dynamics.integrator = IntegratorKind::Gjf;
    c.model.diagonals = Diagonals::Zigzag;
    c.model.mu_l = 2.5;
    c.model.start = 3;
    c.output.progress = false;
    let text = c.to_toml_string().unwrap();
    assert!(
        text.contains("version = 1") && !text.contains("preset"),
        "{text}"
    );
    let back = RunConfig::from_str(&text, "resolved.toml").unwrap();
    assert_eq!(back, c);
    assert_eq!(back.model.b.to_bits(), (-0.0f64).to_bits());
    for key in MODEL_KEYS.iter().chain(&DYNAMICS_KEYS).chain(&OUTPUT_KEYS) {
        assert!(
            text.lines().any(|l| l.starts_with(&format!("{key} = "))),
            "{key} missing"
        );
    }
}

#[test]
fn unwritable_integers_are_refused() {
    let mut c = RunConfig::default();
    c.dynamics.seed = u64::MAX;
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("dynamics.seed = 18446744073709551615: expected an integer ≤ 9223372036854775807 (the largest"), "{e}");
    assert!(c.to_toml_string().is_err());
}

/// Every file in tests/configs/good is accepted; every file in tests/configs/bad is
/// refused with an error containing the fragment of its first line `# expect: …`.
#[test]
fn example_configs() {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/configs"));
    let list = |dir: &str| -> Vec<std::path::PathBuf> {
        let mut v: Vec<_> = std::fs::read_dir(root.join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        v.sort();
        v
    };
    let good = list("good");
    let bad = list("bad");
    assert!(good.len() >= 5, "too few good examples: {good:?}");
    assert!(bad.len() >= 15, "too few bad examples: {bad:?}");
    for path in good {
        if let Err(e) = RunConfig::from_file(&path) {
            panic!("{} refused: {e}", path.display());
        }
    }
    for path in bad {
        let text = std::fs::read_to_string(&path).unwrap();
        let first = text.lines().next().unwrap_or_default();
        let fragment = first
            .strip_prefix("# expect:")
            .unwrap_or_else(|| panic!("{}: no `# expect:` line", path.display()))
            .trim();
        assert!(
            !fragment.is_empty(),
            "{}: empty expectation",
            path.display()
        );
        // An optional second line `# set: table.key=value` adds a --set override.
        let sets: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("# set:").map(str::trim))
            .collect();
        match RunConfig::resolve(Some(&path), None, &sets) {
            Ok(c) => panic!("{} accepted: {c:?}", path.display()),
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.contains(fragment),
                    "{}: error `{msg}` lacks `{fragment}`",
                    path.display()
                );
                assert!(!msg.contains('\n'), "{}: multi-line error", path.display());
                assert!(
                    msg.contains(&path.display().to_string()) || msg.starts_with("--set"),
                    "{}: error does not name the file: {msg}",
                    path.display()
                );
            }
        }
    }
}

#[test]
fn the_vertex_limit_counts_the_start_numbers_extra_vertices() {
    // P = 14, N = 71428: (2N+1)·P = 1999998 vertices, so S = 2 reaches the limit exactly
    // and S = 3 passes it by one.
    let text = |s: usize| format!("[model]\nP = 14\nN = 71428\nstart = {s}\n");
    let c = RunConfig::from_str(&text(2), "c.toml").unwrap();
    assert_eq!(c.model.vertex_count() as u64, MAX_VERTICES);
    let e = err(&text(3));
    assert!(
        e.contains(&format!(
            "a lattice of at most {MAX_VERTICES} vertices (about 2.2 GB): P·(2N+1) + S = 14 · 142857 + 3 = 2000001 vertices"
        )),
        "{e}"
    );
    assert!(
        e.starts_with("config.toml:3:1: model.N = 71428: expected"),
        "{e}"
    );
}
