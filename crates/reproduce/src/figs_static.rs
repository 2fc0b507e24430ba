//! The figures without dynamics: the model (Fig. 1), single-ring ground states (Fig. 2)
//! and the three-circle model (Fig. 4).

use super::{num, write_csv, Ctx};
use anyhow::Result;
use polytube_analysis::theory::hinge::{hinge_energy, hinge_figures_for, HingeSplit};
use polytube_analysis::theory::three_circle::{scan, MuGrid, SectionState, ThreeCircleParams};
use polytube_core::ground_state::{search, RingState, SearchOptions};
use polytube_core::lattice::Lattice;
use polytube_core::{Diagonals, ForceField, ModelParams};
use polytube_viz::plot::{Figure, LegendPosition, Series};
use polytube_viz::render::{render_png, LatticeDrawing, RenderOptions, Scene, View};
use serde_json::{json, Value};
use std::path::Path;

fn split_of(d: Diagonals) -> HingeSplit {
    match d {
        Diagonals::Crossed => HingeSplit::Crossed,
        Diagonals::Zigzag => HingeSplit::Zigzag,
        Diagonals::Uniform => HingeSplit::Uniform,
    }
}

/// Renders a frame coloured by the hinge sines, the clamped rings marked.
pub fn snapshot(
    path: &Path,
    ff: &ForceField,
    x: &[[f64; 3]],
    clamp_rings: usize,
    title: &str,
    view: View,
) -> Result<()> {
    let lat = ff.lattice();
    let drawing = LatticeDrawing::new(ff, clamp_rings, x);
    // Every triangle edge, not only the B1–B3 ones of `polytube render`.
    let scene = Scene {
        edges: &[],
        ..drawing.scene(x)
    };
    // A tall image for a long tube, as `polytube render` does.
    let zr = x
        .iter()
        .map(|v| v[2])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), z| {
            (a.min(z), b.max(z))
        });
    let tall = zr.1 - zr.0 > 4.0 * lat.radius * 2.0;
    let opts = RenderOptions {
        view,
        title: title.to_string(),
        color_range: Some(0.6),
        width: if tall { 750 } else { 1200 },
        height: if tall { 1200 } else { 900 },
        ..RenderOptions::default()
    };
    render_png(&scene, &opts, path)?;
    Ok(())
}

/// Fig. 1: the lattice with its bond types, and the hinge double well.
pub fn fig1(ctx: &Ctx) -> Result<Value> {
    let model = ModelParams {
        n: 3,
        diagonals: Diagonals::Zigzag,
        ..ModelParams::default()
    };
    let lat = Lattice::of_model(&model);
    let x = lat.reference.clone();
    let tris = lat.display_triangles();
    // B1 red, B2 (hinges) blue, B3 black, B4 (the zigzag split's diagonals) grey.
    let mut edges = Vec::new();
    let mut colors = Vec::new();
    for (list, c) in [
        (&lat.b4, [150, 150, 150]),
        (&lat.b3, [20, 20, 20]),
        (&lat.b1, [210, 30, 30]),
        (&lat.b2, [30, 80, 220]),
    ] {
        for e in list {
            edges.push([e[0] as usize, e[1] as usize]);
            colors.push(c);
        }
    }
    let scene = Scene {
        positions: &x,
        triangles: &tris,
        scalar: &[],
        clamped: &[],
        edges: &edges,
        centerline: &[],
    };
    let opts = RenderOptions {
        title: "B1 red, B2 (hinge) blue, B3 black, B4 grey".into(),
        edge_colors: colors,
        edge_width: 3.0,
        legend: false,
        view: View {
            azimuth_deg: -70.0,
            elevation_deg: 12.0,
            zoom: 1.0,
        },
        ..RenderOptions::default()
    };
    render_png(&scene, &opts, &ctx.dir.join("fig1a_lattice.png"))?;

    let d = ModelParams::default();
    let split = split_of(d.diagonals);
    let once = hinge_figures_for(d.a, d.b, d.c, HingeSplit::Zigzag)?;
    let counted = hinge_figures_for(d.a, d.b, d.c, split)?;
    let m = split.multiplicity() as f64;
    let s: Vec<f64> = (0..=400).map(|i| -0.8 + 1.0 * i as f64 / 400.0).collect();
    let e1: Vec<f64> = s.iter().map(|&v| hinge_energy(d.a, d.b, d.c, v)).collect();
    let em: Vec<f64> = e1.iter().map(|e| m * e).collect();
    let rows: Vec<Vec<String>> = s
        .iter()
        .zip(e1.iter().zip(&em))
        .map(|(s, (a, b))| vec![num(*s), num(*a), num(*b)])
        .collect();
    write_csv(
        &ctx.dir.join("fig1b_hinge_potential.csv"),
        &["s", "E2_per_mesh", "E2_per_hinge"],
        &rows,
    )?;
    let mut fig = Figure::new(
        "Hinge double well E2(s) = A s^4 + B s^3 + C s^2",
        "s (bending sine of the hinge)",
        "energy (kT0)",
    )
    .with(Series::line("once (zigzag, uniform)", s.clone(), e1))
    .with(Series::line(
        &format!("x{} ({} split, default)", m, d.diagonals.name()),
        s,
        em,
    ))
    .with(Series::circles(
        "curved minimum and barrier",
        vec![counted.s_min, counted.s_barrier],
        vec![-counted.depth, counted.barrier],
    ));
    fig.legend = LegendPosition::LowerRight;
    ctx.save(&fig, "fig1b_hinge_potential")?;
    Ok(json!({
        "hinge_once": once,
        "hinge_as_counted": counted,
        "paper": {"delta_G": 200.0, "delta_g": 1.0, "s_min": -0.588, "mu_b2": 2000.0},
        "note": "ΔG and δG of the paper equal the written potential counted twice (crossed split); its μb2 ≈ 2000 is half of E''(s*) per hinge",
    }))
}

fn ring_model(mu_s: f64) -> ModelParams {
    ModelParams {
        n: 1,
        mu_s,
        mu_c: 0.0,
        ..ModelParams::default()
    }
}

struct RingResult {
    state: RingState,
    curved: usize,
    energy: f64,
    start: String,
    by_state: [f64; 3],
    positions: Vec<[f64; 3]>,
}

fn ring_search(mu_s: f64, random: usize) -> Result<RingResult> {
    let model = ring_model(mu_s);
    let gs = search(
        &model,
        &SearchOptions {
            random_starts: random,
            ..SearchOptions::default()
        },
    )?;
    let mut by_state = [f64::INFINITY; 3];
    for c in &gs.candidates {
        if !c.minimize.converged {
            continue;
        }
        let k = match c.rings[0] {
            RingState::Cylinder => 0,
            RingState::Partial => 1,
            RingState::Full => 2,
        };
        by_state[k] = by_state[k].min(c.energy.total);
    }
    let b = gs.best();
    Ok(RingResult {
        state: b.rings[0],
        curved: b.pattern[0].chars().filter(|&c| c == 'C').count(),
        energy: b.energy.total,
        start: b.start.clone(),
        by_state,
        positions: b.positions.clone(),
    })
}

fn state_name(s: RingState) -> &'static str {
    match s {
        RingState::Cylinder => "cylinder",
        RingState::Partial => "partial",
        RingState::Full => "full",
    }
}

/// Fig. 2: single-ring ground states and the μs scan.
pub fn fig2(ctx: &Ctx) -> Result<Value> {
    let f = ctx.fidelity;
    let random = f.pick(4, 8, 16);
    let mut states = Vec::new();
    for mu_s in [1e5, 4e4, 2e4] {
        let r = ring_search(mu_s, random)?;
        let ff = ForceField::new(&ring_model(mu_s))?;
        snapshot(
            &ctx.dir.join(format!("fig2_ring_mu_s_{mu_s:e}.png")),
            &ff,
            &r.positions,
            0,
            &format!(
                "μs = {mu_s:e}: {} ({} curved), E = {:.2}",
                state_name(r.state),
                r.curved,
                r.energy
            ),
            View {
                azimuth_deg: -60.0,
                elevation_deg: 55.0,
                zoom: 1.0,
            },
        )?;
        states.push(json!({
            "mu_s": mu_s,
            "state": state_name(r.state),
            "curved_hinges": r.curved,
            "energy": r.energy,
            "found_from": r.start,
            "lowest_by_state": {"cylinder": finite(r.by_state[0]), "partial": finite(r.by_state[1]), "full": finite(r.by_state[2])},
        }));
    }
    // The scan on a log grid, then bisection of every change of state.
    let points = f.pick(10, 30, 60);
    let (lo, hi) = (5e3f64, 2e5f64);
    let grid: Vec<f64> = (0..points)
        .map(|i| lo * (hi / lo).powf(i as f64 / (points - 1) as f64))
        .collect();
    let mut rows = Vec::new();
    let mut scan_states = Vec::new();
    let mut curves = [vec![], vec![], vec![]];
    for &mu in &grid {
        let r = ring_search(mu, random)?;
        rows.push(vec![
            num(mu),
            state_name(r.state).to_string(),
            r.curved.to_string(),
            num(r.energy),
            num(r.by_state[0]),
            num(r.by_state[1]),
            num(r.by_state[2]),
        ]);
        for k in 0..3 {
            curves[k].push(r.by_state[k]);
        }
        scan_states.push(r.state);
    }
    write_csv(
        &ctx.dir.join("fig2_scan.csv"),
        &[
            "mu_s",
            "state",
            "curved_hinges",
            "energy",
            "lowest_cylinder",
            "lowest_partial",
            "lowest_full",
        ],
        &rows,
    )?;
    let mut transitions = Vec::new();
    let iters = f.pick(5, 12, 20);
    for i in 1..grid.len() {
        if scan_states[i] == scan_states[i - 1] {
            continue;
        }
        let (mut a, mut b) = (grid[i - 1], grid[i]);
        let sa = scan_states[i - 1];
        for _ in 0..iters {
            let mid = (a * b).sqrt();
            if ring_search(mid, random)?.state == sa {
                a = mid;
            } else {
                b = mid;
            }
        }
        transitions.push(json!({
            "from": state_name(sa),
            "to": state_name(scan_states[i]),
            "mu_s": (a * b).sqrt(),
            "bracket": [a, b],
        }));
    }
    let mut fig = Figure::new(
        "Single ring: lowest energy of each state",
        "μs (kT0/d^2)",
        "energy (kT0)",
    );
    fig.x_log = true;
    for (k, name) in ["cylinder", "partial confoplex", "full confoplex"]
        .iter()
        .enumerate()
    {
        fig = fig.with(Series::line(name, grid.clone(), curves[k].clone()));
    }
    ctx.save(&fig, "fig2_scan")?;
    Ok(json!({
        "ground_states": states,
        "transitions": transitions,
        "paper": {"1e5": "cylinder", "4e4": "partial", "2e4": "full"},
        "starts_per_search": 2 + 5 + random,
    }))
}

fn finite(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// Fig. 4: the three-circle model.
pub fn fig4(ctx: &Ctx) -> Result<Value> {
    let params = ThreeCircleParams::default();
    let grid = MuGrid {
        from: 1e3,
        to: 1e5,
        steps: ctx.fidelity.pick(200, 800, 2000),
        log: true,
    };
    let sc = scan(&params, &grid)?;
    let rows: Vec<Vec<String>> = (0..sc.mu_s.len())
        .map(|i| {
            vec![
                num(sc.mu_s[i]),
                num(sc.cylinder[i]),
                num(sc.full[i]),
                num(sc.global[i]),
                num(sc.delta_r[i]),
                num(sc.delta_x[i]),
                format!("{:?}", sc.state[i]).to_lowercase(),
            ]
        })
        .collect();
    write_csv(
        &ctx.dir.join("fig4_three_circle.csv"),
        &[
            "mu_s",
            "E_cylinder",
            "E_full",
            "E_min",
            "delta_r",
            "delta_x",
            "state",
        ],
        &rows,
    )?;
    let mut fig = Figure::new("Three-circle model", "μs (kT0/d^2)", "energy (kT0)")
        .with(Series::line(
            "cylinder",
            sc.mu_s.clone(),
            sc.cylinder.clone(),
        ))
        .with(Series::line(
            "full confoplex (dX = 0)",
            sc.mu_s.clone(),
            sc.full.clone(),
        ))
        .with(Series::dashed(
            "minimum (partial where dX > 0)",
            sc.mu_s.clone(),
            sc.global.clone(),
        ));
    fig.x_log = true;
    fig.legend = LegendPosition::LowerRight;
    ctx.save(&fig, "fig4_energy")?;
    let mut fig = Figure::new(
        "Three-circle model: the middle circle",
        "μs (kT0/d^2)",
        "shift (d)",
    )
    .with(Series::line("dR", sc.mu_s.clone(), sc.delta_r.clone()))
    .with(Series::line("dX", sc.mu_s.clone(), sc.delta_x.clone()));
    fig.x_log = true;
    ctx.save(&fig, "fig4_shape")?;
    let regimes: Vec<&str> = [
        SectionState::Full,
        SectionState::Partial,
        SectionState::Cylinder,
    ]
    .iter()
    .filter(|s| sc.state.contains(s))
    .map(|s| match s {
        SectionState::Full => "full",
        SectionState::Partial => "partial",
        SectionState::Cylinder => "cylinder",
    })
    .collect();
    Ok(json!({
        "transitions": sc.transitions,
        "regimes_in_order": regimes,
        "grid": {"from": grid.from, "to": grid.to, "steps": grid.steps},
    }))
}
