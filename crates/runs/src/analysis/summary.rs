//! The short human summary that `polytube analyze` prints.

use super::report::{Measured, Report};
use polytube_analysis::observables::Well;

/// `x` with `digits` significant digits: fixed notation between 10⁻³ and 10⁵, else
/// scientific.
pub(super) fn significant(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let e = x.abs().log10().floor() as i32;
    if (-3..5).contains(&e) {
        let decimals = (digits as i32 - 1 - e).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.*e}", digits.saturating_sub(1))
    }
}

/// A short human summary of the report (what `polytube analyze` prints without `--json`).
pub fn summary_text(r: &Report) -> String {
    use std::fmt::Write as _;
    let m = |v: &Option<Measured>| match v {
        Some(Measured {
            value,
            se: Some(se),
        }) => format!("{} ± {}", significant(*value, 4), significant(*se, 2)),
        Some(Measured { value, se: None }) => format!("{} (no SE)", significant(*value, 4)),
        None => "n/a".into(),
    };
    let why = |key: &str| {
        r.unavailable
            .get(key)
            .map(|s| format!(" ({s})"))
            .unwrap_or_default()
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} run(s): P = {}, N = {}, T = {}; {} time-series samples (every {} tau), {} frames; skipped {} steps",
        r.inputs.replicas.len(),
        r.inputs.model.p,
        r.inputs.model.n,
        r.inputs.dynamics.t,
        r.samples.timeseries,
        r.inputs.sample_dt,
        r.samples.frames,
        r.inputs
            .replicas
            .iter()
            .map(|x| x.skip_steps.to_string())
            .collect::<Vec<_>>()
            .join("/")
    );
    match &r.diffusion {
        Some(d) => {
            let _ = writeln!(
                s,
                "D_phi = {} rad^2/tau (fit {:.4}..{:.4} tau); D_phi/kT = {}",
                m(&d.d_phi),
                d.fit_t_min,
                d.fit_t_max,
                m(&d.mobility)
            );
        }
        None => {
            let _ = writeln!(s, "D_phi: n/a{}", why("diffusion"));
        }
    }
    match &r.barrier {
        Some(b) => {
            let _ = writeln!(
                s,
                "barrier: Delta E = {} ({} kT); min at {} periods, max at {} periods from a protofilament",
                m(&b.delta_e),
                m(&b.delta_e_kt),
                m(&b.phase_min_periods),
                m(&b.phase_max_periods)
            );
        }
        None => {
            let _ = writeln!(s, "barrier: n/a{}", why("barrier"));
        }
    }
    if r.inputs.model.start > 0 {
        match &r.barrier_turn {
            Some(b) => {
                let list = |ws: &[Well]| {
                    ws.iter()
                        .map(|w| format!("{} at {} rad", m(&Some(w.v)), m(&Some(w.phase))))
                        .collect::<Vec<_>>()
                        .join("; ")
                };
                let _ = writeln!(
                    s,
                    "barrier over the turn: Delta E = {} ({} kT)",
                    m(&b.delta_e),
                    m(&b.delta_e_kt)
                );
                let _ = writeln!(s, "  wells (V above the lowest): {}", list(&b.wells));
                let _ = writeln!(s, "  saddles: {}", list(&b.saddles));
            }
            None => {
                let _ = writeln!(s, "barrier over the turn: n/a{}", why("barrier_turn"));
            }
        }
    }
    if let Some(t) = &r.transitions {
        let _ = writeln!(
            s,
            "transition states: {} frames, {} time-series rows",
            t.frames, t.timeseries_rows
        );
    }
    match &r.curvature {
        Some(c) => {
            let _ = writeln!(
                s,
                "kappa = {} 1/d (quadratic fit {})",
                m(&c.kappa),
                m(&c.kappa_quadratic)
            );
        }
        None => {
            let _ = writeln!(s, "kappa: n/a{}", why("curvature"));
        }
    }
    if let Some(d) = &r.deflection {
        let _ = writeln!(
            s,
            "max sqrt<y^2>: all {}, transition {}, model {}",
            m(&d.all.max),
            m(&d.transition.as_ref().and_then(|t| t.max)),
            m(&d.model.as_ref().and_then(|t| t.max))
        );
    }
    match &r.kink_density {
        Some(k) => {
            let _ = writeln!(
                s,
                "kink density: P = {}, P1 = {}, Delta E = {}{}",
                m(&k.p),
                m(&k.p1),
                m(&k.delta_e),
                if k.p1.is_none() {
                    why("kink_density.p1")
                } else {
                    String::new()
                }
            );
        }
        None => {
            let _ = writeln!(s, "kink density: n/a{}", why("kink_density"));
        }
    }
    match &r.kinks {
        Some(k) => {
            let _ = writeln!(
                s,
                "kinks counted: <K> = {}, P = {}, P1 = {}, Delta E(P1) = {}; at transitions <K> = {} \
                 ({} x all)",
                m(&k.all.mean_kinks),
                m(&k.all.p),
                m(&k.all.p1),
                m(&k.delta_e),
                m(&k.transition.as_ref().and_then(|t| t.mean_kinks)),
                m(&k.transition_to_all)
            );
        }
        None => {
            let _ = writeln!(s, "kinks counted: n/a{}", why("kinks"));
        }
    }
    if let Some(c) = &r.conformation {
        let _ = writeln!(
            s,
            "rings: cylinder {}, partial {}, full {}; curved hinges/ring {}; neighbour alignment \
             <cos(psi_n+1 - psi_n)> = {} (+1: aligned, as in an arc; -1: a perfect zigzag); \
             twist {} rad/ring ({}), coherence length {} rings",
            m(&c.fractions.cylinder),
            m(&c.fractions.partial),
            m(&c.fractions.full),
            m(&c.curved_per_ring),
            m(&c.zigzag),
            m(&c.twist.mean_slope),
            c.twist.handedness.unwrap_or("n/a"),
            m(&c.coherence_length)
        );
    }
    match (&r.rotor, &r.scaled_mobility) {
        (Some(ro), sm) => {
            let _ = writeln!(
                s,
                "rigid rotor: D_phi0 = {}, D_phi0/kT = {}; measured D_tilde = {} (ratio {})",
                m(&ro.d_phi0),
                m(&ro.d_tilde0),
                m(&sm.as_ref().and_then(|x| x.d_tilde)),
                m(&sm.as_ref().and_then(|x| x.ratio_to_rotor))
            );
        }
        (None, _) => {
            let _ = writeln!(s, "rigid rotor: n/a{}", why("rotor"));
        }
    }
    for w in &r.warnings {
        let _ = writeln!(s, "warning: {w}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(significant(0.012345, 2), "0.012");
        assert_eq!(significant(123.456, 4), "123.5");
        assert_eq!(significant(1.5e-7, 2), "1.5e-7");
        assert_eq!(significant(0.0, 3), "0");
    }
}
