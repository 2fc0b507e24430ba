//! `seam`: what the seam of the 13_3 lattice (`model.start` = 3) does to confoplexes,
//! confostacks and the wobbling tube (beyond the paper, which has no seam).
//!
//! Protofilament j lies between vertex columns j and j+1; the last, P−1, closes onto
//! column 0 three monomers higher, so that the seam runs along vertex column 0 between
//! protofilaments P−1 and 0. A protofilament's distance from the seam is min(j, P−1−j):
//! 0 for the two beside it, 6 for the one opposite.
//!
//! - `ground_states`: T = 0 searches ([`search`]) of 13_3 against 13_0 at the ring
//!   preset's values (μs = 4·10⁴, μc = 0) and at `wobble-barrier`'s (μs = 7·10⁴,
//!   μc = 1600), free tubes of N = 2 (the shortest that holds S = 3, S ≤ 2N) and a short
//!   tube: the energies, the ring states and where the curved hinges sit relative to the
//!   seam;
//! - `flip`: the energy of ONE hinge of the middle hinge ring held at its curved minimum
//!   s* in an otherwise straight tube (the rest minimised, clamped as `wobble`), in every
//!   column, at `wobble`'s values and at `wobble-barrier`'s;
//! - `fold`: the straight clamped N = 4 cylinder at `wobble`'s values and T = 3, replicas
//!   in SIMD lanes: the time of the first fold (a hinge's sine beyond the barrier of its
//!   double well) and the protofilament where it happens, for S = 0 and S = 3; and the
//!   consistency of the S = 3 model at the configurations it reaches (the reference's
//!   energy and forces, the forces against central differences of the energy);
//! - `diffusion`: D_φ of 13_3 against 13_0 at `wobble-barrier`, N = 8, T = 3 (13_0: the
//!   `nscan` figure's unbiased replicas as they stand, with its fit window; 13_3: replicas
//!   of its own, fitted over the same window);
//! - `handedness`: the cooperative tubes of Fig. 3b–d from independent random starts,
//!   S = 0 and S = 3: each replica's superhelix handedness by the sign of its mean twist
//!   (beyond 2 SE; undetermined otherwise), the fractions and an exact two-sided binomial
//!   test of 50/50 among the determined ones;
//! - `turn`: V(φ) over the whole turn at `wobble-barrier`, N = 8, T = 3, S = 0 (the
//!   control, whose P wells are alike) and S = 3: an umbrella plan around the circle
//!   (`range = "turn"`), its windows joined over the whole turn by WHAM, with the P wells
//!   and saddles, their spread and the deepest well's distance from the seam; and each
//!   window's hold on its tube (where φ sat, the end's distance ρ from the axis, whether
//!   it ran to its end), with V(φ̄) by umbrella integration of the windows' mean forces
//!   k(φ0 − φ̄) from φ0 = 0 each way, which stands where windows that blow up leave WHAM
//!   nothing to join.
//!
//! Everything is in the figure's CSV files and `summary.json`.

use super::figs_barrier_scan::{stiffness, umbrella_plan_text, umbrella_point, Windows};
use super::figs_conformation::{conformation_of, twist_sense};
use super::figs_nscan::{mobility, quotient};
use super::measured::pair_json;
use super::{num, write_csv, Ctx, Fidelity, Runs};
use anyhow::{Context, Result};
use polytube_analysis::observables::stats::{circular_mean, Measured};
use polytube_analysis::observables::wham::{integrate_mean_forces, mean_force, UmbrellaWindow};
use polytube_core::ground_state::{curved_minimum, is_curved, search, SearchOptions};
use polytube_core::laws::Hinge;
use polytube_core::minimize::{minimize_restrained, HingeRestraint, MinimizeOptions};
use polytube_core::vec3::V3;
use polytube_core::{Ensemble, ForceField, ModelParams};
use polytube_io::config::RunConfig;
use polytube_io::presets::preset;
use polytube_io::run_files::names;

use polytube_runs::analysis::{analyze, discover, AnalysisOptions};
use polytube_runs::launch::ensure_runs;

use polytube_core::bias::wrap_pi;
use polytube_runs::sweep::{Plan, Sweep};
use polytube_runs::umbrella::read_column;
use polytube_viz::plot::{Figure, LegendPosition, Series, PALETTE};
use serde_json::{json, Value};
use std::f64::consts::{PI, TAU};

/// Protofilaments (every tube of the study has the default P).
const P: usize = 13;
/// The start number of the seam lattice.
const SEAM: usize = 3;
/// The temperature of the runs.
const T: f64 = 3.0;

/// The settings of one fidelity.
struct Settings {
    /// N of the ground-state searches: the shortest 13_3 tube and a short one.
    gs_n: Vec<usize>,
    /// Random starts of a search beside the systematic ones.
    random: usize,
    /// Force tolerance of every minimisation.
    ftol: f64,
    /// N of the flip costs, and the columns where a hinge is flipped.
    flip_n: usize,
    flip_columns: Vec<usize>,
    /// Steps M of the path of the flipped hinge from 0 to s*.
    flip_path: usize,
    /// Replicas of the fold times, and how long each runs at most (τ).
    fold_replicas: usize,
    fold_t_max: f64,
    /// N, replicas and steps of the 13_3 mobility.
    diff: (usize, usize, u64),
    /// N (None: the presets'), replicas and steps of the handedness runs.
    hand: (Option<usize>, usize, u64),
    /// V(φ) over the turn: N, windows a period, steps a window, WHAM bins a period and
    /// steps between time-series rows.
    turn: (usize, usize, u64, usize, u64),
}

fn settings(f: Fidelity) -> Settings {
    match f {
        Fidelity::Quick => Settings {
            gs_n: vec![2],
            random: 0,
            ftol: 1e-3,
            flip_n: 3,
            flip_columns: vec![0, 6, 12],
            flip_path: 3,
            fold_replicas: 8,
            fold_t_max: 0.5,
            diff: (4, 2, 4000),
            hand: (Some(6), 2, 2000),
            turn: (4, 3, 1200, 7, 5),
        },
        Fidelity::Standard => Settings {
            gs_n: vec![2, 4],
            random: 8,
            ftol: 1e-6,
            flip_n: 4,
            flip_columns: (0..P).collect(),
            flip_path: 8,
            fold_replicas: 64,
            fold_t_max: 20.0,
            diff: (8, 8, 1_000_000),
            hand: (None, 16, 40_000),
            turn: (8, 8, 300_000, 30, 20),
        },
        Fidelity::Full => Settings {
            gs_n: vec![2, 4, 6],
            random: 16,
            ftol: 1e-6,
            flip_n: 6,
            flip_columns: (0..P).collect(),
            flip_path: 16,
            fold_replicas: 256,
            fold_t_max: 40.0,
            diff: (8, 8, 6_000_000),
            hand: (None, 64, 400_000),
            turn: (8, 8, 1_000_000, 50, 20),
        },
    }
}

/// A protofilament's distance from the seam (between protofilaments P−1 and 0).
fn seam_distance(j: usize) -> usize {
    j.min(P - 1 - j)
}

/// The model of a preset with N and S set.
fn model_of(name: &str, n: usize, start: usize) -> Result<ModelParams> {
    let mut m = preset(name)?.model;
    m.n = n;
    m.start = start;
    Ok(m)
}

// ---------------------------------------------------------------- 1. ground states

/// The curved columns of every ring of a hinge pattern (`C` curved), with each ring's
/// circular mean column (None for a cylinder or a full ring).
fn curved_columns(pattern: &[String]) -> Vec<(Vec<usize>, Option<f64>)> {
    pattern
        .iter()
        .map(|ring| {
            let cols: Vec<usize> = ring
                .chars()
                .enumerate()
                .filter(|(_, c)| *c == 'C')
                .map(|(j, _)| j)
                .collect();
            let centre = (!cols.is_empty() && cols.len() < P)
                .then(|| {
                    // The centre of protofilament j is at column j + ½.
                    circular_mean(cols.iter().map(|&j| TAU * (j as f64 + 0.5) / P as f64))
                })
                .flatten()
                .map(|a| (a.rem_euclid(TAU) * P as f64 / TAU - 0.5).rem_euclid(P as f64));
            (cols, centre)
        })
        .collect()
}

/// A ring centre's distance from the seam, in protofilaments: from the seam line at
/// column 0 (between protofilaments P−1 and 0, i.e. at position −½).
fn centre_distance(c: f64) -> f64 {
    let x = (c + 0.5).rem_euclid(P as f64);
    x.min(P as f64 - x)
}

fn ground_states(ctx: &Ctx, s: &Settings) -> Result<Value> {
    let sets = [
        ("ring values (mu_s = 4e4, mu_c = 0)", "ring"),
        (
            "wobble-barrier values (mu_s = 7e4, mu_c = 1600)",
            "wobble-barrier",
        ),
    ];
    let mut rows = Vec::new();
    let mut out = Vec::new();
    for (label, base) in sets {
        for &n in &s.gs_n {
            let mut pair_e = [f64::NAN; 2];
            let mut cases = Vec::new();
            for (k, start) in [0, SEAM].into_iter().enumerate() {
                let model = model_of(base, n, start)?;
                let gs = search(
                    &model,
                    &SearchOptions {
                        random_starts: s.random,
                        minimize: MinimizeOptions {
                            ftol: s.ftol,
                            ..MinimizeOptions::default()
                        },
                        ..SearchOptions::default()
                    },
                )?;
                let b = gs.best();
                let per_dimer = b.energy.total / (n * P) as f64;
                pair_e[k] = b.energy.total;
                let cols = curved_columns(&b.pattern);
                let mut dist_hist = [0usize; 7];
                for (c, _) in &cols {
                    for &j in c {
                        dist_hist[seam_distance(j)] += 1;
                    }
                }
                let curved: usize = cols.iter().map(|(c, _)| c.len()).sum();
                let states: Vec<String> = b
                    .rings
                    .iter()
                    .map(|r| format!("{r:?}").to_lowercase())
                    .collect();
                let centres: Vec<Option<f64>> = cols.iter().map(|(_, c)| *c).collect();
                rows.push(vec![
                    base.to_string(),
                    n.to_string(),
                    start.to_string(),
                    num(b.energy.total),
                    num(per_dimer),
                    curved.to_string(),
                    states.join(" "),
                    b.pattern.join("|"),
                    centres
                        .iter()
                        .map(|c| c.map_or("-".into(), |c| format!("{c:.2}")))
                        .collect::<Vec<_>>()
                        .join(" "),
                    b.start.clone(),
                    b.minimize.converged.to_string(),
                ]);
                cases.push(json!({
                    "S": start,
                    "energy": b.energy.total,
                    "energy_per_dimer": per_dimer,
                    "converged": b.minimize.converged,
                    "found_from": b.start,
                    "ring_states": states,
                    "pattern": b.pattern,
                    "curved_hinges": curved,
                    "curved_by_seam_distance": dist_hist,
                    "ring_centres_column": centres,
                    "ring_centres_seam_distance": centres.iter().map(|c| c.map(centre_distance)).collect::<Vec<_>>(),
                }));
            }
            out.push(json!({
                "values": label,
                "preset": base,
                "N": n,
                "cases": cases,
                "seam_minus_symmetric": pair_e[1] - pair_e[0],
                "seam_minus_symmetric_per_dimer": (pair_e[1] - pair_e[0]) / (n * P) as f64,
            }));
        }
    }
    write_csv(
        &ctx.dir.join("seam_ground_states.csv"),
        &[
            "preset",
            "N",
            "S",
            "energy",
            "energy_per_dimer",
            "curved_hinges",
            "ring_states",
            "pattern",
            "ring_centre_columns",
            "found_from",
            "converged",
        ],
        &rows,
    )?;
    Ok(json!({
        "note": "free tubes (no clamping), lowest of the search's starts; N = 2 is the shortest 13_3 tube (S ≤ 2N); the seam lies between protofilaments 12 and 0 (distance min(j, 12 − j))",
        "points": out,
    }))
}

// ---------------------------------------------------------------- 2a. flip costs

/// What a restrained minimisation reached.
struct Held {
    /// The lattice's energy (the restraint's not counted).
    energy: f64,
    /// The held hinge's sine at the end.
    s: f64,
    /// Hinges curved at the end (the held one included).
    curved: usize,
    converged: bool,
}

/// Minimises the lattice's energy with hinge `h` held near `target` by ½ k (s − target)²
/// (FIRE, the first `fixed` vertices still), from `x`.
fn minimise_held(
    ff: &ForceField,
    x: &mut [V3],
    fixed: usize,
    h: usize,
    target: f64,
    ftol: f64,
) -> Result<Held> {
    const K: f64 = 2e5;
    let opts = MinimizeOptions {
        ftol,
        max_steps: 400_000,
        ..MinimizeOptions::default()
    };
    let hold = HingeRestraint::new(ff.lattice(), h, K, target)?;
    let rep = minimize_restrained(ff, x, fixed, &opts, &mut |x, f| {
        hold.apply(ff, x, f);
    });
    let p = ff.params();
    let sc = curved_minimum(p.a, p.b, p.c);
    let s2 = ff.hinge_sines(x);
    Ok(Held {
        energy: ff.energy(x).total,
        s: s2[h],
        curved: s2.iter().filter(|&&q| is_curved(q, sc)).count(),
        converged: rep.converged,
    })
}

/// The cost of one curved hinge in the middle hinge ring, column by column.
fn flip(ctx: &Ctx, s: &Settings) -> Result<Value> {
    let n = s.flip_n;
    let ring = n / 2;
    let mut out = Vec::new();
    let mut rows = Vec::new();
    let mut fig = Figure::new(
        &format!("One hinge curved in the straight tube (N = {n}, hinge ring {ring}, clamped)"),
        "protofilament j (the seam between 12 and 0)",
        "highest energy on the path of one hinge to s* (kB T0)",
    );
    fig.legend = LegendPosition::Outside;
    let mut series = 0;
    for base in ["wobble", "wobble-barrier"] {
        let clamp = preset(base)?.dynamics.clamp_rings;
        for start in [0, SEAM] {
            let model = model_of(base, n, start)?;
            let ff = ForceField::new(&model)?;
            let sc = curved_minimum(model.a, model.b, model.c)
                .context("the hinge has no curved state")?;
            let fixed = ff.lattice().clamped(clamp);
            let e0 = ff.energy(&ff.lattice().reference).total;
            let mut costs = Vec::new();
            for &j in &s.flip_columns {
                let h = ring * P + j;
                // Quasi-statically from the cylinder to s*: the hinge held at s* k/M,
                // each minimisation from the last.
                let mut x = ff.lattice().reference.clone();
                let mut path = Vec::new();
                let mut held = None;
                for k in 1..=s.flip_path {
                    let target = sc * k as f64 / s.flip_path as f64;
                    let tol = if k == s.flip_path {
                        s.ftol.max(1e-5)
                    } else {
                        1e-3
                    };
                    let r = minimise_held(&ff, &mut x, fixed, h, target, tol)?;
                    path.push((target, r.energy - e0, r.curved));
                    held = Some(r);
                }
                let held = held.context("a path of no steps")?;
                let (s_top, barrier, _) = path
                    .iter()
                    .copied()
                    .max_by(|a, b| a.1.total_cmp(&b.1))
                    .context("a path of no steps")?;
                // Released: does the curved hinge stay curved on its own?
                let mut free = x.clone();
                let rep = polytube_core::minimize::minimize(
                    &ff,
                    &mut free,
                    fixed,
                    &MinimizeOptions {
                        ftol: s.ftol.max(1e-5),
                        ..MinimizeOptions::default()
                    },
                );
                let s2 = ff.hinge_sines(&free);
                let released_curved = s2.iter().filter(|&&q| is_curved(q, Some(sc))).count();
                let cost = held.energy - e0;
                rows.push(vec![
                    base.to_string(),
                    start.to_string(),
                    j.to_string(),
                    seam_distance(j).to_string(),
                    num(barrier),
                    num(s_top),
                    num(cost),
                    num(held.s),
                    held.curved.to_string(),
                    held.converged.to_string(),
                    num(rep.energy.total - e0),
                    released_curved.to_string(),
                ]);
                costs.push(json!({
                    "j": j,
                    "seam_distance": seam_distance(j),
                    "path_barrier": barrier,
                    "path_barrier_at_s": s_top,
                    "path": path.iter().map(|p| json!({"s": p.0, "energy": p.1, "curved": p.2})).collect::<Vec<_>>(),
                    "cost": cost,
                    "held_s": held.s,
                    "curved_while_held": held.curved,
                    "converged": held.converged,
                    "released_energy": rep.energy.total - e0,
                    "released_curved": released_curved,
                }));
            }
            let (xs, ys): (Vec<f64>, Vec<f64>) = costs
                .iter()
                .map(|c| {
                    (
                        c["j"].as_f64().unwrap_or(f64::NAN),
                        c["path_barrier"].as_f64().unwrap_or(f64::NAN),
                    )
                })
                .unzip();
            let spread = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - ys.iter().copied().fold(f64::INFINITY, f64::min);
            let cheapest = costs
                .iter()
                .min_by(|a, b| {
                    a["path_barrier"]
                        .as_f64()
                        .unwrap_or(f64::INFINITY)
                        .total_cmp(&b["path_barrier"].as_f64().unwrap_or(f64::INFINITY))
                })
                .map(|c| c["j"].clone());
            fig = fig.with(
                Series::line(&format!("{base}, S = {start}"), xs, ys)
                    .with_color(PALETTE[series % PALETTE.len()]),
            );
            series += 1;
            out.push(json!({
                "preset": base,
                "S": start,
                "N": n,
                "hinge_ring": ring,
                "clamp_rings": clamp,
                "s_star": sc,
                "columns": costs,
                "spread": spread,
                "lowest_barrier_column": cheapest,
            }));
        }
    }
    ctx.save(&fig, "seam_flip")?;
    write_csv(
        &ctx.dir.join("seam_flip.csv"),
        &[
            "preset",
            "S",
            "j",
            "seam_distance",
            "path_barrier",
            "path_barrier_at_s",
            "cost",
            "held_s",
            "curved_while_held",
            "converged",
            "released_energy",
            "released_curved",
        ],
        &rows,
    )?;
    Ok(json!({
        "note": "one hinge of the middle hinge ring held at s = s* k/M, k = 1 … M (restraint 2e5 (s − target)²/2, not counted), the rest minimised with the preset's clamped rings, each step from the last: path_barrier = the highest lattice energy on that path over the cylinder's (an upper bound of the nucleation barrier at that column), cost = the energy at s*; curved_while_held counts the hinges curved then (neighbours that followed); released: minimised again without the restraint",
        "cases": out,
    }))
}

// ---------------------------------------------------------------- 2b. fold times

/// The events watched in one replica of the straight cylinder: each the first time it
/// happened (with the protofilament and hinge ring of the hinge where it did), or None
/// when it did not by the end.
#[derive(Debug, Clone, Copy, Default)]
struct Watch {
    /// A hinge's sine beyond the barrier s_b of its double well.
    crossed: Option<(f64, usize, usize)>,
    /// A hinge curved: nearer s* than the straight state (the rule of ring states).
    curved: Option<(f64, usize, usize)>,
    /// The collapse: the lattice's energy below 0 (the straight tube holds about +400
    /// kB·T0 at T = 3 by equipartition; a folded one about −1700).
    collapse: Option<f64>,
    /// Energy and kinetic temperature at t = 3 (or at the end if earlier).
    at3: (f64, f64),
}

/// [`Watch`] of every replica of the straight clamped cylinder, at rest at first, up to
/// `t_max` (checked every 10 steps); and a frame for the consistency check (the first
/// collapse seen, else replica 0's last).
fn fold_times(
    model: &ModelParams,
    cfg: &RunConfig,
    replicas: usize,
    t_max: f64,
) -> Result<(Vec<Watch>, Vec<V3>)> {
    let hinge = Hinge::<f64>::new(model.a, model.b, model.c)
        .stationary()
        .context("the hinge has no barrier")?;
    let sc = Some(hinge.curved);
    let mut dynamics = cfg.dynamics.clone();
    dynamics.t = T;
    dynamics.steps = (t_max / dynamics.dt).ceil() as u64;
    let ids: Vec<u64> = (0..replicas as u64).collect();
    let mut ens = Ensemble::new(model, &dynamics, &ids, None)?;
    let every = 10u64;
    let at3 = (3.0 / dynamics.dt).round() as u64;
    let mut w = vec![Watch::default(); replicas];
    let mut last = Vec::new();
    let mut step = 0;
    let deepest = |s2: &[f64], pick: &dyn Fn(f64) -> bool| {
        s2.iter()
            .enumerate()
            .filter(|(_, &s)| pick(s))
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(h, _)| h)
    };
    while step < dynamics.steps {
        ens.run(every)?;
        step += every;
        for (r, x) in w.iter_mut().enumerate() {
            let frame = ens.frame(r);
            let e = frame.energy().total;
            if step <= at3 {
                x.at3 = (e, frame.kinetic_temperature());
            }
            let t = frame.time();
            let s2 = frame.hinge_sines();
            if x.crossed.is_none() {
                if let Some(h) = deepest(&s2, &|s| s < hinge.barrier) {
                    x.crossed = Some((t, h % P, h / P));
                }
            }
            if x.curved.is_none() {
                if let Some(h) = deepest(&s2, &|s| is_curved(s, sc)) {
                    x.curved = Some((t, h % P, h / P));
                }
            }
            if x.collapse.is_none() && e < 0.0 {
                x.collapse = Some(t);
                if last.is_empty() {
                    last = frame.positions().to_vec();
                }
            }
        }
        if w.iter().all(|x| x.collapse.is_some()) && step >= at3 {
            break;
        }
    }
    if last.is_empty() {
        last = ens.frame(0).positions().to_vec();
    }
    Ok((w, last))
}

/// The statistics of one event over the replicas: how many saw it, its rate (events
/// over the time watched, a censored exponential, SE rate/√events), the mean and median
/// time when every replica saw it, and the protofilaments where it happened.
fn event_stats(times: &[Option<(f64, Option<usize>)>], t_max: f64) -> Value {
    let seen: Vec<f64> = times.iter().filter_map(|x| x.map(|x| x.0)).collect();
    let k = seen.len();
    let watched: f64 = times.iter().map(|x| x.map_or(t_max, |x| x.0)).sum();
    let rate = (k > 0).then(|| {
        let r = k as f64 / watched;
        Measured::new(r, r / (k as f64).sqrt())
    });
    let mean = (k == times.len() && k >= 2).then(|| {
        let m = seen.iter().sum::<f64>() / k as f64;
        let v = seen.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (k - 1) as f64;
        Measured::new(m, (v / k as f64).sqrt())
    });
    let mut sorted = seen.clone();
    sorted.sort_by(f64::total_cmp);
    let median = (k * 2 > times.len()).then(|| sorted[times.len() / 2]);
    let mut by_col = [0usize; P];
    for j in times.iter().filter_map(|x| x.and_then(|x| x.1)) {
        by_col[j] += 1;
    }
    let located: usize = by_col.iter().sum();
    let seam = by_col[0] + by_col[P - 1];
    let frac = (located > 0).then(|| {
        let p = seam as f64 / located as f64;
        Measured::new(p, (p * (1.0 - p) / located as f64).sqrt())
    });
    json!({
        "replicas_seen": k,
        "rate": pair_json(&rate),
        "mean_time": pair_json(&mean),
        "median_time": median,
        "by_column": by_col,
        "beside_the_seam_fraction": pair_json(&frac),
        "beside_the_seam_expected_if_uniform": 2.0 / P as f64,
        "at_column_12_fraction": (located > 0).then(|| by_col[P - 1] as f64 / located as f64),
    })
}

/// max |F − (−∇E by central differences)| over max |F| at `x`, over every free vertex.
fn force_check(ff: &ForceField, x: &[V3], fixed: usize) -> (f64, f64) {
    let (_, f) = ff.energy_forces(x);
    let h = 1e-6;
    let mut y = x.to_vec();
    let (mut err, mut big) = (0.0f64, 0.0f64);
    for i in fixed..x.len() {
        for c in 0..3 {
            y[i][c] = x[i][c] + h;
            let ep = ff.energy(&y).total;
            y[i][c] = x[i][c] - h;
            let em = ff.energy(&y).total;
            y[i][c] = x[i][c];
            let num = -(ep - em) / (2.0 * h);
            err = err.max((num - f[i][c]).abs());
            big = big.max(f[i][c].abs());
        }
    }
    (err, big)
}

fn fold(ctx: &Ctx, s: &Settings) -> Result<Value> {
    let cfg = preset("wobble")?;
    let n = 4;
    let mut out = Vec::new();
    let mut rows = Vec::new();
    let mut hist_fig = Figure::new(
        &format!("First curved hinge of the straight cylinder (wobble, N = {n}, T = 3)"),
        "protofilament j of the first curved hinge (the seam between 12 and 0)",
        "replicas",
    );
    let mut consistency = Value::Null;
    for (k, start) in [0, SEAM].into_iter().enumerate() {
        let mut model = cfg.model.clone();
        model.n = n;
        model.start = start;
        let (watch, frame) = fold_times(&model, &cfg, s.fold_replicas, s.fold_t_max)?;
        let cell = |x: Option<(f64, usize, usize)>| -> [String; 3] {
            x.map_or(
                [String::new(), String::new(), String::new()],
                |(t, j, n)| [num(t), j.to_string(), n.to_string()],
            )
        };
        for (r, x) in watch.iter().enumerate() {
            let mut row = vec![start.to_string(), r.to_string()];
            row.extend(cell(x.crossed));
            row.extend(cell(x.curved));
            row.push(x.collapse.map_or(String::new(), num));
            row.push(num(x.at3.0));
            row.push(num(x.at3.1));
            rows.push(row);
        }
        let with_col = |x: Option<(f64, usize, usize)>| x.map(|(t, j, _)| (t, Some(j)));
        let crossed: Vec<_> = watch.iter().map(|x| with_col(x.crossed)).collect();
        let curved: Vec<_> = watch.iter().map(|x| with_col(x.curved)).collect();
        let collapse: Vec<_> = watch
            .iter()
            .map(|x| x.collapse.map(|t| (t, None)))
            .collect();
        let mean = |xs: &[f64]| -> Option<Measured> {
            (xs.len() >= 2).then(|| {
                let m = xs.iter().sum::<f64>() / xs.len() as f64;
                let v = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() - 1) as f64;
                Measured::new(m, (v / xs.len() as f64).sqrt())
            })
        };
        let e3: Vec<f64> = watch.iter().map(|x| x.at3.0).collect();
        let t3: Vec<f64> = watch.iter().map(|x| x.at3.1).collect();
        let mut by_col = [0usize; P];
        for j in curved.iter().filter_map(|x| x.and_then(|x| x.1)) {
            by_col[j] += 1;
        }
        let collapsed = collapse.iter().filter(|x| x.is_some()).count();
        hist_fig = hist_fig.with(
            Series::line(
                &format!(
                    "S = {start}: first curved hinge; {collapsed}/{} collapsed",
                    s.fold_replicas
                ),
                (0..P).map(|j| j as f64).collect(),
                by_col.iter().map(|&c| c as f64).collect(),
            )
            .with_color(PALETTE[k]),
        );
        // Is the straight cylinder a minimum? Minimised from it nudged by 10⁻³ d.
        let ff = ForceField::new(&model)?;
        let fixed = ff.lattice().clamped(cfg.dynamics.clamp_rings);
        let mut nudged = ff.lattice().reference.clone();
        for (i, v) in nudged.iter_mut().enumerate().skip(fixed) {
            for (c, q) in v.iter_mut().enumerate() {
                *q += 1e-3 * ((1 + 3 * i + c) as f64 * 0.618_034).sin();
            }
        }
        let rep = polytube_core::minimize::minimize(
            &ff,
            &mut nudged,
            fixed,
            &MinimizeOptions {
                ftol: s.ftol.max(1e-5),
                ..MinimizeOptions::default()
            },
        );
        let sc = curved_minimum(model.a, model.b, model.c);
        let nudged_curved = ff
            .hinge_sines(&nudged)
            .iter()
            .filter(|&&q| is_curved(q, sc))
            .count();
        if start > 0 {
            let (e_ref, f_ref) = ff.energy_forces(&ff.lattice().reference);
            let f_ref_max = f_ref
                .iter()
                .flat_map(|q| q.iter())
                .fold(0.0f64, |m, c| m.max(c.abs()));
            let (err, big) = force_check(&ff, &frame, fixed);
            consistency = json!({
                "S": start,
                "reference_energy": e_ref.total,
                "reference_max_force": f_ref_max,
                "frame_energy": ff.energy(&frame).total,
                "frame_force_error_max": err,
                "frame_force_max": big,
                "frame_force_relative_error": err / big,
                "note": "the S = 3 reference and the frame of the first collapse seen (else replica 0's last): energy and forces, the forces against central differences (h = 1e-6)",
            });
        }
        out.push(json!({
            "S": start,
            "replicas": s.fold_replicas,
            "t_max": s.fold_t_max,
            "barrier_crossed": event_stats(&crossed, s.fold_t_max),
            "hinge_curved": event_stats(&curved, s.fold_t_max),
            "collapse": event_stats(&collapse, s.fold_t_max),
            "nudged_cylinder_minimised": {"energy": rep.energy.total, "curved_hinges": nudged_curved, "converged": rep.converged},
            "energy_at_t3": pair_json(&mean(&e3)),
            "kinetic_T_at_t3": pair_json(&mean(&t3)),
        }));
    }
    ctx.save(&hist_fig, "seam_fold")?;
    write_csv(
        &ctx.dir.join("seam_fold.csv"),
        &[
            "S",
            "replica",
            "barrier_crossed_time",
            "j",
            "hinge_ring",
            "curved_time",
            "j",
            "hinge_ring",
            "collapse_time",
            "energy_at_t3",
            "kinetic_T_at_t3",
        ],
        &rows,
    )?;
    Ok(json!({
        "note": "wobble's values, N = 4, T = 3, two rings clamped, from the straight cylinder at rest, checked every 10 steps: barrier_crossed, the first time a hinge's sine is beyond the barrier s_b of its double well (thermal excursions reach it); hinge_curved, the first time one is nearer s* than 0; collapse, the first time the lattice's energy is below 0; rates are events over the time watched (censored at t_max)",
        "cases": out,
        "consistency": consistency,
    }))
}

// ---------------------------------------------------------------- 4. D_φ

fn diffusion(ctx: &Ctx, s: &Settings) -> Result<Value> {
    let (n, replicas, steps) = s.diff;
    let quick = ctx.fidelity == Fidelity::Quick;
    // 13_0: the nscan figure's replicas at this N, as they stand, with its fit window.
    let nscan: Vec<_> = if quick {
        Vec::new()
    } else {
        mobility(ctx, Runs::AsTheyStand)?
            .into_iter()
            .filter(|m| m.n == n)
            .collect()
    };
    let starts: Vec<usize> = if nscan.is_empty() {
        vec![0, SEAM]
    } else {
        vec![SEAM]
    };
    // One plan per S: a sweep's grid cannot hold `model.start` = 0, which a resolved
    // configuration leaves out.
    std::fs::create_dir_all(&ctx.runs)
        .with_context(|| format!("cannot create `{}`", ctx.runs.display()))?;
    let mut reports = Vec::new();
    for &start in &starts {
        let name = format!("seam-diffusion-S{start}");
        let start_line = if start > 0 {
            format!("\"model.start\" = {start}\n")
        } else {
            String::new()
        };
        let text = format!(
            "version = 1\nname = \"{name}\"\nbase = \"wobble-barrier\"\nreplicas = {replicas}\nseed = 13\n\n[set]\n\
             \"model.N\" = {n}\n{start_line}\"dynamics.steps\" = {steps}\n\"output.timeseries_every\" = {}\n\
             \"output.trajectory_every\" = {}\n\"output.checkpoint_seconds\" = 300\n\"output.progress\" = false\n",
            if quick { 10 } else { 100 },
            if quick { 100 } else { 5000 },
        );
        let plan_path = ctx.runs.join(format!("{name}.toml"));
        polytube_io::fsio::write_atomic(&plan_path, ctx.plan_text(&text).as_bytes())?;
        let sweep = Sweep::new(Plan::from_file(&plan_path)?, Some(&ctx.runs.join(&name)))?;
        ctx.run_sweep(&sweep, &plan_path)?;
        reports.push((start, discover(&[sweep.point_dir(0)])?));
    }
    let fit = nscan.first().map(|m| m.fit);
    let opts = AnalysisOptions {
        fit_range: fit.filter(|f| f.0.is_finite() && f.1 > f.0),
        ..AnalysisOptions::default()
    };
    let mut d = [None, None];
    let mut rows = Vec::new();
    let mut cases = Vec::new();
    if let Some(m) = nscan.first() {
        d[0] = m.report.diffusion.as_ref().and_then(|x| x.d_phi);
        cases.push(json!({
            "S": 0,
            "source": "nscan's unbiased replicas (nscan-diffusion), as they stand",
            "replicas": m.report.inputs.replicas.len(),
            "steps_reached": m.report.inputs.replicas.iter().filter_map(|x| x.last_step).min(),
            "D_phi": pair_json(&d[0]),
            "warnings": m.report.warnings,
        }));
    }
    for (start, set) in &reports {
        let r = analyze(set, &opts)
            .with_context(|| format!("analysing S = {start}"))?
            .report;
        let dp = r.diffusion.as_ref().and_then(|x| x.d_phi);
        d[usize::from(*start > 0)] = dp;
        cases.push(json!({
            "S": start,
            "source": "replicas of this figure",
            "replicas": r.inputs.replicas.len(),
            "steps_reached": r.inputs.replicas.iter().filter_map(|x| x.last_step).min(),
            "D_phi": pair_json(&dp),
            "diffuses": dp.map(|d| d.value > 2.0 * d.se_or_nan()),
            "fit_range": r.diffusion.as_ref().map(|x| [x.fit_t_min, x.fit_t_max]),
            "warnings": r.warnings,
        }));
    }
    let ratio = d[1].zip(d[0]).map(|(a, b)| quotient(a, b));
    for (k, start) in [0, SEAM].into_iter().enumerate() {
        let (v, e) = d[k].map_or((f64::NAN, f64::NAN), |m| (m.value, m.se_or_nan()));
        rows.push(vec![start.to_string(), num(v), num(e)]);
    }
    write_csv(
        &ctx.dir.join("seam_diffusion.csv"),
        &["S", "D_phi", "se"],
        &rows,
    )?;
    let mut fig = Figure::new(
        &format!("D_φ at wobble-barrier, N = {n}, T = 3: 13_0 and 13_3"),
        "S",
        "D_φ (rad²/τ)",
    );
    let pts: Vec<(f64, f64, f64)> = [0, SEAM]
        .iter()
        .zip(&d)
        .filter_map(|(s, m)| m.map(|m| (*s as f64, m.value, m.se_or_nan())))
        .collect();
    fig = fig.with(
        Series::points(
            &format!(
                "D_φ{}",
                ratio.map_or(String::new(), |r| format!(
                    ": 13_3/13_0 = {:.3} ± {:.3}",
                    r.value,
                    r.se_or_nan()
                ))
            ),
            pts.iter().map(|p| p.0).collect(),
            pts.iter().map(|p| p.1).collect(),
        )
        .with_errors(pts.iter().map(|p| p.2).collect()),
    );
    ctx.save(&fig, "seam_diffusion")?;
    Ok(json!({
        "preset": "wobble-barrier",
        "N": n,
        "T": T,
        "steps_per_replica_13_3": steps,
        "fit_range": fit,
        "cases": cases,
        "ratio_13_3_over_13_0": pair_json(&ratio),
        "note": "diffuses: D_φ above 2 SE over the fit window; where it is not, the ratio bounds the mobility and is no rate",
    }))
}

// ---------------------------------------------------------------- 5. handedness

/// The exact two-sided binomial test of p = ½: the probability of counts at most as
/// likely as `k` of `n`.
fn binomial_two_sided(k: usize, n: usize) -> f64 {
    if n == 0 {
        return 1.0;
    }
    let ln_choose =
        |m: usize| -> f64 { (1..=m).map(|i| ((n - m + i) as f64 / i as f64).ln()).sum() };
    let p = |m: usize| (ln_choose(m) - n as f64 * std::f64::consts::LN_2).exp();
    let pk = p(k);
    (0..=n)
        .map(p)
        .filter(|&q| q <= pk * (1.0 + 1e-9))
        .sum::<f64>()
        .min(1.0)
}

/// The handedness of a tube by fig3bcd's sign rule ([`twist_sense`]), "undetermined"
/// where the rule does not decide.
fn handedness(slope: Option<Measured>) -> &'static str {
    twist_sense(slope).unwrap_or("undetermined")
}

fn handedness_study(ctx: &Ctx, s: &Settings) -> Result<Value> {
    let (n, replicas, steps) = s.hand;
    let presets = ["coop-helix-300", "coop-helix-200", "coop-arc-0"];
    let mut runs = Vec::new();
    for name in presets {
        for start in [0, SEAM] {
            for r in 0..replicas {
                let mut sets = vec![
                    "dynamics.initial=random".to_string(),
                    format!("model.start={start}"),
                    format!("dynamics.seed={}", 1000 + r),
                ];
                if let Some(n) = n {
                    sets.push(format!("model.N={n}"));
                }
                let cfg = super::figs_conformation::sized(name, steps, &sets)?;
                let dir = ctx
                    .runs
                    .join("seam-handedness")
                    .join(format!("{name}-S{start}"))
                    .join(format!("seed-{:03}", r));
                runs.push((dir, ctx.config(&cfg)));
            }
        }
    }
    ensure_runs(&runs, ctx.threads, ctx.progress)?;
    let mut rows = Vec::new();
    let mut out = Vec::new();
    let mut k = 0;
    for name in presets {
        for start in [0, SEAM] {
            let mut count = [0usize; 3];
            for r in 0..replicas {
                let (dir, cfg) = &runs[k];
                k += 1;
                let (sum, _) = conformation_of(dir, cfg, 0.25)?;
                let hand = handedness(sum.mean_slope);
                count[match hand {
                    "right" => 0,
                    "left" => 1,
                    _ => 2,
                }] += 1;
                let (v, e) = sum
                    .mean_slope
                    .map_or((f64::NAN, f64::NAN), |m| (m.value, m.se_or_nan()));
                rows.push(vec![
                    name.to_string(),
                    start.to_string(),
                    r.to_string(),
                    num(v),
                    num(e),
                    hand.to_string(),
                ]);
            }
            let frac = |c: usize| {
                let p = c as f64 / replicas as f64;
                json!([p, (p * (1.0 - p) / replicas as f64).sqrt()])
            };
            let det = count[0] + count[1];
            out.push(json!({
                "preset": name,
                "S": start,
                "replicas": replicas,
                "right": count[0],
                "left": count[1],
                "undetermined": count[2],
                "right_fraction": frac(count[0]),
                "left_fraction": frac(count[1]),
                "undetermined_fraction": frac(count[2]),
                "binomial_p_50_50": binomial_two_sided(count[0], det),
            }));
        }
    }
    write_csv(
        &ctx.dir.join("seam_handedness.csv"),
        &["preset", "S", "replica", "mean_twist", "se", "handedness"],
        &rows,
    )?;
    let mut fig = Figure::new(
        "Superhelix handedness from random starts (T = 3, μc = 50)",
        "case (presets 300, 200, 0 by μb1; S = 0 then 3)",
        "fraction of replicas",
    );
    fig.legend = LegendPosition::Outside;
    fig.y_range = Some((-0.05, 1.05));
    for (i, key) in ["right_fraction", "left_fraction", "undetermined_fraction"]
        .iter()
        .enumerate()
    {
        let xs: Vec<f64> = (0..out.len()).map(|c| c as f64).collect();
        let ys: Vec<f64> = out
            .iter()
            .map(|c| c[key][0].as_f64().unwrap_or(f64::NAN))
            .collect();
        let es: Vec<f64> = out
            .iter()
            .map(|c| c[key][1].as_f64().unwrap_or(f64::NAN))
            .collect();
        fig = fig.with(
            Series::points(key.trim_end_matches("_fraction"), xs, ys)
                .with_errors(es)
                .with_color(PALETTE[i]),
        );
    }
    ctx.save(&fig, "seam_handedness")?;
    Ok(json!({
        "note": "independent random starts (dynamics.seed 1000 + replica), the frames after the first quarter; handedness by the sign of the mean twist beyond 2 SE (fig3bcd's rule); binomial_p_50_50: exact two-sided test of right against left among the determined",
        "steps": steps,
        "N": n,
        "cases": out,
    }))
}

// ---------------------------------------------------------------- 3. V(φ) over the turn

/// A protofilament direction's distance from the seam: φ in units of 2π/P from column 0,
/// folded to [0, P/2].
fn phase_from_seam(phi: f64) -> f64 {
    let x = phi.rem_euclid(TAU) * P as f64 / TAU;
    x.min(P as f64 - x)
}

/// The spread of `xs` (values with SEs): their SD, max − min and χ² about their mean
/// weighted by 1/SE² (with P − 1 degrees of freedom when every SE is there).
fn spread(xs: &[Measured]) -> Value {
    if xs.len() < 2 {
        return Value::Null;
    }
    let n = xs.len() as f64;
    let m = xs.iter().map(|x| x.value).sum::<f64>() / n;
    let sd = (xs.iter().map(|x| (x.value - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x.value), b.max(x.value))
        });
    let ses: Option<Vec<f64>> = xs.iter().map(|x| x.se.filter(|e| *e > 0.0)).collect();
    let chi2 = ses.map(|ses| {
        let w: Vec<f64> = ses.iter().map(|e| 1.0 / (e * e)).collect();
        let wm = xs.iter().zip(&w).map(|(x, w)| x.value * w).sum::<f64>() / w.iter().sum::<f64>();
        xs.iter()
            .zip(&w)
            .map(|(x, w)| (x.value - wm).powi(2) * w)
            .sum::<f64>()
    });
    let mean_se = xs.iter().map(|x| x.se_or_nan()).sum::<f64>() / n;
    json!({
        "mean": m,
        "sd": sd,
        "max_minus_min": hi - lo,
        "mean_se": mean_se,
        "chi2": chi2,
        "dof": xs.len() - 1,
    })
}

/// How one umbrella window held its tube.
struct WindowHeld {
    /// The restraint's centre, rad.
    phi0: f64,
    /// Whether it ran to its end.
    finished: bool,
    /// The last step in its time series.
    last_step: u64,
    /// The median of its φ (wrapped to (−π, π]) and of the end's distance ρ from the axis,
    /// and the least ρ, d.
    phi_median: f64,
    rho_median: f64,
    rho_min: f64,
    /// The window's mean φ̄ and the mean force dV/dφ there ([`mean_force`]: the first
    /// tenth of the series left out, SE from 10 blocks).
    mean: Option<(f64, Measured)>,
}

/// V(φ̄) by umbrella integration ([`integrate_mean_forces`]) over the finished windows
/// next to window 0 (φ0 = 0), going up in φ0 and then down (wrapping), each way until the
/// first window that did not finish or one already reached: (window, φ̄ unwrapped from 0,
/// V), window 0 first at V = 0.
fn integrated_profile(held: &[WindowHeld]) -> Vec<(usize, f64, Measured)> {
    let w = held.len();
    let mut out = Vec::new();
    let Some((x0, f0)) = held.first().filter(|h| h.finished).and_then(|h| h.mean) else {
        return out;
    };
    out.push((0, x0, Measured::new(0.0, 0.0)));
    for dir in [1isize, -1] {
        let mut chain = vec![(0, x0, f0)];
        for step in 1..w {
            let i = (dir * step as isize).rem_euclid(w as isize) as usize;
            if !held[i].finished || out.iter().any(|e| e.0 == i) {
                break;
            }
            let Some((x, f)) = held[i].mean else {
                break;
            };
            // φ̄ unwrapped from window 0: the windows below it sit just under 2π.
            chain.push((i, x - if dir < 0 { TAU } else { 0.0 }, f));
        }
        let forces: Vec<(f64, Measured)> = chain.iter().map(|c| (c.1, c.2)).collect();
        let v = integrate_mean_forces(&forces);
        out.extend(chain.iter().zip(v).skip(1).map(|(c, v)| (c.0, c.1, v)));
    }
    out
}

/// The windows of the umbrella folder `dir`, in window order.
fn window_table(dir: &std::path::Path) -> Result<Vec<WindowHeld>> {
    let points = dir.join("points");
    let mut dirs: Vec<std::path::PathBuf> = std::fs::read_dir(&points)
        .with_context(|| format!("cannot read `{}`", points.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    let mut out = Vec::new();
    for d in dirs {
        let cfg = RunConfig::from_file(d.join(names::CONFIG))?;
        let phi0 = cfg.bias.as_ref().map_or(f64::NAN, |b| b.phi0);
        let series = d.join(names::TIMESERIES);
        let k = cfg.bias.as_ref().map_or(f64::NAN, |b| b.k);
        let (phi, rho, last_step) = if series.is_file() {
            let (phi, last) = read_column(&series, "phi")?;
            let (rho, _) = read_column(&series, "rho")?;
            (phi, rho, last)
        } else {
            (Vec::new(), Vec::new(), 0)
        };
        let window = UmbrellaWindow {
            phi0,
            k,
            samples: phi,
        };
        let mean = mean_force(&window, 0.1, 10);
        let phi = window.samples;
        out.push(WindowHeld {
            phi0,
            mean,
            finished: d.join(names::SUMMARY).is_file(),
            last_step,
            phi_median: median(phi.iter().map(|&p| wrap_pi(p)).collect()),
            rho_min: rho.iter().copied().fold(f64::INFINITY, f64::min),
            rho_median: median(rho),
        });
    }
    Ok(out)
}

fn turn_profile(ctx: &Ctx, s: &Settings) -> Result<Value> {
    let (n, per_period, steps, bins, every) = s.turn;
    let windows = per_period * P;
    let k = stiffness(T, per_period);
    let mut out = Vec::new();
    let mut fig = Figure::new(
        &format!("V(φ) over the turn at wobble-barrier, N = {n}, T = 3 ({windows} windows)"),
        "φ (rad; the seam at 0)",
        "V (kB T0)",
    );
    fig.legend = LegendPosition::Outside;
    // (S, φ of the bins, V, SE).
    type Profile = (usize, Vec<f64>, Vec<f64>, Vec<f64>);
    let mut profiles: Vec<Profile> = Vec::new();
    let mut well_rows = Vec::new();
    let mut window_rows = Vec::new();
    for (c, start) in [0, SEAM].into_iter().enumerate() {
        let name = format!("seam-turn-S{start}");
        let mut set = vec![
            ("output.trajectory_every", "0".to_string()),
            ("output.timeseries_every", every.to_string()),
            ("output.checkpoint_seconds", "300".into()),
            ("output.progress", "false".into()),
        ];
        if start > 0 {
            set.insert(0, ("model.start", start.to_string()));
        }
        let text = umbrella_plan_text(
            &name,
            "wobble-barrier",
            (n, T),
            Windows::Turn,
            (per_period, steps, bins),
            &set,
        );
        let point = umbrella_point(ctx, "seam-turn", &name, &text, (n, T), &[], Runs::ToTheEnd);
        // How each window held its tube: where the end pointed and how far off the axis.
        let held = match window_table(&ctx.runs.join("seam-turn").join(&name)) {
            Ok(held) => held,
            // No windows to read: the plan's own error comes first.
            Err(e) => {
                point?;
                return Err(e);
            }
        };
        let integrated = integrated_profile(&held);
        for (i, w) in held.iter().enumerate() {
            let f = w.mean.map(|m| m.1);
            let v = integrated.iter().find(|e| e.0 == i);
            window_rows.push(vec![
                start.to_string(),
                num(w.phi0),
                w.finished.to_string(),
                w.last_step.to_string(),
                num(w.phi_median),
                num(w.rho_median),
                num(w.rho_min),
                num(f.map_or(f64::NAN, |f| f.value)),
                num(f.map_or(f64::NAN, |f| f.se_or_nan())),
                num(v.map_or(f64::NAN, |v| v.1)),
                num(v.map_or(f64::NAN, |v| v.2.value)),
                num(v.map_or(f64::NAN, |v| v.2.se_or_nan())),
            ]);
        }
        // The highest V the mean forces reach on each side of φ0 = 0, with where.
        let side = |up: bool| {
            integrated
                .iter()
                .filter(|e| (held[e.0].phi0 < PI) == up && e.0 != 0)
                .max_by(|a, b| a.2.value.total_cmp(&b.2.value))
                .map(|e| json!({"phi": e.1, "v": pair_json(&Some(e.2)), "window": e.0}))
        };
        let mean_force = json!({
            "windows": integrated.len(),
            "highest_above": side(true),
            "highest_below": side(false),
        });
        let failed: Vec<&WindowHeld> = held.iter().filter(|w| !w.finished).collect();
        let (umbrella, report) = match point {
            Ok(p) => p,
            // Windows that blew up: the turn cannot be joined; say where and how (any
            // other failure, an interruption say, is the figure's error).
            Err(e) if !failed.is_empty() && format!("{e:#}").contains("the run blew up") => {
                let (lo, hi) = failed
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |a, w| {
                        (a.0.min(w.phi0), a.1.max(w.phi0))
                    });
                let median = |f: &dyn Fn(&WindowHeld) -> bool| {
                    let mut r: Vec<f64> =
                        held.iter().filter(|w| f(w)).map(|w| w.rho_median).collect();
                    r.sort_by(f64::total_cmp);
                    r.get(r.len() / 2).copied().unwrap_or(f64::NAN)
                };
                let first = format!("{e:#}");
                out.push(json!({
                    "S": start,
                    "unavailable": format!(
                        "{} of {} windows did not finish (phi0 from {lo:.3} to {hi:.3} rad): {}",
                        failed.len(),
                        held.len(),
                        first
                            .find("the run blew up")
                            .map_or(first.as_str(), |i| &first[i..])
                    ),
                    "failed_windows": failed.len(),
                    "failed_phi0_range": [lo, hi],
                    "rho_median_of_failed": median(&|w| !w.finished),
                    "rho_median_of_finished": median(&|w| w.finished),
                    "mean_force_profile": mean_force,
                }));
                continue;
            }
            Err(e) => return Err(e),
        };
        let Some(est) = report.map(|r| r.wham) else {
            out.push(json!({"S": start, "umbrella": umbrella, "mean_force_profile": mean_force}));
            continue;
        };
        let wells: Vec<Measured> = est.wells.iter().map(|w| w.v).collect();
        let saddles: Vec<Measured> = est.saddles.iter().map(|w| w.v).collect();
        let deepest = est
            .wells
            .iter()
            .min_by(|a, b| a.v.value.total_cmp(&b.v.value));
        let highest = est
            .saddles
            .iter()
            .max_by(|a, b| a.v.value.total_cmp(&b.v.value));
        // The barrier of each well: the lower of its two saddles above it.
        let barriers: Vec<Measured> = (0..est.wells.len().min(est.saddles.len()))
            .map(|m| {
                let w = est.wells[m].v;
                let l = est.saddles[(m + est.saddles.len() - 1) % est.saddles.len()].v;
                let r = est.saddles[m].v;
                let sd = if l.value < r.value { l } else { r };
                Measured::new(
                    sd.value - w.value,
                    (sd.se_or_nan().powi(2) + w.se_or_nan().powi(2)).sqrt(),
                )
            })
            .collect();
        for (kind, list) in [("well", &est.wells), ("saddle", &est.saddles)] {
            for (m, w) in list.iter().enumerate() {
                well_rows.push(vec![
                    start.to_string(),
                    kind.to_string(),
                    m.to_string(),
                    num(w.phase.value),
                    num(w.phase.se_or_nan()),
                    num(phase_from_seam(w.phase.value)),
                    num(w.v.value),
                    num(w.v.se_or_nan()),
                ]);
            }
        }
        let wj = |w: &polytube_analysis::observables::barrier::Well| {
            json!({
                "phase": pair_json(&Some(w.phase)),
                "from_seam_protofilaments": phase_from_seam(w.phase.value),
                "v": pair_json(&Some(w.v)),
            })
        };
        fig = fig.with(
            Series::line(
                &format!(
                    "S = {start}: ΔE over the turn {:.2} ± {:.2}",
                    est.delta_e.value,
                    est.delta_e.se_or_nan()
                ),
                est.bin_centres.clone(),
                est.v.clone(),
            )
            .with_errors(est.v_se.clone())
            .with_color(PALETTE[c]),
        );
        fig = fig.with(
            Series::circles(
                &format!("S = {start}: wells and saddles"),
                est.wells
                    .iter()
                    .chain(&est.saddles)
                    .map(|w| w.phase.value)
                    .collect(),
                est.wells
                    .iter()
                    .chain(&est.saddles)
                    .map(|w| w.v.value)
                    .collect(),
            )
            .with_color(PALETTE[c]),
        );
        profiles.push((
            start,
            est.bin_centres.clone(),
            est.v.clone(),
            est.v_se.clone(),
        ));
        out.push(json!({
            "S": start,
            "umbrella": umbrella,
            "mean_force_profile": mean_force,
            "delta_e_turn": pair_json(&Some(est.delta_e)),
            "wells": est.wells.iter().map(wj).collect::<Vec<_>>(),
            "saddles": est.saddles.iter().map(wj).collect::<Vec<_>>(),
            "well_barriers": barriers.iter().map(|b| pair_json(&Some(*b))).collect::<Vec<_>>(),
            "well_spread": spread(&wells),
            "saddle_spread": spread(&saddles),
            "barrier_spread": spread(&barriers),
            "deepest_well": deepest.map(wj),
            "highest_saddle": highest.map(wj),
        }));
    }
    if !profiles.is_empty() {
        ctx.save(&fig, "seam_turn")?;
    }
    let mut rows = Vec::new();
    if let Some((_, xs, _, _)) = profiles.first() {
        for (i, x) in xs.iter().enumerate() {
            let mut r = vec![num(*x)];
            for (_, px, v, e) in &profiles {
                let ok = px.get(i).is_some_and(|p| (p - x).abs() < 1e-12);
                r.push(if ok { num(v[i]) } else { String::new() });
                r.push(if ok { num(e[i]) } else { String::new() });
            }
            rows.push(r);
        }
    }
    let mut header = vec!["phi".to_string()];
    for (start, ..) in &profiles {
        header.push(format!("v_S{start}"));
        header.push("se".into());
    }
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    write_csv(&ctx.dir.join("seam_turn.csv"), &header, &rows)?;
    write_csv(
        &ctx.dir.join("seam_turn_windows.csv"),
        &[
            "S",
            "phi0",
            "finished",
            "last_step",
            "phi_median",
            "rho_median",
            "rho_min",
            "mean_force",
            "mean_force_se",
            "phi_mean_from_0",
            "v_integrated",
            "v_integrated_se",
        ],
        &window_rows,
    )?;
    write_csv(
        &ctx.dir.join("seam_turn_wells.csv"),
        &[
            "S",
            "kind",
            "m",
            "phase",
            "se",
            "from_seam_protofilaments",
            "v",
            "se",
        ],
        &well_rows,
    )?;
    Ok(json!({
        "preset": "wobble-barrier",
        "N": n,
        "T": T,
        "windows": windows,
        "k": k,
        "steps_per_window": steps,
        "bins_per_period": bins,
        "note": "windows around the circle, joined over the whole turn (umbrella range turn): V above the turn's lowest point; well m near 2πm/P; a well's barrier is the lower of its two saddles above it; from_seam_protofilaments: φ from column 0 in units of 2π/P, folded to [0, 6.5]; chi2 of the wells about their weighted mean with dof P − 1 tests their agreement; mean_force_profile: V(φ̄) by umbrella integration of the windows' mean forces k(φ0 − φ̄) (trapezoid rule from φ0 = 0 each way to the first window that did not finish; SEs from the forces' 10-block SEs only), its highest point on each side (φ0 below and above π); unavailable: windows that blew up, where and how",
        "cases": out,
    }))
}

/// The figure.
pub fn seam(ctx: &Ctx) -> Result<Value> {
    let s = settings(ctx.fidelity);
    let gs = ground_states(ctx, &s)?;
    let flips = flip(ctx, &s)?;
    let folds = fold(ctx, &s)?;
    let diff = diffusion(ctx, &s)?;
    let hand = handedness_study(ctx, &s)?;
    let turn = turn_profile(ctx, &s)?;
    Ok(json!({
        "P": P,
        "seam_start": SEAM,
        "ground_states": gs,
        "flip": flips,
        "fold": folds,
        "diffusion": diff,
        "handedness": hand,
        "turn": turn,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binomial_test_matches_exact_values() {
        // 8 of 16: p = 1; 0 of 16: 2/2^16; 3 of 10: 2·(1 + 10 + 45 + 120)/1024.
        assert!((binomial_two_sided(8, 16) - 1.0).abs() < 1e-12);
        assert!((binomial_two_sided(0, 16) - 2.0 / 65536.0).abs() < 1e-15);
        assert!((binomial_two_sided(3, 10) - 2.0 * 176.0 / 1024.0).abs() < 1e-12);
        assert!((binomial_two_sided(7, 10) - 2.0 * 176.0 / 1024.0).abs() < 1e-12);
        assert_eq!(binomial_two_sided(0, 0), 1.0);
    }

    #[test]
    fn seam_distances_and_ring_centres() {
        assert_eq!(seam_distance(0), 0);
        assert_eq!(seam_distance(12), 0);
        assert_eq!(seam_distance(6), 6);
        assert_eq!(seam_distance(5), 5);
        // A cluster 11, 12, 0, 1 is centred on the seam.
        let c = curved_columns(&["CC.........CC".to_string()]);
        let centre = c[0].1.unwrap();
        assert!(centre_distance(centre).abs() < 1e-9, "{centre}");
        // A cluster 5, 6, 7 is opposite it.
        let c = curved_columns(&[".....CCC.....".to_string()]);
        assert!((c[0].1.unwrap() - 6.0).abs() < 1e-9);
        assert!((centre_distance(6.0) - 6.5).abs() < 1e-12);
        assert!(curved_columns(&["CCCCCCCCCCCCC".to_string()])[0]
            .1
            .is_none());
    }
}
