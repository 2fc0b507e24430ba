//! Beyond the paper: the clamped tube (N = 20, T = 3) at several cooperativities μc, the
//! default 50 and much stronger ones, against the paper's kink density (P1 ≈ 0.018), its
//! threefold excess of kinks at the transition and its barrier of 12.5 found by V(φ) and
//! by the deflection. A sweep over μc ([`polytube_runs::sweep`]), each point analysed with
//! [`polytube_runs::analysis`].

use super::clamped::{paper_json, paper_line, ClampedPoint, PAPER_BARRIER, PAPER_P1, PAPER_RATIO};
use super::measured::val;
use super::{num, write_csv, Ctx};
use anyhow::{Context, Result};
use polytube_runs::analysis::{analyze, discover, AnalysisOptions, Report};
use polytube_runs::sweep::{Plan, Sweep};
use polytube_viz::plot::{Figure, LegendPosition, Series};
use serde_json::{json, Value};

/// Runs (or resumes) the μc sweep and analyses every point: (μc, report).
fn points(ctx: &Ctx) -> Result<Vec<(f64, Report)>> {
    let (n, steps, replicas, traj) = ctx.fidelity.pick(
        (5, 20_000, 1, 200),
        (20, 10_000_000, 2, 5000),
        (20, 100_000_000, 4, 50_000),
    );
    let plan_text = format!(
        "version = 1\nname = \"mu-c-{fid}\"\nbase = \"wobble\"\nreplicas = {replicas}\nseed = 3\n\n\
         [set]\n\"model.N\" = {n}\n\"dynamics.steps\" = {steps}\n\"dynamics.initial\" = \"arc\"\n\
         \"output.timeseries_every\" = 100\n\"output.trajectory_every\" = {traj}\n\
         \"output.progress\" = false\n\n\
         [grid]\n\"model.mu_c\" = [50.0, 400.0, 800.0]\n",
        fid = ctx.fidelity.name(),
    );
    let folder = ctx.runs.join("mu-c-sweep");
    std::fs::create_dir_all(&ctx.runs)
        .with_context(|| format!("cannot create `{}`", ctx.runs.display()))?;
    let plan_path = ctx.runs.join(format!("mu-c-{}.toml", ctx.fidelity.name()));
    polytube_io::fsio::write_atomic(&plan_path, ctx.plan_text(&plan_text).as_bytes())?;
    let sweep = Sweep::new(Plan::from_file(&plan_path)?, Some(&folder))?;
    ctx.run_sweep(&sweep, &plan_path)?;
    (0..sweep.plan.point_count())
        .map(|i| {
            let set = discover(&[sweep.point_dir(i)])?;
            let mu_c = set.config.model.mu_c;
            let report = analyze(&set, &AnalysisOptions::default())
                .with_context(|| format!("analysing μc = {mu_c}"))?
                .report;
            Ok((mu_c, report))
        })
        .collect()
}

/// The cooperativity study: counted kinks, kinks at the transition, the barrier by V(φ)
/// and by the deflection, and the mobility over the rigid rotor's, against μc.
pub fn cooperativity(ctx: &Ctx) -> Result<Value> {
    let pts = points(ctx)?;
    let mut rows = Vec::new();
    let (mut mus, mut p1s, mut p1e) = (Vec::new(), Vec::new(), Vec::new());
    let (mut ratio, mut ratio_e) = (Vec::new(), Vec::new());
    let (mut dv, mut dve, mut dd, mut dde) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut out = Vec::new();
    for (mu_c, r) in &pts {
        let c = ClampedPoint::of(r);
        let ((p1, p1se), (mk, mkse)) = (val(&c.p1), val(&c.mean_kinks));
        let (tr, trse) = val(&c.transition_over_all);
        let ((de_v, de_v_se), (de_d, de_d_se)) = (val(&c.delta_e_v), val(&c.delta_e_deflection));
        let (mob_ratio, mob_ratio_se) = val(&c.mobility_over_rotor);
        // The mobility over the rotor's that each barrier predicts: I0(ΔE/2kT)⁻².
        let expect = |de: f64| c.expected_slowdown(de);
        let mut row = vec![num(*mu_c), r.samples.frames.to_string(), num(mk), num(mkse)];
        row.extend(c.kink_and_barrier_cells());
        row.extend([mob_ratio, mob_ratio_se, expect(de_v), expect(de_d)].map(num));
        rows.push(row);
        let mut point = json!({
            "mu_c": mu_c,
            "frames": r.samples.frames,
            "mean_kinks": [mk, mkse],
            "mobility_over_rotor": [mob_ratio, mob_ratio_se],
            "expected_from_delta_e_v": expect(de_v),
            "expected_from_delta_e_deflection": expect(de_d),
        });
        c.add_kink_and_barrier_json(&mut point);
        out.push(point);
        mus.push(*mu_c);
        p1s.push(p1);
        p1e.push(p1se);
        ratio.push(tr);
        ratio_e.push(trse);
        dv.push(de_v);
        dve.push(de_v_se);
        dd.push(de_d);
        dde.push(de_d_se);
    }
    let paper = |name: &str, y: f64| paper_line(name, &mus, y);
    let mut f = Figure::new(
        "Confostack-kinks against the cooperativity (N = 20, T = 3)",
        "μc (kB T0)",
        "P1 per step between rings",
    );
    f.x_log = true;
    f.y_log = true;
    f.legend = LegendPosition::UpperRight;
    f = f
        .with(Series::points("counted", mus.clone(), p1s).with_errors(p1e))
        .with(paper("paper: P1 = 0.018", PAPER_P1));
    ctx.save(&f, "cooperativity_kinks")?;
    let mut f = Figure::new(
        "The barrier against the cooperativity (N = 20, T = 3)",
        "μc (kB T0)",
        "ΔE (kB T0)",
    );
    f.x_log = true;
    f.legend = LegendPosition::UpperLeft;
    f = f
        .with(Series::points("V(φ)", mus.clone(), dv).with_errors(dve))
        .with(
            Series::points("from the deflection (paper's route)", mus.clone(), dd)
                .with_errors(dde)
                .with_color([214, 39, 40]),
        )
        .with(paper("paper: 12.5", PAPER_BARRIER));
    ctx.save(&f, "cooperativity_barrier")?;
    let mut f = Figure::new(
        "Kinks at the transition states over all frames (N = 20, T = 3)",
        "μc (kB T0)",
        "<K> transition / <K> all",
    );
    f.x_log = true;
    f = f
        .with(Series::points("counted", mus.clone(), ratio).with_errors(ratio_e))
        .with(paper("paper: about 3", PAPER_RATIO));
    ctx.save(&f, "cooperativity_transition")?;
    write_csv(
        &ctx.dir.join("cooperativity.csv"),
        &[
            &["mu_c", "frames", "mean_kinks", "se"][..],
            &ClampedPoint::COLUMNS,
            &[
                "mobility_over_rotor",
                "se",
                "I0_minus2_of_delta_E_V",
                "I0_minus2_of_delta_E_deflection",
            ],
        ]
        .concat(),
        &rows,
    )?;
    Ok(json!({
        "points": out,
        "paper": paper_json(),
    }))
}
