//! Beyond the paper: the search for its confotronic regime. The paper leaves the
//! stretching rigidity μs, the bending rigidity μb1, the cooperativity μc and the clamping
//! of its wobbling tubes unstated; this figure maps a box of them
//! (`examples/regime-screen*.toml`, N = 12, T = 3, 8 replicas a point) and the
//! confirmation of its candidate at the paper's N = 20 and T = 3, 6, 10
//! (`examples/regime-confirm.toml`) by every observable the paper reports for its wobbling
//! tube: the barrier ΔE by its three routes (the histogram V(φ), the deflection of the
//! transition states, the counted kinks' P₁), the kinks at the transition over all frames,
//! and the mobility over the rigid rotor's against I0(ΔE/2kT)⁻², with the paper's values
//! drawn in. The points are run as sweeps ([`polytube_runs::sweep`]) and analysed with
//! [`polytube_runs::analysis`]; `regime.csv` holds every number with its error.

use super::clamped::{paper_json, paper_line, ClampedPoint, PAPER_BARRIER, PAPER_P1, PAPER_RATIO};
use super::measured::{barrier_slowdown, val};
use super::{num, write_csv, Ctx, Runs};
use anyhow::{Context, Result};
use polytube_runs::analysis::{analyze, discover, AnalysisOptions, Report};
use polytube_runs::sweep::{Plan, Sweep};
use polytube_viz::plot::{Figure, LegendPosition, Marker, Series, PALETTE};
use serde_json::{json, Value};

/// The fit ranges of D_φ (τ) at the standard and full fidelities: beyond the time the free
/// end takes to cross one period 2π/P without a barrier, (2π/P)²/2D_φ0 ≈ 15 τ at N = 12
/// and 170 τ at N = 20, so that the barrier acts on the fitted diffusion (the default
/// range, 1 … 10 % of a block of 100 τ, sees mostly the motion inside one well), and
/// within a block.
const FIT_SCREEN: (f64, f64) = (20.0, 80.0);
const FIT_CONFIRM: (f64, f64) = (100.0, 300.0);

/// The plans, as in the repository's examples (so that a sweep run from them can be placed
/// in the figure's run folder), each with its fit range of D_φ and how it is run.
const PLANS: [(&str, &str, (f64, f64), Runs); 4] = [
    (
        "regime-screen",
        include_str!("../../../examples/regime-screen.toml"),
        FIT_SCREEN,
        Runs::ToTheEnd,
    ),
    (
        "regime-screen-soft",
        include_str!("../../../examples/regime-screen-soft.toml"),
        FIT_SCREEN,
        Runs::ToTheEnd,
    ),
    (
        "regime-screen-b1",
        include_str!("../../../examples/regime-screen-b1.toml"),
        FIT_SCREEN,
        Runs::ToTheEnd,
    ),
    (
        "regime-confirm",
        include_str!("../../../examples/regime-confirm.toml"),
        FIT_CONFIRM,
        Runs::AsTheyStand,
    ),
];

/// The tiny version of a plan for `--quick`: N = 4, two short replicas, the grid cut to
/// its first two cooperativities and its first stretching rigidity.
fn quick(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let l = if let Some(l) = super::quick_plan_line(line) {
            l.to_string()
        } else if let Some(rest) = line.strip_prefix("\"model.mu_c\" = [") {
            let vals: Vec<&str> = rest.trim_end_matches(']').split(',').take(2).collect();
            format!("\"model.mu_c\" = [{}]", vals.join(","))
        } else if let Some(rest) = line.strip_prefix("\"model.mu_s\" = [") {
            let first = rest.trim_end_matches(']').split(',').next().unwrap_or("");
            format!("\"model.mu_s\" = [{first}]")
        } else {
            line.to_string()
        };
        out.push_str(&l);
        out.push('\n');
    }
    out
}

/// One analysed point: its family and μc, and its report.
type Point = (Family, f64, Report);

/// The parameters that the figure's series keep fixed: N, T, μs, μb1 and the clamped
/// rings (μc runs along the x axis).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Family {
    n: usize,
    t: f64,
    mu_s: f64,
    mu_b1: f64,
    clamp: usize,
}

impl Family {
    fn label(&self) -> String {
        let mut l = format!(
            "μs = {:.0}, {} ring{}",
            self.mu_s,
            self.clamp,
            if self.clamp == 1 { "" } else { "s" }
        );
        if self.mu_b1 != 0.0 {
            l.push_str(&format!(", μb1 = {:.0}", self.mu_b1));
        }
        if self.n != 12 || self.t != 3.0 {
            l.push_str(&format!(", N = {}, T = {}", self.n, self.t));
        }
        l
    }
}

/// Runs (or resumes) the screen's sweeps, and analyses every point of them and of the
/// confirmation as it stands.
fn points(ctx: &Ctx) -> Result<Vec<Point>> {
    let mut pts = Vec::new();
    // On a cluster, every plan's job array at once (the plans are independent).
    let mut emitted = Vec::new();
    std::fs::create_dir_all(&ctx.runs)
        .with_context(|| format!("cannot create `{}`", ctx.runs.display()))?;
    for (name, text, fit, runs) in PLANS {
        let text = match ctx.fidelity {
            super::Fidelity::Quick => quick(text),
            _ => text.to_string(),
        };
        // The quick fidelity: the screen's first points and the temperatures of the
        // confirmation (its collapse), each tiny.
        if ctx.fidelity == super::Fidelity::Quick
            && name != "regime-screen"
            && name != "regime-confirm"
        {
            continue;
        }
        let as_they_stand = runs == Runs::AsTheyStand && ctx.fidelity != super::Fidelity::Quick;
        let folder = ctx.runs.join(name);
        if as_they_stand && !folder.is_dir() {
            continue;
        }
        let plan_path = ctx.runs.join(format!("{name}.toml"));
        polytube_io::fsio::write_atomic(&plan_path, ctx.plan_text(&text).as_bytes())?;
        let sweep = Sweep::new(Plan::from_file(&plan_path)?, Some(&folder))?;
        let tasks: Vec<usize> = (0..sweep.plan.point_count()).collect();
        if !as_they_stand {
            if let Err(e) = ctx.run_sweep(&sweep, &plan_path) {
                match e.downcast::<super::Emitted>() {
                    Ok(super::Emitted(what)) => {
                        emitted.push(what);
                        continue;
                    }
                    Err(e) => return Err(e),
                }
            }
        }
        for i in tasks {
            let set = match discover(&[sweep.point_dir(i)]) {
                Ok(set) => set,
                // A point of the confirmation not started yet.
                Err(_) if as_they_stand => continue,
                Err(e) => return Err(e),
            };
            let m = &set.config.model;
            let family = Family {
                n: m.n,
                t: set.config.dynamics.t,
                mu_s: m.mu_s,
                mu_b1: m.mu_b1,
                clamp: set.config.dynamics.clamp_rings,
            };
            let opts = AnalysisOptions {
                fit_range: ctx.fidelity.pick(None, Some(fit), Some(fit)),
                ..AnalysisOptions::default()
            };
            let report = analyze(&set, &opts)
                .with_context(|| format!("analysing μc = {}, {}", m.mu_c, family.label()))?
                .report;
            pts.push((family, m.mu_c, report));
        }
    }
    if !emitted.is_empty() {
        return Err(super::Emitted(emitted.join("; ")).into());
    }
    Ok(pts)
}

/// The paper's collapse (its Fig. 10) at the points measured at several temperatures (the
/// same N, μs, μb1, clamping and μc): D_φ/D_φ0 against T, beside I0(ΔE/2kT)⁻² with each
/// temperature's own barrier ΔE_V(T) and with the barrier of the lowest temperature held
/// fixed, the paper's assumption of one ΔE.
fn collapse(pts: &[Point]) -> Result<Figure> {
    let mut fig = Figure::new(
        "Mobility against T: the barrier factor with one ΔE or with ΔE(T)",
        "T (kB T0)",
        "D_φ / D_φ0",
    );
    // The legend beside the plot, where it covers no curve.
    fig.legend = LegendPosition::Outside;
    fig.size = (1500, 700);
    let same = |a: &Point, b: &Point| {
        let (fa, fb) = (&a.0, &b.0);
        fa.n == fb.n
            && fa.mu_s == fb.mu_s
            && fa.mu_b1 == fb.mu_b1
            && fa.clamp == fb.clamp
            && a.1 == b.1
    };
    let mut done: Vec<usize> = Vec::new();
    let mut k = 0;
    for i in 0..pts.len() {
        if done.contains(&i) {
            continue;
        }
        let mut set: Vec<usize> = (i..pts.len()).filter(|&j| same(&pts[i], &pts[j])).collect();
        done.extend(&set);
        set.sort_by(|&a, &b| pts[a].0.t.total_cmp(&pts[b].0.t));
        if set.len() < 2 {
            continue;
        }
        let (color, marker) = (PALETTE[k % PALETTE.len()], Marker::nth(k));
        k += 1;
        let (mut ts, mut mob, mut mob_se, mut own) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut de_low = f64::NAN;
        for &j in &set {
            let (f, _, r) = &pts[j];
            let (m, m_se) = val(&r.diffusion.as_ref().and_then(|d| d.mobility));
            let (rot, _) = val(&r.rotor.as_ref().and_then(|x| x.d_tilde0));
            let (de_v, _) = val(&r.barrier.as_ref().and_then(|b| b.delta_e));
            if de_low.is_nan() {
                de_low = de_v;
            }
            if (m / rot).is_finite() {
                ts.push(f.t);
                mob.push(m / rot);
                mob_se.push(if m_se.is_finite() { m_se / rot } else { 0.0 });
            }
            if de_v.is_finite() {
                own.push((f.t, barrier_slowdown(de_v, f.t)));
            }
        }
        let f0 = &pts[set[0]].0;
        let name = format!(
            "N = {}, μs = {:.0}, μc = {:.0}, {} rings",
            f0.n, f0.mu_s, pts[set[0]].1, f0.clamp
        );
        fig = fig.with(
            Series::points(&format!("{name}: measured"), ts.clone(), mob)
                .with_errors(mob_se)
                .with_color(color)
                .with_marker(marker),
        );
        let (ot, ov): (Vec<f64>, Vec<f64>) = own.into_iter().unzip();
        fig = fig.with(
            Series::line("I0(ΔE_V(T) / 2kT)^-2, each T its own barrier", ot, ov).with_color(color),
        );
        if de_low.is_finite() {
            let (t0, t1) = (f0.t, pts[*set.last().expect("two points")].0.t);
            let grid: Vec<f64> = (0..=40).map(|i| t0 + (t1 - t0) * i as f64 / 40.0).collect();
            let fixed: Vec<f64> = grid.iter().map(|&t| barrier_slowdown(de_low, t)).collect();
            fig = fig.with(
                Series::dashed(
                    &format!("I0({de_low:.1} / 2kT)^-2, one barrier (the paper's collapse)"),
                    grid,
                    fixed,
                )
                .with_color(color),
            );
        }
    }
    Ok(fig)
}

/// The map of the explored box.
pub fn regime(ctx: &Ctx) -> Result<Value> {
    let pts = points(ctx)?;
    let mut rows = Vec::new();
    let mut out = Vec::new();
    // One series per family, against μc.
    let mut families: Vec<Family> = Vec::new();
    for (f, _, _) in &pts {
        if !families.contains(f) {
            families.push(*f);
        }
    }
    let mut barrier = Figure::new(
        "The barrier of V(φ) in the explored box",
        "μc (kB T0)",
        "ΔE of V(φ) (kB T0)",
    );
    let mut p1_fig = Figure::new(
        "Confostack-kinks counted on the lattice",
        "μc (kB T0)",
        "P1 per step between rings",
    );
    let mut ratio_fig = Figure::new(
        "Kinks at the transition states over all frames",
        "μc (kB T0)",
        "<K> transition / <K> all",
    );
    let mut mob_fig = Figure::new(
        "Mobility over the rigid rotor's",
        "μc (kB T0)",
        "D_φ / D_φ0",
    );
    let mut routes = Figure::new(
        "Three routes to the barrier",
        "ΔE of V(φ) (kB T0)",
        "ΔE by another route (kB T0)",
    );
    // One series per family, told apart by colour and marker, with the legend beside the
    // plot, where it hides no point.
    for f in [&mut barrier, &mut p1_fig, &mut ratio_fig, &mut mob_fig] {
        f.x_log = true;
        f.legend = LegendPosition::Outside;
        f.size = (1500, 700);
    }
    p1_fig.y_log = true;
    let (mut rv, mut rd, mut rde) = (Vec::new(), Vec::new(), Vec::new());
    let (mut rv_k, mut rk, mut rke) = (Vec::new(), Vec::new(), Vec::new());
    // Families side by side around each μc (by a few per cent on the log axis), so that
    // their error bars do not hide each other; the CSV has the exact values.
    let shift = |fi: usize| 1.0 + 0.04 * (fi as f64 - (families.len() as f64 - 1.0) / 2.0);
    for (fi, family) in families.iter().enumerate() {
        let (color, marker) = (PALETTE[fi % PALETTE.len()], Marker::nth(fi));
        let label = family.label();
        let (mu_s, clamp) = (&family.mu_s, &family.clamp);
        let mut s: [(Vec<f64>, Vec<f64>, Vec<f64>); 4] = Default::default();
        for (f, mu_c, r) in &pts {
            if f != family {
                continue;
            }
            let c = ClampedPoint::of(r);
            let kt = c.kt;
            let ((p1, p1se), (tr, trse)) = (val(&c.p1), val(&c.transition_over_all));
            let (de_k, de_k_se) = val(&r.kinks.as_ref().and_then(|k| k.delta_e));
            let ((de_v, de_v_se), (de_d, de_d_se)) =
                (val(&c.delta_e_v), val(&c.delta_e_deflection));
            let (mob_ratio, mob_ratio_se) = val(&c.mobility_over_rotor);
            let (kappa, kappa_se) = val(&r.curvature.as_ref().and_then(|c| c.kappa));
            let conf = r.conformation.as_ref();
            let (partial, _) = val(&conf.and_then(|c| c.fractions.partial));
            let (full, _) = val(&conf.and_then(|c| c.fractions.full));
            let (lc, lcse) = val(&conf.and_then(|c| c.coherence_length));
            let (twist, twist_se) = val(&conf.and_then(|c| c.twist.mean_slope));
            let expect = |de: f64| c.expected_slowdown(de);
            // The steps the replicas reached (the same for a finished point).
            let steps = r
                .inputs
                .replicas
                .iter()
                .filter_map(|x| x.last_step)
                .min()
                .unwrap_or(0);
            let mut row = vec![
                r.inputs.model.n.to_string(),
                num(kt),
                num(*mu_c),
                num(*mu_s),
                num(family.mu_b1),
                clamp.to_string(),
                steps.to_string(),
                r.samples.frames.to_string(),
            ];
            row.extend([partial, full, kappa, kappa_se, lc, lcse, twist, twist_se].map(num));
            row.extend(c.kink_and_barrier_cells());
            row.extend([de_k, de_k_se, mob_ratio, mob_ratio_se, expect(de_v)].map(num));
            rows.push(row);
            let mut point = json!({
                "N": r.inputs.model.n,
                "T": kt,
                "mu_c": mu_c,
                "mu_s": mu_s,
                "mu_b1": family.mu_b1,
                "clamp_rings": clamp,
                "steps_reached": steps,
                "frames": r.samples.frames,
                "partial_fraction": partial,
                "full_fraction": full,
                "kappa": [kappa, kappa_se],
                "coherence_length": [lc, lcse],
                "twist_rad_per_ring": [twist, twist_se],
                "delta_e_counted_p1": [de_k, de_k_se],
                "mobility_over_rotor": [mob_ratio, mob_ratio_se],
                "expected_from_delta_e_v": expect(de_v),
            });
            c.add_kink_and_barrier_json(&mut point);
            out.push(point);
            for (j, (y, e)) in [
                (de_v, de_v_se),
                (p1, p1se),
                (tr, trse),
                (mob_ratio, mob_ratio_se),
            ]
            .into_iter()
            .enumerate()
            {
                if y.is_finite() {
                    s[j].0.push(mu_c * shift(fi));
                    s[j].1.push(y);
                    s[j].2.push(if e.is_finite() { e } else { 0.0 });
                }
            }
            if de_v.is_finite() && de_d.is_finite() {
                rv.push(de_v);
                rd.push(de_d);
                rde.push(de_d_se);
            }
            if de_v.is_finite() && de_k.is_finite() {
                rv_k.push(de_v);
                rk.push(de_k);
                rke.push(de_k_se);
            }
        }
        let [b, p, t, m] = s;
        barrier = barrier.with(
            Series::points(&label, b.0, b.1)
                .with_errors(b.2)
                .with_color(color)
                .with_marker(marker),
        );
        p1_fig = p1_fig.with(
            Series::points(&label, p.0, p.1)
                .with_errors(p.2)
                .with_color(color)
                .with_marker(marker),
        );
        ratio_fig = ratio_fig.with(
            Series::points(&label, t.0, t.1)
                .with_errors(t.2)
                .with_color(color)
                .with_marker(marker),
        );
        mob_fig = mob_fig.with(
            Series::points(&label, m.0, m.1)
                .with_errors(m.2)
                .with_color(color)
                .with_marker(marker),
        );
    }
    let mus: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let paper = |name: &str, y: f64| paper_line(name, &mus, y);
    barrier = barrier.with(paper("paper: 12.5", PAPER_BARRIER));
    p1_fig = p1_fig.with(paper("paper: P1 = 0.018", PAPER_P1));
    ratio_fig = ratio_fig.with(paper("paper: about 3", PAPER_RATIO));
    let (mut de_lo, mut de_hi) = (0.0f64, PAPER_BARRIER);
    for v in rv.iter().chain(&rd).chain(&rk) {
        if v.is_finite() {
            de_lo = de_lo.min(*v);
            de_hi = de_hi.max(*v);
        }
    }
    routes.legend = LegendPosition::UpperLeft;
    routes = routes
        .with(
            Series::points("from the deflection (paper's route)", rv, rd)
                .with_errors(rde)
                .with_color([214, 39, 40]),
        )
        .with(
            Series::points("from the counted P1 (two-state)", rv_k, rk)
                .with_errors(rke)
                .with_color([31, 119, 180]),
        )
        .with(
            Series::dashed("equal", vec![de_lo, de_hi], vec![de_lo, de_hi])
                .with_color([150, 150, 150]),
        )
        .with(
            Series::points("paper", vec![PAPER_BARRIER], vec![PAPER_BARRIER])
                .with_color([20, 20, 20]),
        );
    ctx.save(&collapse(&pts)?, "regime_collapse")?;
    ctx.save(&barrier, "regime_barrier")?;
    ctx.save(&p1_fig, "regime_kinks")?;
    ctx.save(&ratio_fig, "regime_transition")?;
    ctx.save(&mob_fig, "regime_mobility")?;
    ctx.save(&routes, "regime_routes")?;
    write_csv(
        &ctx.dir.join("regime.csv"),
        &[
            &[
                "N",
                "T",
                "mu_c",
                "mu_s",
                "mu_b1",
                "clamp_rings",
                "steps_reached",
                "frames",
                "partial_fraction",
                "full_fraction",
                "kappa",
                "se",
                "coherence_length",
                "se",
                "twist_rad_per_ring",
                "se",
            ][..],
            &ClampedPoint::COLUMNS,
            &[
                "delta_E_counted_P1",
                "se",
                "mobility_over_rotor",
                "se",
                "I0_minus2_of_delta_E_V",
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
