//! `barrier-scan`: the barrier ΔE of V(φ) at the `wobble` preset by umbrella sampling
//! along φ joined by WHAM ([`polytube_runs::umbrella`]), against T (1, 2, 3, 6) and
//! against N (8 … 30), with the cost (steps, wall seconds) of every point; and, at the
//! smallest point, V(φ) from the windows beside the plain histogram of an unbiased run of
//! the same total steps.

use crate::{num, write_csv, Ctx, Fidelity, Runs};
use anyhow::Result;
use polytube_io::config::RunConfig;
use polytube_runs::launch::ensure_run;
use polytube_runs::umbrella::{self, UmbrellaPlan, UmbrellaReport};
use polytube_viz::plot::{Figure, Series};
use polytube_viz::umbrella_plots::plot_profile;
use serde_json::{json, Value};
use std::path::Path;
use std::time::Instant;

/// The settings of one fidelity.
struct Settings {
    /// (N, T) of the T scan.
    t_scan: Vec<(usize, f64)>,
    /// N of the N scan at T = 3.
    n_scan: Vec<usize>,
    windows: usize,
    steps: u64,
    bins: usize,
    every: u64,
}

fn settings(f: Fidelity) -> Settings {
    match f {
        Fidelity::Quick => Settings {
            t_scan: [1.0, 2.0, 3.0, 6.0].iter().map(|&t| (4, t)).collect(),
            n_scan: vec![4, 5],
            windows: 6,
            steps: 800,
            bins: 8,
            every: 10,
        },
        Fidelity::Standard => Settings {
            t_scan: [1.0, 2.0, 3.0, 6.0].iter().map(|&t| (20, t)).collect(),
            n_scan: vec![8, 12, 16, 20, 25, 30],
            windows: 16,
            steps: 400_000,
            bins: 50,
            every: 20,
        },
        Fidelity::Full => Settings {
            t_scan: [1.0, 2.0, 3.0, 6.0].iter().map(|&t| (20, t)).collect(),
            n_scan: vec![8, 10, 12, 14, 16, 18, 20, 25, 30],
            windows: 24,
            steps: 2_000_000,
            bins: 50,
            every: 20,
        },
    }
}

/// Protofilaments P of every preset whose windows the figures run.
const P: usize = 13;

/// The stiffness of `windows` windows a period: σ = √(kT/k) of a window equal to the
/// spacing of the centres, so that neighbours overlap.
pub(crate) fn stiffness(t: f64, windows: usize) -> f64 {
    let spacing = std::f64::consts::TAU / P as f64 / windows as f64;
    t / (spacing * spacing)
}

/// Where a figure's umbrella windows sit.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Windows {
    /// Over one period (`range = "period"`): V on the period.
    Period,
    /// Around the whole circle, P periods (`range = "turn"`): V over the whole turn.
    Turn,
}

/// The text of an umbrella plan named `name` on the preset `base`: `per_period` windows a
/// period over `range` at temperature `t` (stiffness [`stiffness`]), `steps` a window,
/// `bins` bins of WHAM a period, and the `[set]` lines `model.N` = `n`, `dynamics.T` = `t`
/// and then `set` (key, TOML value).
pub(crate) fn umbrella_plan_text(
    name: &str,
    base: &str,
    (n, t): (usize, f64),
    range: Windows,
    (per_period, steps, bins): (usize, u64, usize),
    set: &[(&str, String)],
) -> String {
    let (windows, range) = match range {
        Windows::Period => (per_period, "period"),
        Windows::Turn => (per_period * P, "turn"),
    };
    let mut text = format!(
        "version = 1\nname = \"{name}\"\nbase = \"{base}\"\nwindows = {windows}\nrange = \"{range}\"\nk = {:?}\nsteps = {steps}\nbins = {bins}\n[set]\n\"model.N\" = {n}\n\"dynamics.T\" = {t:?}\n",
        stiffness(t, per_period),
    );
    for (k, v) in set {
        text.push_str(&format!("\"{k}\" = {v}\n"));
    }
    text
}

fn plan_text(n: usize, t: f64, s: &Settings, name: &str) -> String {
    umbrella_plan_text(
        name,
        "wobble",
        (n, t),
        Windows::Period,
        (s.windows, s.steps, s.bins),
        &[
            ("output.trajectory_every", "0".into()),
            ("output.timeseries_every", s.every.to_string()),
            ("output.checkpoint_seconds", "0".into()),
        ],
    )
}

/// One umbrella point of a figure: the plan `text` named `name` set up in the folder
/// `ctx.runs/folder/name`, its windows run (or found done; with [`Runs::AsTheyStand`],
/// taken as they stand, the plan written beside them as `name.toml`) and joined, with the plain
/// histogram of the run directories `plain` beside it. The JSON holds N, T, the windows,
/// their stiffness and the wall seconds, and ΔE with its SE, the phases of the extremes and
/// the steps, or why the join failed (`unavailable`); `(n, t)` are the plan's N and T.
pub(crate) fn umbrella_point(
    ctx: &Ctx,
    folder: &str,
    name: &str,
    text: &str,
    (n, t): (usize, f64),
    plain: &[std::path::PathBuf],
    run: Runs,
) -> Result<(Value, Option<UmbrellaReport>)> {
    let folder = ctx.runs.join(folder);
    std::fs::create_dir_all(&folder)?;
    let text = ctx.plan_text(text);
    let plan = UmbrellaPlan::from_text(&text, name, &folder, name)?;
    let out = folder.join(name);
    let start = Instant::now();
    if run == Runs::ToTheEnd {
        let sweep = umbrella::setup(&plan, Some(&out))?;
        let rep = umbrella::run_windows(&sweep, ctx.threads, ctx.progress)?;
        if let Some((i, m)) = rep.failed.first() {
            anyhow::bail!("window {i} of {name} failed: {m}");
        }
    } else {
        // The plan beside its folder, to be run (or continued) with `polytube umbrella`.
        let path = folder.join(format!("{name}.toml"));
        polytube_io::fsio::write_atomic(&path, text.as_bytes())?;
        if !out.join(umbrella::files::PLAN).is_file() {
            return Ok((
                json!({
                    "N": n,
                    "T": t,
                    "unavailable": format!(
                        "not run: polytube umbrella {} --out {}",
                        path.display(),
                        out.display()
                    ),
                }),
                None,
            ));
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let result = umbrella::analyze(&out, plain).and_then(|r| {
        umbrella::write_report(&out, &r)?;
        Ok(r)
    });
    let mut v = json!({
        "N": n,
        "T": t,
        "windows": plan.windows,
        "k": plan.k,
        "wall_seconds": wall,
    });
    match result {
        Ok(r) => {
            v["delta_e"] = json!(r.delta_e.value);
            v["delta_e_se"] = json!(r.delta_e.se);
            v["phase_min"] = json!(r.wham.phase_min.value);
            v["phase_max"] = json!(r.wham.phase_max.value);
            v["steps_total"] = json!(r.steps_total);
            Ok((v, Some(r)))
        }
        Err(e) => {
            v["unavailable"] = json!(format!("{e:#}"));
            Ok((v, None))
        }
    }
}

/// One point: its windows run (or found done) and joined.
fn point(
    ctx: &Ctx,
    n: usize,
    t: f64,
    s: &Settings,
    plain: Option<&Path>,
) -> Result<(Value, Option<UmbrellaReport>)> {
    let name = format!("umbrella-N{n}-T{t}");
    let plain_dirs: Vec<std::path::PathBuf> = plain.iter().map(|p| p.to_path_buf()).collect();
    umbrella_point(
        ctx,
        "barrier-scan",
        &name,
        &plan_text(n, t, s, &name),
        (n, t),
        &plain_dirs,
        Runs::ToTheEnd,
    )
}

/// The figure: ΔE against T and against N, the cost of each point, and V(φ) at the
/// smallest point beside the plain histogram.
pub fn barrier_scan(ctx: &Ctx) -> Result<Value> {
    let s = settings(ctx.fidelity);
    // The plain comparison at the first point of the N scan, T = 3: one unbiased run of
    // the windows' total steps.
    let n0 = s.n_scan[0];
    let mut plain_cfg = RunConfig::resolve_text(
        None,
        Some("wobble"),
        &[
            format!("model.N={n0}"),
            "dynamics.T=3.0".to_string(),
            format!("dynamics.steps={}", s.steps * s.windows as u64),
            "output.trajectory_every=0".to_string(),
            format!("output.timeseries_every={}", s.every),
            "output.checkpoint_seconds=0".to_string(),
        ],
    )?;
    plain_cfg.output.progress = false;
    let plain_dir = ctx
        .runs
        .join("barrier-scan")
        .join(format!("plain-N{n0}-T3"));
    let t0 = Instant::now();
    ensure_run(
        &plain_dir,
        &ctx.config(&plain_cfg),
        1,
        ctx.threads,
        ctx.progress,
    )?;
    let plain_wall = t0.elapsed().as_secs_f64();

    let mut t_rows = Vec::new();
    let mut t_points = Vec::new();
    // A point of both scans (N of the T scan at T = 3) is computed once.
    let mut done: Vec<((usize, u64), Value)> = Vec::new();
    for &(n, t) in &s.t_scan {
        let (v, _) = point(ctx, n, t, &s, None)?;
        done.push(((n, t.to_bits()), v.clone()));
        t_points.push(v);
    }
    let mut n_points = Vec::new();
    let mut compare = None;
    for (i, &n) in s.n_scan.iter().enumerate() {
        let plain = (i == 0).then_some(plain_dir.as_path());
        if plain.is_none() {
            if let Some((_, v)) = done.iter().find(|(key, _)| *key == (n, 3.0f64.to_bits())) {
                n_points.push(v.clone());
                continue;
            }
        }
        let (v, r) = point(ctx, n, 3.0, &s, plain)?;
        if i == 0 {
            compare = r;
        }
        n_points.push(v);
    }
    let get = |v: &Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    for v in &t_points {
        t_rows.push(vec![
            num(get(v, "T")),
            num(get(v, "N")),
            num(get(v, "delta_e")),
            num(get(v, "delta_e_se")),
            num(get(v, "steps_total")),
            num(get(v, "wall_seconds")),
        ]);
    }
    let header = ["T", "N", "delta_e", "delta_e_se", "steps", "wall_seconds"];
    write_csv(&ctx.dir.join("barrier_vs_T.csv"), &header, &t_rows)?;
    let n_rows: Vec<Vec<String>> = n_points
        .iter()
        .map(|v| {
            vec![
                num(get(v, "T")),
                num(get(v, "N")),
                num(get(v, "delta_e")),
                num(get(v, "delta_e_se")),
                num(get(v, "steps_total")),
                num(get(v, "wall_seconds")),
            ]
        })
        .collect();
    write_csv(&ctx.dir.join("barrier_vs_N.csv"), &header, &n_rows)?;
    for (pts, key, stem, title) in [
        (
            &t_points,
            "T",
            "barrier_vs_T",
            "Barrier of V(φ) by umbrella sampling against T",
        ),
        (
            &n_points,
            "N",
            "barrier_vs_N",
            "Barrier of V(φ) by umbrella sampling against N, T = 3",
        ),
    ] {
        let ok: Vec<&Value> = pts.iter().filter(|v| v["delta_e"].is_number()).collect();
        let xs: Vec<f64> = ok.iter().map(|v| get(v, key)).collect();
        let ys: Vec<f64> = ok.iter().map(|v| get(v, "delta_e")).collect();
        let es: Vec<f64> = ok.iter().map(|v| get(v, "delta_e_se")).collect();
        let x_label = if key == "T" { "T (T0)" } else { "N" };
        let fig = Figure::new(title, x_label, "ΔE (kB T0)")
            .with(Series::points("umbrella + WHAM", xs, ys).with_errors(es));
        ctx.save(&fig, stem)?;
    }
    let mut comparison = Value::Null;
    if let Some(r) = &compare {
        plot_profile(
            r,
            &ctx.dir,
            "profile",
            &ctx.title(&format!(
                "V(φ) at N = {n0}, T = 3: umbrella windows and plain histogram"
            )),
        )?;
        let p = r.plain.as_ref();
        let pe = p.and_then(|p| p.estimate.as_ref());
        comparison = json!({
            "N": n0,
            "T": 3.0,
            "umbrella_steps": r.steps_total,
            "umbrella_delta_e": r.delta_e.value,
            "umbrella_delta_e_se": r.delta_e.se,
            "plain_steps": p.map(|p| p.steps),
            "plain_wall_seconds": plain_wall,
            "plain_delta_e": pe.map(|e| e.delta_e.value),
            "plain_delta_e_se": pe.map(|e| e.delta_e.se),
            "plain_unavailable": p.and_then(|p| p.unavailable.clone()),
            "variance_ratio": r.variance_ratio(),
        });
    }
    Ok(json!({
        "windows": s.windows,
        "steps_per_window": s.steps,
        "bins_per_period": s.bins,
        "against_T": t_points,
        "against_N": n_points,
        "comparison": comparison,
    }))
}
