//! The numbers the figures read out of an analysis report, and the library's rotor laws
//! applied to them (never written again here): the scaled mobility D̃ and the slowing
//! I0(ΔE/2kT)⁻² a barrier predicts, both by [`rotor::scaled_mobility`].

use polytube_analysis::theory::rotor;
use polytube_runs::analysis::Measured;

/// A measured number as (value, SE) for the plots, CSV cells and `[value, SE]` pairs of
/// the summaries, NaN (a gap; `null` in JSON) for what is missing.
pub(crate) fn val(m: &Option<Measured>) -> (f64, f64) {
    m.map_or((f64::NAN, f64::NAN), |m| (m.value, m.se_or_nan()))
}

/// A measured number as the summaries' `[value, SE]`, `null` for what is missing.
pub(crate) fn pair_json(m: &Option<Measured>) -> serde_json::Value {
    let (v, e) = val(m);
    let finite = |x: f64| x.is_finite().then_some(x);
    serde_json::json!([finite(v), finite(e)])
}

/// The paper's scaled mobility D̃ = D_φ/kT · I0(ΔE/2kT)² of a D_φ (rad²/τ, or its SE:
/// D̃ is linear in D_φ), by the library's [`rotor::scaled_mobility`]; NaN where that is
/// undefined (a missing D_φ or ΔE, ΔE < 0, kT ≤ 0).
pub(crate) fn scaled_mobility(d_phi: f64, barrier: f64, kt: f64) -> f64 {
    rotor::scaled_mobility(d_phi, barrier, kt).unwrap_or(f64::NAN)
}

/// I0(ΔE/2kT)⁻², the rigid rotor's D_φ/D_φ0 under a barrier ΔE: the mobility D_φ/kT over
/// its scaled D̃ ([`scaled_mobility`] of D_φ = kT); NaN where that is undefined.
pub(crate) fn barrier_slowdown(barrier: f64, kt: f64) -> f64 {
    1.0 / scaled_mobility(kt, barrier, kt)
}
