//! The plan's parsing, order of points, seeds and comparison.

use super::*;
use polytube_io::error::InputError;
use std::path::Path;

fn plan(text: &str) -> Result<Plan, InputError> {
    Plan::from_text(text, "p.toml", Path::new("."), "p")
}

#[test]
fn grid_order_indices_and_slugs() {
    let p = plan(
        "seed = 3\nreplicas = 2\n[set]\n\"dynamics.steps\" = 10\n[grid]\n\"model.N\" = [2, 3]\ndynamics.T = [1, 2.5]\n",
    )
    .unwrap();
    assert_eq!(p.grid[0].key, "model.N");
    assert_eq!(p.grid[1].key, "dynamics.T");
    let pts = p.points();
    assert_eq!(pts.len(), 4);
    assert_eq!(pts[1].dir_name, "001-N2_T2.5");
    assert_eq!(pts[2].params_text(), "model.N=3 dynamics.T=1.0");
    let c = p.point_config(&pts[3]).unwrap();
    assert_eq!((c.model.n, c.dynamics.t, c.dynamics.steps), (3, 2.5, 10));
    assert_eq!(c.dynamics.seed, pts[3].seed);
}

#[test]
fn keys_left_out_at_their_default_can_be_swept() {
    // `model.start` and `model.mu_l` are not written out at 0; a grid may still hold 0.
    let p = plan("[grid]\n\"model.start\" = [0, 3]\n\"model.mu_l\" = [0, 100]\n").unwrap();
    let pts = p.points();
    assert_eq!(pts.len(), 4);
    assert_eq!(pts[0].params_text(), "model.start=0 model.mu_l=0.0");
    let c = p.point_config(&pts[3]).unwrap();
    assert_eq!((c.model.start, c.model.mu_l), (3, 100.0));
    let same = plan("[grid]\n\"model.start\" = [0, 3]\n\"model.mu_l\" = [0.0, 100]\n").unwrap();
    assert_eq!(same.points()[0].seed, pts[0].seed);
}

#[test]
fn seeds_follow_values_not_indices() {
    let a = plan("seed = 1\n[grid]\n\"model.N\" = [2, 3]\n\"dynamics.T\" = [1.0]\n").unwrap();
    let b = plan("seed = 1\n[grid]\n\"dynamics.T\" = [1, 4.0]\n\"model.N\" = [5, 3, 2]\n").unwrap();
    let find = |p: &Plan, n: i64| {
        p.points()
            .into_iter()
            .find(|s| {
                s.params
                    .contains(&("model.N".into(), toml::Value::Integer(n)))
                    && s.params
                        .contains(&("dynamics.T".into(), toml::Value::Float(1.0)))
            })
            .unwrap()
            .seed
    };
    assert_eq!(find(&a, 2), find(&b, 2));
    assert_eq!(find(&a, 3), find(&b, 3));
    assert_ne!(find(&a, 2), find(&a, 3));
    let c = plan("seed = 2\n[grid]\n\"model.N\" = [2, 3]\n\"dynamics.T\" = [1.0]\n").unwrap();
    assert_ne!(find(&a, 2), find(&c, 2));
}

#[test]
fn bad_plans_name_the_key() {
    let cases = [
        ("[grid]\n\"model.X\" = [1]\n", "model.X"),
        ("[grid]\n\"model.N\" = []\n", "empty"),
        ("[grid]\n\"model.N\" = [\"a\"]\n", "model.N"),
        ("[grid]\n\"dynamics.seed\" = [1]\n", "dynamics.seed"),
        ("[set]\nfoo = 1\n", "foo"),
        ("[grid]\n\"model.N\" = 3\n", "list"),
        ("replicas = 0\n", "replicas"),
        ("colour = 1\n", "colour"),
        (
            "[set]\n\"model.N\" = 2\n[grid]\n\"model.N\" = [3]\n",
            "also in [set]",
        ),
        ("[grid]\n\"model.N\" = [2, 2]\n", "twice"),
    ];
    for (text, needle) in cases {
        let e = plan(text).unwrap_err().to_string();
        assert!(e.starts_with("p.toml"), "{e}");
        assert!(e.contains(needle), "`{needle}` not in `{e}`");
        assert!(!e.contains('\n'));
    }
    // Range errors appear when the points are resolved.
    let p = plan("[grid]\n\"model.N\" = [2, 0]\n").unwrap();
    let e = p.check_points().unwrap_err().to_string();
    assert!(e.starts_with("p.toml:2: [grid] model.N = 0"), "{e}");
}

#[test]
fn same_sweep_allows_more_steps_only() {
    let a = plan("[set]\n\"dynamics.steps\" = 10\n[grid]\n\"model.N\" = [2]\n").unwrap();
    let b = plan("[set]\n\"dynamics.steps\" = 20\n[grid]\n\"model.N\" = [2]\n").unwrap();
    let c = plan("[set]\n\"dynamics.T\" = 2.0\n[grid]\n\"model.N\" = [2]\n").unwrap();
    assert!(a.same_sweep(&b).is_ok());
    assert!(a.same_sweep(&c).is_err());
}
