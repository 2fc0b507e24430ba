//! `nscan`: how the barrier grows with the tube where the barrier is (beyond the paper).
//!
//! The paper's mechanism is a barrier ΔE of V(φ) that does not depend on the length of the
//! tube, because the confostack crosses it by a localised kink (its Sec. IV B: the kink
//! regime L > πℓ of [`polytube_analysis::theory::kink`]); below πℓ the whole stack turns
//! as one block over a barrier W·L that grows with L. This figure decides which regime a
//! point of the model is in:
//!
//! - ΔE(N) by umbrella windows along φ (joined by WHAM, [`polytube_runs::umbrella`]) at
//!   the preset `wobble-barrier` for N = 8 … 40, with the kink theory's ΔE(L; Cp, W)
//!   fitted to it (weighted least squares in ln Cp, ln W; L = 2N d): the barrier per
//!   length W, the polymorphic stiffness Cp, the kink length ℓ, the crossover
//!   N* = πℓ/2 and the plateau 8C̃p/ℓ, each with its SE from the fit's curvature;
//! - D_φ at N = 8 … 20 from unbiased replicas (`examples/nscan-diffusion.toml`), fitted
//!   past the barrier-free crossing time t0 = (2π/P)²/(2 D_φ0) of each N (the rigid
//!   rotor's D_φ0 from a first pass of the analysis; `past_t0` says whether the run was
//!   long enough for a fit window from t0 on, and is false where the window had to be cut
//!   below t0): the mobility's exponent in N (the paper's Fig. 8 at this point), the scaled D̃ with the measured ΔE(N) (its Fig. 10),
//!   D_φ/D_φ0 against I0(ΔE/2kT)⁻², and √⟨y²(s)⟩ of the transition states over all
//!   frames' (the paper's transition states are kinks, about 2.7 times all frames);
//! - a screen of other points at N = 8 and 16 (the target of the paper's regime:
//!   ΔE(16)/ΔE(8) in [0.8, 1.25] with ΔE(16) in [10, 15] kB·T0);
//! - Figs. 7 and 9 at this point, on the longest tube that the scan and the unbiased
//!   replicas share (N = 20): V(φ) by the windows beside the replicas' histogram, and the
//!   transition states' deflection (the same panels that `fig7` and `fig9` draw beside
//!   `wobble`'s).
//!
//! Everything is in `nscan.csv`, `search.csv` and `summary.json`.

use super::clamped::{paper_line, ClampedPoint, PAPER_BARRIER};
use super::figs_barrier_scan::{umbrella_plan_text, umbrella_point, Windows};
use super::figs_wobble::{fig7_barrier, fig9_barrier};
use super::measured::{barrier_slowdown, pair_json, scaled_mobility, val};
use super::Runs;
use super::{num, write_csv, Ctx, Fidelity};
use anyhow::{Context, Result};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use polytube_analysis::observables::stats::{fit_line, Measured};
use polytube_analysis::theory::kink::{solve_kink, KinkParams};
use polytube_runs::analysis::{analyze, discover, Analysis, AnalysisOptions, Report, RunSet};
use polytube_runs::sweep::{Plan, Sweep};
use polytube_runs::umbrella::UmbrellaReport;
use polytube_viz::plot::{Figure, LegendPosition, Marker, Series, PALETTE};
use serde_json::{json, Value};
use std::f64::consts::{PI, TAU};
use std::path::PathBuf;

/// The preset whose barrier is measured against N.
const BASE: &str = "wobble-barrier";
/// The temperature of every point (the preset's).
const T: f64 = 3.0;
/// Protofilaments (every point has the default P).
const P: usize = 13;
/// The unbiased replicas of the mobility.
const DIFFUSION_PLAN: (&str, &str) = (
    "nscan-diffusion",
    include_str!("../../../examples/nscan-diffusion.toml"),
);
/// The paper's regime, as a target of the screen: ΔE(16)/ΔE(8) and ΔE(16).
const TARGET_RATIO: (f64, f64) = (0.8, 1.25);
const TARGET_BARRIER: (f64, f64) = (10.0, 15.0);

/// A point of the screen: its label and its `[set]` lines beyond N and T (key, TOML
/// value) on the preset [`BASE`].
struct Candidate {
    label: &'static str,
    set: &'static [(&'static str, &'static str)],
    /// The N beyond the pair at which a candidate that met the pair's targets is
    /// confirmed (not at `--quick`).
    confirm: &'static [usize],
}

/// The screen: the knobs of the model (μc, μs, clamping), the literal reading of the
/// paper's hinge, one mesh (the zigzag split) with A, B, C doubled so that the one mesh
/// has the quoted ΔG = 200 and δG = 1, and the lateral coupling μl beside the μc = 400
/// point. (`wobble-barrier` itself is the scan's.)
const SEARCH: &[Candidate] = &[
    Candidate {
        label: "mu_c = 800",
        set: &[("model.mu_c", "800.0")],
        confirm: &[],
    },
    Candidate {
        label: "mu_c = 400",
        set: &[("model.mu_c", "400.0")],
        confirm: &[],
    },
    Candidate {
        label: "mu_c = 800, 1 ring",
        set: &[("model.mu_c", "800.0"), ("dynamics.clamp_rings", "1")],
        confirm: &[],
    },
    Candidate {
        label: "mu_s = 9e4, mu_c = 800",
        set: &[("model.mu_s", "90000.0"), ("model.mu_c", "800.0")],
        confirm: &[],
    },
    Candidate {
        label: "one mesh, A B C doubled, mu_c = 1600",
        set: &[
            ("model.diagonals", "\"zigzag\""),
            ("model.A", "6700.0"),
            ("model.B", "5920.0"),
            ("model.C", "580.0"),
        ],
        confirm: &[],
    },
    Candidate {
        label: "one mesh, A B C doubled, mu_c = 800",
        set: &[
            ("model.diagonals", "\"zigzag\""),
            ("model.A", "6700.0"),
            ("model.B", "5920.0"),
            ("model.C", "580.0"),
            ("model.mu_c", "800.0"),
        ],
        confirm: &[],
    },
    Candidate {
        label: "one mesh, A B C doubled, mu_c = 200",
        set: &[
            ("model.diagonals", "\"zigzag\""),
            ("model.A", "6700.0"),
            ("model.B", "5920.0"),
            ("model.C", "580.0"),
            ("model.mu_c", "200.0"),
        ],
        confirm: &[12, 20, 25],
    },
    Candidate {
        label: "mu_c = 400, mu_l = 100",
        set: &[("model.mu_c", "400.0"), ("model.mu_l", "100.0")],
        confirm: &[],
    },
    Candidate {
        label: "mu_c = 1600, mu_l = 100",
        set: &[("model.mu_c", "1600.0"), ("model.mu_l", "100.0")],
        confirm: &[],
    },
    Candidate {
        label: "mu_c = 400, mu_l = 400",
        set: &[("model.mu_c", "400.0"), ("model.mu_l", "400.0")],
        confirm: &[],
    },
];

/// The settings of one fidelity.
struct Settings {
    /// N of the umbrella scan at [`BASE`].
    n_scan: Vec<usize>,
    /// N of the screen's pairs.
    n_pair: (usize, usize),
    /// Candidates of the screen run ([`SEARCH`]'s first ones).
    candidates: usize,
    /// (windows, steps a window, WHAM bins) of the scan and of the screen.
    scan: (usize, u64, usize),
    screen: (usize, u64, usize),
    /// Steps between time-series rows of the windows.
    every: u64,
    /// Whether the parts beyond the pair of the scan (its other N, the screen, the
    /// unbiased replicas) are run, or analysed as they stand.
    rest: Runs,
}

fn settings(f: Fidelity) -> Settings {
    match f {
        Fidelity::Quick => Settings {
            n_scan: vec![4, 5, 6],
            n_pair: (4, 6),
            candidates: 1,
            scan: (6, 800, 8),
            screen: (6, 800, 8),
            every: 10,
            rest: Runs::ToTheEnd,
        },
        Fidelity::Standard => Settings {
            n_scan: vec![8, 12, 16, 20, 25, 40],
            n_pair: (8, 16),
            candidates: SEARCH.len(),
            scan: (16, 800_000, 50),
            screen: (16, 200_000, 50),
            every: 20,
            rest: Runs::AsTheyStand,
        },
        Fidelity::Full => Settings {
            n_scan: vec![8, 10, 12, 14, 16, 20, 25, 30, 40, 60],
            n_pair: (8, 16),
            candidates: SEARCH.len(),
            scan: (16, 3_200_000, 50),
            screen: (16, 1_600_000, 50),
            every: 20,
            rest: Runs::ToTheEnd,
        },
    }
}

/// The `[set]` lines every window shares (after N and T): no frames, time-series rows
/// every `every` steps, a checkpoint every five minutes (the scan's windows run for
/// hours), no progress lines.
fn window_lines(every: u64) -> Vec<(&'static str, String)> {
    vec![
        ("output.trajectory_every", "0".into()),
        ("output.timeseries_every", every.to_string()),
        ("output.checkpoint_seconds", "300".into()),
        ("output.progress", "false".into()),
    ]
}

/// One point of the scan at [`BASE`]: its JSON and its report (None where the join
/// failed or the windows are not there), with `plain`'s histogram beside the windows'.
fn scan_point(
    ctx: &Ctx,
    s: &Settings,
    n: usize,
    plain: &[PathBuf],
) -> Result<(Value, Option<UmbrellaReport>)> {
    let name = format!("umbrella-N{n}-T3");
    let text = umbrella_plan_text(
        &name,
        BASE,
        (n, T),
        Windows::Period,
        s.scan,
        &window_lines(s.every),
    );
    let run = if n == s.n_pair.0 || n == s.n_pair.1 {
        Runs::ToTheEnd
    } else {
        s.rest
    };
    umbrella_point(ctx, "nscan", &name, &text, (n, T), plain, run)
}

/// ΔE(N) of the scan at [`BASE`]: each point's JSON and its ΔE (None where the join
/// failed).
fn scan(ctx: &Ctx, s: &Settings) -> Result<Vec<(usize, Value, Option<Measured>)>> {
    let mut out = Vec::new();
    for &n in &s.n_scan {
        let (v, r) = scan_point(ctx, s, n, &[])?;
        out.push((n, v, r.map(|r| r.delta_e)));
    }
    Ok(out)
}

/// The screen: ΔE at the two N of [`Settings::n_pair`] for each candidate, in double
/// precision like the scan (in mixed precision a window of the first candidate blew up in
/// the hot relaxation from the arc, at step 1 280, where the same window in double did
/// not).
fn screen(ctx: &Ctx, s: &Settings) -> Result<Vec<Value>> {
    let mut out = Vec::new();
    for (i, c) in SEARCH.iter().take(s.candidates).enumerate() {
        let confirm = if ctx.fidelity == Fidelity::Quick {
            &[][..]
        } else {
            c.confirm
        };
        let ns: Vec<usize> = [s.n_pair.0, s.n_pair.1]
            .into_iter()
            .chain(confirm.iter().copied())
            .collect();
        let mut barriers = Vec::new();
        for &n in &ns {
            let name = format!("search{i}-N{n}");
            let mut lines: Vec<(&str, String)> =
                c.set.iter().map(|(k, v)| (*k, v.to_string())).collect();
            lines.extend(window_lines(s.every));
            let text = umbrella_plan_text(&name, BASE, (n, T), Windows::Period, s.screen, &lines);
            let (_, r) = umbrella_point(ctx, "nscan-search", &name, &text, (n, T), &[], s.rest)?;
            barriers.push(r.map(|r| r.delta_e));
        }
        let (a, b) = (barriers[0], barriers[1]);
        let ratio = a.zip(b).map(|(a, b)| quotient(b, a));
        let measured: Vec<(usize, Measured)> = ns
            .iter()
            .zip(&barriers)
            .filter_map(|(n, d)| d.map(|d| (*n, d)))
            .collect();
        let fit = fit_kink(&measured);
        let meets = ratio.zip(b).map(|(r, b)| {
            (TARGET_RATIO.0..=TARGET_RATIO.1).contains(&r.value)
                && (TARGET_BARRIER.0..=TARGET_BARRIER.1).contains(&b.value)
        });
        out.push(json!({
            "label": c.label,
            "set": c.set.iter().map(|(k, v)| format!("{k} = {v}")).collect::<Vec<_>>(),
            "N": [s.n_pair.0, s.n_pair.1],
            "delta_e": [pair_json(&a), pair_json(&b)],
            "ratio": pair_json(&ratio),
            "meets_target": meets,
            "kink_fit": fit.map(|k| k.json()),
            "confirmation": ns[2..]
                .iter()
                .zip(&barriers[2..])
                .map(|(n, d)| json!({"N": n, "delta_e": pair_json(d)}))
                .collect::<Vec<_>>(),
        }));
    }
    Ok(out)
}

/// A JSON number, NaN for anything else.
fn json_f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// a/b with the SE of independent a and b.
pub(crate) fn quotient(a: Measured, b: Measured) -> Measured {
    let q = a.value / b.value;
    let (ea, eb) = (a.se.unwrap_or(0.0), b.se.unwrap_or(0.0));
    Measured::new(
        q,
        q.abs() * ((ea / a.value).powi(2) + (eb / b.value).powi(2)).sqrt(),
    )
}

/// The kink theory fitted to ΔE(N): ln Cp, ln W, their covariance and χ².
#[derive(Debug, Clone, Copy)]
struct KinkFit {
    ln_cp: f64,
    ln_w: f64,
    /// Covariance of (ln Cp, ln W), scaled by χ²/dof when that exceeds 1.
    cov: [[f64; 2]; 2],
    chi2: f64,
    dof: usize,
}

/// ΔE(L = 2N) of the kink theory at (ln Cp, ln W).
fn theory_barrier(n: f64, ln_cp: f64, ln_w: f64) -> f64 {
    solve_kink(&KinkParams {
        cp: ln_cp.exp(),
        w: ln_w.exp(),
        length: 2.0 * n,
        p: P as u32,
    })
    .map_or(f64::NAN, |s| s.barrier)
}

fn chi2(pts: &[(usize, Measured)], x: [f64; 2]) -> f64 {
    pts.iter()
        .map(|(n, m)| {
            let se = m.se.filter(|s| *s > 0.0).unwrap_or(1.0);
            ((m.value - theory_barrier(*n as f64, x[0], x[1])) / se).powi(2)
        })
        .sum::<f64>()
}

/// χ² as argmin's cost function.
struct Chi2<'a, F: Fn([f64; 2]) -> f64>(&'a F);

impl<F: Fn([f64; 2]) -> f64> CostFunction for Chi2<'_, F> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        Ok((self.0)([x[0], x[1]]))
    }
}

/// Nelder–Mead on χ² in (ln Cp, ln W), from a grid's best point; then the covariance
/// from the Hessian of χ² by central differences (cov = 2 H⁻¹, scaled by χ²/dof when that
/// exceeds 1). Two points determine the two parameters exactly (χ² = 0, no degree of
/// freedom): their SEs then propagate the two barriers' SEs.
fn fit_kink(pts: &[(usize, Measured)]) -> Option<KinkFit> {
    if pts.len() < 2 {
        return None;
    }
    let f = |x: [f64; 2]| {
        let c = chi2(pts, x);
        if c.is_finite() {
            c
        } else {
            f64::INFINITY
        }
    };
    let mut best = ([0.0, 0.0], f64::INFINITY);
    for i in 0..=24 {
        for j in 0..=24 {
            let x = [
                (10.0f64).ln() + i as f64 * (1e6f64 / 10.0).ln() / 24.0,
                (1e-3f64).ln() + j as f64 * (1e3f64).ln() / 24.0,
            ];
            let c = f(x);
            if c < best.1 {
                best = (x, c);
            }
        }
    }
    // Nelder–Mead from the grid's best point.
    let simplex = vec![
        best.0.to_vec(),
        vec![best.0[0] + 0.2, best.0[1]],
        vec![best.0[0], best.0[1] + 0.2],
    ];
    let solver = NelderMead::new(simplex).with_sd_tolerance(1e-12).ok()?;
    let run = Executor::new(Chi2(&f), solver)
        .configure(|s| s.max_iters(2000))
        .run()
        .ok()?;
    let x = match run.state().get_best_param() {
        Some(p) => [p[0], p[1]],
        None => best.0,
    };
    let c0 = f(x);
    if !c0.is_finite() {
        return None;
    }
    let h = 1e-3;
    let at = |dx: f64, dy: f64| f([x[0] + dx, x[1] + dy]);
    let hxx = (at(h, 0.0) - 2.0 * c0 + at(-h, 0.0)) / (h * h);
    let hyy = (at(0.0, h) - 2.0 * c0 + at(0.0, -h)) / (h * h);
    let hxy = (at(h, h) - at(h, -h) - at(-h, h) + at(-h, -h)) / (4.0 * h * h);
    let det = hxx * hyy - hxy * hxy;
    let dof = pts.len() - 2;
    let scale = if dof > 0 {
        (c0 / dof as f64).max(1.0)
    } else {
        1.0
    };
    let cov = if det > 0.0 {
        let k = 2.0 * scale / det;
        [[k * hyy, -k * hxy], [-k * hxy, k * hxx]]
    } else {
        [[f64::NAN; 2]; 2]
    };
    Some(KinkFit {
        ln_cp: x[0],
        ln_w: x[1],
        cov,
        chi2: c0,
        dof,
    })
}

impl KinkFit {
    /// A quantity exp(a·ln Cp + b·ln W)·k with its SE by the delta method.
    fn power(&self, a: f64, b: f64, k: f64) -> Measured {
        let v = (a * self.ln_cp + b * self.ln_w).exp() * k;
        let var = a * a * self.cov[0][0] + b * b * self.cov[1][1] + 2.0 * a * b * self.cov[0][1];
        Measured::new(v, v * var.sqrt())
    }
    /// Cp, kB·T0·d.
    fn cp(&self) -> Measured {
        self.power(1.0, 0.0, 1.0)
    }
    /// W, kB·T0/d.
    fn w(&self) -> Measured {
        self.power(0.0, 1.0, 1.0)
    }
    /// ℓ = √(2Cp/(P²W)), d.
    fn ell(&self) -> Measured {
        self.power(0.5, -0.5, (2.0f64).sqrt() / P as f64)
    }
    /// The crossover N* = πℓ/2 (L = 2N).
    fn n_star(&self) -> Measured {
        self.ell().times(PI / 2.0)
    }
    /// The plateau 8C̃p/ℓ = (8/P)√(Cp W/2), kB·T0.
    fn plateau(&self) -> Measured {
        self.power(0.5, 0.5, 8.0 / P as f64 / (2.0f64).sqrt())
    }
    /// Each derived number as `[value, SE]`, with χ² and its degrees of freedom.
    fn json(&self) -> Value {
        let m = |x: Measured| json!([x.value, finite(x.se_or_nan())]);
        json!({
            "Cp": m(self.cp()),
            "W": m(self.w()),
            "ell": m(self.ell()),
            "N_star": m(self.n_star()),
            "plateau": m(self.plateau()),
            "chi2": self.chi2,
            "dof": self.dof,
        })
    }
}

/// The diffusion plan at a fidelity: `--quick` cuts it to N = 4, 5, two replicas of 4 000
/// steps.
fn diffusion_plan(f: Fidelity) -> String {
    let text = DIFFUSION_PLAN.1;
    match f {
        Fidelity::Quick => text
            .lines()
            .map(|l| {
                if l.starts_with("\"model.N\"") {
                    "\"model.N\" = [4, 5]".to_string()
                } else {
                    super::quick_plan_line(l).unwrap_or(l).to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n"),
        _ => text.to_string(),
    }
}

/// One analysed point of the mobility: N, the report, the fit range used and the
/// barrier-free crossing time t0.
pub(crate) struct Mobility {
    pub(crate) n: usize,
    pub(crate) report: Report,
    pub(crate) fit: (f64, f64),
    pub(crate) t0: Option<f64>,
}

impl Mobility {
    /// Whether D_φ was fitted from t0 on (a short run's window is cut below t0, towards
    /// the wobble inside one well).
    fn past_t0(&self) -> bool {
        self.t0.is_some_and(|t0| self.fit.0 >= t0)
    }
}

/// The sweep of the unbiased replicas, run (or resumed) to its end or as it stands, and
/// the run set of each of its points that has started, in the plan's order.
fn diffusion_sets(ctx: &Ctx, run: Runs) -> Result<Vec<RunSet>> {
    let (name, _) = DIFFUSION_PLAN;
    std::fs::create_dir_all(&ctx.runs)
        .with_context(|| format!("cannot create `{}`", ctx.runs.display()))?;
    let plan_path = ctx.runs.join(format!("{name}.toml"));
    polytube_io::fsio::write_atomic(
        &plan_path,
        ctx.plan_text(&diffusion_plan(ctx.fidelity)).as_bytes(),
    )?;
    let folder = ctx.runs.join(name);
    if run == Runs::AsTheyStand && !folder.is_dir() {
        return Ok(Vec::new());
    }
    let sweep = Sweep::new(Plan::from_file(&plan_path)?, Some(&folder))?;
    if run == Runs::ToTheEnd {
        ctx.run_sweep(&sweep, &plan_path)?;
    }
    let mut out = Vec::new();
    for i in 0..sweep.plan.point_count() {
        match discover(&[sweep.point_dir(i)]) {
            Ok(set) => out.push(set),
            // A point not started yet.
            Err(_) if run == Runs::AsTheyStand => continue,
            Err(e) => return Err(e),
        }
    }
    Ok(out)
}

/// Runs (or resumes) the unbiased replicas and analyses each N twice: once to get the
/// rotor's D_φ0 (so t0), then with D_φ fitted over [t0, 3 t0], cut to at most half a
/// block of the SE (a tenth of the run) so that every block holds two such lags.
pub(crate) fn mobility(ctx: &Ctx, run: Runs) -> Result<Vec<Mobility>> {
    let mut out = Vec::new();
    for set in diffusion_sets(ctx, run)? {
        let n = set.config.model.n;
        let first = analyze(&set, &AnalysisOptions::default())
            .with_context(|| format!("analysing N = {n}"))?
            .report;
        let d0 = first.rotor.as_ref().and_then(|r| r.d_phi0);
        let block = first.diffusion.as_ref().map(|d| d.fit_t_max * 10.0);
        let t0 = d0.map(|d| (TAU / P as f64).powi(2) / (2.0 * d.value));
        let fit = match (t0, block) {
            (Some(t0), Some(b)) => {
                let hi = (3.0 * t0).min(0.5 * b);
                (t0.min(hi / 3.0), hi)
            }
            _ => {
                let d = first.diffusion.as_ref();
                (
                    d.map_or(f64::NAN, |d| d.fit_t_min),
                    d.map_or(f64::NAN, |d| d.fit_t_max),
                )
            }
        };
        let report = if fit.0.is_finite() && fit.1 > fit.0 {
            let opts = AnalysisOptions {
                fit_range: Some(fit),
                ..AnalysisOptions::default()
            };
            analyze(&set, &opts)
                .with_context(|| format!("analysing N = {n}"))?
                .report
        } else {
            first
        };
        out.push(Mobility { n, report, fit, t0 });
    }
    Ok(out)
}

/// √⟨y²⟩ at its maximum over the transition states over that of all frames.
pub(crate) fn deflection_ratio(r: &Report) -> Option<Measured> {
    let d = r.deflection.as_ref()?;
    Some(quotient(d.transition.as_ref()?.max?, d.all.max?))
}

/// The single-kink model's maximum over all frames' (the paper's transition states are
/// its kink).
fn model_ratio(r: &Report) -> Option<Measured> {
    let d = r.deflection.as_ref()?;
    Some(quotient(d.model.as_ref()?.max?, d.all.max?))
}

/// The point where Figs. 7 and 9 are re-made beside `wobble`: [`BASE`] at T = 3 and the
/// longest tube that both the scan and the unbiased replicas have (N = 20 at
/// `--standard`), with the scan's policy for its runs.
pub(crate) struct BarrierPoint {
    /// Sections.
    pub n: usize,
    /// The unbiased replicas (None where they have not started).
    pub set: Option<RunSet>,
    /// Their analysis.
    pub analysis: Option<Analysis>,
    /// The umbrella windows' JSON and report (V(φ) by WHAM, the replicas' histogram
    /// beside it).
    pub umbrella: (Value, Option<UmbrellaReport>),
}

/// The [`BarrierPoint`] of this fidelity.
pub(crate) fn barrier_point(ctx: &Ctx) -> Result<BarrierPoint> {
    let s = settings(ctx.fidelity);
    let (name, _) = DIFFUSION_PLAN;
    let plan = Plan::from_text(&diffusion_plan(ctx.fidelity), name, &ctx.runs, name)?;
    let n = plan
        .points()
        .iter()
        .flat_map(|p| p.params.iter())
        .filter(|(key, _)| key == "model.N")
        .filter_map(|(_, v)| v.as_integer())
        .filter_map(|n| usize::try_from(n).ok())
        .filter(|n| s.n_scan.contains(n))
        .max()
        .context("the unbiased replicas' plan shares no N with the scan")?;
    let set = diffusion_sets(ctx, s.rest)?
        .into_iter()
        .find(|set| set.config.model.n == n);
    let analysis = match &set {
        Some(set) => Some(
            analyze(set, &AnalysisOptions::default())
                .with_context(|| format!("analysing {BASE} at N = {n}"))?,
        ),
        None => None,
    };
    let plain: Vec<PathBuf> = set.iter().flat_map(|set| set.given.clone()).collect();
    let umbrella = scan_point(ctx, &s, n, &plain)?;
    Ok(BarrierPoint {
        n,
        set,
        analysis,
        umbrella,
    })
}

/// D̃ = D_φ/kT · I0(ΔE(N)/2kT)² at [`BASE`], T = 3, with the scan's ΔE(N), for each N
/// where both are measured: (N, D̃, its SE, ΔE).
pub(crate) fn barrier_scaled_mobility(ctx: &Ctx) -> Result<Vec<(usize, f64, f64, f64)>> {
    let s = settings(ctx.fidelity);
    let scanned = scan(ctx, &s)?;
    let mut out = Vec::new();
    for m in mobility(ctx, s.rest)? {
        let Some(de) = scanned.iter().find(|x| x.0 == m.n).and_then(|x| x.2) else {
            continue;
        };
        let (d, d_se) = val(&m.report.diffusion.as_ref().and_then(|d| d.d_phi));
        if d.is_finite() && d > 0.0 {
            out.push((
                m.n,
                scaled_mobility(d, de.value, T),
                scaled_mobility(d_se, de.value, T),
                de.value,
            ));
        }
    }
    Ok(out)
}

/// The figure.
pub fn nscan(ctx: &Ctx) -> Result<Value> {
    let s = settings(ctx.fidelity);
    let scanned = scan(ctx, &s)?;
    let pts: Vec<(usize, Measured)> = scanned
        .iter()
        .filter_map(|(n, _, d)| d.map(|d| (*n, d)))
        .collect();
    let fit = fit_kink(&pts);
    let line = if pts.len() >= 2 {
        let xs: Vec<f64> = pts.iter().map(|(n, _)| *n as f64).collect();
        let ys: Vec<f64> = pts.iter().map(|(_, d)| d.value).collect();
        fit_line(&xs, &ys).ok()
    } else {
        None
    };
    let mob = mobility(ctx, s.rest)?;
    let search = screen(ctx, &s)?;

    // The verdict: the ratio of the barriers at the screen's pair of N.
    let at = |n: usize| pts.iter().find(|(m, _)| *m == n).map(|(_, d)| *d);
    let ratio = at(s.n_pair.0)
        .zip(at(s.n_pair.1))
        .map(|(a, b)| quotient(b, a));
    let regime = match (ratio, fit) {
        (Some(r), _) if r.value > TARGET_RATIO.1 => "block: the barrier grows with N",
        (Some(r), _) if r.value >= TARGET_RATIO.0 => "kink: the barrier does not grow with N",
        (Some(_), _) => "the barrier falls with N",
        _ => "undecided (a barrier is missing)",
    };

    // nscan.csv: one row per N of the scan, the mobility where it was measured.
    let mut rows = Vec::new();
    let mut d_pts = Vec::new();
    for (n, v, de) in &scanned {
        let m = mob.iter().find(|m| m.n == *n);
        let r = m.map(|m| &m.report);
        let cp = r.map(ClampedPoint::of);
        let d_phi = r.and_then(|r| r.diffusion.as_ref().and_then(|d| d.d_phi));
        let d0 = r.and_then(|r| r.rotor.as_ref().and_then(|x| x.d_phi0));
        let (de_v, de_se) = val(de);
        let (d, d_se) = val(&d_phi);
        let (d0v, _) = val(&d0);
        let (mo, mo_se) = val(&cp.as_ref().and_then(|c| c.mobility_over_rotor));
        let (dv_hist, dv_hist_se) = val(&cp.as_ref().and_then(|c| c.delta_e_v));
        let (tr, tr_se) = val(&r.and_then(deflection_ratio));
        let (mr, _) = val(&r.and_then(model_ratio));
        let d_tilde = scaled_mobility(d, de_v, T);
        let d_tilde_se = scaled_mobility(d_se, de_v, T);
        if d.is_finite() && d > 0.0 {
            d_pts.push((*n as f64, d, d_se, d_tilde, d_tilde_se, mo, mo_se, de_v));
        }
        rows.push(vec![
            n.to_string(),
            num(de_v),
            num(de_se),
            num(v["steps_total"].as_f64().unwrap_or(f64::NAN)),
            num(dv_hist),
            num(dv_hist_se),
            num(d),
            num(d_se),
            num(d0v),
            num(mo),
            num(mo_se),
            num(barrier_slowdown(de_v, T)),
            num(d_tilde),
            num(d_tilde_se),
            num(m.map_or(f64::NAN, |m| m.fit.0)),
            num(m.map_or(f64::NAN, |m| m.fit.1)),
            num(m.and_then(|m| m.t0).unwrap_or(f64::NAN)),
            num(tr),
            num(tr_se),
            num(mr),
        ]);
    }
    write_csv(
        &ctx.dir.join("nscan.csv"),
        &[
            "N",
            "delta_E_umbrella",
            "se",
            "umbrella_steps",
            "delta_E_histogram",
            "se",
            "D_phi",
            "se",
            "D_phi0_rotor",
            "mobility_over_rotor",
            "se",
            "I0_minus2_of_delta_E_umbrella",
            "D_tilde",
            "se",
            "fit_t_min",
            "fit_t_max",
            "t0",
            "transition_over_all_deflection",
            "se",
            "single_kink_model_over_all",
        ],
        &rows,
    )?;

    // The barrier against N with the kink theory's fit.
    let xs: Vec<f64> = pts.iter().map(|(n, _)| *n as f64).collect();
    let mut fig = Figure::new(
        &format!("ΔE(N) at {BASE}, T = 3 (umbrella windows)"),
        "N (sections)",
        "ΔE (kB T0)",
    )
    .with(
        Series::points(
            "umbrella + WHAM",
            xs.clone(),
            pts.iter().map(|(_, d)| d.value).collect(),
        )
        .with_errors(pts.iter().map(|(_, d)| d.se_or_nan()).collect()),
    );
    fig.legend = LegendPosition::Outside;
    if let (Some(k), false) = (fit, xs.is_empty()) {
        let hi = xs.iter().copied().fold(0.0, f64::max) * 1.5;
        let gx: Vec<f64> = (1..=120).map(|i| hi * i as f64 / 120.0).collect();
        let th: Vec<f64> = gx
            .iter()
            .map(|&x| theory_barrier(x, k.ln_cp, k.ln_w))
            .collect();
        fig = fig.with(
            Series::line(
                &format!(
                    "kink theory fitted: W = {:.3} /d, N* = {:.1}, plateau {:.1}",
                    k.w().value,
                    k.n_star().value,
                    k.plateau().value
                ),
                gx.clone(),
                th,
            )
            .with_color(PALETTE[1]),
        );
        // The block's W·L, up to twice the largest barrier measured.
        let top = 2.0
            * pts
                .iter()
                .map(|(_, d)| d.value)
                .fold(PAPER_BARRIER, f64::max);
        let (bx, by): (Vec<f64>, Vec<f64>) = gx
            .iter()
            .map(|&x| (x, k.w().value * 2.0 * x))
            .filter(|&(_, y)| y <= top)
            .unzip();
        fig = fig.with(Series::dashed("W L (block)", bx, by).with_color(PALETTE[2]));
        fig = fig.with(paper_line("the paper's 12.5", &gx, PAPER_BARRIER));
    }
    // The candidates confirmed over more N, beside the scan.
    for (i, c) in search.iter().enumerate() {
        let Some(conf) = c["confirmation"].as_array().filter(|v| !v.is_empty()) else {
            continue;
        };
        let mut p: Vec<(f64, f64, f64)> = Vec::new();
        for (k, n) in [s.n_pair.0, s.n_pair.1].into_iter().enumerate() {
            p.push((
                n as f64,
                json_f(&c["delta_e"][k][0]),
                json_f(&c["delta_e"][k][1]),
            ));
        }
        for x in conf {
            p.push((
                json_f(&x["N"]),
                json_f(&x["delta_e"][0]),
                json_f(&x["delta_e"][1]),
            ));
        }
        p.retain(|q| q.1.is_finite());
        p.sort_by(|a, b| a.0.total_cmp(&b.0));
        fig = fig.with(
            Series::circles(
                c["label"].as_str().unwrap_or(""),
                p.iter().map(|q| q.0).collect(),
                p.iter().map(|q| q.1).collect(),
            )
            .with_errors(p.iter().map(|q| q.2).collect())
            .with_color(PALETTE[(3 + i) % PALETTE.len()]),
        );
    }
    ctx.save(&fig, "nscan_barrier")?;

    // The mobility against N (Fig. 8 at this point) and the scaled D̃ (Fig. 10).
    let mut mob_fit = Value::Null;
    if !d_pts.is_empty() {
        let ln_n: Vec<f64> = d_pts.iter().map(|p| p.0.ln()).collect();
        let ln_d: Vec<f64> = d_pts.iter().map(|p| (p.1 / T).ln()).collect();
        let tilde: Vec<(f64, f64)> = d_pts
            .iter()
            .filter(|p| p.3.is_finite() && p.3 > 0.0)
            .map(|p| (p.0.ln(), p.3.ln()))
            .collect();
        let x = fit_line(&ln_n, &ln_d).ok();
        let (tx, ty): (Vec<f64>, Vec<f64>) = tilde.iter().copied().unzip();
        let xt = fit_line(&tx, &ty).ok();
        mob_fit = json!({
            "exponent_D_phi": x.map(|f| [f.slope.value, f.slope.se_or_nan()]),
            "exponent_D_tilde": xt.map(|f| [f.slope.value, f.slope.se_or_nan()]),
        });
        let mut fig = Figure::new(
            &format!("D_φ(N) at {BASE}, T = 3"),
            "N (sections)",
            "D_φ/kT, D̃ (rad²/τ/kB T0)",
        );
        fig.x_log = true;
        fig.y_log = true;
        fig.legend = LegendPosition::UpperRight;
        let ns: Vec<f64> = d_pts.iter().map(|p| p.0).collect();
        fig = fig
            .with(
                Series::points(
                    &format!(
                        "D_φ/kT{}",
                        x.map_or(String::new(), |f| format!(
                            ": N^({:.2} ± {:.2})",
                            f.slope.value,
                            f.slope.se_or_nan()
                        ))
                    ),
                    ns.clone(),
                    d_pts.iter().map(|p| p.1 / T).collect(),
                )
                .with_errors(d_pts.iter().map(|p| p.2 / T).collect()),
            )
            .with(
                Series::circles(
                    &format!(
                        "D̃ with ΔE(N){}",
                        xt.map_or(String::new(), |f| format!(
                            ": N^({:.2} ± {:.2})",
                            f.slope.value,
                            f.slope.se_or_nan()
                        ))
                    ),
                    ns.clone(),
                    d_pts.iter().map(|p| p.3).collect(),
                )
                .with_errors(d_pts.iter().map(|p| p.4).collect())
                .with_color(PALETTE[1]),
            );
        ctx.save(&fig, "nscan_mobility")?;

        // D_φ/D_φ0 against the rotor's I0(ΔE/2kT)⁻² with the umbrella ΔE(N).
        let pred: Vec<f64> = d_pts.iter().map(|p| barrier_slowdown(p.7, T)).collect();
        let mut fig = Figure::new(
            &format!("D_φ/D_φ0 against I0(ΔE/2kT)⁻² at {BASE}"),
            "I0(ΔE(N)/2kT)^-2",
            "D_φ/D_φ0",
        )
        .with(
            Series::points(
                "measured",
                pred.clone(),
                d_pts.iter().map(|p| p.5).collect(),
            )
            .with_errors(d_pts.iter().map(|p| p.6).collect()),
        )
        .with(Series::dashed("y = x", vec![0.0, 1.0], vec![0.0, 1.0]).with_color([20, 20, 20]));
        fig.legend = LegendPosition::UpperLeft;
        ctx.save(&fig, "nscan_collapse")?;
    }

    // The screen: ΔE at the larger N against ΔE at the smaller, with the target box.
    let mut fig = Figure::new(
        &format!(
            "Screen at N = {} and {}, T = 3: the paper's regime is the box",
            s.n_pair.0, s.n_pair.1
        ),
        &format!("ΔE(N = {}) (kB T0)", s.n_pair.0),
        &format!("ΔE(N = {}) (kB T0)", s.n_pair.1),
    );
    fig.legend = LegendPosition::Outside;
    let mut srows = Vec::new();
    let mut hi = 1.0f64;
    for (i, c) in search.iter().enumerate() {
        let d = |k: usize, j: usize| c["delta_e"][k][j].as_f64().unwrap_or(f64::NAN);
        let (a, b) = (d(0, 0), d(1, 0));
        hi = hi.max(a).max(b);
        fig = fig.with(
            Series::points(c["label"].as_str().unwrap_or(""), vec![a], vec![b])
                .with_errors(vec![d(1, 1)])
                .with_color(PALETTE[i % PALETTE.len()])
                .with_marker(Marker::nth(i)),
        );
        srows.push(vec![
            c["label"].as_str().unwrap_or("").replace(',', ";"),
            num(a),
            num(d(0, 1)),
            num(b),
            num(d(1, 1)),
            num(c["ratio"][0].as_f64().unwrap_or(f64::NAN)),
            num(c["ratio"][1].as_f64().unwrap_or(f64::NAN)),
            num(c["kink_fit"]["N_star"][0].as_f64().unwrap_or(f64::NAN)),
            num(c["kink_fit"]["N_star"][1].as_f64().unwrap_or(f64::NAN)),
            num(c["kink_fit"]["plateau"][0].as_f64().unwrap_or(f64::NAN)),
            num(c["kink_fit"]["plateau"][1].as_f64().unwrap_or(f64::NAN)),
        ]);
    }
    let hi = hi * 1.2;
    for r in [TARGET_RATIO.0, TARGET_RATIO.1] {
        fig = fig.with(
            Series::dashed(
                &format!("ΔE({}) = {r} ΔE({})", s.n_pair.1, s.n_pair.0),
                vec![0.0, hi / r.max(1.0)],
                vec![0.0, hi / r.max(1.0) * r],
            )
            .with_color([120, 120, 120]),
        );
    }
    for b in [TARGET_BARRIER.0, TARGET_BARRIER.1] {
        fig = fig.with(
            Series::dashed(
                &format!("ΔE({}) = {b}", s.n_pair.1),
                vec![0.0, hi],
                vec![b, b],
            )
            .with_color([20, 20, 20]),
        );
    }
    ctx.save(&fig, "nscan_search")?;
    write_csv(
        &ctx.dir.join("search.csv"),
        &[
            "candidate",
            "delta_E_small_N",
            "se",
            "delta_E_large_N",
            "se",
            "ratio",
            "se",
            "N_star",
            "se",
            "plateau",
            "se",
        ],
        &srows,
    )?;

    // Figs. 7 and 9 at this point (Figs. 8 and 10 are the mobility above).
    let bp = barrier_point(ctx)?;
    let fig7 = fig7_barrier(ctx, &bp)?;
    let fig9 = fig9_barrier(ctx, &bp)?;

    let m = |x: Measured| json!([x.value, x.se_or_nan()]);
    Ok(json!({
        "fig7": fig7,
        "fig9": fig9,
        "base": BASE,
        "T": T,
        "windows_scan": s.scan.0,
        "steps_per_window_scan": s.scan.1,
        "windows_screen": s.screen.0,
        "steps_per_window_screen": s.screen.1,
        "scan": scanned.iter().map(|(_, v, _)| v.clone()).collect::<Vec<_>>(),
        "ratio": ratio.map(m),
        "ratio_of_N": [s.n_pair.1, s.n_pair.0],
        "regime": regime,
        "line": line.map(|l| json!({
            "per_section": m(l.slope),
            "intercept": m(l.intercept),
        })),
        "kink_fit": fit.map(|k| k.json()),
        "mobility": mob.iter().map(|x| {
            let r = &x.report;
            json!({
                "N": x.n,
                "steps_reached": r.inputs.replicas.iter().filter_map(|x| x.last_step).min(),
                "fit_range": [x.fit.0, x.fit.1],
                "t0": x.t0,
                "past_t0": x.past_t0(),
                "D_phi": r.diffusion.as_ref().and_then(|d| d.d_phi).map(m),
                "mobility_over_rotor": ClampedPoint::of(r).mobility_over_rotor.map(m),
                "delta_e_histogram": r.barrier.as_ref().and_then(|b| b.delta_e).map(m),
                "transition_over_all_deflection": deflection_ratio(r).map(m),
                "single_kink_model_over_all": model_ratio(r).map(m),
                "warnings": r.warnings,
            })
        }).collect::<Vec<_>>(),
        "mobility_fit": mob_fit,
        "search": search,
        "target": {"ratio": TARGET_RATIO, "delta_e_large_N": TARGET_BARRIER},
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fit recovers Cp and W from barriers that the theory itself made, in both
    /// regimes, with the crossover and plateau that follow from them.
    #[test]
    fn kink_fit_recovers_its_own_parameters() {
        for (cp, w) in [(3000.0, 0.25), (800.0, 0.6)] {
            let pts: Vec<(usize, Measured)> = [8usize, 12, 16, 20, 25, 40]
                .iter()
                .map(|&n| {
                    let b = theory_barrier(n as f64, f64::ln(cp), f64::ln(w));
                    (n, Measured::new(b, 0.01 * b))
                })
                .collect();
            let k = fit_kink(&pts).expect("a fit");
            assert!((k.cp().value / cp - 1.0).abs() < 1e-3, "{cp}: {:?}", k.cp());
            assert!((k.w().value / w - 1.0).abs() < 1e-3, "{w}: {:?}", k.w());
            let ell = (2.0 * cp / (169.0 * w)).sqrt();
            assert!((k.n_star().value - PI * ell / 2.0).abs() < 1e-2 * ell);
            assert!((k.plateau().value - 8.0 * cp / 169.0 / ell).abs() < 1e-2 * k.plateau().value);
            assert!(k.chi2 < 1e-6, "{}", k.chi2);
        }
    }

    /// Two barriers determine Cp and W exactly.
    #[test]
    fn two_points_determine_the_kink_fit() {
        let (cp, w) = (1500.0, 0.3);
        let pts: Vec<(usize, Measured)> = [8usize, 16]
            .iter()
            .map(|&n| {
                let b = theory_barrier(n as f64, f64::ln(cp), f64::ln(w));
                (n, Measured::new(b, 0.05 * b))
            })
            .collect();
        let k = fit_kink(&pts).expect("a fit");
        assert!((k.cp().value / cp - 1.0).abs() < 1e-3, "{:?}", k.cp());
        assert!((k.w().value / w - 1.0).abs() < 1e-3, "{:?}", k.w());
        assert_eq!(k.dof, 0);
        assert!(k.cp().se.is_some_and(|s| s > 0.0 && s.is_finite()));
    }

    #[test]
    fn quotient_propagates_relative_errors() {
        let q = quotient(Measured::new(6.0, 0.3), Measured::new(3.0, 0.3));
        assert!((q.value - 2.0).abs() < 1e-15);
        let rel = (0.05f64.powi(2) + 0.1f64.powi(2)).sqrt();
        assert!((q.se.unwrap() - 2.0 * rel).abs() < 1e-12);
    }

    /// Every candidate of the screen is a valid configuration on the preset.
    #[test]
    fn every_candidate_resolves() {
        for c in SEARCH {
            let sets: Vec<String> = c.set.iter().map(|(k, v)| format!("{k}={v}")).collect();
            let cfg = polytube_io::config::RunConfig::resolve_text(None, Some(BASE), &sets);
            assert!(cfg.is_ok(), "{}: {:?}", c.label, cfg.err());
        }
    }

    #[test]
    fn quick_diffusion_plan_is_tiny() {
        let p = diffusion_plan(Fidelity::Quick);
        assert!(p.contains("\"model.N\" = [4, 5]"), "{p}");
        assert!(p.contains("\"dynamics.steps\" = 4000"), "{p}");
        assert!(p.contains("replicas = 2"), "{p}");
    }
}
