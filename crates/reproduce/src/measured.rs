//! The numbers the figures read out of an analysis report, and the library's rotor laws
//! applied to them (never written again here): the scaled mobility D̃ and the slowing
//! I0(ΔE/2kT)⁻² a barrier predicts, both by [`rotor::scaled_mobility`].

use polytube_analysis::theory::rotor;
use polytube_runs::analysis::{Measured, Report};

/// A measured number as (value, SE), NaN for what is missing.
pub(crate) fn val(m: &Option<Measured>) -> (f64, f64) {
    match m {
        Some(m) => (m.value, m.se.unwrap_or(f64::NAN)),
        None => (f64::NAN, f64::NAN),
    }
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

/// What the clamped-tube figures (cooperativity, regime) read of one point: the counted
/// kinks, the barrier by V(φ) and by the deflection, and the mobility over the rigid
/// rotor's beside the slowing the V(φ) barrier predicts, each (value, SE).
pub(crate) struct ClampedPoint {
    pub p1: (f64, f64),
    pub mean_kinks: (f64, f64),
    pub transition_over_all: (f64, f64),
    pub delta_e_v: (f64, f64),
    pub delta_e_deflection: (f64, f64),
    pub mobility_over_rotor: (f64, f64),
    /// kT of the point.
    pub kt: f64,
}

impl ClampedPoint {
    pub(crate) fn of(r: &Report) -> ClampedPoint {
        let k = r.kinks.as_ref();
        let (mob, mob_se) = val(&r.diffusion.as_ref().and_then(|d| d.mobility));
        let (rot, _) = val(&r.rotor.as_ref().and_then(|x| x.d_tilde0));
        ClampedPoint {
            p1: val(&k.and_then(|k| k.all.p1)),
            mean_kinks: val(&k.and_then(|k| k.all.mean_kinks)),
            transition_over_all: val(&k.and_then(|k| k.transition_to_all)),
            delta_e_v: val(&r.barrier.as_ref().and_then(|b| b.delta_e)),
            delta_e_deflection: val(&r.kink_density.as_ref().and_then(|k| k.delta_e)),
            mobility_over_rotor: (mob / rot, mob_se / rot),
            kt: r.inputs.dynamics.t,
        }
    }

    /// [`barrier_slowdown`] of a barrier at this point's kT.
    pub(crate) fn expected_slowdown(&self, barrier: f64) -> f64 {
        barrier_slowdown(barrier, self.kt)
    }
}
