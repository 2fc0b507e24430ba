//! Warnings about numbers that the data cannot support, added to the report's `warnings`
//! (the numbers themselves are never changed):
//!
//! - too few barrier crossings for V(φ) and ΔE ([`barrier_crossings`]);
//! - too short a run for D_φ: the MSD never leaves a well ([`short_for_diffusion`]);
//! - no confostack in the frames: V(φ) and D_φ then describe a cylinder's wobble
//!   ([`no_confostack`]);
//! - replicas in different conformational states pooled ([`mixed_states`]);
//! - the equilibration not over: the total energy still drifts ([`energy_drift`]);
//! - runs under a bias on φ (an umbrella window): every number describes the biased
//!   ensemble ([`biased`]).

use super::report::{ConformationReport, DiffusionReport, ReplicaReport};
use super::summary::significant;
use polytube_analysis::observables::stats::{block_means, mean_se, Measured};
use polytube_core::bias::{BiasKind, BiasParams};

/// Crossings between minima of V per minimum of the full turn (P minima) below which
/// V(φ) and ΔE are flagged.
pub(super) const CROSSINGS_PER_MINIMUM: usize = 3;

/// How many squared periods (2π/P)² the MSD must reach for D_φ to be a diffusion over the
/// barriers rather than inside one well.
pub(super) const PERIODS_SQUARED: f64 = 3.0;

/// Largest fraction of confoplex (partial or full) rings that still counts as "no
/// confostack".
pub(super) const CONFOSTACK_FRACTION: f64 = 0.05;

/// Difference in any ring fraction above which two replicas are in different states.
pub(super) const STATE_DIFFERENCE: f64 = 0.5;

/// Standard errors of the difference between the halves' mean energies above which the
/// energy is drifting.
pub(super) const DRIFT_SIGMAS: f64 = 3.0;

/// Crossings of the unwrapped `phi` between minima of V (at `phase_min + k·period`), and
/// the number of distinct minima visited. A series is in the well of minimum k when it
/// is within a quarter period of it; a crossing is a move from one well to another
/// (however long it lingers near the maximum in between).
pub(super) fn barrier_crossings(phi: &[f64], phase_min: f64, period: f64) -> (usize, usize) {
    let mut visited = std::collections::BTreeSet::new();
    let mut current: Option<i64> = None;
    let mut crossings = 0;
    for &p in phi {
        let x = (p - phase_min) / period;
        let k = x.round();
        if (x - k).abs() > 0.25 || !k.is_finite() {
            continue;
        }
        let k = k as i64;
        visited.insert(k);
        if current.is_some_and(|c| c != k) {
            crossings += 1;
        }
        current = Some(k);
    }
    (crossings, visited.len())
}

/// The warning for V(φ) and ΔE when the φ series cross between minima fewer than
/// [`CROSSINGS_PER_MINIMUM`] times per minimum of the turn (3P crossings in all).
pub(super) fn few_crossings(crossings: usize, distinct: usize, p: usize) -> Option<String> {
    let needed = CROSSINGS_PER_MINIMUM * p;
    (crossings < needed).then(|| {
        format!(
            "V(phi) and Delta E rest on {crossings} crossing(s) of phi between minima of V \
             ({distinct} distinct minima visited), fewer than {CROSSINGS_PER_MINIMUM} per \
             minimum of the turn ({needed} for P = {p}): the histogram has not sampled the \
             barrier and Delta E cannot be trusted; run longer or pool more replicas"
        )
    })
}

/// The warning for D_φ when the run is shorter than a few hops between wells: the MSD at
/// its longest lag below [`PERIODS_SQUARED`]·(2π/P)², or the longest series (`longest`, τ,
/// from its first analysed row to its last) shorter than that many hop times
/// (2π/P)²/(2D). It names the reasons that hold, and asks for a length longer than the run.
pub(super) fn short_for_diffusion(
    d: &DiffusionReport,
    longest: f64,
    period: f64,
) -> Option<String> {
    let dphi = d.d_phi?.value;
    let msd_reached = d.curve.iter().map(|r| r.msd).fold(f64::NAN, f64::max);
    let p2 = period * period;
    let msd_needed = PERIODS_SQUARED * p2;
    let hop = p2 / (2.0 * dphi);
    let time_needed = PERIODS_SQUARED * hop;
    let short_msd = msd_reached.is_finite() && msd_reached < msd_needed;
    let short_time = dphi > 0.0 && longest < time_needed;
    if !(short_msd || short_time) {
        return None;
    }
    let sig = |x: f64| significant(x, 3);
    let mut why = Vec::new();
    if short_msd {
        why.push(format!(
            "the MSD reaches {} rad^2 at its longest lag (needed: {PERIODS_SQUARED} (2 pi/P)^2 = {} rad^2)",
            sig(msd_reached),
            sig(msd_needed)
        ));
    }
    if short_time {
        why.push(format!(
            "the longest replica spans {} tau, less than {PERIODS_SQUARED} hops of (2 pi/P)^2/(2 D_phi) = {} tau",
            sig(longest),
            sig(hop)
        ));
    }
    let advice = if short_time {
        format!("run at least {} tau", sig(time_needed))
    } else {
        format!(
            "run longer than the {} tau of the longest replica",
            sig(longest)
        )
    };
    Some(format!(
        "D_phi comes from a run shorter than a few rotational hops: {}: the fit may measure \
         the wobble inside one well, not the diffusion over the barriers; {advice}",
        why.join(", and ")
    ))
}

/// The warning when (almost) no ring of any frame is a confoplex: below
/// [`CONFOSTACK_FRACTION`] of the rings partial or full.
pub(super) fn no_confostack(c: &ConformationReport) -> Option<String> {
    let f = |m: Option<Measured>| m.map_or(0.0, |m| m.value);
    let confoplex = f(c.fractions.partial) + f(c.fractions.full);
    (c.fractions.cylinder.is_some() && confoplex < CONFOSTACK_FRACTION).then(|| {
        format!(
            "no confostack in the frames: {:.2} % of the rings are confoplexes (partial or \
             full), the rest cylinders, so the tube is straight: V(phi)/Delta E and D_phi \
             describe the thermal wobble of a cylinder, not the rotation of a confostack, and \
             mean nothing for the lattice barrier",
            100.0 * confoplex
        )
    })
}

/// The warning when pooled replicas are in different conformational states: two of them
/// whose mean fractions of cylinder, partial or full rings differ by more than
/// [`STATE_DIFFERENCE`]. `states` holds each replica's directory and its fraction sums
/// and frames.
pub(super) fn mixed_states(states: &[(&str, [f64; 3], usize)]) -> Option<String> {
    let means: Vec<(&str, [f64; 3])> = states
        .iter()
        .filter(|s| s.2 > 0)
        .map(|&(d, sums, n)| (d, sums.map(|x| x / n as f64)))
        .collect();
    let differ = means.iter().enumerate().any(|(i, a)| {
        means[i + 1..]
            .iter()
            .any(|b| (0..3).any(|k| (a.1[k] - b.1[k]).abs() > STATE_DIFFERENCE))
    });
    differ.then(|| {
        let each: Vec<String> = means
            .iter()
            .map(|(d, f)| {
                format!(
                    "`{d}`: cylinder {:.2}, partial {:.2}, full {:.2}",
                    f[0], f[1], f[2]
                )
            })
            .collect();
        format!(
            "replicas in different conformational states are pooled (fractions of rings: {}): \
             the pooled D_phi, V(phi) and ring fractions average over different tubes; analyse \
             them apart",
            each.join("; ")
        )
    })
}

/// The means and SEs (batch means, 10 blocks each) of the total energy over the first and
/// second halves of `energy`; `None` with fewer than 20 finite values per half.
pub(super) fn halves(energy: &[f64]) -> Option<[Measured; 2]> {
    if energy.iter().any(|e| !e.is_finite()) {
        return None;
    }
    let mid = energy.len() / 2;
    let half = |xs: &[f64]| {
        let b = block_means(xs, 10).ok()?;
        let m = mean_se(&b).ok()?;
        (xs.len() >= 20).then_some(m)
    };
    Some([half(&energy[..mid])?, half(&energy[mid..])?])
}

/// The warning when a replica's total energy still drifts: the means of the two halves of
/// its analysed rows differ by more than [`DRIFT_SIGMAS`] of their combined SE.
pub(super) fn energy_drift(dir: &str, energy: &[f64]) -> Option<String> {
    let [a, b] = halves(energy)?;
    let ((m1, s1), (m2, s2)) = ((a.value, a.se?), (b.value, b.se?));
    let se = s1.hypot(s2);
    let sigmas = (m2 - m1).abs() / se;
    (sigmas > DRIFT_SIGMAS || (se == 0.0 && m1 != m2)).then(|| {
        format!(
            "`{dir}`: the total energy still drifts: {m1:.4} ± {s1:.2} kB·T0 over the first half \
             of the analysed rows, {m2:.4} ± {s2:.2} over the second ({sigmas:.1} SE apart): \
             the equilibration is not over, and every average mixes it in; pass a larger --skip \
             or run longer"
        )
    })
}

/// The warning for runs made under a restraint on φ (an umbrella window, `[bias]`): their
/// histogram of φ, V(φ), ΔE, D_φ and the transition states are those of the biased
/// ensemble, not of the tube.
pub(super) fn biased(bias: Option<&BiasParams>) -> Option<String> {
    let b = bias.filter(|b| b.kind == BiasKind::Umbrella && b.k > 0.0)?;
    Some(format!(
        "the runs carry a bias on phi (umbrella: k = {} kB·T0/rad², phi0 = {} rad): V(phi),          Delta E, D_phi and the transition states describe the restrained tube, not the free          one; join the windows of an umbrella plan with `polytube umbrella` for the unbiased          V(phi)",
        b.k, b.phi0
    ))
}

/// Everything the checks look at.
pub(super) struct Evidence<'a> {
    /// The runs' bias on φ, if any.
    pub bias: Option<&'a BiasParams>,
    /// The replicas (their directories).
    pub replicas: &'a [ReplicaReport],
    /// Per replica, its unwrapped φ series and total energies after the skip.
    pub series: Vec<(&'a [f64], &'a [f64])>,
    /// Protofilaments.
    pub p: usize,
    /// 2π/P.
    pub period: f64,
    /// Time between rows, τ.
    pub sample_dt: f64,
    /// The phase of the minimum of V, when there is a barrier estimate.
    pub phase_min: Option<f64>,
    /// The diffusion report.
    pub diffusion: Option<&'a DiffusionReport>,
    /// The conformation report.
    pub conformation: Option<&'a ConformationReport>,
    /// Per replica, its ring-fraction sums and frames (from the frame pass).
    pub replica_kinds: &'a [([f64; 3], usize)],
}

/// Every warning the checks raise, in a fixed order.
pub(super) fn warnings(ev: &Evidence) -> Vec<String> {
    let mut out = Vec::new();
    out.extend(biased(ev.bias));
    if let Some(phase_min) = ev.phase_min {
        let (mut c, mut d) = (0, 0);
        for (phi, _) in &ev.series {
            let (ci, di) = barrier_crossings(phi, phase_min, ev.period);
            c += ci;
            d = d.max(di);
        }
        out.extend(few_crossings(c, d, ev.p));
    }
    if let Some(diff) = ev.diffusion {
        // A series of n rows spans n − 1 sampling intervals.
        let longest = ev.series.iter().map(|s| s.0.len()).max().unwrap_or(0);
        let span = longest.saturating_sub(1) as f64 * ev.sample_dt;
        out.extend(short_for_diffusion(diff, span, ev.period));
    }
    if let Some(c) = ev.conformation {
        out.extend(no_confostack(c));
    }
    let states: Vec<(&str, [f64; 3], usize)> = ev
        .replica_kinds
        .iter()
        .zip(ev.replicas)
        .map(|(k, r)| (r.dir.as_str(), k.0, k.1))
        .collect();
    out.extend(mixed_states(&states));
    for (r, (_, e)) in ev.replicas.iter().zip(&ev.series) {
        out.extend(energy_drift(&r.dir, e));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{KindFractions, MsdRow, TwistReport};

    fn m(v: f64) -> Option<Measured> {
        Some(Measured {
            value: v,
            se: Some(0.01),
        })
    }

    #[test]
    fn crossings_count_moves_between_wells_not_visits_to_the_barrier() {
        let period = 0.5;
        // Minimum 0 → over the barrier to minimum 1 → back to 0; a trip to the barrier
        // top (0.25) and back is no crossing.
        let phi = [
            0.0, 0.1, 0.24, 0.26, 0.1, 0.0, 0.3, 0.45, 0.5, 0.3, 0.05, 0.0,
        ];
        assert_eq!(barrier_crossings(&phi, 0.0, period), (2, 2));
        // A phase of the minimum shifts the wells.
        assert_eq!(barrier_crossings(&[0.1, 0.6, 1.1], 0.1, period), (2, 3));
        assert_eq!(barrier_crossings(&[], 0.0, period), (0, 0));
    }

    #[test]
    fn few_crossings_warn_below_three_per_minimum_of_the_turn() {
        assert!(few_crossings(38, 5, 13).unwrap().contains("38 crossing"));
        assert!(few_crossings(39, 5, 13).is_none());
        assert!(few_crossings(0, 1, 11).is_some());
    }

    fn diffusion(d: f64, msd_max: f64) -> DiffusionReport {
        DiffusionReport {
            d_phi: m(d),
            mobility: m(d / 3.0),
            intercept: 0.0,
            fit_t_min: 1.0,
            fit_t_max: 10.0,
            fit_range_source: "",
            fit_lags: 3,
            blocks: 10,
            se_method: "",
            curve: vec![
                MsdRow {
                    t: 1.0,
                    msd: msd_max / 10.0,
                    pairs: 1,
                },
                MsdRow {
                    t: 10.0,
                    msd: msd_max,
                    pairs: 1,
                },
            ],
        }
    }

    #[test]
    fn a_run_shorter_than_a_few_hops_warns_for_d_phi() {
        let period = std::f64::consts::TAU / 13.0;
        let p2 = period * period;
        // D = 0.01: a hop takes p2/0.02 ≈ 11.7 τ.
        let hop = p2 / 0.02;
        assert!(short_for_diffusion(&diffusion(0.01, 10.0 * p2), 10.0 * hop, period).is_none());
        let w = short_for_diffusion(&diffusion(0.01, 1.0 * p2), 10.0 * hop, period).unwrap();
        assert!(w.contains("MSD reaches"), "{w}");
        assert!(short_for_diffusion(&diffusion(0.01, 10.0 * p2), 2.0 * hop, period).is_some());
    }

    #[test]
    fn the_short_run_warning_never_asks_for_less_than_the_run() {
        let period = std::f64::consts::TAU / 13.0;
        let p2 = period * period;
        // An 80 τ run whose MSD stays in one well, though D = 0.01 makes a hop ≈ 11.7 τ.
        let w = short_for_diffusion(&diffusion(0.01, 0.5 * p2), 80.0, period).unwrap();
        assert!(w.contains("MSD reaches 0.117 rad^2"), "{w}");
        assert!(
            w.ends_with("run longer than the 80.0 tau of the longest replica"),
            "{w}"
        );
        assert!(!w.contains("run at least"), "{w}");
        // Too short in time: the length asked for is longer than the run, in 3 figures.
        let w = short_for_diffusion(&diffusion(0.01, 10.0 * p2), 20.0, period).unwrap();
        assert!(w.contains("spans 20.0 tau"), "{w}");
        assert!(w.ends_with("run at least 35.0 tau"), "{w}");
        assert!(!w.contains("MSD reaches"), "{w}");
    }

    fn conformation(cyl: f64, partial: f64, full: f64) -> ConformationReport {
        ConformationReport {
            s_curved: -0.59,
            frames: 10,
            fractions: KindFractions {
                cylinder: m(cyl),
                partial: m(partial),
                full: m(full),
            },
            curved_per_ring: m(0.0),
            zigzag: None,
            twist: TwistReport {
                mean_slope: None,
                mean_abs_slope: None,
                pitch_rings: None,
                handedness: None,
                frames_with_twist: 0,
                handedness_fractions: None,
            },
            coherence_length: None,
            coherence_fit_max_dn: None,
            correlation: Vec::new(),
            se_method: "",
        }
    }

    #[test]
    fn all_cylinders_warn_that_there_is_no_confostack() {
        let w = no_confostack(&conformation(1.0, 0.0, 0.0)).unwrap();
        assert!(w.contains("no confostack") && w.contains("0.00 %"), "{w}");
        assert!(no_confostack(&conformation(0.98, 0.02, 0.0)).is_some());
        assert!(no_confostack(&conformation(0.05, 0.95, 0.0)).is_none());
        assert!(no_confostack(&conformation(0.0, 0.0, 1.0)).is_none());
    }

    #[test]
    fn replicas_in_different_states_warn_when_pooled() {
        // 20 frames each: one all cylinder, one with 19 of 20 rings partial.
        let cyl = ("a", [20.0, 0.0, 0.0], 20);
        let partial = ("b", [1.0, 19.0, 0.0], 20);
        let w = mixed_states(&[cyl, partial]).unwrap();
        assert!(
            w.contains("`a`: cylinder 1.00") && w.contains("partial 0.95"),
            "{w}"
        );
        assert!(mixed_states(&[cyl, ("c", [18.0, 2.0, 0.0], 20)]).is_none());
        assert!(mixed_states(&[cyl]).is_none());
        // A replica without frames is left out.
        assert!(mixed_states(&[cyl, ("d", [0.0; 3], 0)]).is_none());
    }

    #[test]
    fn a_drifting_energy_warns_and_a_stationary_one_does_not() {
        // Stationary: a deterministic zigzag around 100.
        let flat: Vec<f64> = (0..400)
            .map(|i| 100.0 + if i % 2 == 0 { 1.0 } else { -1.0 } * (i % 7) as f64)
            .collect();
        assert!(energy_drift("r", &flat).is_none());
        // Drifting: the same plus a ramp of 10 over the rows.
        let relaxing: Vec<f64> = flat
            .iter()
            .enumerate()
            .map(|(i, e)| e + 10.0 * i as f64 / 400.0)
            .collect();
        let w = energy_drift("r", &relaxing).unwrap();
        assert!(w.contains("still drifts"), "{w}");
        // Too few rows, or energies missing from the file: no verdict.
        assert!(energy_drift("r", &relaxing[..30]).is_none());
        assert!(energy_drift("r", &[f64::NAN; 400]).is_none());
    }

    #[test]
    fn a_biased_run_warns_and_a_free_one_does_not() {
        assert!(biased(None).is_none());
        let off = BiasParams {
            kind: BiasKind::None,
            ..BiasParams::default()
        };
        assert!(biased(Some(&off)).is_none());
        let window = BiasParams::umbrella(120.0, 0.25);
        let w = biased(Some(&window)).expect("a warning");
        assert!(w.contains("k = 120") && w.contains("phi0 = 0.25"), "{w}");
        assert!(w.contains("polytube umbrella"), "{w}");
    }
}
