//! The frame pass: every trajectory frame after the skip goes through [`FramePass`]
//! (centerline, arc fit, deflection, transition states, ring states, counted kinks) and,
//! for the first replica, the kymograph accumulator.

use super::report::{Kymograph, TransitionPoint};
use super::{input_err, KINK_TRACK_FRAMES, KYMOGRAPH_COLUMNS};
use anyhow::Result;
use polytube_analysis::observables::stats::{wrap_angle, BlockedStats};
use polytube_analysis::observables::{
    centerline, classify_rings, end_point, twist, weighted_orientations, BarrierEstimate,
    ConfoplexKind, ConfostackAccumulator, CurvatureAccumulator, DeflectionAccumulator, Handedness,
    KinkAccumulator, KinkOrientation, TRANSITION_HALF_WIDTH,
};
use polytube_core::ForceField;

/// The kymograph accumulator: columns of `per_col` frames, merged pairwise whenever
/// there are more than [`KYMOGRAPH_COLUMNS`].
pub(super) struct KymoAcc {
    rows: usize,
    per_col: usize,
    sums: Vec<Vec<f64>>,
    counts: Vec<usize>,
    t_first: Option<f64>,
    frames: usize,
}

impl KymoAcc {
    pub(super) fn new(rows: usize) -> Self {
        KymoAcc {
            rows,
            per_col: 1,
            sums: Vec::new(),
            counts: Vec::new(),
            t_first: None,
            frames: 0,
        }
    }

    /// Adds one frame's values, row after row.
    pub(super) fn push(&mut self, t: f64, values: impl Iterator<Item = f64>) {
        self.t_first.get_or_insert(t);
        self.frames += 1;
        if self.counts.last().is_none_or(|&c| c >= self.per_col) {
            self.sums.push(vec![0.0; self.rows]);
            self.counts.push(0);
        }
        let last = self.sums.len() - 1;
        for (a, v) in self.sums[last].iter_mut().zip(values) {
            *a += v;
        }
        self.counts[last] += 1;
        if self.sums.len() > KYMOGRAPH_COLUMNS {
            let mut sums = Vec::with_capacity(self.sums.len() / 2 + 1);
            let mut counts = Vec::with_capacity(sums.capacity());
            for (pair, cs) in self.sums.chunks(2).zip(self.counts.chunks(2)) {
                let mut s = pair[0].clone();
                if let Some(b) = pair.get(1) {
                    for (a, v) in s.iter_mut().zip(b) {
                        *a += v;
                    }
                }
                sums.push(s);
                counts.push(cs.iter().sum());
            }
            self.sums = sums;
            self.counts = counts;
            self.per_col *= 2;
        }
    }

    pub(super) fn finish(self, frame_dt: f64) -> Option<Kymograph> {
        let t0 = self.t_first?;
        let cols = self.sums.len();
        let mut values = vec![f64::NAN; self.rows * cols];
        for (c, (s, &n)) in self.sums.iter().zip(&self.counts).enumerate() {
            for r in 0..self.rows {
                values[r * cols + c] = s[r] / n.max(1) as f64;
            }
        }
        Some(Kymograph {
            rows: self.rows,
            cols,
            values,
            t_extent: (t0, t0 + self.frames as f64 * frame_dt),
            frames_per_column: self.per_col,
        })
    }
}

/// Everything the frame pass accumulates.
pub(super) struct FramePass {
    /// The model's force field, and with it its lattice.
    pub(super) ff: ForceField,
    pub(super) curvature: CurvatureAccumulator,
    pub(super) deflection_all: DeflectionAccumulator,
    pub(super) deflection_ts: DeflectionAccumulator,
    pub(super) stack: Option<ConfostackAccumulator>,
    /// Confostack-kinks counted in every frame and in the transition states.
    pub(super) kinks_all: Option<KinkAccumulator>,
    pub(super) kinks_ts: Option<KinkAccumulator>,
    /// Where the kinks' ring orientations come from, and the curved minimum for the
    /// weighted ones.
    pub(super) kink_orientation: KinkOrientation,
    pub(super) s_curved: Option<f64>,
    /// (t, ring, sign) of the first replica's kinks in its first [`KINK_TRACK_FRAMES`]
    /// frames, for the figure.
    pub(super) kink_marks: Vec<(f64, usize, i8)>,
    /// Frames of the first replica seen.
    pub(super) first_replica_frames: usize,
    pub(super) kinds: [BlockedStats; 3],
    /// Per replica: the sums of the fractions of cylinder, partial and full rings over
    /// its frames, and its frames (for the check that pooled replicas share a state).
    pub(super) replica_kinds: Vec<([f64; 3], usize)>,
    pub(super) curved_per_ring: BlockedStats,
    pub(super) handedness: [usize; 3],
    pub(super) frames: usize,
    pub(super) transitions: Vec<TransitionPoint>,
    pub(super) kymo: Option<KymoAcc>,
}

impl FramePass {
    /// Feeds one frame; `phi_ref` is the time-series φ at or before its step (for the
    /// unwrapping), `barrier` the estimate that says what a transition state is.
    pub(super) fn push(
        &mut self,
        replica: usize,
        positions: &[[f64; 3]],
        t: f64,
        phi_ref: Option<f64>,
        barrier: Option<&BarrierEstimate>,
        origin: &str,
    ) -> Result<()> {
        let lattice = self.ff.lattice();
        let c = centerline(positions, lattice).map_err(|e| input_err(format!("{origin}: {e}")))?;
        let e = end_point(&c).map_err(|e| input_err(format!("{origin}: {e}")))?;
        let phi = match phi_ref {
            Some(r) => r + wrap_angle(e.phi - r),
            None => e.phi,
        };
        self.curvature
            .push(&c)
            .map_err(|e| input_err(format!("{origin}: {e}")))?;
        self.deflection_all
            .push(&c)
            .map_err(|e| input_err(format!("{origin}: {e}")))?;
        let is_transition = barrier.is_some_and(|b| b.is_transition(phi, TRANSITION_HALF_WIDTH));
        if is_transition {
            self.deflection_ts
                .push(&c)
                .map_err(|e| input_err(format!("{origin}: {e}")))?;
            self.transitions.push(TransitionPoint {
                replica,
                t,
                phi,
                x: e.x,
                y: e.y,
            });
        }
        let s2 = self.ff.hinge_sines(positions);
        if let (Some(stack), Some(sc)) = (&mut self.stack, self.s_curved) {
            let rings = classify_rings(&s2, lattice, sc)
                .and_then(|rings| stack.push(&rings).map(|()| rings))
                .map_err(|e| input_err(format!("{origin}: hinge sines: {e}")))?;
            let weighted;
            let kink_rings = match (self.kink_orientation, self.s_curved) {
                (KinkOrientation::Weighted, Some(sc)) => {
                    weighted = weighted_orientations(&rings, &s2, lattice, sc)
                        .map_err(|e| input_err(format!("{origin}: kinks: {e}")))?;
                    &weighted
                }
                _ => &rings,
            };
            let kink_accs = [
                Some(&mut self.kinks_all),
                is_transition.then_some(&mut self.kinks_ts),
            ];
            for (i, acc) in kink_accs.into_iter().enumerate() {
                let Some(acc) = acc.and_then(Option::as_mut) else {
                    continue;
                };
                let k = acc
                    .push(kink_rings)
                    .map_err(|e| input_err(format!("{origin}: kinks: {e}")))?;
                if i == 0 && replica == 0 && self.first_replica_frames < KINK_TRACK_FRAMES {
                    self.kink_marks
                        .extend(k.kinks.iter().map(|kink| (t, kink.ring, kink.sign)));
                }
            }
            let n = rings.len().max(1) as f64;
            let mut k = [0usize; 3];
            let mut curved = 0usize;
            for r in &rings {
                k[match r.kind {
                    ConfoplexKind::None => 0,
                    ConfoplexKind::Partial => 1,
                    ConfoplexKind::Full => 2,
                }] += 1;
                curved += r.n_curved;
            }
            for i in 0..3 {
                self.kinds[i].push(k[i] as f64 / n);
            }
            if self.replica_kinds.len() <= replica {
                self.replica_kinds.resize(replica + 1, ([0.0; 3], 0));
            }
            let own = &mut self.replica_kinds[replica];
            for i in 0..3 {
                own.0[i] += k[i] as f64 / n;
            }
            own.1 += 1;
            self.curved_per_ring.push(curved as f64 / n);
            if let Ok(tw) = twist(&rings) {
                self.handedness[match tw.handedness {
                    Handedness::Right => 0,
                    Handedness::Left => 1,
                    Handedness::Untwisted => 2,
                }] += 1;
            }
        }
        if let Some(k) = &mut self.kymo {
            // Row n·P + j: hinge j of hinge ring n.
            k.push(t, lattice.hinge_rings().flatten().map(|&h| s2[h as usize]));
        }
        if replica == 0 {
            self.first_replica_frames += 1;
        }
        self.frames += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::KYMOGRAPH_COLUMNS;

    #[test]
    fn kymograph_bins_frames_into_at_most_the_column_limit() {
        let rows = 3;
        let mut k = KymoAcc::new(rows);
        let n = 2 * KYMOGRAPH_COLUMNS + 7;
        for f in 0..n {
            k.push(f as f64, [f as f64, 1.0, -(f as f64)].into_iter());
        }
        let m = k.finish(1.0).unwrap();
        assert!(m.cols <= KYMOGRAPH_COLUMNS && m.cols > KYMOGRAPH_COLUMNS / 2);
        assert_eq!(m.frames_per_column, 4);
        // Column c holds frames 4c … 4c + 3: its mean of f is 4c + 1.5.
        for c in 0..m.cols - 1 {
            assert!((m.values[c] - (4.0 * c as f64 + 1.5)).abs() < 1e-12);
            assert!((m.values[m.cols + c] - 1.0).abs() < 1e-12);
            assert!((m.values[2 * m.cols + c] + m.values[c]).abs() < 1e-12);
        }
        assert_eq!(m.t_extent, (0.0, n as f64));
        assert!(KymoAcc::new(2).finish(1.0).is_none());
    }
}
