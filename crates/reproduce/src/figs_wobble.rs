//! The clamped wobbling tube (Figs. 6, 7, 9): runs at N = 20 and T = 3, 10, shared by the
//! three figures, analysed with [`polytube_runs::analysis`].

use super::figs_conformation::sized;
use super::figs_nscan::{barrier_point, deflection_ratio, BarrierPoint};
use super::figs_static::snapshot;
use super::{num, write_csv, Ctx};
use anyhow::{Context, Result};
use polytube_analysis::observables::{centerline, end_point};
use polytube_core::{ForceField, Lattice};
use polytube_io::config::RunConfig;
use polytube_io::run_files::names;
use polytube_io::xyz::{ExpectedCount, FrameReader};
use polytube_runs::analysis::{analyze, discover, Analysis, AnalysisOptions, Measured};
use polytube_runs::launch::ensure_run;
use polytube_viz::analysis_plots::write_outputs;
use polytube_viz::plot::{Figure, LegendPosition, Marker, Series, PALETTE};
use polytube_viz::render::View;
use polytube_viz::umbrella_plots::plot_profile;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// One wobbling-tube run set: its folder, configuration and replicas.
pub struct WobbleRun {
    /// The run folder (a run directory, or replicas under it).
    pub dir: PathBuf,
    /// Its configuration.
    pub config: RunConfig,
    /// Replicas.
    pub replicas: usize,
}

/// The wobbling-tube run at temperature `t` and `n` sections for this fidelity, started from
/// an arc (the ground state's shape) so that no time is spent nucleating the confostack.
pub fn wobble_run(ctx: &Ctx, t: f64, n: usize) -> Result<WobbleRun> {
    let f = ctx.fidelity;
    let hot = t > 5.0;
    let steps = if hot {
        f.pick(20_000, 3_000_000, 20_000_000)
    } else {
        f.pick(30_000, 15_000_000, 100_000_000)
    };
    let replicas = if hot { 1 } else { f.pick(1, 2, 4) };
    let mut cfg = sized(
        "wobble",
        steps,
        &[
            format!("dynamics.T={t:?}"),
            format!("model.N={n}"),
            "dynamics.initial=arc".into(),
        ],
    )?;
    cfg.output.timeseries_every = f.pick(20, 100, 100);
    cfg.output.trajectory_every = (steps / 2000).max(500);
    let dir = ctx.runs.join(format!("wobble-N{n}-T{t}"));
    Ok(WobbleRun {
        dir,
        config: cfg,
        replicas,
    })
}

/// Runs (or resumes) a wobbling-tube run set and analyses it.
pub fn wobble_analysis(ctx: &Ctx, run: &WobbleRun) -> Result<Analysis> {
    ensure_run(
        &run.dir,
        &ctx.config(&run.config),
        run.replicas,
        ctx.threads,
        ctx.progress,
    )?;
    let set = discover(std::slice::from_ref(&run.dir))?;
    analyze(&set, &AnalysisOptions::default())
}

fn m(x: &Option<Measured>) -> Value {
    match x {
        Some(v) => json!({"value": v.value, "se": v.se}),
        None => Value::Null,
    }
}

fn run_dirs(run: &WobbleRun) -> Vec<PathBuf> {
    if run.replicas == 1 {
        vec![run.dir.clone()]
    } else {
        (0..run.replicas)
            .map(|r| run.dir.join(format!("replica-{r:03}")))
            .collect()
    }
}

/// Frames of a run's trajectory at the given steps (the nearest recorded ones).
fn frames_at(dir: &Path, cfg: &RunConfig, steps: &[u64]) -> Result<Vec<(u64, Vec<[f64; 3]>)>> {
    let every = cfg.output.trajectory_every.max(1);
    let wanted: Vec<u64> = steps.iter().map(|s| s / every * every).collect();
    let mut out = Vec::new();
    let path = dir.join(names::TRAJECTORY);
    for frame in FrameReader::open(&path, Some(ExpectedCount::for_model(&cfg.model)))? {
        let frame = frame?;
        let step = frame.step.unwrap_or(0);
        if wanted.contains(&step) {
            out.push((step, frame.positions));
        }
        if out.len() == wanted.len() {
            break;
        }
    }
    Ok(out)
}

impl WobbleRun {
    /// Renders positions `x` of this run's lattice, recorded at `step`, to `path` (see
    /// [`snapshot_at`]).
    fn snapshot(
        &self,
        ff: &ForceField,
        path: &Path,
        frame: (u64, &[[f64; 3]]),
        what: &str,
        view: (f64, f64),
    ) -> Result<()> {
        snapshot_at(&self.config, ff, path, frame, what, view)
    }
}

/// Renders positions `x` of a run of configuration `cfg`, recorded at `step`, to `path`,
/// titled `what, t = … tau` and seen from (azimuth, elevation) in degrees.
fn snapshot_at(
    cfg: &RunConfig,
    ff: &ForceField,
    path: &Path,
    (step, x): (u64, &[[f64; 3]]),
    what: &str,
    (azimuth_deg, elevation_deg): (f64, f64),
) -> Result<()> {
    let t = step as f64 * cfg.dynamics.dt;
    snapshot(
        path,
        ff,
        x,
        cfg.dynamics.clamp_rings,
        &format!("{what}, t = {t:.0} τ"),
        View {
            azimuth_deg,
            elevation_deg,
            zoom: 1.0,
        },
    )
}

/// Fig. 6: the rotating arc, the end point in the ρφ plane at T = 3 and 10, φ(t).
pub fn fig6(ctx: &Ctx) -> Result<Value> {
    let cold = wobble_run(ctx, 3.0, 20)?;
    let hot = wobble_run(ctx, 10.0, 20)?;
    let mut a3 = wobble_analysis(ctx, &cold)?;
    let mut a10 = wobble_analysis(ctx, &hot)?;
    write_outputs(&mut a3, &ctx.dir.join("analysis-T3"))?;
    write_outputs(&mut a10, &ctx.dir.join("analysis-T10"))?;
    // The end point at both temperatures in one figure (the paper's Fig. 6b).
    let mut fig = Figure::new("End point of the centerline, N = 20", "X (d)", "Y (d)");
    fig.equal_aspect = true;
    // T = 10's wider cloud first, so that T = 3's points are drawn on top of it.
    for (name, a, color, marker) in [
        ("T = 10", &a10, PALETTE[1], Marker::Triangle),
        ("T = 3", &a3, PALETTE[0], Marker::Circle),
    ] {
        if let Some(pts) = a.plots.endpoint.first() {
            let (xs, ys): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
            fig = fig.with(
                Series::points(name, xs, ys)
                    .with_color(color)
                    .with_marker(marker),
            );
        }
    }
    ctx.save(&fig, "fig6b_endpoint")?;
    // φ(t) at T = 3 with the transition states circled (Fig. 6c).
    if let Some(pts) = a3.plots.phi_t.first() {
        let (ts, ps): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
        let rows: Vec<Vec<String>> = pts.iter().map(|(t, p)| vec![num(*t), num(*p)]).collect();
        write_csv(&ctx.dir.join("fig6c_phi_t.csv"), &["t", "phi"], &rows)?;
        let tr: Vec<_> = a3
            .plots
            .transitions
            .iter()
            .filter(|p| p.replica == 0)
            .collect();
        let mut fig = Figure::new(
            "Azimuth of the end, T = 3, N = 20 (first replica)",
            "t (τ)",
            "φ (rad)",
        )
        .with(Series::line("φ(t)", ts, ps));
        if !tr.is_empty() {
            fig = fig.with(
                Series::circles(
                    "transition states",
                    tr.iter().map(|p| p.t).collect(),
                    tr.iter().map(|p| p.phi).collect(),
                )
                .with_color([220, 30, 30]),
            );
        }
        fig.legend = LegendPosition::UpperLeft;
        ctx.save(&fig, "fig6c_phi_t")?;
    }
    // Snapshots of the rotating arc (Fig. 6a): three frames of the first replica.
    let first = &run_dirs(&cold)[0];
    let steps = cold.config.dynamics.steps;
    let ff = ForceField::new(&cold.config.model)?;
    let picks = [steps / 3, 2 * steps / 3, steps];
    for (k, (step, x)) in frames_at(first, &cold.config, &picks)?
        .into_iter()
        .enumerate()
    {
        cold.snapshot(
            &ff,
            &ctx.dir.join(format!("fig6a_snapshot_{k}.png")),
            (step, &x),
            "T = 3, N = 20",
            (-60.0, 20.0),
        )?;
    }
    let part = |a: &Analysis| {
        let r = &a.report;
        json!({
            "d_phi": r.diffusion.as_ref().map(|d| m(&d.d_phi)),
            "mean_rho": r.end_point.as_ref().map(|e| m(&e.rho)),
            "transition_frames": r.transitions.as_ref().map(|t| t.frames),
            "samples": r.samples,
            "phi_change_per_replica": r.inputs.replicas.iter().map(|x| x.phi_change).collect::<Vec<_>>(),
        })
    };
    Ok(json!({
        "T3": part(&a3),
        "T10": part(&a10),
        "steps": {"T3": cold.config.dynamics.steps, "T10": hot.config.dynamics.steps},
        "replicas": {"T3": cold.replicas, "T10": hot.replicas},
        "paper": "the arc rotates about the clamp axis; at T = 3 the end point visits 13 blobs at the protofilament directions, at T = 10 a smeared annulus",
    }))
}

/// Fig. 7: V(φ) at T = 3, N = 20, and ΔE, at `wobble` and beside it at `wobble-barrier`
/// (the preset that carries the paper's barrier, from the runs of `nscan`).
pub fn fig7(ctx: &Ctx) -> Result<Value> {
    let mut v = fig7_wobble(ctx)?;
    v["wobble_barrier"] = fig7_barrier(ctx, &barrier_point(ctx)?)?;
    Ok(v)
}

/// Fig. 7 at `wobble-barrier`: V(φ) by umbrella windows joined by WHAM, beside the
/// histogram of the unbiased replicas, where each has been run.
pub(crate) fn fig7_barrier(ctx: &Ctx, bp: &BarrierPoint) -> Result<Value> {
    let (v, report) = &bp.umbrella;
    let n = bp.n;
    let Some(r) = report else {
        return Ok(json!({"N": n, "umbrella": v}));
    };
    plot_profile(
        r,
        &ctx.dir,
        "fig7_barrier_wobble_barrier",
        &ctx.title(&format!(
            "V(φ) at wobble-barrier, T = 3, N = {n}: umbrella windows and unbiased replicas"
        )),
    )?;
    let plain = r.plain.as_ref();
    let pe = plain.and_then(|p| p.estimate.as_ref());
    Ok(json!({
        "N": n,
        "T": 3.0,
        "delta_e_umbrella": m(&Some(r.delta_e)),
        "umbrella_steps": r.steps_total,
        "phase_min_umbrella": m(&Some(r.wham.phase_min)),
        "phase_max_umbrella": m(&Some(r.wham.phase_max)),
        "delta_e_histogram": pe.map(|e| m(&Some(e.delta_e))),
        "histogram_steps": plain.map(|p| p.steps),
        "histogram_unavailable": plain.and_then(|p| p.unavailable.clone()),
        "paper": {"delta_e": 12.5},
    }))
}

/// Fig. 7 at `wobble`: the histogram of the shared N = 20 run.
fn fig7_wobble(ctx: &Ctx) -> Result<Value> {
    let cold = wobble_run(ctx, 3.0, 20)?;
    let a = wobble_analysis(ctx, &cold)?;
    let period = std::f64::consts::TAU / cold.config.model.p as f64;
    let Some(b) = a.report.barrier.as_ref() else {
        // No estimate (too few samples for every bin): show the raw distribution.
        let h = &a.plots.histogram;
        let bins = h.len().max(1);
        let total: u64 = h.iter().sum();
        let (xs, ys): (Vec<f64>, Vec<f64>) = h
            .iter()
            .enumerate()
            .filter(|(_, c)| **c > 0)
            .map(|(i, c)| {
                (
                    (i as f64 + 0.5) * period / bins as f64,
                    -((*c as f64) / total as f64).ln(),
                )
            })
            .unzip();
        let rows: Vec<Vec<String>> = h
            .iter()
            .enumerate()
            .map(|(i, c)| vec![num((i as f64 + 0.5) * period / bins as f64), c.to_string()])
            .collect();
        write_csv(
            &ctx.dir.join("fig7_barrier.csv"),
            &["phi_mod_period", "count"],
            &rows,
        )?;
        let mut fig = Figure::new(
            "Angular distribution, T = 3, N = 20 (too few samples for V)",
            "φ mod 2π/13 (rad)",
            "-ln p",
        )
        .with(Series::histogram("-ln p", xs, ys));
        fig.legend = LegendPosition::None;
        ctx.save(&fig, "fig7_barrier")?;
        return Ok(json!({
            "delta_e": null,
            "reason": a.report.unavailable.get("barrier"),
            "samples": total,
            "paper": {"delta_e": 12.5},
        }));
    };
    let rows: Vec<Vec<String>> = b
        .bin_centres
        .iter()
        .zip(&b.v_kt)
        .zip(&b.counts)
        .map(|((c, v), n)| vec![num(*c), num(*v), n.to_string()])
        .collect();
    write_csv(
        &ctx.dir.join("fig7_barrier.csv"),
        &["phi_mod_period", "V_over_kT", "count"],
        &rows,
    )?;
    let finite: Vec<(f64, f64)> = b
        .bin_centres
        .iter()
        .zip(&b.v_kt)
        .filter(|(_, v)| v.is_finite())
        .map(|(c, v)| (*c, *v))
        .collect();
    let (xs, ys): (Vec<f64>, Vec<f64>) = finite.into_iter().unzip();
    let mut fig = Figure::new(
        "Structural barrier V(φ) from the angular distribution, T = 3, N = 20",
        "φ mod 2π/13 (rad)",
        "V / kT",
    )
    .with(Series::histogram("-ln p", xs, ys));
    fig.legend = LegendPosition::None;
    ctx.save(&fig, "fig7_barrier")?;
    Ok(json!({
        "delta_e": m(&b.delta_e),
        "delta_e_kt": m(&b.delta_e_kt),
        "phase_min_periods": m(&b.phase_min_periods),
        "phase_max_periods": m(&b.phase_max_periods),
        "samples": b.samples,
        "se_method": b.se_method,
        "paper": {"delta_e": 12.5},
    }))
}

/// Rotates positions about Z by −Φ, Φ the azimuth of the end, so that the end lies in the
/// xz plane (the co-moving frame).
fn comoving_positions(x: &[[f64; 3]], lattice: &Lattice) -> Result<Vec<[f64; 3]>> {
    let end = end_point(&centerline(x, lattice)?)?;
    let (s, co) = (-end.phi).sin_cos();
    Ok(x.iter()
        .map(|v| [co * v[0] - s * v[1], s * v[0] + co * v[1], v[2]])
        .collect())
}

/// Fig. 9: a transition state in the co-moving frame; √⟨y²(s)⟩ all, transition, model;
/// the kink density and the ΔE it implies — at `wobble`, and beside it at
/// `wobble-barrier` (the unbiased replicas of `nscan` at its longest tube).
pub fn fig9(ctx: &Ctx) -> Result<Value> {
    let cold = wobble_run(ctx, 3.0, 20)?;
    let a = wobble_analysis(ctx, &cold)?;
    let mut v = transition_panel(
        ctx,
        &a,
        &cold.config,
        &run_dirs(&cold)[0],
        ("T = 3, N = 20", ""),
    )?;
    v["wobble_barrier"] = fig9_barrier(ctx, &barrier_point(ctx)?)?;
    Ok(v)
}

/// Fig. 9 at `wobble-barrier` (the unbiased replicas of `nscan` at its longest tube),
/// where they have been run.
pub(crate) fn fig9_barrier(ctx: &Ctx, bp: &BarrierPoint) -> Result<Value> {
    Ok(match (&bp.analysis, &bp.set) {
        (Some(a), Some(set)) => {
            let what = format!("wobble-barrier, T = 3, N = {}", bp.n);
            let mut w = transition_panel(
                ctx,
                a,
                &set.config,
                &set.runs[0].dir,
                (&what, "_wobble_barrier"),
            )?;
            w["N"] = json!(bp.n);
            w["steps_reached"] = json!(a
                .report
                .inputs
                .replicas
                .iter()
                .filter_map(|x| x.last_step)
                .min());
            w["replicas"] = json!(set.runs.len());
            w
        }
        _ => json!({
            "N": bp.n,
            "unavailable": "the unbiased replicas at wobble-barrier have not been run (polytube reproduce nscan)",
        }),
    })
}

/// One column of Fig. 9 for the analysis `a` of a run set of configuration `cfg` whose
/// first replica is `first`: the deflection profiles (`fig9b_deflection{suffix}`), a
/// transition state's snapshot (`fig9a_transition_state{suffix}.png`) and the numbers,
/// titled `what`.
fn transition_panel(
    ctx: &Ctx,
    a: &Analysis,
    cfg: &RunConfig,
    first: &Path,
    (what, suffix): (&str, &str),
) -> Result<Value> {
    let r = &a.report;
    let d = r
        .deflection
        .as_ref()
        .context("no deflection profile: the run has no frames")?;
    let mut rows = Vec::new();
    for (k, s) in d.s.iter().enumerate() {
        rows.push(vec![
            num(*s),
            num(d.all.rms[k]),
            d.transition
                .as_ref()
                .map(|t| num(t.rms[k]))
                .unwrap_or_default(),
            d.model.as_ref().map(|m| num(m.rms[k])).unwrap_or_default(),
        ]);
    }
    write_csv(
        &ctx.dir.join(format!("fig9b_deflection{suffix}.csv")),
        &["s", "rms_y_all", "rms_y_transition", "rms_y_model"],
        &rows,
    )?;
    let mut fig = Figure::new(
        &format!("Deflection out of the co-moving plane, {what}"),
        "s (d)",
        "sqrt<y^2> (d)",
    )
    .with(Series::line("all frames", d.s.clone(), d.all.rms.clone()).with_color([40, 90, 200]));
    if let Some(t) = &d.transition {
        fig = fig.with(
            Series::line("transition states", d.s.clone(), t.rms.clone()).with_color([210, 40, 40]),
        );
    }
    if let Some(mo) = &d.model {
        fig = fig.with(
            Series::dashed("single-kink model", d.s.clone(), mo.rms.clone())
                .with_color([20, 20, 20]),
        );
    }
    fig.legend = LegendPosition::UpperLeft;
    ctx.save(&fig, &format!("fig9b_deflection{suffix}"))?;
    // A transition-state snapshot in the co-moving frame (Fig. 9a).
    let every = cfg.output.trajectory_every.max(1);
    let pick = a
        .plots
        .transitions
        .iter()
        .filter(|t| t.replica == 0)
        .map(|t| ((t.t / cfg.dynamics.dt).round() as u64 / every) * every)
        .next();
    let mut snapshot_step = None;
    if let Some(step) = pick {
        if let Some((s, x)) = frames_at(first, cfg, &[step])?.into_iter().next() {
            let ff = ForceField::new(&cfg.model)?;
            let y = comoving_positions(&x, ff.lattice())?;
            snapshot_at(
                cfg,
                &ff,
                &ctx.dir.join(format!("fig9a_transition_state{suffix}.png")),
                (s, &y),
                "transition state, co-moving frame (xz plane)",
                (-90.0, 0.0),
            )?;
            snapshot_step = Some(s);
        }
    }
    let k = r.kink_density.as_ref();
    Ok(json!({
        "max_rms_y_all": m(&d.all.max),
        "max_rms_y_transition": d.transition.as_ref().map(|t| m(&t.max)),
        "max_rms_y_model": d.model.as_ref().map(|t| m(&t.max)),
        "transition_over_all": m(&deflection_ratio(r)),
        "kappa": r.curvature.as_ref().map(|c| m(&c.kappa)),
        "kink_density_p": k.map(|k| m(&k.p)),
        "p1": k.map(|k| m(&k.p1)),
        "delta_e_from_kink_density": k.map(|k| m(&k.delta_e)),
        "transition_snapshot_step": snapshot_step,
        "kinks_counted": r.kinks.as_ref().map(|k| json!({
            "mean_kinks": m(&k.all.mean_kinks),
            "p": m(&k.all.p),
            "p1": m(&k.all.p1),
            "delta_e_from_p1": m(&k.delta_e),
            "transition_mean_kinks": k.transition.as_ref().map(|t| m(&t.mean_kinks)),
            "transition_over_all": m(&k.transition_to_all),
        })),
        "unavailable": r.unavailable.iter().filter(|(key, _)| key.starts_with("kink") || key.starts_with("deflection")).collect::<std::collections::BTreeMap<_, _>>(),
        "paper": {"p": 0.368, "p1": 0.018, "delta_e": 12.5, "transition_over_all": "about 3"},
    }))
}
