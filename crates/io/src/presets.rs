//! The paper's experiments as named run configurations.
//!
//! A preset is a complete [`RunConfig`]: the model's defaults with the experiment's values
//! laid over them. A configuration file or the command line starts from one
//! (`preset = "ring"`, `--preset ring`) and overrides what it needs (`--set
//! model.mu_s=1e5` for the other ring of Fig. 2). Values the paper does not state are
//! the defaults of `polytube_core::ModelParams` and `DynamicsParams`. To add a preset: add a `Preset` to [`all`], with a
//! one-line description naming its figure; the tests check that every preset validates
//! and that the names are unique.

use crate::config::{ConfigError, OutputParams, RunConfig};
use polytube_core::params::RealParam;
use polytube_core::InitialShape;

/// The preset a run starts from when it names neither a configuration file nor a preset.
pub const DEFAULT_PRESET: &str = "wobble";

/// A named experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct Preset {
    /// The name given to `--preset` or to the file's `preset` key.
    pub name: &'static str,
    /// One line: what the experiment is and which figure of the paper it reproduces.
    pub description: &'static str,
    /// The full configuration.
    pub config: RunConfig,
}

/// The defaults with the given model and dynamics changes, and output intervals.
fn base(
    n: usize,
    t: f64,
    mu_b1: f64,
    mu_c: f64,
    clamp_rings: usize,
    steps: u64,
    output: OutputParams,
) -> RunConfig {
    let mut c = RunConfig::default();
    c.model.n = n;
    c.model.mu_s = 4.0e4;
    c.model.mu_b1 = mu_b1;
    c.model.mu_c = mu_c;
    c.dynamics.t = t;
    c.dynamics.clamp_rings = clamp_rings;
    c.dynamics.steps = steps;
    c.output = output;
    c
}

fn every(trajectory: u64, timeseries: u64) -> OutputParams {
    OutputParams {
        trajectory_every: trajectory,
        timeseries_every: timeseries,
        ..OutputParams::default()
    }
}

/// The clamped tube at the strongest lattice barrier of the regime search (beyond the
/// paper): the `wobble` tube with μs = 7·10⁴ and μc = 1600, from an arc.
fn wobble_barrier() -> RunConfig {
    let mut c = base(20, 3.0, 0.0, 1600.0, 2, 20_000, every(500, 20));
    c.model.mu_s = 7.0e4;
    c.dynamics.initial = InitialShape::Arc;
    c
}

/// The `wobble` tube on a real microtubule lattice of `p` protofilaments and helical start
/// number `start` (beyond the paper): the clamped-tube dynamics of the wobbling experiment.
fn microtubule(p: usize, start: usize) -> RunConfig {
    let mut c = base(20, 3.0, 0.0, 50.0, 2, 20_000, every(500, 20));
    c.model.p = p;
    c.model.start = start;
    c
}

/// Every preset, the default one first.
pub fn all() -> Vec<Preset> {
    let coop = |mu_b1: f64| base(40, 3.0, mu_b1, 50.0, 0, 100_000, every(1000, 100));
    vec![
        Preset {
            name: "wobble",
            description: "clamped wobbling tube (Figs. 6, 8): N = 20, T = 3, mu_b1 = 0, \
                          mu_c = 50, two rings clamped; a 20 000-step demonstration run. Its \
                          lattice barrier is about 1 kB T0, not the paper's 12.5: for the \
                          barrier of Figs. 7, 9, 10 use wobble-barrier",
            config: base(20, 3.0, 0.0, 50.0, 2, 20_000, every(500, 20)),
        },
        Preset {
            name: "ring",
            description: "single ring ground state (Fig. 2): N = 1, T = 0, mu_c = 0, \
                          mu_s = 4e4 (set model.mu_s=1e5 or 2e4 for the other two)",
            config: base(1, 0.0, 0.0, 0.0, 0, 20_000, every(1000, 100)),
        },
        Preset {
            name: "zigzag-repulsive",
            description: "repulsive partial confoplexes in a zigzag (Fig. 3a): N = 20, T = 3, \
                          mu_b1 = 300, mu_c = 0",
            config: base(20, 3.0, 300.0, 0.0, 0, 100_000, every(1000, 100)),
        },
        Preset {
            name: "coop-helix-300",
            description: "cooperative tube, repulsion dominant (Fig. 3b): N = 40, T = 3, \
                          mu_b1 = 300, mu_c = 50",
            config: coop(300.0),
        },
        Preset {
            name: "coop-helix-200",
            description: "cooperative tube, large-scale helical order (Fig. 3c): N = 40, \
                          T = 3, mu_b1 = 200, mu_c = 50",
            config: coop(200.0),
        },
        Preset {
            name: "coop-arc-0",
            description: "cooperative tube deflected into a C-shaped arc (Fig. 3d): N = 40, \
                          T = 3, mu_b1 = 0, mu_c = 50",
            config: coop(0.0),
        },
        Preset {
            name: "wobble-barrier",
            description: "the clamped tube with the paper's barrier (Figs. 7, 9, 10; mu_s and \
                          mu_c found by the search in REPRODUCTION.md): wobble with mu_s = 7e4, \
                          mu_c = 1600, from an arc; Delta E = 11.2 at N = 20, T = 3, growing \
                          with N (reproduce nscan)",
            config: wobble_barrier(),
        },
        Preset {
            name: "microtubule-13-3",
            description: "the clamped wobbling tube on the 13_3 lattice of cells (beyond the \
                          paper): wobble with P = 13, start = 3, whose seam joins dimer \
                          boundaries to hinges",
            config: microtubule(13, 3),
        },
        Preset {
            name: "microtubule-14-3",
            description: "the clamped wobbling tube on the 14_3 lattice common in vitro (beyond \
                          the paper): wobble with P = 14, start = 3, a seam",
            config: microtubule(14, 3),
        },
    ]
}

/// The names of every preset, in the order of [`all`].
pub fn names() -> Vec<&'static str> {
    all().iter().map(|p| p.name).collect()
}

/// The configuration of the preset `name`; the error lists the known names.
pub fn preset(name: &str) -> Result<RunConfig, ConfigError> {
    lookup(name, "preset")
}

/// [`preset`], with `origin` (where the name was given) in the error, which repeats at
/// most the first [`NAME_CHARS`](crate::util::NAME_CHARS) characters of an unknown name.
pub fn lookup(name: &str, origin: &str) -> Result<RunConfig, ConfigError> {
    all()
        .into_iter()
        .find(|p| p.name == name)
        .map(|p| p.config)
        .ok_or_else(|| ConfigError::UnknownPreset {
            origin: origin.to_string(),
            name: crate::util::clip(name, crate::util::NAME_CHARS),
            known: names().join(", "),
        })
}

/// The unit and meaning of every key of a configuration, `(table, key, comment)`, for
/// [`annotated_toml`]; the real parameters of `[model]` have theirs in the core's table
/// ([`polytube_core::params::REAL_PARAMS`]).
pub const KEY_NOTES: &[(&str, &str, &str)] = &[
    ("", "version", "configuration format version"),
    ("model", "P", "P, protofilaments (vertices per ring)"),
    (
        "model",
        "N",
        "N, sections (dimer rings); the tube has 2N + 1 vertex rings",
    ),
    (
        "model",
        "start",
        "S, helical start number: a turn along the lateral bonds climbs S monomers (odd: a seam)",
    ),
    (
        "model",
        "diagonals",
        "how squares are split into triangles: crossed, zigzag or uniform",
    ),
    (
        "dynamics",
        "T",
        "T, temperature, T0 (kB·T = T); 0 runs deterministic",
    ),
    ("dynamics", "gamma", "γ, damping rate, 1/τ"),
    ("dynamics", "m", "m, bead mass, units of m"),
    ("dynamics", "dt", "Δt, time step, τ"),
    ("dynamics", "integrator", "bbk (the paper's), baoab or gjf"),
    ("dynamics", "seed", "seed of the noise stream"),
    (
        "dynamics",
        "clamp_rings",
        "rings held at their reference positions, from ring 0 (0: free)",
    ),
    ("dynamics", "steps", "steps of the run"),
    (
        "dynamics",
        "initial",
        "start shape: cylinder, full, arc, zigzag, helix or random",
    ),
    (
        "dynamics",
        "precision",
        "force kernel: f64 (default) or mixed (single-precision forces, twice the lanes)",
    ),
    (
        "output",
        "trajectory_every",
        "steps between trajectory frames (0: none)",
    ),
    (
        "output",
        "timeseries_every",
        "steps between time-series rows (0: none)",
    ),
    (
        "output",
        "checkpoint_every",
        "steps between checkpoints (0: by time only)",
    ),
    (
        "output",
        "checkpoint_seconds",
        "wall-clock seconds between checkpoints (0: off)",
    ),
    ("output", "progress", "progress bar on a terminal"),
];

/// `text`, a configuration as [`RunConfig::to_toml_string`] writes it, with the unit and
/// meaning of every key of [`KEY_NOTES`] as a TOML comment at the end of its line
/// (aligned), e.g. `mu_s = 40000.0   # μs, stretching rigidity of B1–B3 edges, kB·T0/d²`.
/// The result is still the same configuration as TOML.
pub fn annotate_toml(text: &str) -> String {
    let mut table = String::new();
    let lines: Vec<&str> = text.lines().collect();
    let width = lines
        .iter()
        .filter(|l| l.contains(" = ") && !l.starts_with('#'))
        .map(|l| l.chars().count())
        .max()
        .unwrap_or(0);
    let mut out = String::new();
    for line in lines {
        let trimmed = line.trim();
        if let Some(name) = trimmed.strip_prefix('[').and_then(|t| t.strip_suffix(']')) {
            table = name.to_string();
        }
        let note = trimmed
            .split_once(" = ")
            .filter(|_| !trimmed.starts_with('#'))
            .and_then(|(key, _)| {
                let key = key.trim();
                KEY_NOTES
                    .iter()
                    .find(|(t, k, _)| *t == table && *k == key)
                    .map(|(_, _, n)| *n)
                    .or_else(|| {
                        (table == "model")
                            .then(|| RealParam::of(key).map(|r| r.note))
                            .flatten()
                    })
            });
        match note {
            Some(n) => {
                let pad = width + 3 - line.chars().count();
                out.push_str(&format!("{line}{}# {n}\n", " ".repeat(pad)));
            }
            None => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    out
}

/// The configuration as TOML with every key's unit and meaning as a comment
/// ([`annotate_toml`]); what `polytube presets --show NAME` prints.
pub fn annotated_toml(cfg: &RunConfig) -> Result<String, ConfigError> {
    Ok(annotate_toml(&cfg.to_toml_string()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_validates_and_round_trips() {
        for p in all() {
            p.config
                .validate()
                .unwrap_or_else(|e| panic!("preset {}: {e}", p.name));
            let text = p.config.to_toml_string().unwrap();
            assert_eq!(RunConfig::from_str(&text, p.name).unwrap(), p.config);
            assert!(!p.description.contains('\n') && !p.description.contains("  "));
        }
    }

    #[test]
    fn names_are_unique_and_default_first() {
        let mut n = names();
        assert_eq!(n[0], DEFAULT_PRESET);
        n.sort_unstable();
        n.dedup();
        assert_eq!(n.len(), all().len());
    }

    #[test]
    fn presets_hold_spec_values() {
        let w = preset("wobble").unwrap();
        assert_eq!(
            (
                w.model.n,
                w.dynamics.t,
                w.model.mu_s,
                w.model.mu_b1,
                w.model.mu_c
            ),
            (20, 3.0, 4.0e4, 0.0, 50.0)
        );
        assert_eq!((w.dynamics.clamp_rings, w.dynamics.steps), (2, 20_000));
        let r = preset("ring").unwrap();
        assert_eq!(
            (
                r.model.n,
                r.dynamics.t,
                r.model.mu_c,
                r.dynamics.clamp_rings,
                r.model.mu_s
            ),
            (1, 0.0, 0.0, 0, 4.0e4)
        );
        let z = preset("zigzag-repulsive").unwrap();
        assert_eq!(
            (
                z.model.n,
                z.dynamics.t,
                z.model.mu_b1,
                z.model.mu_c,
                z.dynamics.clamp_rings
            ),
            (20, 3.0, 300.0, 0.0, 0)
        );
        for (name, mu_b1) in [
            ("coop-helix-300", 300.0),
            ("coop-helix-200", 200.0),
            ("coop-arc-0", 0.0),
        ] {
            let c = preset(name).unwrap();
            assert_eq!(
                (
                    c.model.n,
                    c.dynamics.t,
                    c.model.mu_c,
                    c.model.mu_b1,
                    c.dynamics.clamp_rings
                ),
                (40, 3.0, 50.0, mu_b1, 0),
                "{name}"
            );
        }
        let b = preset("wobble-barrier").unwrap();
        assert_eq!(
            (
                b.model.n,
                b.dynamics.t,
                b.model.mu_s,
                b.model.mu_b1,
                b.model.mu_c
            ),
            (20, 3.0, 7.0e4, 0.0, 1600.0)
        );
        assert_eq!(
            (b.dynamics.clamp_rings, b.dynamics.initial),
            (2, InitialShape::Arc)
        );
        // The microtubule lattices: wobble's model and dynamics on P protofilaments with
        // start number 3.
        let w = preset("wobble").unwrap();
        for (name, p) in [("microtubule-13-3", 13), ("microtubule-14-3", 14)] {
            let mut c = preset(name).unwrap();
            assert_eq!((c.model.p, c.model.start), (p, 3), "{name}");
            c.model.p = 13;
            c.model.start = 0;
            assert_eq!(c, w, "{name}");
        }
        // Everything a preset does not name stays at its default.
        let d = RunConfig::default();
        for p in all()
            .into_iter()
            .filter(|p| !p.name.starts_with("microtubule-"))
        {
            let m = &p.config.model;
            assert_eq!(
                (
                    m.p,
                    m.start,
                    m.diagonals,
                    m.mu_s4,
                    m.mu_b3,
                    m.mu_b4,
                    m.a,
                    m.b,
                    m.c
                ),
                (
                    d.model.p,
                    d.model.start,
                    d.model.diagonals,
                    d.model.mu_s4,
                    d.model.mu_b3,
                    d.model.mu_b4,
                    d.model.a,
                    d.model.b,
                    d.model.c
                ),
                "{}",
                p.name
            );
            assert_eq!(
                (p.config.dynamics.dt, p.config.dynamics.gamma),
                (0.001, 1.0)
            );
        }
    }

    #[test]
    fn unknown_preset_lists_the_names() {
        let e = preset("wibble").unwrap_err().to_string();
        assert_eq!(
            e,
            "preset: unknown preset `wibble`; known presets: wobble, ring, zigzag-repulsive, \
             coop-helix-300, coop-helix-200, coop-arc-0, wobble-barrier, microtubule-13-3, \
             microtubule-14-3"
        );
    }

    #[test]
    fn an_unknown_long_preset_name_is_cut_in_the_error() {
        let long = "x".repeat(100_000);
        let e = lookup(&long, "--preset").unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "--preset: unknown preset `{}…`; known presets: wobble, ring, \
                 zigzag-repulsive, coop-helix-300, coop-helix-200, coop-arc-0, wobble-barrier, \
                 microtubule-13-3, microtubule-14-3",
                "x".repeat(40)
            )
        );
        // A file's `preset` key, and a long --set, are cut alike.
        let text = format!("preset = \"{long}\"\n");
        let e = RunConfig::from_str(&text, "c.toml")
            .unwrap_err()
            .to_string();
        assert!(e.len() < 250 && e.contains("known presets: wobble"), "{e}");
        let mut c = preset("wobble").unwrap();
        let e = c
            .apply_set(&format!("model.{long}=1"))
            .unwrap_err()
            .to_string();
        assert!(e.len() < 300 && e.contains("unknown key `xxx"), "{e}");
        let e = c
            .apply_set(&format!("dynamics.initial={long}"))
            .unwrap_err()
            .to_string();
        assert!(e.len() < 300 && e.contains("expected one of"), "{e}");
    }
    #[test]
    fn annotated_toml_comments_every_key_and_parses_back_to_the_same_config() {
        for p in all() {
            let text = annotated_toml(&p.config).unwrap();
            let back = RunConfig::from_str(&text, p.name).unwrap();
            assert_eq!(back, p.config, "{}", p.name);
            for line in text.lines().filter(|l| l.contains(" = ")) {
                assert!(line.contains("   # "), "{}: no comment on `{line}`", p.name);
            }
        }
        let text = annotated_toml(&preset("wobble").unwrap()).unwrap();
        assert!(
            text.contains("mu_s = 40000.0")
                && text.contains("# μs, stretching rigidity of B1–B3 edges, kB·T0/d²"),
            "{text}"
        );
    }
}
