//! Exact answers for the checks of the V(φ) estimators, shared by this crate's tests and
//! its dependents' (the `testing` feature): the wells and saddles of a known V over the
//! whole turn, and the comparison of an estimate's with them.

use crate::observables::stats::wrap_period;
use crate::observables::Well;
use std::f64::consts::TAU;

/// Positions (rad) and values of extremes.
pub type Points = Vec<(f64, f64)>;

/// The wells and saddles of `v` over the turn, P of each: well m the minimum over the
/// period centred on 2πm/P, saddle m the maximum over the one centred on 2π(m + ½)/P, each
/// from `grid` points; positions in [0, 2π), values above the lowest well.
pub fn exact_turn_extremes(v: impl Fn(f64) -> f64, p: usize, grid: usize) -> (Points, Points) {
    let period = TAU / p as f64;
    let extreme = |centre: f64, sign: f64| {
        (0..grid)
            .map(|i| centre + period * (i as f64 / grid as f64 - 0.5))
            .map(|x| (x.rem_euclid(TAU), v(x)))
            .min_by(|a, b| (sign * a.1).total_cmp(&(sign * b.1)))
            .expect("a grid of at least one point")
    };
    let mut wells: Points = (0..p).map(|m| extreme(m as f64 * period, 1.0)).collect();
    let mut saddles: Points = (0..p)
        .map(|m| extreme((m as f64 + 0.5) * period, -1.0))
        .collect();
    let lo = wells.iter().map(|w| w.1).fold(f64::INFINITY, f64::min);
    for e in wells.iter_mut().chain(saddles.iter_mut()) {
        e.1 -= lo;
    }
    (wells, saddles)
}

/// Asserts that the estimated extremes `found` match `truth` (values times `scale`):
/// each value within 4 of its SE, each position within 4 of its SE and a tenth of the
/// bin width `h`, positions in [0, 2π). Prints each comparison.
pub fn assert_extremes_match(found: &[Well], truth: &[(f64, f64)], scale: f64, h: f64) {
    assert_eq!(found.len(), truth.len(), "number of extremes");
    for (m, (f, t)) in found.iter().zip(truth).enumerate() {
        let dv = f.v.value - scale * t.1;
        let dp = wrap_period(f.phase.value - t.0, TAU);
        let (sv, sp) = (f.v.se.expect("an SE of V"), f.phase.se.expect("an SE of φ"));
        eprintln!(
            "  {m}: φ {:.4} ± {sp:.4} (exact {:.4}), V {:.4} ± {sv:.4} (exact {:.4})",
            f.phase.value,
            t.0,
            f.v.value,
            scale * t.1
        );
        assert!(
            (0.0..TAU).contains(&f.phase.value),
            "{m}: φ {}",
            f.phase.value
        );
        assert!(dv.abs() <= 4.0 * sv + 1e-12, "{m}: V off by {dv} ± {sv}");
        assert!(dp.abs() < 4.0 * sp + 0.1 * h, "{m}: φ off by {dp} ± {sp}");
    }
}
