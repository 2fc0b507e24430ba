//! Mixed precision validated as a numerical method: the `wobble` preset run in double and
//! in mixed precision (`examples/mixed-precision.toml`: 16 replicas × 5·10⁶ steps each), and
//! every observable of the clamped tube compared point against point in units of their
//! joint standard error, z = (mixed − f64)/√(SE²f64 + SE²mixed).

use super::clamped::ClampedPoint;
use super::measured::val;
use super::{num, write_csv, Ctx};
use anyhow::{Context, Result};
use polytube_runs::analysis::{analyze, discover, AnalysisOptions, Measured, Report};
use polytube_runs::sweep::{Plan, Sweep};
use polytube_viz::plot::{Figure, LegendPosition, Series, PALETTE};
use serde_json::{json, Value};

/// The plan, shared with `examples/`.
const PLAN: &str = include_str!("../../../examples/mixed-precision.toml");

/// The tiny version of the plan for `--quick`: N = 4, two replicas of 4 000 steps.
fn quick(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        // The plan sets no N (the preset's 20): the quick one gets the small N with its steps.
        let l = match super::quick_plan_line(line) {
            Some(l) if line.starts_with("\"dynamics.steps\"") => format!("\"model.N\" = 4\n{l}"),
            Some(l) => l.to_string(),
            None => line.to_string(),
        };
        out.push_str(&l);
        out.push('\n');
    }
    out
}

/// The compared observables of one report, by name.
fn observables(r: &Report) -> Vec<(&'static str, Option<Measured>)> {
    let c = ClampedPoint::of(r);
    vec![
        ("D_phi", r.diffusion.as_ref().and_then(|d| d.d_phi)),
        ("delta_E_V", c.delta_e_v),
        ("P1", c.p1),
        ("mean_kinks", c.mean_kinks),
        ("transition_over_all", c.transition_over_all),
        ("delta_E_deflection", c.delta_e_deflection),
        ("kappa", r.curvature.as_ref().and_then(|k| k.kappa)),
    ]
}

/// Runs (or resumes) both points and compares them.
pub fn mixed_precision(ctx: &Ctx) -> Result<Value> {
    let text = match ctx.fidelity {
        super::Fidelity::Quick => quick(PLAN),
        _ => PLAN.to_string(),
    };
    std::fs::create_dir_all(&ctx.runs)
        .with_context(|| format!("cannot create `{}`", ctx.runs.display()))?;
    let plan_path = ctx.runs.join("mixed-precision.toml");
    polytube_io::fsio::write_atomic(&plan_path, text.as_bytes())?;
    let sweep = Sweep::new(
        Plan::from_file(&plan_path)?,
        Some(&ctx.runs.join("mixed-precision")),
    )?;
    sweep.setup()?;
    let tasks: Vec<usize> = (0..sweep.plan.point_count()).collect();
    sweep.run_tasks(&tasks, ctx.threads, ctx.progress)?;
    let mut reports = Vec::new();
    for i in tasks {
        let set = discover(&[sweep.point_dir(i)])?;
        let precision = set.config.dynamics.precision;
        // D_φ fitted over 100–300 τ, the hop time (2π/P)²/2D_φ ≈ 200 τ inside it (as for
        // the regime's N = 20 points); the library's default range at --quick.
        let opts = AnalysisOptions {
            fit_range: ctx
                .fidelity
                .pick(None, Some((100.0, 300.0)), Some((100.0, 300.0))),
            ..AnalysisOptions::default()
        };
        let report = analyze(&set, &opts)
            .with_context(|| format!("analysing the {} point", precision.name()))?
            .report;
        reports.push((precision, report));
    }
    let [(p0, f64_run), (p1, mixed)] = <[_; 2]>::try_from(reports)
        .map_err(|_| anyhow::anyhow!("the plan must have two points"))?;
    anyhow::ensure!(
        p0 == polytube_core::Precision::F64 && p1 == polytube_core::Precision::Mixed,
        "the plan's points must be f64, then mixed"
    );
    let steps = |r: &Report| {
        r.inputs
            .replicas
            .iter()
            .filter_map(|x| x.last_step)
            .min()
            .unwrap_or(0)
    };
    let mut rows = Vec::new();
    let mut out = Vec::new();
    let (mut xs, mut zs, mut names) = (Vec::new(), Vec::new(), Vec::new());
    for ((name, a), (_, b)) in observables(&f64_run).into_iter().zip(observables(&mixed)) {
        let ((va, sa), (vb, sb)) = (val(&a), val(&b));
        let z = (vb - va) / (sa * sa + sb * sb).sqrt();
        rows.push(vec![
            name.to_string(),
            num(va),
            num(sa),
            num(vb),
            num(sb),
            num(z),
        ]);
        out.push(json!({"observable": name, "f64": [va, sa], "mixed": [vb, sb], "z": z}));
        if z.is_finite() {
            xs.push(names.len() as f64);
            zs.push(z);
        }
        names.push(name);
    }
    write_csv(
        &ctx.dir.join("mixed_precision.csv"),
        &["observable", "f64", "se", "mixed", "se", "z"],
        &rows,
    )?;
    let labels: Vec<String> = names
        .iter()
        .enumerate()
        .map(|(i, n)| format!("{i} {n}"))
        .collect();
    let mut fig = Figure::new(
        "Mixed against double precision, the wobble preset",
        &labels.join(", "),
        "(mixed - f64) / joint SE",
    );
    fig.legend = LegendPosition::UpperRight;
    let span = vec![-0.5, names.len() as f64 - 0.5];
    let fig = fig
        .with(Series::points("z", xs, zs).with_color(PALETTE[0]))
        .with(Series::dashed("+2 SE", span.clone(), vec![2.0, 2.0]).with_color([20, 20, 20]))
        .with(Series::dashed("-2 SE", span, vec![-2.0, -2.0]).with_color([20, 20, 20]));
    ctx.save(&fig, "mixed_precision")?;
    Ok(json!({
        "plan": "examples/mixed-precision.toml",
        "N": f64_run.inputs.model.n,
        "T": f64_run.inputs.dynamics.t,
        "replicas": f64_run.inputs.replicas.len(),
        "steps_reached": {"f64": steps(&f64_run), "mixed": steps(&mixed)},
        "frames": {"f64": f64_run.samples.frames, "mixed": mixed.samples.frames},
        "observables": out,
    }))
}
