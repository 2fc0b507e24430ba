//! `polytube.analyze`: the analysis of run directories behind `polytube analyze`
//! ([`polytube_runs::analysis`]), its report as the text of `analysis.json` and the data of
//! its figures ([`PlotData`]) as numpy arrays.

use crate::config::json_loads;
use crate::convert::{array_out, bad};
use crate::runs::run_err;
use numpy::PyArray1;
use polytube_analysis::observables::KinkOrientation;
use polytube_runs::analysis::{self, AnalysisOptions, PlotData};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// `(n, 2)` array of pairs.
fn pairs_out<'py>(py: Python<'py>, v: &[(f64, f64)]) -> Bound<'py, numpy::PyArray2<f64>> {
    let flat: Vec<f64> = v.iter().flat_map(|&(a, b)| [a, b]).collect();
    array_out(py, numpy::Ix2(v.len(), 2), flat)
}

/// The figures' data as a dict of arrays (see `polytube.analyze`).
fn plots_dict<'py>(py: Python<'py>, p: &PlotData) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let phi_t = PyList::empty(py);
    for s in &p.phi_t {
        phi_t.append(pairs_out(py, s))?;
    }
    d.set_item("phi_t", phi_t)?;
    let endpoint = PyList::empty(py);
    for s in &p.endpoint {
        endpoint.append(pairs_out(py, s))?;
    }
    d.set_item("endpoint", endpoint)?;
    let tr = PyDict::new(py);
    let t = &p.transitions;
    tr.set_item(
        "replica",
        PyArray1::from_iter(py, t.iter().map(|x| x.replica as i64)),
    )?;
    tr.set_item("t", PyArray1::from_iter(py, t.iter().map(|x| x.t)))?;
    tr.set_item("phi", PyArray1::from_iter(py, t.iter().map(|x| x.phi)))?;
    tr.set_item("x", PyArray1::from_iter(py, t.iter().map(|x| x.x)))?;
    tr.set_item("y", PyArray1::from_iter(py, t.iter().map(|x| x.y)))?;
    d.set_item("transitions", tr)?;
    d.set_item(
        "histogram",
        PyArray1::from_iter(py, p.histogram.iter().map(|&c| c as i64)),
    )?;
    let msd = PyDict::new(py);
    let m = &p.msd_without_fit;
    msd.set_item("t", PyArray1::from_iter(py, m.iter().map(|r| r.t)))?;
    msd.set_item("msd", PyArray1::from_iter(py, m.iter().map(|r| r.msd)))?;
    msd.set_item(
        "pairs",
        PyArray1::from_iter(py, m.iter().map(|r| r.pairs as i64)),
    )?;
    d.set_item("msd_without_fit", msd)?;
    match &p.kymograph {
        Some(k) => {
            let kd = PyDict::new(py);
            kd.set_item(
                "values",
                array_out(py, numpy::Ix2(k.rows, k.cols), k.values.clone()),
            )?;
            kd.set_item("t_extent", k.t_extent)?;
            kd.set_item("frames_per_column", k.frames_per_column)?;
            d.set_item("kymograph", kd)?;
        }
        None => d.set_item("kymograph", py.None())?,
    }
    let marks = PyDict::new(py);
    let km = &p.kink_marks;
    marks.set_item("t", PyArray1::from_iter(py, km.iter().map(|m| m.0)))?;
    marks.set_item(
        "ring",
        PyArray1::from_iter(py, km.iter().map(|m| m.1 as i64)),
    )?;
    marks.set_item(
        "sign",
        PyArray1::from_iter(py, km.iter().map(|m| i64::from(m.2))),
    )?;
    d.set_item("kink_marks", marks)?;
    d.set_item("kink_track_frames", p.kink_track_frames)?;
    Ok(d)
}

/// `polytube.analyze`'s work: the report (parsed `analysis.json`), the figures' data and
/// the printed summary. With `out`, `analysis.json` is written there; with `figures`,
/// also the CLI's figures (polytube-viz, PNG and SVG), into `out` or, as `polytube
/// analyze` does, the first directory's `analysis/`, and the report lists them.
#[pyfunction]
#[pyo3(signature = (dirs, skip=None, fit_range=None, bins=50, kink_threshold=None, kink_orientation="classified", out=None, figures=false))]
#[allow(clippy::too_many_arguments)]
pub fn _analyze<'py>(
    py: Python<'py>,
    dirs: Vec<PathBuf>,
    skip: Option<u64>,
    fit_range: Option<(f64, f64)>,
    bins: i64,
    kink_threshold: Option<f64>,
    kink_orientation: &str,
    out: Option<PathBuf>,
    figures: bool,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>, String)> {
    let defaults = AnalysisOptions::default();
    let opts = AnalysisOptions {
        skip,
        fit_range,
        bins: usize::try_from(bins).map_err(|_| {
            bad(format!(
                "bins = {bins}: expected an integer from 7 to {}",
                polytube_runs::analysis::MAX_BINS
            ))
        })?,
        kink_threshold: kink_threshold.unwrap_or(defaults.kink_threshold),
        kink_orientation: match kink_orientation {
            "classified" => KinkOrientation::Classified,
            "weighted" => KinkOrientation::Weighted,
            other => {
                return Err(bad(format!(
                    "kink_orientation = {other:?}: expected \"classified\" or \"weighted\""
                )))
            }
        },
    };
    let text = py
        .detach(|| -> anyhow::Result<(String, PlotData, String)> {
            opts.validate()?;
            let set = analysis::discover(&dirs)?;
            let mut result = analysis::analyze(&set, &opts)?;
            if figures {
                let out = match &out {
                    Some(d) => d.clone(),
                    None => dirs
                        .first()
                        .map(|d| d.join("analysis"))
                        .unwrap_or_else(|| PathBuf::from("analysis")),
                };
                polytube_viz::analysis_plots::write_outputs(&mut result, &out)?;
            } else if let Some(out) = &out {
                analysis::write_report(&mut result, out, Vec::new(), Vec::new())?;
            }
            let summary = crate::runs::pythonic(&analysis::summary_text(&result.report));
            Ok((
                serde_json::to_string(&result.report)?,
                result.plots,
                summary,
            ))
        })
        .map_err(|e| run_err(&e))?;
    let (json, plots, summary) = text;
    Ok((json_loads(py, &json)?, plots_dict(py, &plots)?, summary))
}
