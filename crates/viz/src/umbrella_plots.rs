//! The figures and tables of an umbrella folder, as `polytube umbrella` and
//! `polytube.umbrella` write them beside `umbrella.json` ([`write_outputs`]): V(φ) on one
//! period from the windows with error bars, beside the plain histogram's when there is one
//! ([`plot_profile`]); over the whole turn (`range = "turn"`), V(φ) on [0, 2π) with the P
//! wells and saddles marked with their SEs ([`plot_turn_profile`]).

use crate::plot::{Figure, LegendPosition, Marker, PlotError, Series};
use anyhow::Result;
use polytube_io::table::{num, write_csv};
use polytube_runs::umbrella::UmbrellaReport;
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

/// Writes the figure and tables of `report` into its folder `out`: over one period
/// `umbrella.png`/`.svg` and `umbrella.csv` (with plain runs also `umbrella_plain.csv`),
/// over the whole turn those and `umbrella_extremes.csv`.
pub fn write_outputs(report: &UmbrellaReport, out: &Path) -> Result<()> {
    let title = format!(
        "V(phi) from {} umbrella windows, N = {}, T = {}",
        report.windows.len(),
        report.n,
        report.t
    );
    if report.wham.wells.is_empty() {
        plot_profile(report, out, "umbrella", &title)
    } else {
        write_turn_outputs(report, out, &title)
    }
}

/// Draws V(φ) of an umbrella report (with its bootstrap errors), beside the plain
/// histogram's V(φ) when the report has one, into `dir/stem.png` and `.svg`, and writes
/// the numbers to `dir/stem.csv` (φ, V, SE, and the plain V and SE where available).
pub fn plot_profile(report: &UmbrellaReport, dir: &Path, stem: &str, title: &str) -> Result<()> {
    let w = &report.wham;
    let xs = w.bin_centres.clone();
    let mut fig = Figure::new(title, "φ (rad)", "V (kB T0)").with(
        Series::line(
            &format!(
                "windows (WHAM): ΔE = {:.3} ± {:.3}",
                report.delta_e.value,
                report.delta_e.se_or_nan()
            ),
            xs.clone(),
            w.v.clone(),
        )
        .with_errors(w.v_se.clone()),
    );
    // The plain histogram, on the same phases (its bins start at a protofilament
    // direction; shift them onto the windows' period).
    let plain = report
        .plain
        .as_ref()
        .and_then(|p| p.estimate.as_ref())
        .map(|e| {
            let start = xs.first().copied().unwrap_or(0.0) - 0.5 * (w.period / xs.len() as f64);
            let px: Vec<f64> = e
                .bin_centres
                .iter()
                .map(|c| start + (c - start).rem_euclid(e.period))
                .collect();
            let mut pts: Vec<(f64, f64)> = px
                .iter()
                .zip(&e.v_kt)
                .map(|(x, v)| (*x, v * report.t))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            (pts, e.delta_e)
        });
    if let Some((pts, de)) = &plain {
        let (px, py): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
        fig = fig.with(Series::dashed(
            &format!(
                "plain histogram: ΔE = {:.3} ± {:.3}",
                de.value,
                de.se_or_nan()
            ),
            px,
            py,
        ));
    }
    fig.save(dir, stem)?;
    let mut rows = Vec::new();
    for i in 0..xs.len() {
        rows.push(vec![num(xs[i]), num(w.v[i]), num(w.v_se[i])]);
    }
    write_csv(
        &dir.join(format!("{stem}.csv")),
        &["phi", "v", "v_se"],
        &rows,
    )?;
    if let Some((pts, _)) = &plain {
        let rows: Vec<Vec<String>> = pts.iter().map(|(x, v)| vec![num(*x), num(*v)]).collect();
        write_csv(&dir.join(format!("{stem}_plain.csv")), &["phi", "v"], &rows)?;
    }
    Ok(())
}

/// The outputs of a join over the whole turn: `umbrella.png`/`.svg` (V on [0, 2π) with
/// the wells and saddles marked), `umbrella.csv` (φ, V, SE per bin),
/// `umbrella_extremes.csv` (the wells and saddles) and, with plain runs,
/// `umbrella_plain.csv`.
fn write_turn_outputs(report: &UmbrellaReport, out: &Path, title: &str) -> Result<()> {
    plot_turn_profile(report, out, "umbrella", title)?;
    let w = &report.wham;
    let rows: Vec<Vec<String>> = (0..w.v.len())
        .map(|i| vec![num(w.bin_centres[i]), num(w.v[i]), num(w.v_se[i])])
        .collect();
    write_csv(&out.join("umbrella.csv"), &["phi", "v", "v_se"], &rows)?;
    let mut rows = Vec::new();
    for (kind, list) in [("well", &w.wells), ("saddle", &w.saddles)] {
        for (m, e) in list.iter().enumerate() {
            rows.push(vec![
                kind.to_string(),
                m.to_string(),
                num(e.phase.value),
                num(e.phase.se_or_nan()),
                num(e.v.value),
                num(e.v.se_or_nan()),
            ]);
        }
    }
    write_csv(
        &out.join("umbrella_extremes.csv"),
        &["kind", "m", "phi", "phi_se", "v", "v_se"],
        &rows,
    )?;
    if let Some(e) = report.plain.as_ref().and_then(|p| p.estimate.as_ref()) {
        let rows: Vec<Vec<String>> = e
            .bin_centres
            .iter()
            .zip(&e.v_kt)
            .map(|(x, v)| vec![num(*x), num(v * report.t)])
            .collect();
        write_csv(&out.join("umbrella_plain.csv"), &["phi", "v"], &rows)?;
    }
    Ok(())
}

/// Draws `report`'s profile over the turn as `dir/stem.png` and `.svg`, titled `title`;
/// returns the paths. The report must come from windows over the turn (its `wham` has
/// wells).
pub fn plot_turn_profile(
    report: &UmbrellaReport,
    dir: &Path,
    stem: &str,
    title: &str,
) -> Result<Vec<PathBuf>, PlotError> {
    let w = &report.wham;
    let mut fig = Figure::new(title, "φ (rad), the whole turn", "V (kB T0)");
    fig.x_range = Some((0.0, TAU));
    fig.legend = LegendPosition::Outside;
    fig = fig.with(
        Series::line(
            &format!(
                "windows (WHAM): ΔE = {:.3} ± {:.3}",
                report.delta_e.value,
                report.delta_e.se_or_nan()
            ),
            w.bin_centres.clone(),
            w.v.clone(),
        )
        .with_errors(w.v_se.clone()),
    );
    if let Some(e) = report
        .plain
        .as_ref()
        .and_then(|p| p.estimate.as_ref())
        .filter(|e| !e.wells.is_empty())
    {
        fig = fig.with(Series::dashed(
            &format!(
                "plain histogram: ΔE = {:.3} ± {:.3}",
                e.delta_e.value,
                e.delta_e.se_or_nan()
            ),
            e.bin_centres.clone(),
            e.v_kt.iter().map(|v| v * report.t).collect(),
        ));
    }
    for (name, extremes, marker) in [
        ("wells", &w.wells, Marker::Diamond),
        ("saddles", &w.saddles, Marker::Triangle),
    ] {
        fig = fig.with(
            Series::points(
                name,
                extremes.iter().map(|e| e.phase.value).collect(),
                extremes.iter().map(|e| e.v.value).collect(),
            )
            .with_errors(extremes.iter().map(|e| e.v.se_or_nan()).collect())
            .with_marker(marker),
        );
    }
    fig.save(dir, stem)
}
