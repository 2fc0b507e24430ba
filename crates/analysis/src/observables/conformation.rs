//! Conformational state of the lattice (docs/model.md; paper Sec. III A): hinge states,
//! confoplexes per ring, and the confostack's order along the tube.
//!
//! Definitions used here:
//! - a hinge (n, j) is **curved** when its sine s2 is nearer the curved minimum `s_curved`
//!   (≈ −0.589 with the default coefficients) than 0, i.e. |s2 − s_curved| < |s2|;
//!   otherwise straight;
//! - ring n holds a confoplex of kind **none** (no curved hinge), **full** (all P curved) or
//!   **partial** (some); its **orientation** ψ_n is the circular mean of θ_j = 2πj/P over its
//!   curved columns, undefined (`None`) for none or full, or when the curved columns have
//!   no mean direction;
//! - **twist**: ψ_n of the partial rings, unwrapped along n (gaps skipped), fitted by a
//!   straight line; slope in rad per dimer ring, SE from the residuals. A positive slope is
//!   a right-handed helix (ψ turns counter-clockwise seen from +Z as n grows, like
//!   (cos t, sin t, ct), c > 0); pitch = 2π/|slope| rings (one ring is 2d long), infinite
//!   when the slope is not significant (|slope| ≤ 2 SE, or below 1e-9);
//! - **zigzag order** ⟨cos(ψ_{n+1} − ψ_n)⟩ over neighbouring partial rings: −1 for a
//!   perfect antiferro zigzag, +1 for aligned confoplexes;
//! - **orientation correlation** C(Δn) = ⟨cos(ψ_{n+Δn} − ψ_n)⟩ over pairs of partial rings,
//!   and the **coherence length** l_c (in rings) from a least-squares fit of
//!   ln C(Δn) = −Δn/l_c through the origin on Δn = 1 … m, m the last lag before C first
//!   falls to 0.2 or below (or a given m). For an AR(1) walk of ψ with increment variance σ²,
//!   C = exp(−Δn σ²/2) and l_c = 2/σ².
//!
//! Averages over a trajectory go through [`ConfostackAccumulator`]; its errors are
//! delete-one-block jackknife SEs over blocks of consecutive frames. To add an order
//! parameter: add its sums to the per-block `Sums`, and compute it from summed `Sums` so
//! that the jackknife covers it.

use polytube_core::ground_state::{is_curved, RingState as CoreRing};
use polytube_core::Lattice;
use serde::Serialize;

use super::geometry::{column_angle, PhaseUnwrapper};
use super::stats::{circular_mean, fit_line, fit_through_origin, jackknife_se, se_keys, Measured};
use super::{ObservablesError, Result};

/// State of one hinge.
#[derive(Serialize, Debug, Clone, Copy, PartialEq, Eq)]
pub enum HingeState {
    /// Nearer the straight state s2 = 0.
    Straight,
    /// Nearer the curved minimum.
    Curved,
}

/// Hinge state from its sine: curved when |s2 − s_curved| < |s2| (module doc; the core's
/// rule, [`is_curved`]).
pub fn classify_hinge(s2: f64, s_curved: f64) -> HingeState {
    if is_curved(s2, Some(s_curved)) {
        HingeState::Curved
    } else {
        HingeState::Straight
    }
}

/// Kind of confoplex on a dimer ring.
#[derive(Serialize, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConfoplexKind {
    /// No curved hinge: the ring is cylindrical.
    None,
    /// Some but not all hinges curved: broken cylindrical symmetry.
    Partial,
    /// All hinges curved: the catenoid-like full confoplex.
    Full,
}

impl From<CoreRing> for ConfoplexKind {
    /// The core's ring state under this module's names (a cylinder is `None`).
    fn from(r: CoreRing) -> ConfoplexKind {
        match r {
            CoreRing::Cylinder => ConfoplexKind::None,
            CoreRing::Partial => ConfoplexKind::Partial,
            CoreRing::Full => ConfoplexKind::Full,
        }
    }
}

/// State of one dimer ring.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct RingState {
    /// Kind of confoplex.
    pub kind: ConfoplexKind,
    /// Number of curved hinges.
    pub n_curved: usize,
    /// Orientation ψ (rad, in (−π, π]) for a partial confoplex with a mean direction.
    pub orientation: Option<f64>,
}

/// States of the N dimer rings of `lattice`, hinge ring n = 0 … N−1 its hinges
/// [`Lattice::hinge_ring`] at columns j = 0 … P−1, from the hinge sines `s2` by hinge
/// index (as the force field gives them).
pub fn classify_rings(s2: &[f64], lattice: &Lattice, s_curved: f64) -> Result<Vec<RingState>> {
    check_hinge_sines(s2, lattice)?;
    check_s_curved(s_curved)?;
    Ok(lattice
        .hinge_rings()
        .map(|ring| {
            let curved: Vec<usize> = (0..ring.len())
                .filter(|&j| classify_hinge(s2[ring[j] as usize], s_curved) == HingeState::Curved)
                .collect();
            let kind = ConfoplexKind::from(CoreRing::of_count(curved.len(), ring.len()));
            let orientation = match kind {
                ConfoplexKind::Partial => {
                    circular_mean(curved.iter().map(|&j| column_angle(lattice.p, j)))
                }
                _ => None,
            };
            RingState {
                kind,
                n_curved: curved.len(),
                orientation,
            }
        })
        .collect())
}

/// Checks that `s2` holds one finite sine per hinge of `lattice`.
pub(crate) fn check_hinge_sines(s2: &[f64], lattice: &Lattice) -> Result<()> {
    if s2.len() != lattice.hinge_count() {
        return Err(ObservablesError::WrongLength {
            what: "s2",
            expected: lattice.hinge_count(),
            got: s2.len(),
        });
    }
    if s2.iter().any(|v| !v.is_finite()) {
        return Err(ObservablesError::NonFinite { what: "s2" });
    }
    Ok(())
}

pub(crate) fn check_s_curved(s_curved: f64) -> Result<()> {
    if !(s_curved.is_finite() && s_curved != 0.0) {
        return Err(ObservablesError::InvalidParameter {
            name: "s_curved",
            reason: format!("must be finite and non-zero, got {s_curved}"),
        });
    }
    Ok(())
}

/// Handedness of the confostack.
#[derive(Serialize, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Handedness {
    /// ψ increases with n (slope > 0).
    Right,
    /// ψ decreases with n (slope < 0).
    Left,
    /// No significant twist: an arc.
    Untwisted,
}

/// Twist of the confostack along the tube in one frame.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct Twist {
    /// dψ/dn, rad per dimer ring, with its SE from the fit residuals (0 with two rings);
    /// keys `slope`, `slope_se`.
    #[serde(flatten, with = "se_keys::slope")]
    pub slope: Measured,
    /// Sign of the slope, or untwisted.
    pub handedness: Handedness,
    /// Rings per turn, 2π/|slope| (infinite when untwisted).
    pub pitch: f64,
    /// Number of partial rings used.
    pub rings_used: usize,
}

/// Twist from the ring states of one frame; needs two rings with an orientation.
pub fn twist(rings: &[RingState]) -> Result<Twist> {
    let mut unwrap = PhaseUnwrapper::new();
    let (n, psi): (Vec<f64>, Vec<f64>) = rings
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.orientation.map(|o| (i as f64, unwrap.push(o))))
        .unzip();
    if n.len() < 2 {
        return Err(ObservablesError::TooFew {
            what: "rings with a partial confoplex",
            needed: 2,
            got: n.len(),
        });
    }
    let f = fit_line(&n, &psi)?;
    let (slope, slope_se) = (f.slope.value, f.slope.se.unwrap_or(0.0));
    let significant = slope.abs() > (2.0 * slope_se).max(1e-9);
    let handedness = match (significant, slope > 0.0) {
        (false, _) => Handedness::Untwisted,
        (true, true) => Handedness::Right,
        (true, false) => Handedness::Left,
    };
    Ok(Twist {
        slope: f.slope,
        handedness,
        pitch: if significant {
            std::f64::consts::TAU / slope.abs()
        } else {
            f64::INFINITY
        },
        rings_used: n.len(),
    })
}

/// ⟨cos(ψ_{n+1} − ψ_n)⟩ over neighbouring rings that both have an orientation, in one
/// frame; `None` when no such pair exists.
pub fn zigzag_order(rings: &[RingState]) -> Option<f64> {
    let (mut s, mut c) = (0.0, 0usize);
    for w in rings.windows(2) {
        if let (Some(a), Some(b)) = (w[0].orientation, w[1].orientation) {
            s += (b - a).cos();
            c += 1;
        }
    }
    (c > 0).then(|| s / c as f64)
}

/// Sums over the frames of one block (everything is a ratio of these).
#[derive(Serialize, Debug, Clone, PartialEq)]
struct Sums {
    frames: u64,
    kinds: [u64; 3],
    curved_hinges: u64,
    corr: Vec<f64>,
    pairs: Vec<u64>,
    twist_frames: u64,
    slope: f64,
    abs_slope: f64,
}

impl Sums {
    fn new(n: usize) -> Self {
        Self {
            frames: 0,
            kinds: [0; 3],
            curved_hinges: 0,
            corr: vec![0.0; n],
            pairs: vec![0; n],
            twist_frames: 0,
            slope: 0.0,
            abs_slope: 0.0,
        }
    }

    fn add(&mut self, o: &Sums, sign: f64) {
        let add_u = |a: &mut u64, b: u64| {
            if sign > 0.0 {
                *a += b
            } else {
                *a -= b
            }
        };
        add_u(&mut self.frames, o.frames);
        for k in 0..3 {
            add_u(&mut self.kinds[k], o.kinds[k]);
        }
        add_u(&mut self.curved_hinges, o.curved_hinges);
        for (a, b) in self.corr.iter_mut().zip(&o.corr) {
            *a += sign * b;
        }
        for (a, &b) in self.pairs.iter_mut().zip(&o.pairs) {
            add_u(a, b);
        }
        add_u(&mut self.twist_frames, o.twist_frames);
        self.slope += sign * o.slope;
        self.abs_slope += sign * o.abs_slope;
    }
}

/// One point of the orientation correlation.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct CorrelationPoint {
    /// Ring separation Δn.
    pub dn: usize,
    /// C(Δn) = ⟨cos(ψ_{n+Δn} − ψ_n)⟩ (NaN when no pair), with its jackknife SE (`None`
    /// with fewer than two blocks or pairs in too few blocks); keys `c` and `se`.
    #[serde(flatten, with = "se_keys::c")]
    pub c: Measured,
    /// Number of pairs.
    pub pairs: u64,
}

/// Trajectory averages of the conformational state.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct ConfostackSummary {
    /// Frames averaged.
    pub frames: u64,
    /// Fractions of rings with no, partial and full confoplex.
    pub kind_fractions: [f64; 3],
    /// Mean number of curved hinges per ring.
    pub curved_per_ring: f64,
    /// Zigzag order C(1) = ⟨cos(ψ_{n+1} − ψ_n)⟩ over neighbouring partial rings, with its
    /// jackknife SE (as every estimate below); keys `zigzag`, `zigzag_se`.
    #[serde(flatten, with = "se_keys::zigzag")]
    pub zigzag: Option<Measured>,
    /// C(Δn) for Δn = 0 … N − 1.
    pub correlation: Vec<CorrelationPoint>,
    /// Coherence length l_c in rings, from the fit of ln C(Δn) = −Δn/l_c.
    #[serde(flatten, with = "se_keys::coherence_length")]
    pub coherence_length: Option<Measured>,
    /// Largest Δn of that fit.
    pub coherence_fit_max_dn: Option<usize>,
    /// Mean twist slope (rad/ring) over frames with a twist (signed: helices of both
    /// handedness cancel).
    #[serde(flatten, with = "se_keys::mean_slope")]
    pub mean_slope: Option<Measured>,
    /// Mean |slope| (rad/ring).
    #[serde(flatten, with = "se_keys::mean_abs_slope")]
    pub mean_abs_slope: Option<Measured>,
}

/// Accumulates the conformational state over a trajectory, one frame at a time.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct ConfostackAccumulator {
    /// Dimer rings N.
    rings: usize,
    block_len: usize,
    blocks: Vec<Sums>,
    current: Sums,
}

/// Threshold of C(Δn) that ends the default coherence-length fit.
const COHERENCE_FIT_FLOOR: f64 = 0.2;

impl ConfostackAccumulator {
    /// An accumulator of the ring states ([`classify_rings`]) of `lattice`, whose SEs come
    /// from blocks of `block_len` consecutive frames (1 for independent frames).
    pub fn new(lattice: &Lattice, block_len: usize) -> Result<Self> {
        if block_len == 0 {
            return Err(ObservablesError::InvalidParameter {
                name: "block_len",
                reason: "must be at least 1".into(),
            });
        }
        Ok(Self {
            rings: lattice.n,
            block_len,
            blocks: Vec::new(),
            current: Sums::new(lattice.n),
        })
    }

    /// Adds one frame's ring states (N of them, from [`classify_rings`]).
    pub fn push(&mut self, rings: &[RingState]) -> Result<()> {
        let n = self.rings;
        if rings.len() != n {
            return Err(ObservablesError::WrongLength {
                what: "ring states",
                expected: n,
                got: rings.len(),
            });
        }
        let s = &mut self.current;
        s.frames += 1;
        for r in rings {
            s.kinds[r.kind as usize] += 1;
            s.curved_hinges += r.n_curved as u64;
        }
        for a in 0..n {
            let Some(pa) = rings[a].orientation else {
                continue;
            };
            for b in a..n {
                if let Some(pb) = rings[b].orientation {
                    s.corr[b - a] += (pb - pa).cos();
                    s.pairs[b - a] += 1;
                }
            }
        }
        if let Ok(t) = twist(rings) {
            s.twist_frames += 1;
            s.slope += t.slope.value;
            s.abs_slope += t.slope.value.abs();
        }
        if s.frames as usize == self.block_len {
            let full = std::mem::replace(&mut self.current, Sums::new(n));
            self.blocks.push(full);
        }
        Ok(())
    }

    /// Number of frames pushed.
    pub fn frames(&self) -> u64 {
        self.blocks.iter().map(|b| b.frames).sum::<u64>() + self.current.frames
    }

    /// The averages, with the default coherence fit range (module doc).
    pub fn summary(&self) -> Result<ConfostackSummary> {
        self.summary_with(None)
    }

    /// The averages; `coherence_max_dn` fixes the last Δn of the coherence fit.
    pub fn summary_with(&self, coherence_max_dn: Option<usize>) -> Result<ConfostackSummary> {
        let n = self.rings;
        let mut blocks: Vec<&Sums> = self.blocks.iter().collect();
        if self.current.frames > 0 {
            blocks.push(&self.current);
        }
        let mut total = Sums::new(n);
        for b in &blocks {
            total.add(b, 1.0);
        }
        if total.frames == 0 {
            return Err(ObservablesError::TooFew {
                what: "frames",
                needed: 1,
                got: 0,
            });
        }
        // Leave-one-block-out sums for the jackknife.
        let loo: Vec<Sums> = if blocks.len() >= 2 {
            blocks
                .iter()
                .map(|b| {
                    let mut t = total.clone();
                    t.add(b, -1.0);
                    t
                })
                .collect()
        } else {
            Vec::new()
        };
        let jk = |f: &dyn Fn(&Sums) -> Option<f64>| -> Option<f64> {
            if loo.is_empty() {
                return None;
            }
            let v: Option<Vec<f64>> = loo.iter().map(f).collect();
            jackknife_se(&v?).ok()
        };
        // An estimate from all blocks, with its jackknife SE.
        let measured =
            |f: &dyn Fn(&Sums) -> Option<f64>| f(&total).map(|value| Measured { value, se: jk(f) });

        let corr_at =
            |s: &Sums, dn: usize| (s.pairs[dn] > 0).then(|| s.corr[dn] / s.pairs[dn] as f64);
        let correlation: Vec<CorrelationPoint> = (0..n)
            .map(|dn| CorrelationPoint {
                dn,
                c: Measured {
                    value: corr_at(&total, dn).unwrap_or(f64::NAN),
                    se: jk(&|s| corr_at(s, dn)),
                },
                pairs: total.pairs[dn],
            })
            .collect();

        let fit_max = match coherence_max_dn {
            Some(m) => (m >= 1 && m < n).then_some(m),
            None => {
                let mut m = 0;
                for p in correlation.iter().skip(1) {
                    if p.c.value > COHERENCE_FIT_FLOOR {
                        m = p.dn;
                    } else {
                        break;
                    }
                }
                (m >= 1).then_some(m)
            }
        };
        let lc = |s: &Sums| -> Option<f64> {
            let m = fit_max?;
            let mut x = Vec::with_capacity(m);
            let mut y = Vec::with_capacity(m);
            for dn in 1..=m {
                let c = corr_at(s, dn)?;
                if c <= 0.0 {
                    return None;
                }
                x.push(dn as f64);
                y.push(c.ln());
            }
            let f = fit_through_origin(&x, &y).ok()?;
            (f.slope.value < 0.0).then(|| -1.0 / f.slope.value)
        };
        let zz = |s: &Sums| if n > 1 { corr_at(s, 1) } else { None };
        let slope = |s: &Sums| (s.twist_frames > 0).then(|| s.slope / s.twist_frames as f64);
        let abs_slope =
            |s: &Sums| (s.twist_frames > 0).then(|| s.abs_slope / s.twist_frames as f64);
        let rings = (total.frames * n as u64) as f64;
        Ok(ConfostackSummary {
            frames: total.frames,
            kind_fractions: total.kinds.map(|k| k as f64 / rings),
            curved_per_ring: total.curved_hinges as f64 / rings,
            zigzag: measured(&zz),
            correlation,
            coherence_length: measured(&lc),
            coherence_fit_max_dn: fit_max,
            mean_slope: measured(&slope),
            mean_abs_slope: measured(&abs_slope),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observables::stats::wrap_angle;
    use crate::observables::test_support::{lattice, lattices, uniforms};
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    use rand_xoshiro::Xoshiro256PlusPlus;
    use std::f64::consts::{PI, TAU};

    const S_CURVED: f64 = -0.589;

    /// s2 of one frame: in ring n, `m(n)` consecutive curved columns from `j0(n)`.
    fn clusters(lattice: &Lattice, cl: impl Fn(usize) -> (usize, usize)) -> Vec<f64> {
        let p = lattice.p;
        let mut s2 = vec![0.0; lattice.hinge_count()];
        for (n, ring) in lattice.hinge_rings().enumerate() {
            let (j0, m) = cl(n);
            for (i, &h) in ring.iter().enumerate() {
                // Straight hinges near 0, curved near the minimum, deterministic jitter.
                let jitter = 0.02 * ((n * 31 + i * 7) % 11) as f64 / 11.0 - 0.01;
                s2[h as usize] = jitter;
            }
            for d in 0..m {
                s2[ring[(j0 + d) % p] as usize] = S_CURVED + 0.05 * ((n + d) % 3) as f64 - 0.05;
            }
        }
        s2
    }

    /// Every ring's state is that of the sines of its own hinges, the lattice's
    /// `hinge_ring(n)` in column order, whatever the other rings hold.
    #[test]
    fn ring_states_are_those_of_each_hinge_ring_of_the_lattice() {
        for (i, lattice) in lattices().iter().enumerate() {
            let s2 = uniforms(lattice.hinge_count(), -0.8, 0.2, 10 + i as u64);
            let rings = classify_rings(&s2, lattice, S_CURVED).unwrap();
            assert_eq!(rings.len(), lattice.n);
            for (n, r) in rings.iter().enumerate() {
                let ring = lattice.hinge_ring(n);
                assert_eq!(ring.len(), lattice.p);
                let curved: Vec<usize> = (0..ring.len())
                    .filter(|&j| {
                        (s2[ring[j] as usize] - S_CURVED).abs() < s2[ring[j] as usize].abs()
                    })
                    .collect();
                assert_eq!(r.n_curved, curved.len(), "ring {n}");
                if r.kind == ConfoplexKind::Partial {
                    let (y, x) = curved.iter().fold((0.0, 0.0), |(y, x), &j| {
                        let a = TAU * j as f64 / lattice.p as f64;
                        (y + a.sin(), x + a.cos())
                    });
                    assert!(wrap_angle(r.orientation.unwrap() - y.atan2(x)).abs() < 1e-12);
                }
                // Bending every hinge of this ring, and only those, makes it full and
                // leaves the others as they were.
                let mut bent = s2.clone();
                for &h in ring {
                    bent[h as usize] = S_CURVED;
                }
                let again = classify_rings(&bent, lattice, S_CURVED).unwrap();
                assert_eq!(again[n].kind, ConfoplexKind::Full);
                for (m, (a, b)) in again.iter().zip(&rings).enumerate() {
                    assert!(m == n || a == b);
                }
            }
        }
    }

    #[test]
    fn classification_of_constructed_rings() {
        let lat = lattice(13, 3);
        assert_eq!(classify_hinge(0.0, S_CURVED), HingeState::Straight);
        assert_eq!(
            classify_hinge(S_CURVED / 2.0 + 1e-9, S_CURVED),
            HingeState::Straight
        );
        assert_eq!(
            classify_hinge(S_CURVED / 2.0 - 1e-9, S_CURVED),
            HingeState::Curved
        );
        assert_eq!(classify_hinge(-1.0, S_CURVED), HingeState::Curved);
        assert_eq!(classify_hinge(0.3, S_CURVED), HingeState::Straight);

        let straight = classify_rings(&vec![0.01; 39], &lat, S_CURVED).unwrap();
        assert!(straight
            .iter()
            .all(|r| r.kind == ConfoplexKind::None && r.n_curved == 0 && r.orientation.is_none()));
        let full = classify_rings(&vec![-0.6; 39], &lat, S_CURVED).unwrap();
        assert!(full
            .iter()
            .all(|r| r.kind == ConfoplexKind::Full && r.n_curved == 13 && r.orientation.is_none()));
        // A cluster of 4 columns 11, 12, 0, 1 (across the seam j = 0): mean direction
        // between 12 and 0, i.e. θ = −π/13.
        let s2 = clusters(&lat, |_| (11, 4));
        let rings = classify_rings(&s2, &lat, S_CURVED).unwrap();
        for r in &rings {
            assert_eq!(r.kind, ConfoplexKind::Partial);
            assert_eq!(r.n_curved, 4);
            assert!(wrap_angle(r.orientation.unwrap() + PI / 13.0).abs() < 1e-12);
        }
        assert!(classify_rings(&s2[1..], &lat, S_CURVED).is_err());
        assert!(classify_rings(&s2, &lat, 0.0).is_err());
        let mut bad = s2.clone();
        bad[5] = f64::NAN;
        assert!(classify_rings(&bad, &lat, S_CURVED).is_err());
    }

    #[test]
    fn helices_give_pitch_and_handedness() {
        let p = 13;
        let lat = lattice(p, 30);
        // One column per ring: slope ±2π/13 exactly, pitch 13 rings.
        for (step, hand) in [(1isize, Handedness::Right), (-1, Handedness::Left)] {
            let s2 = clusters(&lat, |n| {
                (((5 + step * n as isize).rem_euclid(p as isize)) as usize, 3)
            });
            let rings = classify_rings(&s2, &lat, S_CURVED).unwrap();
            let t = twist(&rings).unwrap();
            assert_eq!(t.handedness, hand);
            assert!(
                (t.slope.value - step as f64 * TAU / 13.0).abs() < 1e-12,
                "{t:?}"
            );
            assert!((t.pitch - 13.0).abs() < 1e-9);
            assert_eq!(t.rings_used, 30);
        }
        // A pitch of 20 rings: columns quantise ψ (±π/13), the fit sees that as noise.
        let pitch = 20.0;
        let s2 = clusters(&lat, |n| {
            (((n as f64 * p as f64 / pitch).round() as usize) % p, 4)
        });
        let t = twist(&classify_rings(&s2, &lat, S_CURVED).unwrap()).unwrap();
        eprintln!(
            "helix pitch 20: slope truth {:.5}, est {:.5} ± {:.5}, pitch {:.3}",
            TAU / pitch,
            t.slope.value,
            t.slope.se.unwrap(),
            t.pitch
        );
        assert_eq!(t.handedness, Handedness::Right);
        assert!((t.slope.value - TAU / pitch).abs() < 4.0 * t.slope.se.unwrap());
        // An untwisted arc: the same cluster on every ring.
        let s2 = clusters(&lat, |_| (2, 5));
        let t = twist(&classify_rings(&s2, &lat, S_CURVED).unwrap()).unwrap();
        assert_eq!(t.handedness, Handedness::Untwisted);
        assert!(t.pitch.is_infinite());
        // Too few partial rings.
        let s2 = vec![0.0; lat.hinge_count()];
        assert!(twist(&classify_rings(&s2, &lat, S_CURVED).unwrap()).is_err());
    }

    #[test]
    fn perfect_zigzag_has_order_minus_one() {
        // P = 13 is odd: 4 columns from 0 (centre 3π/13) against 5 from 6 (centre 16π/13).
        let lat = lattice(13, 12);
        let s2 = clusters(&lat, |n| if n % 2 == 0 { (0, 4) } else { (6, 5) });
        let rings = classify_rings(&s2, &lat, S_CURVED).unwrap();
        assert!((zigzag_order(&rings).unwrap() + 1.0).abs() < 1e-12);
        let mut acc = ConfostackAccumulator::new(&lat, 1).unwrap();
        for _ in 0..3 {
            acc.push(&rings).unwrap();
        }
        let s = acc.summary().unwrap();
        let zz = s.zigzag.unwrap();
        assert!((zz.value + 1.0).abs() < 1e-12);
        assert!(zz.se.unwrap() < 1e-12);
        assert!((s.correlation[2].c.value - 1.0).abs() < 1e-12);
        assert!((s.kind_fractions[1] - 1.0).abs() < 1e-15);
        assert!((s.curved_per_ring - 4.5).abs() < 1e-12);
        // C(1) = −1: no positive decay to fit.
        assert!(s.coherence_length.is_none());
        // Aligned confoplexes: order +1.
        let s2 = clusters(&lat, |_| (3, 4));
        assert!(
            (zigzag_order(&classify_rings(&s2, &lat, S_CURVED).unwrap()).unwrap() - 1.0).abs()
                < 1e-12
        );
    }

    #[test]
    fn ar1_orientations_give_the_coherence_length() {
        let (n, frames, sigma2) = (40, 2000, 0.4);
        let lc_true = 2.0 / sigma2;
        let lat = lattice(13, n);
        let mut acc = ConfostackAccumulator::new(&lat, 100).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
        let normal = Normal::new(0.0, f64::sqrt(sigma2)).unwrap();
        for _ in 0..frames {
            let mut psi = TAU * normal.sample(&mut rng);
            let rings: Vec<RingState> = (0..n)
                .map(|_| {
                    psi += normal.sample(&mut rng);
                    RingState {
                        kind: ConfoplexKind::Partial,
                        n_curved: 4,
                        orientation: Some(wrap_angle(psi)),
                    }
                })
                .collect();
            acc.push(&rings).unwrap();
        }
        let s = acc.summary().unwrap();
        let (lc, zz) = (s.coherence_length.unwrap(), s.zigzag.unwrap());
        let (lc, se) = (lc.value, lc.se.unwrap());
        eprintln!(
            "AR(1): l_c truth {lc_true}, est {lc:.4} ± {se:.4} (fit to Δn = {:?}); C(1) truth {:.4}, est {:.4} ± {:.4}",
            s.coherence_fit_max_dn,
            (-sigma2 / 2.0f64).exp(),
            zz.value,
            zz.se.unwrap()
        );
        assert!((lc - lc_true).abs() < 4.0 * se);
        assert!(se < 0.1 * lc_true);
        let c1 = (-sigma2 / 2.0f64).exp();
        assert!((zz.value - c1).abs() < 4.0 * zz.se.unwrap());
        for p in s.correlation.iter().take(10).skip(1) {
            let truth = (-(p.dn as f64) * sigma2 / 2.0).exp();
            assert!(
                (p.c.value - truth).abs() < 4.0 * p.c.se.unwrap(),
                "{p:?} vs {truth}"
            );
        }
        // Random walks of both signs: the mean slope is consistent with 0.
        let slope = s.mean_slope.unwrap();
        assert!(slope.value.abs() < 4.0 * slope.se.unwrap());
        assert!(acc.push(&[]).is_err());
        assert!(ConfostackAccumulator::new(&lat, 0).is_err());
    }
}
