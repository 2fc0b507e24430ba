//! Geometry of one frame (docs/model.md; paper Sec. IV A): the centerline, the end point and
//! its azimuth, the unwrapping of the azimuth in time, the co-moving frame, the arc
//! curvature κ and the out-of-plane deflection √⟨y²(s)⟩.
//!
//! Lab frame: origin at c_0 of the reference cylinder, Z along its axis (the reference is
//! centred on the Z axis, so lab coordinates are the positions as given). Arc length is
//! s_k = k·d with d = 1, not the measured length of the deformed centerline.
//!
//! Per-frame quantities are functions; averages over a trajectory are accumulators with
//! `push`, so frames can be fed one by one. To add a shape observable: write it as a
//! function of the centerline (or of the co-moving centerline from [`comoving`]), and, if
//! it is averaged over frames, an accumulator built on [`BlockedStats`].

use polytube_core::Lattice;
use serde::Serialize;

use super::stats::{fit_through_origin, se_keys, BlockedStats, Measured};
use super::{ObservablesError, Result};

/// Centerline c_k, the mean of vertex ring k of `lattice` ([`Lattice::ring`]), k = 0 … 2N,
/// at arc length s_k = k, of a frame of the lattice's vertices.
pub fn centerline(frame: &[[f64; 3]], lattice: &Lattice) -> Result<Vec<[f64; 3]>> {
    if frame.len() != lattice.vertex_count() {
        return Err(ObservablesError::WrongLength {
            what: "frame",
            expected: lattice.vertex_count(),
            got: frame.len(),
        });
    }
    Ok(lattice
        .rings_iter()
        .map(|ring| {
            let mut c = [0.0; 3];
            for &v in ring {
                for a in 0..3 {
                    c[a] += frame[v as usize][a];
                }
            }
            c.map(|x| x / ring.len() as f64)
        })
        .collect())
}

/// Angle θ_j = 2πj/P of vertex column j (the direction of protofilament j, and of the
/// hinge at place j of a hinge ring).
pub(crate) fn column_angle(p: usize, j: usize) -> f64 {
    std::f64::consts::TAU * j as f64 / p as f64
}

/// The end of the centerline, c_2N, with its azimuth and distance from the axis.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct EndPoint {
    /// Lab X of c_2N.
    pub x: f64,
    /// Lab Y of c_2N.
    pub y: f64,
    /// Lab Z of c_2N.
    pub z: f64,
    /// Azimuth φ = atan2(Y, X) in (−π, π] (wrapped; see [`PhaseUnwrapper`] for time series).
    pub phi: f64,
    /// Distance from the axis ρ = √(X² + Y²).
    pub rho: f64,
}

/// End point c_2N of a centerline (its last point), with φ and ρ.
pub fn end_point(centerline: &[[f64; 3]]) -> Result<EndPoint> {
    let &[x, y, z] = centerline.last().ok_or(ObservablesError::TooFew {
        what: "centerline points",
        needed: 1,
        got: 0,
    })?;
    Ok(EndPoint {
        x,
        y,
        z,
        phi: y.atan2(x),
        rho: x.hypot(y),
    })
}

/// Streaming unwrapper of an angle time series: each new sample is moved by a multiple of
/// 2π so that it lies within π of the previous unwrapped value (the ±π jumps of atan2
/// removed). Valid when the true change between samples is below π.
#[derive(Serialize, Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseUnwrapper {
    last: Option<f64>,
}

impl PhaseUnwrapper {
    /// A new unwrapper; the first sample is returned unchanged.
    pub fn new() -> Self {
        Self::default()
    }

    /// Takes a raw angle and returns the continuous (unwrapped) one: `raw` moved by the
    /// multiple of 2π that brings it nearest the previous unwrapped value, so that every
    /// output is its raw angle plus an exact multiple of 2π and rounding never accumulates.
    pub fn push(&mut self, raw: f64) -> f64 {
        let out = unwrap_next(self.last, raw);
        self.last = Some(out);
        out
    }
}

/// One step of [`PhaseUnwrapper`]: `raw` moved by the multiple of 2π nearest to the
/// previous unwrapped value `prev` (unchanged when there is none). The time series of a
/// run directory unwrap φ with it as they are written.
pub fn unwrap_next(prev: Option<f64>, raw: f64) -> f64 {
    match prev {
        None => raw,
        Some(p) => {
            let tau = std::f64::consts::TAU;
            raw + tau * ((p - raw) / tau).round()
        }
    }
}

/// Unwraps a whole angle series (see [`PhaseUnwrapper`]).
pub fn unwrap_phase(raw: &[f64]) -> Vec<f64> {
    let mut u = PhaseUnwrapper::new();
    raw.iter().map(|&a| u.push(a)).collect()
}

/// The centerline in the co-moving frame (paper Sec. IV A 4): (X, Y) rotated about
/// Z by −Φ, Φ = atan2(Y(L), X(L)), so that the end lies in the xz plane at x ≥ 0; y(s) is
/// the out-of-plane deflection. If the end is on the axis, Φ = atan2(0, 0) = 0.
pub fn comoving(centerline: &[[f64; 3]]) -> Result<Vec<[f64; 3]>> {
    let end = end_point(centerline)?;
    let (s, c) = end.phi.sin_cos();
    Ok(centerline
        .iter()
        .map(|&[x, y, z]| [c * x + s * y, -s * x + c * y, z])
        .collect())
}

/// Curvature of one frame's centerline, fitted in the co-moving frame.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct ArcFit {
    /// κ from least squares of the circular arc x(s) = (1 − cos κs)/κ (which is ½κs² to
    /// leading order): exact for a circular arc clamped along Z at s = 0.
    pub kappa: f64,
    /// κ from the linear least squares x(s) ≈ ½κs² of the paper (biased low by O((κL)²)
    /// for an exact arc).
    pub kappa_quadratic: f64,
    /// Root-mean-square residual of the circular-arc fit.
    pub rms_residual: f64,
}

/// (1 − cos v)/v and (v sin v − (1 − cos v))/v², with their series near v = 0.
fn arc_functions(v: f64) -> (f64, f64) {
    if v.abs() < 1e-2 {
        let v2 = v * v;
        (
            v * (0.5 - v2 / 24.0 + v2 * v2 / 720.0),
            0.5 - v2 / 8.0 + v2 * v2 / 144.0,
        )
    } else {
        let (s, c) = v.sin_cos();
        ((1.0 - c) / v, (v * s - (1.0 - c)) / (v * v))
    }
}

/// Arc curvature κ of a lab-frame centerline (x(s) ≈ ½κs² in the co-moving
/// frame, s_k = k).
///
/// `kappa_quadratic` is the paper's linear fit; `kappa` refines it by Gauss–Newton on the
/// exact arc x(s) = (1 − cos κs)/κ, so that an exact circular arc gives κ to rounding.
/// Both assume the tube starts at the origin along Z (the clamped tube).
pub fn arc_curvature(centerline: &[[f64; 3]]) -> Result<ArcFit> {
    if centerline.len() < 2 {
        return Err(ObservablesError::TooFew {
            what: "centerline points",
            needed: 2,
            got: centerline.len(),
        });
    }
    let cm = comoving(centerline)?;
    let s: Vec<f64> = (0..cm.len()).map(|k| k as f64).collect();
    let x: Vec<f64> = cm.iter().map(|c| c[0]).collect();
    let half_s2: Vec<f64> = s.iter().map(|s| 0.5 * s * s).collect();
    let kappa_quadratic = fit_through_origin(&half_s2, &x)?.slope.value;

    let rss = |k: f64| -> f64 {
        s.iter()
            .zip(&x)
            .map(|(&si, &xi)| (xi - si * arc_functions(k * si).0).powi(2))
            .sum()
    };
    let mut kappa = kappa_quadratic;
    let mut current = rss(kappa);
    for _ in 0..100 {
        let (mut num, mut den) = (0.0, 0.0);
        for (&si, &xi) in s.iter().zip(&x) {
            let (f, g) = arc_functions(kappa * si);
            let jac = si * si * g;
            num += (xi - si * f) * jac;
            den += jac * jac;
        }
        if den <= 0.0 || !num.is_finite() {
            break;
        }
        // Damped Gauss–Newton: halve the step until the residual does not grow.
        let mut step = num / den;
        let mut accepted = false;
        for _ in 0..40 {
            let trial = rss(kappa + step);
            if trial <= current {
                kappa += step;
                current = trial;
                accepted = true;
                break;
            }
            step *= 0.5;
        }
        if !accepted || step.abs() <= 1e-15 * kappa.abs().max(1e-300) {
            break;
        }
    }
    if !kappa.is_finite() {
        return Err(ObservablesError::NonFinite {
            what: "centerline (arc fit)",
        });
    }
    Ok(ArcFit {
        kappa,
        kappa_quadratic,
        rms_residual: (current / s.len() as f64).sqrt(),
    })
}

fn check_centerline(centerline: &[[f64; 3]], rings: usize) -> Result<()> {
    if centerline.len() != rings {
        return Err(ObservablesError::WrongLength {
            what: "centerline",
            expected: rings,
            got: centerline.len(),
        });
    }
    Ok(())
}

/// Trajectory average of the arc curvature, fed one frame at a time.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct CurvatureAccumulator {
    rings: usize,
    kappa: BlockedStats,
    kappa_quadratic: BlockedStats,
}

/// Mean arc curvature over frames with its block SE.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct CurvatureSummary {
    /// Mean of the per-frame circular-arc κ ([`ArcFit::kappa`]), with its block SE (`None`
    /// with fewer than two complete blocks); keys `kappa`, `kappa_se`.
    #[serde(flatten, with = "se_keys::kappa")]
    pub kappa: Measured,
    /// Mean of the per-frame quadratic-fit κ ([`ArcFit::kappa_quadratic`]), with its
    /// block SE.
    #[serde(flatten, with = "se_keys::kappa_quadratic")]
    pub kappa_quadratic: Measured,
    /// Number of frames.
    pub frames: usize,
}

impl CurvatureAccumulator {
    /// An accumulator of centerlines of `lattice` whose SE comes from blocks of
    /// `block_len` consecutive frames (choose it longer than the correlation time of κ; 1
    /// for independent frames).
    pub fn new(lattice: &Lattice, block_len: usize) -> Result<Self> {
        Ok(Self {
            rings: lattice.rings(),
            kappa: BlockedStats::new(block_len)?,
            kappa_quadratic: BlockedStats::new(block_len)?,
        })
    }

    /// Adds one frame given by its centerline; returns that frame's fit.
    pub fn push(&mut self, centerline: &[[f64; 3]]) -> Result<ArcFit> {
        check_centerline(centerline, self.rings)?;
        let fit = arc_curvature(centerline)?;
        self.kappa.push(fit.kappa);
        self.kappa_quadratic.push(fit.kappa_quadratic);
        Ok(fit)
    }

    /// The averages so far (needs one frame).
    pub fn summary(&self) -> Result<CurvatureSummary> {
        let frames = self.kappa.count();
        if frames == 0 {
            return Err(ObservablesError::TooFew {
                what: "frames",
                needed: 1,
                got: 0,
            });
        }
        Ok(CurvatureSummary {
            kappa: self.kappa.measured(),
            kappa_quadratic: self.kappa_quadratic.measured(),
            frames,
        })
    }
}

/// √⟨y²(s)⟩ of the co-moving out-of-plane deflection (paper Fig. 10b), fed one
/// frame at a time. Use one accumulator for all frames and another for the transition
/// states (see [`crate::observables::barrier::BarrierEstimate::is_transition`]).
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct DeflectionAccumulator {
    /// One per vertex ring.
    y2: Vec<BlockedStats>,
}

/// The deflection profile √⟨y²(s_k)⟩, k = 0 … 2N.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct DeflectionProfile {
    /// Arc lengths s_k = k.
    pub s: Vec<f64>,
    /// √⟨y²(s_k)⟩ over the frames pushed.
    pub rms: Vec<f64>,
    /// Its SE, SE(⟨y²⟩)/(2√⟨y²⟩) with SE(⟨y²⟩) from blocks of frames (`None` with fewer than
    /// two complete blocks).
    pub rms_se: Option<Vec<f64>>,
    /// Number of frames.
    pub frames: usize,
}

impl DeflectionAccumulator {
    /// An accumulator of centerlines of `lattice` whose SE comes from blocks of
    /// `block_len` consecutive frames.
    pub fn new(lattice: &Lattice, block_len: usize) -> Result<Self> {
        Ok(Self {
            y2: vec![BlockedStats::new(block_len)?; lattice.rings()],
        })
    }

    /// Adds one frame given by its (lab-frame) centerline.
    pub fn push(&mut self, centerline: &[[f64; 3]]) -> Result<()> {
        check_centerline(centerline, self.y2.len())?;
        for (acc, c) in self.y2.iter_mut().zip(comoving(centerline)?) {
            acc.push(c[1] * c[1]);
        }
        Ok(())
    }

    /// Number of frames pushed.
    pub fn frames(&self) -> usize {
        self.y2[0].count()
    }

    /// The profile so far (needs one frame).
    pub fn profile(&self) -> Result<DeflectionProfile> {
        let frames = self.frames();
        if frames == 0 {
            return Err(ObservablesError::TooFew {
                what: "frames",
                needed: 1,
                got: 0,
            });
        }
        let rms: Vec<f64> = self.y2.iter().map(|b| b.plain_mean().sqrt()).collect();
        let rms_se = self
            .y2
            .iter()
            .zip(&rms)
            .map(|(b, &r)| {
                b.mean_se()
                    .ok()
                    .and_then(|m| m.se)
                    .map(|se| if r > 0.0 { se / (2.0 * r) } else { 0.0 })
            })
            .collect();
        Ok(DeflectionProfile {
            s: (0..self.y2.len()).map(|k| k as f64).collect(),
            rms,
            rms_se,
            frames,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{arc_frame, lattice, lattices, uniforms};
    use super::*;
    use crate::observables::stats::wrap_angle;
    use std::f64::consts::PI;

    #[test]
    fn reference_cylinder_has_axis_centerline_and_unit_chords() {
        let lattice = lattice(13, 4);
        let frame = &lattice.reference;
        let [a, b] = [0, 1].map(|j| frame[lattice.ring(0)[j] as usize]);
        let chord = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        assert!((chord - 1.0).abs() < 1e-14);
        let c = centerline(frame, &lattice).unwrap();
        assert_eq!(c.len(), 9);
        for (k, ck) in c.iter().enumerate() {
            assert!(ck[0].abs() < 1e-14 && ck[1].abs() < 1e-14);
            assert!((ck[2] - k as f64).abs() < 1e-14);
        }
        assert!(centerline(&frame[1..], &lattice).is_err());
    }

    /// The centerline of any frame is the mean of each vertex ring, the lattice's
    /// `ring(k)`, and no other vertex moves it.
    #[test]
    fn the_centerline_is_the_mean_of_each_ring_of_the_lattice() {
        for (i, lattice) in lattices().iter().enumerate() {
            let nv = lattice.vertex_count();
            let u = uniforms(3 * nv, -5.0, 5.0, i as u64);
            let frame: Vec<[f64; 3]> = u.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
            let c = centerline(&frame, lattice).unwrap();
            assert_eq!(c.len(), lattice.rings());
            let mut in_a_ring = vec![false; nv];
            for (k, ck) in c.iter().enumerate() {
                let ring = lattice.ring(k);
                assert_eq!(ring.len(), lattice.p);
                for a in 0..3 {
                    let mean =
                        ring.iter().map(|&v| frame[v as usize][a]).sum::<f64>() / ring.len() as f64;
                    assert!((ck[a] - mean).abs() < 1e-14, "ring {k}");
                }
                for &v in ring {
                    in_a_ring[v as usize] = true;
                }
            }
            let mut moved = frame.clone();
            for (v, x) in moved.iter_mut().enumerate() {
                if !in_a_ring[v] {
                    *x = [1e3; 3];
                }
            }
            assert_eq!(centerline(&moved, lattice).unwrap(), c);
            let end = lattice.end_ring();
            let e = end_point(&c).unwrap();
            let ex = end.iter().map(|&v| frame[v as usize][0]).sum::<f64>() / end.len() as f64;
            assert!((e.x - ex).abs() < 1e-14);
        }
    }

    #[test]
    fn exact_arc_gives_kappa_phi_and_zero_out_of_plane_deflection() {
        let lattice = lattice(13, 10);
        for &(kappa, big_phi) in &[(0.02, 0.7), (0.05, -2.9), (0.001, 3.1), (0.06, PI)] {
            let frame = arc_frame(&lattice, kappa, big_phi, |_| 0.0);
            let c = centerline(&frame, &lattice).unwrap();
            let fit = arc_curvature(&c).unwrap();
            assert!(
                (fit.kappa - kappa).abs() < 1e-12 * kappa.max(1.0),
                "kappa {kappa}: got {}",
                fit.kappa
            );
            assert!(fit.rms_residual < 1e-12);
            // The paper's quadratic fit is low by O((κL)²) on an exact arc.
            let l = 2.0 * lattice.n as f64;
            assert!(fit.kappa_quadratic < kappa);
            assert!((fit.kappa_quadratic - kappa).abs() < 0.2 * kappa * (kappa * l).powi(2));
            let e = end_point(&c).unwrap();
            assert!(wrap_angle(e.phi - big_phi).abs() < 1e-12);
            let x_end = (1.0 - (kappa * l).cos()) / kappa;
            assert!((e.rho - x_end).abs() < 1e-12);
            for p in comoving(&c).unwrap() {
                assert!(p[1].abs() < 1e-12);
            }
        }
    }

    #[test]
    fn deflection_profile_of_known_out_of_plane_modes() {
        // y(s) = ±a sin(πs/L) keeps both ends in the xz plane, so √⟨y²⟩ = a sin(πs/L).
        let lattice = lattice(13, 6);
        let l = 2.0 * lattice.n as f64;
        let a = 0.3;
        let mut acc = DeflectionAccumulator::new(&lattice, 1).unwrap();
        let mut curv = CurvatureAccumulator::new(&lattice, 1).unwrap();
        for i in 0..8 {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            let phi = 0.4 * i as f64 - 1.3;
            let frame = arc_frame(&lattice, 0.03, phi, |s| sign * a * (PI * s / l).sin());
            let c = centerline(&frame, &lattice).unwrap();
            acc.push(&c).unwrap();
            curv.push(&c).unwrap();
        }
        let prof = acc.profile().unwrap();
        assert_eq!(prof.frames, 8);
        for (s, r) in prof.s.iter().zip(&prof.rms) {
            assert!((r - a * (PI * s / l).sin()).abs() < 1e-12, "s {s}: {r}");
        }
        // Every frame has the same |y|: the SE is 0.
        assert!(prof.rms_se.unwrap().iter().all(|&e| e < 1e-12));
        let k = curv.summary().unwrap();
        assert!((k.kappa.value - 0.03).abs() < 1e-12 && k.kappa.se.unwrap() < 1e-12);
        assert!(acc.push(&[[0.0; 3]; 3]).is_err());
        assert!(curv.push(&[[0.0; 3]; 3]).is_err());
    }

    #[test]
    fn unwrapper_removes_jumps() {
        let truth: Vec<f64> = (0..400)
            .map(|i| 0.05 * i as f64 * (1.0 + 0.3 * (i as f64 * 0.1).sin()))
            .collect();
        let raw: Vec<f64> = truth.iter().map(|&t| wrap_angle(t)).collect();
        let un = unwrap_phase(&raw);
        for (u, t) in un.iter().zip(&truth) {
            assert!((u - t).abs() < 1e-9);
        }
        // Backwards through the ±π branch cut.
        let back = unwrap_phase(&[3.1, -3.1, -3.0, 3.0]);
        let want = [3.1, 2.0 * PI - 3.1, 2.0 * PI - 3.0, 3.0];
        for (b, w) in back.iter().zip(&want) {
            assert!((b - w).abs() < 1e-12);
        }
    }
}
