//! The figures of an analysis of run directories: φ(t), the end point, the MSD, the
//! barrier V(φ), the deflection, the kymograph of hinge states, the kink counts and the
//! kink tracks, each from the report and plot data of `polytube_runs::analysis`.

use crate::plot::{ColorRange, Colormap, Figure, Heatmap, LegendPosition, PlotError, Series};
use anyhow::Result;
use polytube_analysis::observables::stats::wrap_period;
use polytube_runs::analysis::{
    prepare_out, write_report, Analysis, KinkCounts, MsdRow, PlotData, Report,
};
use std::path::{Path, PathBuf};

/// Writes the figures (PNG and SVG) and `analysis.json` into `out` (created if needed), and
/// records the figures' file names in the report. A figure that has no data is left out
/// and its reason recorded under `plots.NAME` in [`Report::unavailable`].
pub fn write_outputs(analysis: &mut Analysis, out: &Path) -> Result<()> {
    prepare_out(out)?;
    let report = &analysis.report;
    let data = &analysis.plots;
    let mut written = Vec::new();
    let mut missing = Vec::new();
    let mut save = |stem: &str, r: Result<Option<Vec<PathBuf>>>| -> Result<()> {
        match r {
            Ok(Some(paths)) => {
                for p in paths {
                    if let Some(n) = p.file_name() {
                        written.push(n.to_string_lossy().into_owned());
                    }
                }
            }
            Ok(None) => missing.push((stem.to_string(), "no data for this figure".to_string())),
            Err(e) => missing.push((stem.to_string(), polytube_io::error::one_line(&e))),
        }
        Ok(())
    };
    save("phi_t", plot_phi_t(report, data, out))?;
    save("endpoint", plot_endpoint(data, out))?;
    save("msd", plot_msd(report, data, out))?;
    save("barrier", plot_barrier(report, data, out))?;
    save("deflection", plot_deflection(report, out))?;
    save("kymograph", plot_kymograph(report, data, out))?;
    save("kinks", plot_kinks(report, out))?;
    save("kink_tracks", plot_kink_tracks(report, data, out))?;
    write_report(analysis, out, written, missing)
}

const RED: [u8; 3] = [214, 39, 40];
const BLUE: [u8; 3] = [31, 119, 180];
const BLACK: [u8; 3] = [20, 20, 20];
const GREY: [u8; 3] = [150, 150, 150];

fn saved(r: std::result::Result<Vec<PathBuf>, PlotError>) -> Result<Option<Vec<PathBuf>>> {
    Ok(Some(r?))
}

fn plot_phi_t(report: &Report, data: &PlotData, out: &Path) -> Result<Option<Vec<PathBuf>>> {
    if data.phi_t.iter().all(|s| s.is_empty()) {
        return Ok(None);
    }
    let mut fig = Figure::new(
        "End azimuth φ(t), transition states circled",
        "t (τ)",
        "φ (rad, unwrapped)",
    );
    fig.legend = LegendPosition::UpperLeft;
    let many = data.phi_t.len() > 1;
    for (i, s) in data.phi_t.iter().enumerate() {
        let name = if many {
            format!("replica {i}")
        } else {
            "φ".into()
        };
        fig = fig.with(Series::line(
            &name,
            s.iter().map(|p| p.0).collect(),
            s.iter().map(|p| p.1).collect(),
        ));
    }
    if let Some(b) = &report.barrier {
        // Dashed lines at the maxima of V inside the range of φ, when there are few.
        let (lo, hi) = data
            .phi_t
            .iter()
            .flatten()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        let (t0, t1) = data
            .phi_t
            .iter()
            .flatten()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            });
        if let Some(pm) = b.phase_max {
            let k0 = ((lo - pm.value) / b.period).ceil() as i64;
            let k1 = ((hi - pm.value) / b.period).floor() as i64;
            if k1 >= k0 && k1 - k0 < 20 {
                for k in k0..=k1 {
                    let y = pm.value + k as f64 * b.period;
                    let name = if k == k0 { "maxima of V" } else { "" };
                    fig = fig.with(Series::dashed(name, vec![t0, t1], vec![y, y]).with_color(GREY));
                }
            }
        }
    }
    if !data.transitions.is_empty() {
        fig = fig.with(
            Series::circles(
                "transition states",
                data.transitions.iter().map(|p| p.t).collect(),
                data.transitions.iter().map(|p| p.phi).collect(),
            )
            .with_color(RED),
        );
    }
    saved(fig.save(out, "phi_t"))
}

fn plot_endpoint(data: &PlotData, out: &Path) -> Result<Option<Vec<PathBuf>>> {
    if data.endpoint.iter().all(|s| s.is_empty()) {
        return Ok(None);
    }
    let mut fig = Figure::new("End point of the centerline", "X (d)", "Y (d)");
    fig.equal_aspect = true;
    fig.size = (800, 800);
    let many = data.endpoint.len() > 1;
    for (i, s) in data.endpoint.iter().enumerate() {
        let name = if many {
            format!("replica {i}")
        } else {
            "end point".into()
        };
        fig = fig.with(Series::line(
            &name,
            s.iter().map(|p| p.0).collect(),
            s.iter().map(|p| p.1).collect(),
        ));
    }
    if !data.transitions.is_empty() {
        fig = fig.with(
            Series::circles(
                "transition states",
                data.transitions.iter().map(|p| p.x).collect(),
                data.transitions.iter().map(|p| p.y).collect(),
            )
            .with_color(RED),
        );
    }
    saved(fig.save(out, "endpoint"))
}

fn plot_msd(report: &Report, data: &PlotData, out: &Path) -> Result<Option<Vec<PathBuf>>> {
    let curve = match &report.diffusion {
        Some(d) => &d.curve,
        None => &data.msd_without_fit,
    };
    let pts: Vec<&MsdRow> = curve.iter().filter(|p| p.t > 0.0 && p.msd > 0.0).collect();
    if pts.is_empty() {
        return Ok(None);
    }
    let mut fig = Figure::new("Angular mean-square displacement", "t (τ)", "MSD (rad²)");
    fig.x_log = true;
    fig.y_log = true;
    fig.legend = LegendPosition::UpperLeft;
    fig = fig.with(Series::points(
        "MSD",
        pts.iter().map(|p| p.t).collect(),
        pts.iter().map(|p| p.msd).collect(),
    ));
    if let Some(d) = &report.diffusion {
        if let Some(dp) = d.d_phi {
            let n = 40;
            let (a, b) = (d.fit_t_min.ln(), d.fit_t_max.ln());
            let ts: Vec<f64> = (0..=n)
                .map(|i| (a + (b - a) * i as f64 / n as f64).exp())
                .collect();
            let ys: Vec<f64> = ts
                .iter()
                .map(|t| 2.0 * dp.value * t + d.intercept)
                .collect();
            fig = fig.with(
                Series::line(&format!("fit 2 D t + b, D = {:.4e}", dp.value), ts, ys)
                    .with_color(RED),
            );
        }
    }
    saved(fig.save(out, "msd"))
}

fn plot_barrier(report: &Report, data: &PlotData, out: &Path) -> Result<Option<Vec<PathBuf>>> {
    let bins = data.histogram.len();
    let cmax = data.histogram.iter().copied().max().unwrap_or(0);
    if bins == 0 || cmax == 0 {
        return Ok(None);
    }
    let period = std::f64::consts::TAU / report.inputs.model.p as f64;
    let h = period / bins as f64;
    // One convention for every phase: φ mod 2π/P in [−π/P, π/P), 0 = a protofilament
    // direction (as the report's phases and bin centres).
    let half = period / 2.0;
    let place = |x: f64| wrap_period(x, period);
    let mut pts: Vec<(f64, f64, f64)> = Vec::new();
    for (i, &c) in data.histogram.iter().enumerate() {
        if c > 0 {
            pts.push((
                place((i as f64 + 0.5) * h),
                -(c as f64 / cmax as f64).ln(),
                1.0 / (c as f64).sqrt(),
            ));
        }
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let ys: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let es: Vec<f64> = pts.iter().map(|p| p.2).collect();
    let mut fig = Figure::new(
        "Barrier V(φ) over one period (0 = a protofilament direction)",
        "φ mod 2π/P (rad), in [−π/P, π/P)",
        "V/kT",
    );
    fig.x_range = Some((-half, half));
    // The legend beside the plot: the profile fills the period from edge to edge.
    fig.legend = LegendPosition::Outside;
    fig = fig.with(Series::line("−ln p(φ)", xs, ys.clone()).with_errors(es));
    if let Some(b) = &report.barrier {
        let top = ys.iter().copied().fold(0.0, f64::max).max(1e-3);
        for (name, ph, color) in [
            ("minimum", b.phase_min, BLACK),
            ("maximum", b.phase_max, RED),
        ] {
            if let Some(ph) = ph {
                let x = place(ph.value);
                fig = fig.with(Series::dashed(name, vec![x, x], vec![0.0, top]).with_color(color));
            }
        }
    }
    saved(fig.save(out, "barrier"))
}

fn plot_deflection(report: &Report, out: &Path) -> Result<Option<Vec<PathBuf>>> {
    let Some(d) = &report.deflection else {
        return Ok(None);
    };
    let mut fig = Figure::new(
        "Out-of-plane deflection in the co-moving frame",
        "s (d)",
        "√⟨y²(s)⟩ (d)",
    );
    fig.legend = LegendPosition::UpperLeft;
    let mut all = Series::line(
        &format!("all frames ({})", d.all.frames),
        d.s.clone(),
        d.all.rms.clone(),
    );
    if let Some(se) = &d.all.se {
        all = all.with_errors(se.clone());
    }
    fig = fig.with(all);
    if let Some(t) = &d.transition {
        let mut s = Series::line(
            &format!("transition states ({})", t.frames),
            d.s.clone(),
            t.rms.clone(),
        )
        .with_color(RED);
        if let Some(se) = &t.se {
            s = s.with_errors(se.clone());
        }
        fig = fig.with(s);
    }
    if let Some(m) = &d.model {
        fig = fig.with(
            Series::dashed("single short kink model", d.s.clone(), m.rms.clone()).with_color(BLACK),
        );
    }
    saved(fig.save(out, "deflection"))
}

fn plot_kinks(report: &Report, out: &Path) -> Result<Option<Vec<PathBuf>>> {
    let Some(k) = &report.kinks else {
        return Ok(None);
    };
    if k.all.frames == 0 {
        return Ok(None);
    }
    let rings: Vec<f64> = (0..k.per_ring.len()).map(|n| n as f64).collect();
    let mean = |c: &KinkCounts| {
        c.mean_kinks
            .map_or("n/a".into(), |m| format!("{:.3}", m.value))
    };
    let mut fig = Figure::new(
        &format!(
            "Confostack-kinks counted on the lattice ({} frames, ⟨K⟩ = {})",
            k.all.frames,
            mean(&k.all)
        ),
        "ring n (upper ring of the kink's step)",
        "kinks per frame",
    )
    .with(Series::line(
        "all frames",
        rings.clone(),
        k.per_ring.clone(),
    ));
    if let (Some(t), Some(per_ring)) = (&k.transition, &k.per_ring_transition) {
        fig = fig.with(
            Series::line(
                &format!("transition states ({} frames, ⟨K⟩ = {})", t.frames, mean(t)),
                rings,
                per_ring.clone(),
            )
            .with_color(RED),
        );
    }
    saved(fig.save(out, "kinks"))
}

fn plot_kink_tracks(report: &Report, data: &PlotData, out: &Path) -> Result<Option<Vec<PathBuf>>> {
    if data.kink_marks.is_empty() {
        return Ok(None);
    }
    let mut fig = Figure::new(
        &format!(
            "Confostack-kinks in the first {} frames of the first replica",
            data.kink_track_frames
        ),
        "t (τ)",
        "ring n (upper ring of the kink's step)",
    );
    // Room above the top ring for the legend.
    let n = report.inputs.model.n as f64;
    fig.y_range = Some((-0.5, n - 0.5 + 0.2 * n.max(5.0)));
    for (sign, name, color) in [
        (
            1,
            "+1: the confostack turns towards growing ψ (its azimuth, counter-clockwise from +Z) as n grows",
            RED,
        ),
        (-1, "−1: towards decreasing ψ", BLUE),
    ] {
        let (ts, ns): (Vec<f64>, Vec<f64>) = data
            .kink_marks
            .iter()
            .filter(|m| m.2 == sign)
            .map(|m| (m.0, m.1 as f64))
            .unzip();
        if !ts.is_empty() {
            fig = fig.with(Series::points(name, ts, ns).with_color(color));
        }
    }
    saved(fig.save(out, "kink_tracks"))
}

fn plot_kymograph(report: &Report, data: &PlotData, out: &Path) -> Result<Option<Vec<PathBuf>>> {
    let Some(k) = &data.kymograph else {
        return Ok(None);
    };
    let n = report.inputs.model.n as f64;
    let map = Heatmap {
        title: format!(
            "Hinge sines of {} (hinge n·P + j at height n + j/P; {} frame(s) per column)",
            report
                .inputs
                .replicas
                .first()
                .map(|r| r.dir.as_str())
                .unwrap_or("the run"),
            k.frames_per_column
        ),
        x_label: "t (τ)".into(),
        y_label: "hinge n·P + j, at ring n + column j/P".into(),
        colorbar_label: match report.inputs.s_curved {
            Some(sc) => format!("hinge sine s₂ (straight 0, curved {sc:.2})"),
            None => "hinge sine s₂ (straight 0)".into(),
        },
        n_rows: k.rows,
        n_cols: k.cols,
        values: k.values.clone(),
        x_extent: if k.t_extent.1 > k.t_extent.0 {
            k.t_extent
        } else {
            (k.t_extent.0, k.t_extent.0 + 1.0)
        },
        y_extent: (0.0, n),
        color_range: ColorRange::Symmetric,
        colormap: Colormap::Diverging,
        ..Heatmap::default()
    };
    saved(map.save(out, "kymograph"))
}
