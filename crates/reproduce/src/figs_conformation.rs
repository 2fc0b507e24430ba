//! The figures of interacting confoplexes (Fig. 3): repulsive zigzag order, and the
//! confostacks of cooperative tubes (short helices, a coherent superhelix, a C-shaped arc).

use super::figs_static::snapshot;
use super::{num, write_csv, Ctx};
use anyhow::{Context, Result};
use polytube_analysis::observables::conformation::{
    classify_rings, ConfostackAccumulator, ConfostackSummary,
};
use polytube_analysis::observables::stats::Measured;
use polytube_core::ground_state::curved_minimum;
use polytube_core::ForceField;
use polytube_io::config::RunConfig;
use polytube_io::presets::preset;
use polytube_io::run_files::names;
use polytube_io::xyz::{ExpectedCount, FrameReader};
use polytube_runs::launch::ensure_run;
use polytube_viz::plot::{Figure, Series};
use polytube_viz::render::View;
use rayon::prelude::*;
use serde_json::{json, Value};
use std::path::Path;

/// A preset with the run length and output intervals of a fidelity: about 200 frames.
pub fn sized(name: &str, steps: u64, sets: &[String]) -> Result<RunConfig> {
    let mut cfg = preset(name)?;
    for s in sets {
        cfg.apply_set(s)?;
    }
    cfg.dynamics.steps = steps;
    cfg.output.trajectory_every = (steps / 200).max(1);
    cfg.output.timeseries_every = (steps / 2000).max(1);
    cfg.output.checkpoint_every = 0;
    cfg.output.checkpoint_seconds = 120;
    cfg.output.progress = false;
    cfg.validate()?;
    Ok(cfg)
}

/// Accumulates the conformational state of the frames of a run after `skip` of them.
pub fn conformation_of(
    dir: &Path,
    cfg: &RunConfig,
    skip_fraction: f64,
) -> Result<(ConfostackSummary, Vec<[f64; 3]>)> {
    let model = &cfg.model;
    let ff = ForceField::new(model)?;
    let sc = curved_minimum(model.a, model.b, model.c).context("the hinge has no curved state")?;
    let path = dir.join(names::TRAJECTORY);
    let total = cfg.dynamics.steps / cfg.output.trajectory_every.max(1) + 1;
    let skip = (skip_fraction * total as f64) as usize;
    // Blocks of 10 frames for the errors: frames 1/200 of the run apart are correlated.
    let mut acc = ConfostackAccumulator::new(ff.lattice(), 10)?;
    let mut last = Vec::new();
    for (i, frame) in FrameReader::open(&path, Some(ExpectedCount::for_model(model)))?.enumerate() {
        let frame = frame?;
        if i >= skip {
            acc.push(&classify_rings(
                &ff.hinge_sines(&frame.positions),
                ff.lattice(),
                sc,
            )?)?;
        }
        last = frame.positions;
    }
    Ok((acc.summary()?, last))
}

fn correlation_series(name: &str, s: &ConfostackSummary) -> Series {
    let xs: Vec<f64> = s.correlation.iter().map(|c| c.dn as f64).collect();
    let ys: Vec<f64> = s.correlation.iter().map(|c| c.c.value).collect();
    let es: Vec<f64> = s.correlation.iter().map(|c| c.c.se_or_nan()).collect();
    Series::line(name, xs, ys).with_errors(es)
}

fn side_view() -> View {
    View {
        azimuth_deg: -60.0,
        elevation_deg: 10.0,
        zoom: 1.0,
    }
}

/// Fig. 3a: repulsive partial confoplexes order as a zigzag along the tube.
pub fn fig3a(ctx: &Ctx) -> Result<Value> {
    let steps = ctx.fidelity.pick(20_000, 400_000, 4_000_000);
    let cfg = sized("zigzag-repulsive", steps, &[])?;
    let dir = ctx.runs.join("zigzag-repulsive");
    ensure_run(&dir, &ctx.config(&cfg), 1, ctx.threads, ctx.progress)?;
    let (s, last) = conformation_of(&dir, &cfg, 0.25)?;
    let ff = ForceField::new(&cfg.model)?;
    snapshot(
        &ctx.dir.join("fig3a_snapshot.png"),
        &ff,
        &last,
        0,
        &format!(
            "μb1 = 300, μc = 0, T = 3: zigzag order {}",
            fmt_pm(s.zigzag)
        ),
        side_view(),
    )?;
    let mut fig = Figure::new(
        "Orientation correlation of partial confoplexes (μb1 = 300, μc = 0)",
        "ring separation dn",
        "C(dn) = <cos(psi_n+dn - psi_n)>",
    )
    .with(correlation_series("C(dn)", &s));
    fig.y_range = Some((-1.05, 1.05));
    ctx.save(&fig, "fig3a_correlation")?;
    write_correlation_csv(&ctx.dir.join("fig3a_correlation.csv"), &s)?;
    Ok(json!({
        "zigzag_order": s.zigzag.map(|m| m.value),
        "zigzag_order_se": s.zigzag.and_then(|m| m.se),
        "ring_fractions": {"none": s.kind_fractions[0], "partial": s.kind_fractions[1], "full": s.kind_fractions[2]},
        "curved_per_ring": s.curved_per_ring,
        "frames": s.frames,
        "steps": steps,
        "paper": "neighbouring partial confoplexes align opposite to each other: an antiferromagnetic zigzag (order parameter −1 for a perfect zigzag)",
    }))
}

fn write_correlation_csv(path: &Path, s: &ConfostackSummary) -> Result<()> {
    let rows: Vec<Vec<String>> = s
        .correlation
        .iter()
        .map(|c| vec![c.dn.to_string(), num(c.c.value), num(c.c.se_or_nan())])
        .collect();
    write_csv(path, &["dn", "C", "C_se"], &rows)
}

fn fmt_pm(m: Option<Measured>) -> String {
    match m {
        Some(Measured { value, se: Some(e) }) => format!("{value:.3} ± {e:.3}"),
        Some(Measured { value, se: None }) => format!("{value:.3}"),
        None => "undefined".into(),
    }
}

/// Fig. 3b–d: cooperative tubes, μc = 50, N = 40, T = 3, μb1 = 300, 200, 0.
/// The superhelix's sense from the mean twist per ring: "right" or "left" where it is
/// beyond 2 SE of 0, `None` where it is not (or has no SE).
pub(crate) fn twist_sense(slope: Option<Measured>) -> Option<&'static str> {
    match slope {
        Some(Measured {
            value: m,
            se: Some(e),
        }) if m.abs() > 2.0 * e => Some(if m > 0.0 { "right" } else { "left" }),
        _ => None,
    }
}

pub fn fig3bcd(ctx: &Ctx) -> Result<Value> {
    let steps = ctx.fidelity.pick(20_000, 400_000, 4_000_000);
    let cases = [
        ("coop-helix-300", 300.0, "b"),
        ("coop-helix-200", 200.0, "c"),
        ("coop-arc-0", 0.0, "d"),
    ];
    let configs: Vec<RunConfig> = cases
        .iter()
        // From random hinge folds: with μc = 50 a lone curved hinge costs ~4μc s*² ≈ 70 kT
        // against its straight neighbours, so confoplexes do not nucleate from the cylinder.
        .map(|(name, _, _)| sized(name, steps, &["dynamics.initial=random".to_string()]))
        .collect::<Result<_>>()?;
    // The three runs side by side, one thread each.
    cases
        .par_iter()
        .zip(configs.par_iter())
        .map(|((name, _, _), cfg)| {
            ensure_run(
                &ctx.runs.join(name),
                &ctx.config(cfg),
                1,
                Some(1),
                ctx.progress,
            )
        })
        .collect::<Result<Vec<()>>>()?;
    let mut fig = Figure::new(
        "Confostack orientation correlation, μc = 50, N = 40, T = 3",
        "ring separation dn",
        "C(dn)",
    );
    fig.y_range = Some((-1.05, 1.05));
    let mut out = Vec::new();
    for ((name, mu_b1, panel), cfg) in cases.iter().zip(&configs) {
        let dir = ctx.runs.join(name);
        let (s, last) = conformation_of(&dir, cfg, 0.25)?;
        let ff = ForceField::new(&cfg.model)?;
        let hand = match (twist_sense(s.mean_slope), s.mean_slope) {
            (Some(sense), _) => sense,
            (None, Some(_)) => "both (no net handedness)",
            (None, None) => "undefined",
        };
        // 2π/⟨|slope|⟩, its SE by the relative SE of ⟨|slope|⟩.
        let pitch = s.mean_abs_slope.filter(|a| a.value > 0.0).map(|a| {
            let p = std::f64::consts::TAU / a.value;
            Measured {
                value: p,
                se: a.se.map(|e| p * e / a.value),
            }
        });
        snapshot(
            &ctx.dir.join(format!("fig3{panel}_snapshot.png")),
            &ff,
            &last,
            0,
            &format!(
                "μb1 = {mu_b1}: l_c = {} rings, |twist| = {} rad/ring",
                fmt_pm(s.coherence_length),
                fmt_pm(s.mean_abs_slope)
            ),
            side_view(),
        )?;
        write_correlation_csv(&ctx.dir.join(format!("fig3{panel}_correlation.csv")), &s)?;
        fig = fig.with(correlation_series(&format!("μb1 = {mu_b1}"), &s));
        out.push(json!({
            "panel": panel,
            "mu_b1": mu_b1,
            "nu": if *mu_b1 > 0.0 { json!(50.0 / mu_b1) } else { json!("infinite") },
            "coherence_length_rings": s.coherence_length.map(|m| m.value),
            "coherence_length_se": s.coherence_length.and_then(|m| m.se),
            "mean_twist_rad_per_ring": s.mean_slope.map(|m| m.value),
            "mean_twist_se": s.mean_slope.and_then(|m| m.se),
            "mean_abs_twist_rad_per_ring": s.mean_abs_slope.map(|m| m.value),
            "mean_abs_twist_se": s.mean_abs_slope.and_then(|m| m.se),
            "pitch_rings": pitch.map(|m| m.value),
            "pitch_rings_se": pitch.and_then(|m| m.se),
            "handedness": hand,
            "zigzag_order": s.zigzag.map(|m| m.value),
            "ring_fractions": {"none": s.kind_fractions[0], "partial": s.kind_fractions[1], "full": s.kind_fractions[2]},
            "frames": s.frames,
        }));
    }
    ctx.save(&fig, "fig3bcd_correlation")?;
    Ok(json!({
        "panels": out,
        "steps": steps,
        "paper": "μb1 = 300: short helices of random handedness; 200: a coherent superhelix; 0: a C-shaped arc (untwisted confostack)",
    }))
}
