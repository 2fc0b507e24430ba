//! What the figures of the clamped tube beyond the paper (cooperativity, regime) share:
//! the paper's numbers they are drawn against, and the numbers they read of each point.

use super::measured::{barrier_slowdown, val};
use super::num;
use polytube_runs::analysis::{Measured, Report};
use polytube_viz::plot::Series;
use serde_json::{json, Value};

/// The paper's kink density P1 (Sec. IV A 2).
pub(crate) const PAPER_P1: f64 = 0.018;
/// The paper's excess of kinks at the transition over all frames (Sec. IV A 4).
pub(crate) const PAPER_RATIO: f64 = 3.0;
/// The paper's barrier ΔE (Sec. IV B 2).
pub(crate) const PAPER_BARRIER: f64 = 12.5;

/// The paper's numbers, for a figure's `summary.json`.
pub(crate) fn paper_json() -> Value {
    json!({"p1": PAPER_P1, "transition_over_all": PAPER_RATIO, "delta_e": PAPER_BARRIER})
}

/// A paper's value `y` as a dashed line across the range of `xs`.
pub(crate) fn paper_line(name: &str, xs: &[f64], y: f64) -> Series {
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &m| {
            (a.min(m), b.max(m))
        });
    Series::dashed(name, vec![lo, hi], vec![y, y]).with_color([20, 20, 20])
}

/// What the clamped-tube figures (cooperativity, regime) read of one point: the counted
/// kinks, the barrier by V(φ) and by the deflection, and the mobility over the rigid
/// rotor's beside the slowing the V(φ) barrier predicts, each `None` when the report has
/// none (read as NaN by [`val`]).
pub(crate) struct ClampedPoint {
    pub p1: Option<Measured>,
    pub mean_kinks: Option<Measured>,
    pub transition_over_all: Option<Measured>,
    pub delta_e_v: Option<Measured>,
    pub delta_e_deflection: Option<Measured>,
    pub mobility_over_rotor: Option<Measured>,
    /// kT of the point.
    pub kt: f64,
}

impl ClampedPoint {
    /// The CSV columns of [`ClampedPoint::kink_and_barrier_cells`].
    pub(crate) const COLUMNS: [&'static str; 8] = [
        "P1",
        "se",
        "transition_over_all",
        "se",
        "delta_E_V",
        "se",
        "delta_E_deflection",
        "se",
    ];

    pub(crate) fn of(r: &Report) -> ClampedPoint {
        let k = r.kinks.as_ref();
        let mob = r.diffusion.as_ref().and_then(|d| d.mobility);
        let (rot, _) = val(&r.rotor.as_ref().and_then(|x| x.d_tilde0));
        ClampedPoint {
            p1: k.and_then(|k| k.all.p1),
            mean_kinks: k.and_then(|k| k.all.mean_kinks),
            transition_over_all: k.and_then(|k| k.transition_to_all),
            delta_e_v: r.barrier.as_ref().and_then(|b| b.delta_e),
            delta_e_deflection: r.kink_density.as_ref().and_then(|k| k.delta_e),
            mobility_over_rotor: mob.map(|m| m.over(rot)),
            kt: r.inputs.dynamics.t,
        }
    }

    /// P1, the transitions' kinks over all frames' and the barriers by V(φ) and by the
    /// deflection, each value and SE: the cells under [`ClampedPoint::COLUMNS`].
    pub(crate) fn kink_and_barrier_cells(&self) -> [String; 8] {
        let (p1, tr) = (val(&self.p1), val(&self.transition_over_all));
        let (v, d) = (val(&self.delta_e_v), val(&self.delta_e_deflection));
        [p1.0, p1.1, tr.0, tr.1, v.0, v.1, d.0, d.1].map(num)
    }

    /// The same numbers for a figure's `summary.json`: `p1`, `transition_over_all`,
    /// `delta_e_v` and `delta_e_deflection`, each [value, SE], added to `point`.
    pub(crate) fn add_kink_and_barrier_json(&self, point: &mut Value) {
        if let (Value::Object(o), Value::Object(more)) = (
            point,
            json!({
                "p1": val(&self.p1),
                "transition_over_all": val(&self.transition_over_all),
                "delta_e_v": val(&self.delta_e_v),
                "delta_e_deflection": val(&self.delta_e_deflection),
            }),
        ) {
            o.extend(more);
        }
    }

    /// [`barrier_slowdown`] of a barrier at this point's kT.
    pub(crate) fn expected_slowdown(&self, barrier: f64) -> f64 {
        barrier_slowdown(barrier, self.kt)
    }
}
