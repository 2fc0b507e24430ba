//! Rotary diffusion of the clamped tube against its length (Figs. 8 and 10): a sweep of
//! N × T run with [`polytube_runs::sweep`] (so that it scales out to a cluster with
//! `polytube sweep PLAN --task I`), each point analysed with [`polytube_runs::analysis`].

use super::figs_nscan::barrier_scaled_mobility;
use super::measured::{scaled_mobility, val};
use super::{num, write_csv, Ctx};
use anyhow::{Context, Result};
use polytube_analysis::observables::stats::fit_line;
use polytube_analysis::theory::rotor::{rotor_diffusion, RotorParams};
use polytube_runs::analysis::{analyze, discover, AnalysisOptions, Measured, Report};
use polytube_runs::sweep::{Plan, Sweep};
use polytube_viz::plot::{Figure, LegendPosition, Series, PALETTE};
use rayon::prelude::*;
use serde_json::{json, Value};

/// The grid of a fidelity: sections, temperatures, steps per run, replicas.
fn grid(ctx: &Ctx) -> (Vec<usize>, Vec<f64>, u64, usize) {
    ctx.fidelity.pick(
        (vec![5, 7], vec![3.0, 10.0], 20_000, 1),
        (
            vec![8, 10, 12, 14, 17, 20],
            vec![3.0, 6.0, 10.0],
            4_000_000,
            1,
        ),
        (
            vec![7, 10, 13, 16, 19, 22, 25],
            vec![3.0, 4.5, 6.0, 8.0, 10.0],
            100_000_000,
            4,
        ),
    )
}

/// One analysed point of the sweep.
struct Point {
    n: usize,
    t: f64,
    report: Report,
}

/// Runs (or resumes) the diffusion sweep and analyses every point.
fn sweep_points(ctx: &Ctx) -> Result<Vec<Point>> {
    let (ns, ts, steps, replicas) = grid(ctx);
    let list = |v: Vec<String>| v.join(", ");
    let plan_text = format!(
        "version = 1\nname = \"diffusion-{fid}\"\nbase = \"wobble\"\nreplicas = {replicas}\nseed = 8\n\n\
         [set]\n\"dynamics.steps\" = {steps}\n\"dynamics.initial\" = \"arc\"\n\
         \"output.timeseries_every\" = {ts}\n\"output.trajectory_every\" = {traj}\n\
         \"output.checkpoint_seconds\" = 120\n\"output.progress\" = false\n\n\
         [grid]\n\"model.N\" = [{n}]\n\"dynamics.T\" = [{t}]\n",
        fid = ctx.fidelity.name(),
        traj = (steps / 1000).max(500),
        ts = ctx.fidelity.pick(20, 100, 100),
        n = list(ns.iter().map(|n| n.to_string()).collect()),
        t = list(ts.iter().map(|t| format!("{t:?}")).collect()),
    );
    let folder = ctx.runs.join("diffusion-sweep");
    std::fs::create_dir_all(&ctx.runs)
        .with_context(|| format!("cannot create `{}`", ctx.runs.display()))?;
    let plan_path = ctx
        .runs
        .join(format!("diffusion-{}.toml", ctx.fidelity.name()));
    polytube_io::fsio::write_atomic(&plan_path, ctx.plan_text(&plan_text).as_bytes())?;
    let plan = Plan::from_file(&plan_path)?;
    let sweep = Sweep::new(plan, Some(&folder))?;
    ctx.run_sweep(&sweep, &plan_path)?;
    let specs = sweep.plan.points();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(ctx.threads.unwrap_or(0))
        .build()?;
    pool.install(|| {
        specs
            .par_iter()
            .enumerate()
            .map(|(i, spec)| {
                let dir = sweep.point_dir(i);
                let set = discover(std::slice::from_ref(&dir))?;
                let report = analyze(&set, &AnalysisOptions::default())
                    .with_context(|| format!("analysing point {}", spec.params_text()))?
                    .report;
                Ok(Point {
                    n: set.config.model.n,
                    t: set.config.dynamics.t,
                    report,
                })
            })
            .collect::<Result<Vec<Point>>>()
    })
}

/// Weighted least-squares fit of ln y = a + b ln N; returns (b with its SE, a) or None.
fn power_law(ns: &[f64], ys: &[f64], es: &[f64]) -> Option<(Measured, f64)> {
    let pts: Vec<(f64, f64, f64)> = ns
        .iter()
        .zip(ys.iter().zip(es))
        .filter(|(n, (y, e))| **n > 0.0 && **y > 0.0 && e.is_finite() && **e > 0.0)
        .map(|(n, (y, e))| (n.ln(), y.ln(), (e / y).powi(-2)))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let sw: f64 = pts.iter().map(|p| p.2).sum();
    let sx: f64 = pts.iter().map(|p| p.2 * p.0).sum::<f64>() / sw;
    let sy: f64 = pts.iter().map(|p| p.2 * p.1).sum::<f64>() / sw;
    let sxx: f64 = pts.iter().map(|p| p.2 * (p.0 - sx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let b = pts
        .iter()
        .map(|p| p.2 * (p.0 - sx) * (p.1 - sy))
        .sum::<f64>()
        / sxx;
    let a = sy - b * sx;
    // Scale the SE by the reduced χ² when there are degrees of freedom left.
    let chi2: f64 = pts.iter().map(|p| p.2 * (p.1 - a - b * p.0).powi(2)).sum();
    let dof = pts.len() as f64 - 2.0;
    let scale = if dof > 0.0 {
        (chi2 / dof).max(1.0)
    } else {
        1.0
    };
    Some((Measured::new(b, (scale / sxx).sqrt()), a))
}

fn temperatures(points: &[Point]) -> Vec<f64> {
    let mut ts: Vec<f64> = points.iter().map(|p| p.t).collect();
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    ts
}

/// Fig. 8: the mobility D_φ/kT against N for every T, with the fitted exponent.
pub fn fig8(ctx: &Ctx) -> Result<Value> {
    let points = sweep_points(ctx)?;
    let mut rows = Vec::new();
    let mut fig = Figure::new(
        "Mobility of the wobbling mode",
        "N (sections)",
        "D_φ/kT (rad² τ⁻¹ (kB·T0)⁻¹)",
    );
    fig.x_log = true;
    fig.y_log = true;
    fig.legend = LegendPosition::UpperRight;
    let mut fits = Vec::new();
    for (ti, t) in temperatures(&points).into_iter().enumerate() {
        // The points of one temperature and their fit share a colour.
        let color = PALETTE[ti % PALETTE.len()];
        let mut sel: Vec<&Point> = points.iter().filter(|p| p.t == t).collect();
        sel.sort_by_key(|p| p.n);
        let ns: Vec<f64> = sel.iter().map(|p| p.n as f64).collect();
        let (ds, es): (Vec<f64>, Vec<f64>) = sel
            .iter()
            .map(|p| val(&p.report.diffusion.as_ref().and_then(|d| d.mobility)))
            .unzip();
        for (p, (d, e)) in sel.iter().zip(ds.iter().zip(&es)) {
            let (de, dee) = val(&p.report.barrier.as_ref().and_then(|b| b.delta_e));
            let (k, ke) = val(&p.report.curvature.as_ref().and_then(|c| c.kappa));
            rows.push(vec![
                p.n.to_string(),
                num(t),
                num(*d),
                num(*e),
                num(de),
                num(dee),
                num(k),
                num(ke),
            ]);
        }
        fig = fig.with(
            Series::points(&format!("T = {t}"), ns.clone(), ds.clone())
                .with_errors(es.clone())
                .with_color(color),
        );
        let fit = power_law(&ns, &ds, &es);
        if let Some((exponent, a)) = fit {
            let (b, se) = (exponent.value, exponent.se_or_nan());
            let (lo, hi) = (ns[0], ns[ns.len() - 1]);
            let xs: Vec<f64> = (0..=20)
                .map(|i| lo * (hi / lo).powf(i as f64 / 20.0))
                .collect();
            let ys: Vec<f64> = xs.iter().map(|x| (a + b * x.ln()).exp()).collect();
            fig = fig.with(
                Series::dashed(&format!("T = {t}: fit ∝ N^({b:.2} ± {se:.2})"), xs, ys)
                    .with_color(color),
            );
        }
        let exponent = fit.map(|f| f.0);
        fits.push(json!({"T": t, "exponent": exponent.map(|m| m.value), "exponent_se": exponent.and_then(|m| m.se), "points": ns.len()}));
    }
    write_csv(
        &ctx.dir.join("fig8_mobility.csv"),
        &[
            "N",
            "T",
            "D_phi_over_kT",
            "se",
            "delta_E",
            "delta_E_se",
            "kappa",
            "kappa_se",
        ],
        &rows,
    )?;
    ctx.save(&fig, "fig8_mobility")?;
    Ok(json!({
        "fits": fits,
        "points": rows.len(),
        "paper": {"exponent": -5.0, "collapse_without_barrier": false},
    }))
}

/// Fig. 10: the scaled D̃ = D_φ/kT · I0(ΔE/2kT)² against N, beside the rigid rotor.
pub fn fig10(ctx: &Ctx) -> Result<Value> {
    let points = sweep_points(ctx)?;
    // The collapse needs one ΔE for all temperatures: the mean of the measured barriers,
    // weighted by their errors (the paper uses its ΔE ≈ 12.5 found three ways).
    let (mut sw, mut swx) = (0.0, 0.0);
    for p in &points {
        let (d, e) = val(&p.report.barrier.as_ref().and_then(|b| b.delta_e));
        if d.is_finite() && e.is_finite() && e > 0.0 {
            sw += e.powi(-2);
            swx += d * e.powi(-2);
        }
    }
    let de = if sw > 0.0 { swx / sw } else { f64::NAN };
    let de_se = if sw > 0.0 { sw.powf(-0.5) } else { f64::NAN };
    let mut fig = Figure::new(
        &format!("Scaled mobility D_φ/kT * I0(ΔE/2kT)^2, ΔE = {de:.2}"),
        "N (sections)",
        "scaled D̃ (rad² τ⁻¹ (kB·T0)⁻¹)",
    );
    fig.x_log = true;
    fig.y_log = true;
    let mut rows = Vec::new();
    let mut all = Vec::new();
    for t in temperatures(&points) {
        let mut sel: Vec<&Point> = points.iter().filter(|p| p.t == t).collect();
        sel.sort_by_key(|p| p.n);
        let mut ns = Vec::new();
        let mut ys = Vec::new();
        let mut es = Vec::new();
        for p in &sel {
            let (d, e) = val(&p.report.diffusion.as_ref().and_then(|d| d.d_phi));
            let (y, ye) = (scaled_mobility(d, de, t), scaled_mobility(e, de, t));
            rows.push(vec![p.n.to_string(), num(t), num(y), num(ye)]);
            ns.push(p.n as f64);
            ys.push(y);
            es.push(ye);
            all.push((p.n as f64, y, ye));
        }
        fig = fig.with(Series::points(&format!("T = {t}"), ns, ys).with_errors(es));
    }
    // The rigid rotor for the κ measured at the lowest temperature.
    let t0 = temperatures(&points).first().copied().unwrap_or(3.0);
    let mut rotor = Vec::new();
    let mut sel: Vec<&Point> = points.iter().filter(|p| p.t == t0).collect();
    sel.sort_by_key(|p| p.n);
    for p in &sel {
        let (k, _) = val(&p.report.curvature.as_ref().and_then(|c| c.kappa));
        if !(k.is_finite() && k > 0.0) {
            continue;
        }
        let m = &p.report.inputs;
        let r = rotor_diffusion(&RotorParams {
            kappa: k,
            sections: p.n as u32,
            temperature: p.t,
            barrier: 0.0,
            p: m.model.p as u32,
            gamma: m.dynamics.gamma,
            mass: m.dynamics.m,
        })?;
        rotor.push((p.n as f64, r.d_phi0 / p.t, k));
    }
    if !rotor.is_empty() {
        fig = fig.with(Series::dashed(
            "rigid rotor D_φ0/kT (measured kappa)",
            rotor.iter().map(|r| r.0).collect(),
            rotor.iter().map(|r| r.1).collect(),
        ));
    }
    // Beside them, the preset that carries the paper's barrier, each N scaled with its
    // own ΔE(N) from umbrella windows (the runs of `nscan`).
    let wb = barrier_scaled_mobility(ctx)?;
    let wb_fit = if wb.len() >= 2 {
        let xs: Vec<f64> = wb.iter().map(|w| (w.0 as f64).ln()).collect();
        let ys: Vec<f64> = wb.iter().map(|w| w.1.ln()).collect();
        fit_line(&xs, &ys).ok()
    } else {
        None
    };
    if !wb.is_empty() {
        fig = fig.with(
            Series::circles(
                "wobble-barrier, T = 3, ΔE(N) by umbrella windows",
                wb.iter().map(|w| w.0 as f64).collect(),
                wb.iter().map(|w| w.1).collect(),
            )
            .with_errors(wb.iter().map(|w| w.2).collect())
            .with_color([20, 20, 20]),
        );
    }
    ctx.save(&fig, "fig10_scaled")?;
    let wb_rows: Vec<Vec<String>> = wb
        .iter()
        .map(|w| vec![w.0.to_string(), num(w.1), num(w.2), num(w.3)])
        .collect();
    write_csv(
        &ctx.dir.join("fig10_wobble_barrier.csv"),
        &["N", "D_scaled", "se", "delta_e_umbrella"],
        &wb_rows,
    )?;
    write_csv(
        &ctx.dir.join("fig10_scaled.csv"),
        &["N", "T", "D_scaled", "se"],
        &rows,
    )?;
    let rotor_rows: Vec<Vec<String>> = rotor
        .iter()
        .map(|r| vec![num(r.0), num(r.1), num(r.2)])
        .collect();
    write_csv(
        &ctx.dir.join("fig10_rotor.csv"),
        &["N", "D_phi0_over_kT", "kappa"],
        &rotor_rows,
    )?;
    // The collapse: scatter of ln D̃ across temperatures at each N, against the errors.
    let mut spread = Vec::new();
    let mut ns: Vec<f64> = all.iter().map(|a| a.0).collect();
    ns.sort_by(f64::total_cmp);
    ns.dedup();
    for n in ns {
        let v: Vec<f64> = all
            .iter()
            .filter(|a| a.0 == n && a.1 > 0.0)
            .map(|a| a.1.ln())
            .collect();
        if v.len() > 1 {
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let sd =
                (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
            spread.push(json!({"N": n, "sd_ln_D_scaled": sd, "temperatures": v.len()}));
        }
    }
    let ratio: Vec<Value> = sel
        .iter()
        .filter_map(|p| {
            let (d, e) = val(&p.report.diffusion.as_ref().and_then(|d| d.d_phi));
            let (y, ye) = (scaled_mobility(d, de, p.t), scaled_mobility(e, de, p.t));
            let r = rotor.iter().find(|r| r.0 == p.n as f64)?;
            Some(json!({"N": p.n, "scaled_over_rotor": y / r.1, "se": ye / r.1}))
        })
        .collect();
    Ok(json!({
        "wobble_barrier": {
            "T": 3.0,
            "points": wb.iter().map(|w| json!({"N": w.0, "D_scaled": w.1, "se": w.2, "delta_e_umbrella": w.3})).collect::<Vec<_>>(),
            "exponent": wb_fit.map(|f| [f.slope.value, f.slope.se_or_nan()]),
        },
        "delta_e_used": de,
        "delta_e_used_se": de_se,
        "delta_e_source": "error-weighted mean of the barriers measured at every point",
        "collapse_spread": spread,
        "scaled_over_rotor_at_lowest_T": ratio,
        "paper": {"delta_e": 12.5, "master_curve": "slightly below the rigid rotor D_phi0"},
    }))
}

/// Beyond the paper: the confostack-kinks counted on the lattice at every point of the
/// diffusion sweep, against the kink density the paper infers from the deflection
/// (P₁ ≈ 0.018 at N = 20, T = 3) and its "three times more frequent at the transition".
pub fn kinks(ctx: &Ctx) -> Result<Value> {
    /// The paper's numbers (Sec. IV B 2).
    const PAPER_P1: f64 = 0.018;
    const PAPER_RATIO: f64 = 3.0;
    let points = sweep_points(ctx)?;
    let mut p1_fig = Figure::new(
        "Confostack-kinks counted on the lattice: P1 per step between rings",
        "N (sections)",
        "P1",
    );
    p1_fig.legend = LegendPosition::UpperLeft;
    let mut ratio_fig = Figure::new(
        "Kinks at the transition states over kinks in all frames",
        "N (sections)",
        "<K> transition / <K> all",
    );
    let mut rows = Vec::new();
    let mut per_t = Vec::new();
    let (mut n_lo, mut n_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for t in temperatures(&points) {
        let mut sel: Vec<&Point> = points.iter().filter(|p| p.t == t).collect();
        sel.sort_by_key(|p| p.n);
        let (mut ns, mut p1s, mut p1e, mut rs, mut re) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for p in &sel {
            let Some(k) = &p.report.kinks else {
                continue;
            };
            let (p1, p1se) = val(&k.all.p1);
            let (r, rse) = val(&k.transition_to_all);
            let (mk, mkse) = val(&k.all.mean_kinks);
            let (pa, pase) = val(&k.all.p);
            let (de, dese) = val(&k.delta_e);
            rows.push(vec![
                p.n.to_string(),
                num(t),
                k.all.frames.to_string(),
                num(mk),
                num(mkse),
                num(pa),
                num(pase),
                num(p1),
                num(p1se),
                num(de),
                num(dese),
                num(r),
                num(rse),
            ]);
            let n = p.n as f64;
            (n_lo, n_hi) = (n_lo.min(n), n_hi.max(n));
            ns.push(n);
            p1s.push(p1);
            p1e.push(p1se);
            rs.push(r);
            re.push(rse);
        }
        let finite = |v: &[f64]| {
            v.iter()
                .copied()
                .filter(|x| x.is_finite())
                .collect::<Vec<_>>()
        };
        let (fp, fr) = (finite(&p1s), finite(&rs));
        per_t.push(json!({
            "T": t,
            "points": ns.len(),
            "p1_min": fp.iter().copied().fold(f64::INFINITY, f64::min),
            "p1_max": fp.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            "transition_to_all_mean": (!fr.is_empty()).then(|| fr.iter().sum::<f64>() / fr.len() as f64),
        }));
        p1_fig = p1_fig.with(Series::points(&format!("T = {t}"), ns.clone(), p1s).with_errors(p1e));
        ratio_fig = ratio_fig.with(Series::points(&format!("T = {t}"), ns, rs).with_errors(re));
    }
    if n_lo <= n_hi {
        p1_fig = p1_fig.with(
            Series::dashed(
                "paper: P1 = 0.018 (N = 20, T = 3, from the deflection)",
                vec![n_lo, n_hi],
                vec![PAPER_P1; 2],
            )
            .with_color([20, 20, 20]),
        );
        ratio_fig = ratio_fig.with(
            Series::dashed("paper: about 3", vec![n_lo, n_hi], vec![PAPER_RATIO; 2])
                .with_color([20, 20, 20]),
        );
    }
    write_csv(
        &ctx.dir.join("kinks.csv"),
        &[
            "N",
            "T",
            "frames",
            "mean_kinks",
            "se",
            "P_any",
            "se",
            "P1",
            "se",
            "delta_E_from_P1",
            "se",
            "transition_over_all",
            "se",
        ],
        &rows,
    )?;
    ctx.save(&p1_fig, "kinks_p1")?;
    ctx.save(&ratio_fig, "kinks_transition_ratio")?;
    Ok(json!({
        "threshold_spacings": polytube_analysis::observables::KINK_THRESHOLD,
        "per_temperature": per_t,
        "points": rows.len(),
        "paper": {"p1": PAPER_P1, "transition_over_all": PAPER_RATIO},
    }))
}
