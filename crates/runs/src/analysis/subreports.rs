//! The reports computed from other reports and the frame pass: the kink density inferred
//! from the deflection, the confostack-kinks counted on the lattice, the conformational
//! state, the rigid rotor and the scaled mobility.

use super::frames::FramePass;
use super::propagate;
use super::report::*;
use super::AnalysisOptions;
use polytube_analysis::observables::stats::BlockedStats;
use polytube_analysis::observables::{KinkAccumulator, KinkSummary};
use polytube_analysis::theory::{kink_density, rotor};

const CONFORMATION_SE: &str = "fractions and curved hinges per ring: batch means over blocks \
                               of frames; zigzag, twist and coherence length: delete-one-block \
                               jackknife over the same blocks";

pub(super) fn kink_density_report(
    deflection: &Option<DeflectionReport>,
    n: usize,
    kt: f64,
    notes: &mut Notes,
) -> Option<KinkDensityReport> {
    let Some(d) = deflection else {
        notes.miss(
            "kink_density",
            "needs the deflection (see unavailable.deflection)",
        );
        return None;
    };
    let (Some(all), Some(m)) = (d.all.max, d.model.as_ref().and_then(|m| m.max)) else {
        notes.miss(
            "kink_density",
            "needs max sqrt<y^2> of all frames and of the model (see unavailable.deflection)",
        );
        return None;
    };
    if m.value <= 0.0 {
        notes.miss("kink_density", "the model curve is zero");
        return None;
    }
    if kt <= 0.0 {
        notes.miss(
            "kink_density",
            "T = 0: the two-state kink probability is undefined",
        );
        return None;
    }
    let p = all.value / m.value;
    let p_se = match (all.se, m.se) {
        (Some(a), Some(b)) if all.value > 0.0 => {
            Some(p * ((a / all.value).powi(2) + (b / m.value).powi(2)).sqrt())
        }
        _ => None,
    };
    let p_meas = notes.measured(
        "kink_density.p",
        p,
        p_se,
        "max sqrt<y^2> or the model's maximum has no SE",
    );
    let sections = u32::try_from(n).unwrap_or(u32::MAX);
    if !(p > 0.0 && p < 1.0) {
        let reason = format!(
            "P = {p:.4} is not in (0, 1): the measured deflection is not below the single-kink \
             model's, so P1 and Delta E do not follow"
        );
        notes.miss("kink_density.p1", &reason);
        notes.miss("kink_density.delta_e", &reason);
        notes.miss("kink_density.delta_e_kt", &reason);
        notes.miss("kink_density.mean_kinks", &reason);
        return Some(KinkDensityReport {
            p: p_meas,
            p1: None,
            delta_e: None,
            delta_e_kt: None,
            mean_kinks: None,
        });
    }
    let at = |x: f64| kink_density::from_probability(x, sections, kt).ok();
    let Some(k) = at(p) else {
        notes.miss("kink_density.p1", "kink density inversion failed");
        return None;
    };
    let se_of = |f: &dyn Fn(&kink_density::KinkDensity) -> f64| {
        p_se.and_then(|s| propagate(|x| at(x).map(|k| f(&k)), p, s))
    };
    let reason = "P has no SE";
    Some(KinkDensityReport {
        p: p_meas,
        p1: notes.measured("kink_density.p1", k.p1, se_of(&|k| k.p1), reason),
        delta_e: notes.measured(
            "kink_density.delta_e",
            k.barrier,
            se_of(&|k| k.barrier),
            reason,
        ),
        delta_e_kt: notes.measured(
            "kink_density.delta_e_kt",
            k.barrier / kt,
            se_of(&|k| k.barrier / kt),
            reason,
        ),
        mean_kinks: notes.measured(
            "kink_density.mean_kinks",
            k.mean_kinks,
            se_of(&|k| k.mean_kinks),
            reason,
        ),
    })
}

/// The counts of `acc` under `key`; when there are none, the reason goes to `missing`
/// (the key of what is then null).
fn kink_counts(
    acc: &KinkAccumulator,
    key: &str,
    missing: &str,
    notes: &mut Notes,
) -> Option<(KinkCounts, KinkSummary)> {
    let s = match acc.summary() {
        Ok(s) => s,
        Err(e) => {
            notes.miss(missing, e);
            return None;
        }
    };
    let why = "fewer than two complete blocks of frames";
    let mut m = |name: &str, v: &Measured| notes.checked(&format!("{key}.{name}"), *v, why);
    let counts = KinkCounts {
        frames: s.frames,
        mean_kinks: m("mean_kinks", &s.mean_kinks),
        p: m("p", &s.probability_any),
        p1: s.p1.as_ref().and_then(|v| m("p1", v)),
        mean_abs_net: m("mean_abs_net", &s.mean_abs_net),
    };
    if s.p1.is_none() {
        notes.miss(&format!("{key}.p1"), "no frame has two oriented rings");
    }
    Some((counts, s))
}

pub(super) fn counted_kinks_report(
    pass: &FramePass,
    kt: f64,
    opts: &AnalysisOptions,
    notes: &mut Notes,
) -> Option<KinkReport> {
    let Some(acc) = &pass.kinks_all else {
        notes.miss(
            "kinks",
            "the hinge potential has no curved minimum: no hinge can be curved",
        );
        return None;
    };
    let (all, s) = kink_counts(acc, "kinks.all", "kinks", notes)?;
    let transition = match &pass.kinks_ts {
        Some(ts) if ts.frames() > 0 => {
            kink_counts(ts, "kinks.transition", "kinks.transition", notes)
        }
        _ => {
            notes.miss("kinks.transition", "no transition state among the frames");
            None
        }
    };
    let ratio = match (&transition, &all.mean_kinks) {
        (Some((t, _)), Some(a)) if a.value > 0.0 => t.mean_kinks.and_then(|tk| {
            let r = tk.value / a.value;
            let se = match (tk.se, a.se) {
                (Some(x), Some(y)) if tk.value > 0.0 => {
                    Some(r * ((x / tk.value).powi(2) + (y / a.value).powi(2)).sqrt())
                }
                _ => None,
            };
            notes.measured("kinks.transition_to_all", r, se, "a mean has no SE")
        }),
        _ => {
            notes.miss(
                "kinks.transition_to_all",
                "needs kinks at the transition states and in all frames",
            );
            None
        }
    };
    let (delta_e, delta_e_kt) = match all.p1 {
        Some(p1) if kt > 0.0 && p1.value > 0.0 && p1.value < 0.5 => {
            let de = kt * ((1.0 - p1.value) / p1.value).ln();
            let se = p1.se.map(|e| kt * e / (p1.value * (1.0 - p1.value)));
            (
                notes.measured("kinks.delta_e", de, se, "P1 has no SE"),
                notes.measured(
                    "kinks.delta_e_kt",
                    de / kt,
                    se.map(|e| e / kt),
                    "P1 has no SE",
                ),
            )
        }
        _ => {
            let reason = if kt <= 0.0 {
                "T = 0: the two-state kink probability is undefined".to_string()
            } else {
                format!(
                    "P1 = {} is not in (0, 1/2): no positive barrier follows",
                    all.p1.map_or("none".into(), |p| format!("{:.4}", p.value))
                )
            };
            notes.miss("kinks.delta_e", &reason);
            notes.miss("kinks.delta_e_kt", &reason);
            (None, None)
        }
    };
    let frames = s.frames.max(1) as f64;
    let per_ring_transition = transition.as_ref().map(|(_, ts)| {
        let n = ts.frames.max(1) as f64;
        ts.positions.iter().map(|&c| c as f64 / n).collect()
    });
    if per_ring_transition.is_none() {
        notes.miss(
            "kinks.per_ring_transition",
            "no kinks counted at the transition states (kinks.transition says why)",
        );
    }
    Some(KinkReport {
        threshold: opts.kink_threshold,
        orientation: opts.kink_orientation,
        all,
        transition: transition.map(|t| t.0),
        transition_to_all: ratio,
        delta_e,
        delta_e_kt,
        per_ring: s.positions.iter().map(|&c| c as f64 / frames).collect(),
        per_ring_transition,
    })
}

pub(super) fn conformation_report(
    s_curved: f64,
    s: &polytube_analysis::observables::ConfostackSummary,
    pass: &FramePass,
    notes: &mut Notes,
) -> ConformationReport {
    let blocks = "fewer than two complete blocks of frames";
    let frac =
        |notes: &mut Notes, key: &str, b: &BlockedStats| notes.checked(key, b.measured(), blocks);
    let fractions = KindFractions {
        cylinder: frac(notes, "conformation.fractions.cylinder", &pass.kinds[0]),
        partial: frac(notes, "conformation.fractions.partial", &pass.kinds[1]),
        full: frac(notes, "conformation.fractions.full", &pass.kinds[2]),
    };
    let curved_per_ring = frac(notes, "conformation.curved_per_ring", &pass.curved_per_ring);
    let no_pair = "no two neighbouring rings with a partial confoplex in any frame";
    let zigzag = match s.zigzag {
        Some(z) => notes.checked("conformation.zigzag", z, blocks),
        None => {
            notes.miss("conformation.zigzag", no_pair);
            None
        }
    };
    let twist_frames: usize = pass.handedness.iter().sum();
    let no_twist = "no frame has two rings with a partial confoplex";
    let mean_slope = match s.mean_slope {
        Some(v) => notes.checked("conformation.twist.mean_slope", v, blocks),
        None => {
            notes.miss("conformation.twist.mean_slope", no_twist);
            None
        }
    };
    let mean_abs_slope = match s.mean_abs_slope {
        Some(v) => notes.checked("conformation.twist.mean_abs_slope", v, blocks),
        None => {
            notes.miss("conformation.twist.mean_abs_slope", no_twist);
            None
        }
    };
    let pitch_rings = match mean_abs_slope {
        Some(m) if m.value > 1e-9 => {
            let tau = std::f64::consts::TAU;
            notes.measured(
                "conformation.twist.pitch_rings",
                tau / m.value,
                m.se.map(|se| tau * se / (m.value * m.value)),
                "the mean |slope| has no SE",
            )
        }
        Some(_) => {
            notes.miss(
                "conformation.twist.pitch_rings",
                "the stack is not twisted (|slope| = 0)",
            );
            None
        }
        None => {
            notes.miss("conformation.twist.pitch_rings", no_twist);
            None
        }
    };
    let handedness = match mean_slope {
        Some(Measured {
            value,
            se: Some(se),
        }) => Some(if value.abs() > 2.0 * se {
            if value > 0.0 {
                "right"
            } else {
                "left"
            }
        } else {
            "untwisted"
        }),
        Some(_) => {
            notes.miss(
                "conformation.twist.handedness",
                "the mean slope has no SE to judge its sign",
            );
            None
        }
        None => {
            notes.miss("conformation.twist.handedness", no_twist);
            None
        }
    };
    let handedness_fractions = if twist_frames > 0 {
        let f = |i: usize| pass.handedness[i] as f64 / twist_frames as f64;
        Some(HandednessFractions {
            right: f(0),
            left: f(1),
            untwisted: f(2),
        })
    } else {
        notes.miss("conformation.twist.handedness_fractions", no_twist);
        None
    };
    let coherence_length = match s.coherence_length {
        Some(l) => notes.checked(
            "conformation.coherence_length",
            l,
            "the jackknife needs two blocks with a defined coherence length",
        ),
        None => {
            notes.miss(
                "conformation.coherence_length",
                "C(dn) is not above 0.2 at dn = 1, or not positive and decaying on the fit range",
            );
            None
        }
    };
    if s.coherence_fit_max_dn.is_none() {
        notes.miss(
            "conformation.coherence_fit_max_dn",
            "no fit range: C(1) is not above 0.2 (or N = 1)",
        );
    }
    ConformationReport {
        s_curved,
        frames: s.frames as usize,
        fractions,
        curved_per_ring,
        zigzag,
        twist: TwistReport {
            mean_slope,
            mean_abs_slope,
            pitch_rings,
            handedness,
            frames_with_twist: twist_frames,
            handedness_fractions,
        },
        coherence_length,
        coherence_fit_max_dn: s.coherence_fit_max_dn,
        correlation: s
            .correlation
            .iter()
            .filter(|c| c.pairs > 0 && c.c.value.is_finite())
            .map(|c| CorrelationRow {
                dn: c.dn,
                c: Measured {
                    value: c.c.value,
                    se: c.c.se.filter(|v| v.is_finite()),
                },
                pairs: c.pairs,
            })
            .collect(),
        se_method: CONFORMATION_SE,
    }
}

pub(super) fn rotor_report(
    model: &polytube_core::ModelParams,
    dynamics: &polytube_core::DynamicsParams,
    kappa: Option<Measured>,
    barrier: Option<Measured>,
    notes: &mut Notes,
) -> Option<RotorReport> {
    let Some(k) = kappa else {
        notes.miss("rotor", "needs kappa (see unavailable.curvature)");
        return None;
    };
    let params = |kappa: f64, de: f64| rotor::RotorParams {
        kappa,
        sections: u32::try_from(model.n).unwrap_or(u32::MAX),
        temperature: dynamics.t,
        barrier: de.max(0.0),
        p: u32::try_from(model.p).unwrap_or(u32::MAX),
        gamma: dynamics.gamma,
        mass: dynamics.m,
    };
    let r = match rotor::rotor_diffusion(&params(k.value, 0.0)) {
        Ok(r) => r,
        Err(e) => {
            notes.miss("rotor", e);
            return None;
        }
    };
    let kt = dynamics.t;
    // D_φ0 ∝ κ⁻²: SE = 2 D σκ/κ.
    let d0_se = k.se.map(|s| 2.0 * r.d_phi0 * s / k.value);
    let kreason = "kappa has no SE";
    let d_phi0 = notes.measured("rotor.d_phi0", r.d_phi0, d0_se, kreason);
    let d_tilde0 = notes.measured(
        "rotor.d_tilde0",
        r.d_phi0 / kt,
        d0_se.map(|s| s / kt),
        kreason,
    );
    let d_phi_with_barrier = match barrier {
        None => {
            notes.miss(
                "rotor.d_phi_with_barrier",
                "needs Delta E (see unavailable.barrier)",
            );
            None
        }
        Some(de) => match rotor::rotor_diffusion(&params(k.value, de.value)) {
            Err(e) => {
                notes.miss("rotor.d_phi_with_barrier", e);
                None
            }
            Ok(rb) => {
                let f_k = |x: f64| {
                    rotor::rotor_diffusion(&params(x, de.value))
                        .ok()
                        .map(|r| r.d_phi)
                };
                let f_e = |x: f64| {
                    rotor::rotor_diffusion(&params(k.value, x))
                        .ok()
                        .map(|r| r.d_phi)
                };
                let se = match (k.se, de.se) {
                    (Some(sk), Some(se)) => {
                        let a = propagate(f_k, k.value, sk);
                        let b = propagate(f_e, de.value, se);
                        a.zip(b).map(|(a, b)| (a * a + b * b).sqrt())
                    }
                    _ => None,
                };
                notes.measured(
                    "rotor.d_phi_with_barrier",
                    rb.d_phi,
                    se,
                    "kappa or Delta E has no SE",
                )
            }
        },
    };
    Some(RotorReport {
        kappa: k.value,
        xi_perp: r.xi_perp,
        d_phi0,
        d_tilde0,
        d_phi_with_barrier,
    })
}

pub(super) fn scaled_report(
    d_phi: Option<Measured>,
    barrier: Option<Measured>,
    kt: f64,
    d_tilde0: Option<Measured>,
    notes: &mut Notes,
) -> Option<ScaledMobilityReport> {
    let (Some(d), Some(de)) = (d_phi, barrier) else {
        notes.miss(
            "scaled_mobility",
            "needs D_phi and Delta E (see unavailable.diffusion, unavailable.barrier)",
        );
        return None;
    };
    let f = |dv: f64, ev: f64| rotor::scaled_mobility(dv, ev.max(0.0), kt).ok();
    let Some(value) = f(d.value, de.value) else {
        notes.miss(
            "scaled_mobility",
            "D_tilde is undefined for these values (T = 0?)",
        );
        return None;
    };
    let se = match (d.se, de.se) {
        (Some(sd), Some(se)) => {
            let a = propagate(|x| f(x, de.value), d.value, sd);
            let b = propagate(|x| f(d.value, x), de.value, se);
            a.zip(b).map(|(a, b)| (a * a + b * b).sqrt())
        }
        _ => None,
    };
    let d_tilde = notes.measured(
        "scaled_mobility.d_tilde",
        value,
        se,
        "D_phi or Delta E has no SE",
    );
    let ratio_to_rotor = match (d_tilde, d_tilde0) {
        (Some(a), Some(b)) if b.value > 0.0 => {
            let r = a.value / b.value;
            let se = match (a.se, b.se) {
                (Some(sa), Some(sb)) => {
                    Some(r.abs() * ((sa / a.value).powi(2) + (sb / b.value).powi(2)).sqrt())
                }
                _ => None,
            };
            notes.measured(
                "scaled_mobility.ratio_to_rotor",
                r,
                se,
                "D_tilde or the rotor's D_phi0 has no SE",
            )
        }
        _ => {
            notes.miss(
                "scaled_mobility.ratio_to_rotor",
                "needs the rotor's D_phi0 (see unavailable.rotor)",
            );
            None
        }
    };
    Some(ScaledMobilityReport {
        d_tilde,
        ratio_to_rotor,
    })
}

// ---------------------------------------------------------------------------------------
// Output
