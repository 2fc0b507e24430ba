//! Confostack-kinks counted on the lattice (paper Sec. IV A 4 and IV B 2): where the
//! confostack steps from one protofilament to the next along the tube.
//!
//! The paper infers the kink density indirectly, from √⟨y²(s)⟩ of all frames over that of
//! a one-kink model (P ≈ 0.368, hence P₁ and ΔE). Here kinks are counted directly from the
//! hinge states of each frame:
//!
//! - the orientation ψ_n of every partial ring (the circular mean of its curved columns,
//!   [`crate::observables::conformation`]) is turned into a position along the
//!   circumference in protofilament spacings, m_n = ψ_n P/2π, unwrapped along n (each
//!   m_n the representative nearest the previous one); rings without an orientation
//!   (cylinder, full, no mean direction) are skipped, and the step across them counts as
//!   one step;
//! - the stack keeps a level, starting at the first oriented ring's m; a **kink** is
//!   where m moves 3/4 of a spacing or more away from the level, which then moves by one
//!   spacing in that direction (several kinks at one step if m jumped further). One hinge
//!   more or fewer at an edge of a confoplex moves its centre by half a spacing and is not
//!   a kink; the whole confoplex moved by one protofilament is. A kink's **sign** is +1
//!   when the stack turns towards growing ψ (counter-clockwise seen from +Z) as n grows;
//! - a kink and an opposite one-hinge change at an edge in the same ring move the centre
//!   by half a spacing only: such a kink is counted at the next ring where the confoplex
//!   is whole again (or missed if none follows), so on a lattice whose confoplexes often
//!   change width at one edge P₁ is a slight underestimate;
//! - per frame: the number of kinks K, their net sum, and the steps between consecutive
//!   oriented rings S. P₁ = K/S is the probability that a step carries a kink, the
//!   quantity of the paper's two-state formula P₁ = e^(−ΔE/kT)/(1 + e^(−ΔE/kT)), and
//!   P = Prob(K ≥ 1) its "at least one kink on the tube".
//!
//! The ring orientations come, by default, from the hinges classified curved (every one
//! of weight 1). [`KinkOrientation::Weighted`] weighs every hinge instead by how far it
//! is bent towards the curved minimum, clamp(s/s*, 0, 1), so that a hinge halfway between
//! the wells counts half: the orientation then moves continuously and the count depends
//! on the threshold, which measures how much the classification's sharp edge adds.
//!
//! [`KinkAccumulator`] averages these over frames with batch-means SEs over blocks of
//! consecutive frames, and keeps where the kinks were (a count per ring).

use polytube_core::Lattice;
use serde::Serialize;

use super::conformation::{check_hinge_sines, check_s_curved, ConfoplexKind, RingState};
use super::geometry::column_angle;
use super::stats::{BlockedStats, Measured};
use super::{ObservablesError, Result};

/// How far (in protofilament spacings) the stack must move from its level to make a kink,
/// by default. Any value in (1/2, 1] separates the half-spacing moves of one edge hinge
/// from a whole-confoplex move; [`check_threshold`] enforces that range.
pub const KINK_THRESHOLD: f64 = 0.75;

/// Checks a kink threshold: finite and in (1/2, 1].
pub fn check_threshold(threshold: f64) -> Result<()> {
    if threshold.is_finite() && threshold > 0.5 && threshold <= 1.0 {
        Ok(())
    } else {
        Err(ObservablesError::InvalidParameter {
            name: "kink threshold",
            reason: format!(
                "must lie in (0.5, 1] protofilament spacings (0.5 counts one edge hinge as a \
                 kink, above 1 a one-protofilament move is missed), got {threshold}"
            ),
        })
    }
}

/// Where the ring orientations that kinks are counted on come from.
#[derive(Serialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum KinkOrientation {
    /// The circular mean of the columns of the hinges classified curved.
    #[default]
    Classified,
    /// The mean of every column's direction weighted by clamp(s/s*, 0, 1), for the rings
    /// classified partial.
    Weighted,
}

/// `rings` (the states of `lattice`'s hinge rings) with the orientation of every partial
/// ring replaced by the weighted one ([`KinkOrientation::Weighted`]) of the hinge sines
/// `s2`, by hinge index.
pub fn weighted_orientations(
    rings: &[RingState],
    s2: &[f64],
    lattice: &Lattice,
    s_curved: f64,
) -> Result<Vec<RingState>> {
    if rings.len() != lattice.n {
        return Err(ObservablesError::WrongLength {
            what: "ring states",
            expected: lattice.n,
            got: rings.len(),
        });
    }
    check_hinge_sines(s2, lattice)?;
    check_s_curved(s_curved)?;
    Ok(rings
        .iter()
        .zip(lattice.hinge_rings())
        .map(|(r, ring)| {
            let mut out = *r;
            if r.kind == ConfoplexKind::Partial {
                let (mut sx, mut sy, mut w) = (0.0f64, 0.0f64, 0.0f64);
                for (j, &h) in ring.iter().enumerate() {
                    let wt = (s2[h as usize] / s_curved).clamp(0.0, 1.0);
                    let th = column_angle(lattice.p, j);
                    sx += wt * th.cos();
                    sy += wt * th.sin();
                    w += wt;
                }
                out.orientation = (w > 0.0 && sx.hypot(sy) > 1e-9 * w).then(|| sy.atan2(sx));
            }
            out
        })
        .collect())
}

/// One confostack-kink.
#[derive(Serialize, Debug, Clone, Copy, PartialEq, Eq)]
pub struct Kink {
    /// The ring at which the stack has arrived on its new protofilament (the upper ring of
    /// the step).
    pub ring: usize,
    /// +1 towards growing ψ, −1 towards decreasing ψ.
    pub sign: i8,
}

/// The kinks of one frame.
#[derive(Serialize, Debug, Clone, PartialEq, Eq, Default)]
pub struct FrameKinks {
    /// The kinks, from the clamped end up.
    pub kinks: Vec<Kink>,
    /// Steps between consecutive oriented rings that were examined.
    pub steps: usize,
}

impl FrameKinks {
    /// Sum of the signs: the net number of protofilaments the stack turns along the tube.
    pub fn net(&self) -> i32 {
        self.kinks.iter().map(|k| i32::from(k.sign)).sum()
    }
}

/// The confostack-kinks of one frame's ring states, for a lattice of `p` protofilaments,
/// with a kink where the stack moves `threshold` spacings from its level
/// ([`KINK_THRESHOLD`] by default).
pub fn confostack_kinks(rings: &[RingState], p: usize, threshold: f64) -> Result<FrameKinks> {
    check_threshold(threshold)?;
    if p < 5 {
        return Err(ObservablesError::InvalidParameter {
            name: "p",
            reason: format!("need at least 5 protofilaments, got {p}"),
        });
    }
    let per_rad = p as f64 / std::f64::consts::TAU;
    let half = p as f64 / 2.0;
    let mut out = FrameKinks::default();
    let mut state: Option<(f64, f64)> = None; // (m of the previous oriented ring, level)
    for (n, r) in rings.iter().enumerate() {
        let Some(psi) = r.orientation else {
            continue;
        };
        if !psi.is_finite() {
            return Err(ObservablesError::NonFinite {
                what: "ring orientation",
            });
        }
        let raw = psi * per_rad;
        let Some((prev, mut level)) = state else {
            state = Some((raw, raw));
            continue;
        };
        let m = prev + (raw - prev + half).rem_euclid(p as f64) - half;
        out.steps += 1;
        while m - level >= threshold {
            level += 1.0;
            out.kinks.push(Kink { ring: n, sign: 1 });
        }
        while level - m >= threshold {
            level -= 1.0;
            out.kinks.push(Kink { ring: n, sign: -1 });
        }
        state = Some((m, level));
    }
    Ok(out)
}

/// Trajectory averages of the kinks.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct KinkSummary {
    /// Frames pushed.
    pub frames: usize,
    /// Mean number of kinks on the tube, ⟨K⟩, with its block SE (as every mean here).
    pub mean_kinks: Measured,
    /// P = Prob(K ≥ 1).
    pub probability_any: Measured,
    /// P₁ = ⟨K/S⟩ over frames with a step: the probability that a step carries a kink.
    pub p1: Option<Measured>,
    /// Mean |net sum of signs| per frame.
    pub mean_abs_net: Measured,
    /// Kinks found at each ring (the upper ring of their step), summed over frames.
    pub positions: Vec<u64>,
}

/// Accumulates [`confostack_kinks`] over frames.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct KinkAccumulator {
    p: usize,
    threshold: f64,
    count: BlockedStats,
    any: BlockedStats,
    p1: BlockedStats,
    abs_net: BlockedStats,
    positions: Vec<u64>,
}

impl KinkAccumulator {
    /// For the ring states of `lattice` and a kink `threshold` in spacings, SEs over blocks
    /// of `block_len` frames.
    pub fn new(lattice: &Lattice, threshold: f64, block_len: usize) -> Result<Self> {
        check_threshold(threshold)?;
        Ok(Self {
            p: lattice.p,
            threshold,
            count: BlockedStats::new(block_len)?,
            any: BlockedStats::new(block_len)?,
            p1: BlockedStats::new(block_len)?,
            abs_net: BlockedStats::new(block_len)?,
            positions: vec![0; lattice.n],
        })
    }

    /// Adds one frame's ring states; returns its kinks.
    pub fn push(&mut self, rings: &[RingState]) -> Result<FrameKinks> {
        if rings.len() != self.positions.len() {
            return Err(ObservablesError::WrongLength {
                what: "ring states",
                expected: self.positions.len(),
                got: rings.len(),
            });
        }
        let k = confostack_kinks(rings, self.p, self.threshold)?;
        let count = k.kinks.len() as f64;
        self.count.push(count);
        self.any.push(if k.kinks.is_empty() { 0.0 } else { 1.0 });
        self.abs_net.push(f64::from(k.net().abs()));
        if k.steps > 0 {
            self.p1.push(count / k.steps as f64);
        }
        for kink in &k.kinks {
            self.positions[kink.ring] += 1;
        }
        Ok(k)
    }

    /// Frames pushed.
    pub fn frames(&self) -> usize {
        self.count.count()
    }

    /// The averages (needs two complete blocks of frames for the SEs).
    pub fn summary(&self) -> Result<KinkSummary> {
        Ok(KinkSummary {
            frames: self.frames(),
            mean_kinks: self.count.mean_se()?,
            probability_any: self.any.mean_se()?,
            p1: self.p1.mean_se().ok(),
            mean_abs_net: self.abs_net.mean_se()?,
            positions: self.positions.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observables::conformation::ConfoplexKind;
    use crate::observables::stats::SplitMix64;
    use crate::observables::test_support::{lattice, lattices, uniform, uniforms};
    use polytube_core::seeding::SeedableRng;
    use std::f64::consts::TAU;

    const P: usize = 13;

    /// A partial ring whose curved columns are `first .. first + width` (mod P).
    fn ring(first: i64, width: usize) -> RingState {
        let cols: Vec<f64> = (0..width as i64)
            .map(|c| TAU * (first + c).rem_euclid(P as i64) as f64 / P as f64)
            .collect();
        let (s, c) = cols
            .iter()
            .fold((0.0, 0.0), |(s, c), a| (s + a.sin(), c + a.cos()));
        RingState {
            kind: ConfoplexKind::Partial,
            n_curved: width,
            orientation: Some(s.atan2(c)),
        }
    }

    fn cylinder() -> RingState {
        RingState {
            kind: ConfoplexKind::None,
            n_curved: 0,
            orientation: None,
        }
    }

    #[test]
    fn a_straight_stack_has_no_kink_and_edge_hinges_make_none() {
        let rings: Vec<RingState> = (0..20).map(|_| ring(3, 6)).collect();
        let k = confostack_kinks(&rings, P, KINK_THRESHOLD).unwrap();
        assert_eq!(k.kinks, vec![]);
        assert_eq!(k.steps, 19);
        // One hinge more or fewer at either edge, ring by ring: half-spacing moves.
        let widths = [(3, 6), (3, 7), (2, 7), (3, 5), (2, 8), (3, 6), (4, 5)];
        let rings: Vec<RingState> = widths.iter().map(|&(f, w)| ring(f, w)).collect();
        assert_eq!(
            confostack_kinks(&rings, P, KINK_THRESHOLD).unwrap().kinks,
            vec![]
        );
    }

    #[test]
    fn shifted_blocks_are_kinks_with_their_signs_and_rings() {
        // Columns 3..9 for rings 0-4, 4..10 for 5-9, back to 3..9 at 10, then down one
        // column every second ring, across the wrap (column 0 to 12) and back up.
        let firsts = [
            3, 3, 3, 3, 3, 4, 4, 4, 4, 4, 3, 3, 2, 2, 1, 1, 0, 0, 12, 12, 0, 1,
        ];
        let rings: Vec<RingState> = firsts.iter().map(|&f| ring(f, 6)).collect();
        let k = confostack_kinks(&rings, P, KINK_THRESHOLD).unwrap();
        let want = [
            (5, 1),
            (10, -1),
            (12, -1),
            (14, -1),
            (16, -1),
            (18, -1),
            (20, 1),
            (21, 1),
        ];
        let got: Vec<(usize, i8)> = k.kinks.iter().map(|k| (k.ring, k.sign)).collect();
        assert_eq!(got, want);
        assert_eq!(k.net(), -2);
        // The lowest threshold still leaves a half-spacing move (one edge hinge) out, the
        // highest still counts a whole-confoplex move.
        let half = vec![ring(3, 6), ring(3, 7)];
        assert_eq!(confostack_kinks(&half, P, 0.5001).unwrap().kinks.len(), 0);
        let shifted = vec![ring(3, 6), ring(4, 6)];
        assert_eq!(confostack_kinks(&shifted, P, 1.0).unwrap().kinks.len(), 1);
        // A jump of two columns at once is two kinks at that ring.
        let rings = vec![ring(0, 5), ring(0, 5), ring(2, 5)];
        let k = confostack_kinks(&rings, P, KINK_THRESHOLD).unwrap();
        assert_eq!(k.kinks, vec![Kink { ring: 2, sign: 1 }; 2]);
    }

    #[test]
    fn a_long_kink_over_half_steps_counts_once_and_gaps_are_skipped() {
        // The centre moves by halves: 3..9 → 3..10 → 4..10: one kink, at the ring that
        // completes the move.
        let rings = vec![ring(3, 6), ring(3, 7), ring(4, 6), ring(4, 7), ring(5, 6)];
        let got: Vec<usize> = confostack_kinks(&rings, P, KINK_THRESHOLD)
            .unwrap()
            .kinks
            .iter()
            .map(|k| k.ring)
            .collect();
        assert_eq!(got, vec![2, 4]);
        let rings = vec![ring(3, 6), cylinder(), cylinder(), ring(4, 6)];
        let k = confostack_kinks(&rings, P, KINK_THRESHOLD).unwrap();
        assert_eq!((k.kinks.len(), k.steps), (1, 1));
        assert_eq!(k.kinks[0].ring, 3);
        assert_eq!(
            confostack_kinks(&[cylinder(); 4], P, KINK_THRESHOLD).unwrap(),
            FrameKinks::default()
        );
    }

    #[test]
    fn weighted_orientations_follow_partly_bent_hinges() {
        let lat = lattice(P, 2);
        let sc = -0.6;
        // Ring 0: columns 2, 3, 4 fully curved; ring 1: the same and column 5 half bent.
        let mut s2 = vec![0.0; 2 * P];
        let [r0, r1] = [0, 1].map(|n| lat.hinge_ring(n).to_vec());
        for j in [2, 3, 4] {
            s2[r0[j] as usize] = sc;
            s2[r1[j] as usize] = sc;
        }
        s2[r1[5] as usize] = 0.5 * sc;
        s2[r0[7] as usize] = 0.3; // bent the other way: weight 0
        let rings = crate::observables::classify_rings(&s2, &lat, sc).unwrap();
        let w = weighted_orientations(&rings, &s2, &lat, sc).unwrap();
        let col = |o: Option<f64>| o.unwrap() * P as f64 / TAU;
        assert!((col(w[0].orientation) - 3.0).abs() < 1e-12);
        // Weights 1, 1, 1, 1/2 at columns 2 … 5: the direction of their weighted sum.
        let (mut x, mut y) = (0.0, 0.0);
        for (j, wt) in [(2, 1.0), (3, 1.0), (4, 1.0), (5, 0.5)] {
            let a = TAU * j as f64 / P as f64;
            x += wt * a.cos();
            y += wt * a.sin();
        }
        assert!((w[1].orientation.unwrap() - y.atan2(x)).abs() < 1e-12);
        assert!(weighted_orientations(&rings, &s2[1..], &lat, sc).is_err());
        assert!(weighted_orientations(&rings[1..], &s2, &lat, sc).is_err());
        assert!(weighted_orientations(&rings, &s2, &lat, 0.0).is_err());
    }

    /// A partial ring's weighted orientation is the weighted mean direction of its own
    /// hinges, the lattice's `hinge_ring(n)` in column order.
    #[test]
    fn weighted_orientations_are_those_of_each_hinge_ring_of_the_lattice() {
        let sc = -0.6;
        for (i, lat) in lattices().iter().enumerate() {
            let s2 = uniforms(lat.hinge_count(), -0.8, 0.2, 20 + i as u64);
            let rings = crate::observables::classify_rings(&s2, lat, sc).unwrap();
            let w = weighted_orientations(&rings, &s2, lat, sc).unwrap();
            for (n, (r, wr)) in rings.iter().zip(&w).enumerate() {
                if r.kind != ConfoplexKind::Partial {
                    assert_eq!(r, wr);
                    continue;
                }
                let (x, y) =
                    lat.hinge_ring(n)
                        .iter()
                        .enumerate()
                        .fold((0.0, 0.0), |(x, y), (j, &h)| {
                            let wt = (s2[h as usize] / sc).clamp(0.0, 1.0);
                            let a = TAU * j as f64 / lat.p as f64;
                            (x + wt * a.cos(), y + wt * a.sin())
                        });
                let d = wr.orientation.unwrap() - y.atan2(x);
                assert!(d.sin().abs() < 1e-12 && d.cos() > 0.0, "ring {n}");
            }
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(confostack_kinks(&[ring(0, 3)], 4, KINK_THRESHOLD).is_err());
        let mut r = ring(0, 3);
        r.orientation = Some(f64::NAN);
        assert!(confostack_kinks(&[ring(0, 3), r], P, KINK_THRESHOLD).is_err());
        let mut acc = KinkAccumulator::new(&lattice(P, 3), KINK_THRESHOLD, 2).unwrap();
        assert!(acc.push(&[ring(0, 3)]).is_err());
        assert!(acc.summary().is_err());
        assert!(KinkAccumulator::new(&lattice(P, 3), KINK_THRESHOLD, 0).is_err());
        for t in [0.5, 1.01, f64::NAN] {
            assert!(confostack_kinks(&[ring(0, 3)], P, t).is_err(), "{t}");
            assert!(KinkAccumulator::new(&lattice(P, 3), t, 2).is_err(), "{t}");
        }
    }

    /// Random stacks with a kink at each step with probability q and confoplexes that
    /// breathe (a hinge more at both edges now and then, which keeps the centre): P₁
    /// recovers q, the mean count (N − 1) q and P = 1 − (1 − q)^(N−1), within 4 SE of
    /// their own errors.
    #[test]
    fn the_accumulator_recovers_a_known_kink_probability() {
        let (n, q, frames) = (20usize, 0.05, 20_000);
        let mut rng = SplitMix64::seed_from_u64(7);
        let mut acc = KinkAccumulator::new(&lattice(P, n), KINK_THRESHOLD, 200).unwrap();
        let mut total = 0usize;
        for _ in 0..frames {
            let mut first = (uniform(&mut rng) * P as f64) as i64;
            let mut rings = Vec::with_capacity(n);
            for r in 0..n {
                if r > 0 && uniform(&mut rng) < q {
                    first += if uniform(&mut rng) < 0.5 { 1 } else { -1 };
                    total += 1;
                }
                let (f, w) = if uniform(&mut rng) < 0.3 {
                    (first - 1, 8)
                } else {
                    (first, 6)
                };
                rings.push(ring(f, w));
            }
            acc.push(&rings).unwrap();
        }
        let s = acc.summary().unwrap();
        let p1 = s.p1.unwrap();
        assert!((p1.value - q).abs() < 4.0 * p1.se.unwrap(), "{p1:?}");
        let count = (n - 1) as f64 * q;
        assert!((s.mean_kinks.value - count).abs() < 4.0 * s.mean_kinks.se.unwrap());
        let any = 1.0 - (1.0 - q).powi(n as i32 - 1);
        assert!((s.probability_any.value - any).abs() < 4.0 * s.probability_any.se.unwrap());
        assert_eq!(s.positions.iter().sum::<u64>() as usize, total);
        assert_eq!(s.positions[0], 0);
    }
}
