//! The figure of an umbrella join over the whole turn (`range = "turn"`): V(φ) on
//! [0, 2π) from the windows with error bars, the plain histogram's V(φ) over the turn when
//! there is one, and the P wells and saddles marked with their SEs.

use crate::plot::{Figure, LegendPosition, Marker, PlotError, Series};
use polytube_runs::umbrella::UmbrellaReport;
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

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
