//! Lattices and synthetic frames with known geometry for the tests.

use super::geometry::column_angle;
use polytube_core::seeding::{RngCore, SeedableRng, SplitMix64};
use polytube_core::{Lattice, ModelParams};

/// The lattice of P protofilaments and N sections, the model's defaults otherwise.
pub(crate) fn lattice(p: usize, n: usize) -> Lattice {
    Lattice::of_model(&ModelParams {
        p,
        n,
        ..ModelParams::default()
    })
}

/// Every kind of lattice the observables must index correctly, by their tables alone:
/// symmetric ones, and S-start ones with a seam (13_3, 14_3, S odd) and without (S = 2),
/// in every split.
pub(crate) fn lattices() -> Vec<Lattice> {
    use polytube_core::params::Diagonals::{Crossed, Uniform, Zigzag};
    [
        (5, 1, 0, Crossed),
        (13, 3, 0, Crossed),
        (14, 4, 0, Crossed),
        (13, 3, 3, Crossed),
        (14, 4, 3, Zigzag),
        (8, 2, 2, Crossed),
        (7, 2, 1, Uniform),
    ]
    .into_iter()
    .map(|(p, n, start, diagonals)| Lattice::with_start(p, n, start, diagonals))
    .collect()
}

/// A uniform number in [0, 1).
pub(crate) fn uniform(g: &mut SplitMix64) -> f64 {
    (g.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// `len` numbers uniform in [lo, hi), seeded.
pub(crate) fn uniforms(len: usize, lo: f64, hi: f64, seed: u64) -> Vec<f64> {
    let mut g = SplitMix64::seed_from_u64(seed);
    (0..len).map(|_| lo + (hi - lo) * uniform(&mut g)).collect()
}

/// A frame whose centerline is the exact circular arc x(s) = (1 − cos κs)/κ,
/// z(s) = sin(κs)/κ in the xz plane, moved out of plane by `y_extra(s)`, then rotated
/// about Z by `big_phi`. Ring k sits in the plane normal to the arc at s = k, so its mean
/// is exactly the arc point. Vertices outside every ring keep their reference positions.
pub(crate) fn arc_frame(
    lattice: &Lattice,
    kappa: f64,
    big_phi: f64,
    y_extra: impl Fn(f64) -> f64,
) -> Vec<[f64; 3]> {
    let r = lattice.radius;
    let (sp, cp) = big_phi.sin_cos();
    let mut frame = lattice.reference.clone();
    for (k, ring) in lattice.rings_iter().enumerate() {
        let s = k as f64;
        let (sk, ck) = (kappa * s).sin_cos();
        let centre = [(1.0 - ck) / kappa, y_extra(s), sk / kappa];
        // In-plane normal e1 = (cos κs, 0, −sin κs), binormal e2 = (0, 1, 0).
        for (j, &v) in ring.iter().enumerate() {
            let (st, ct) = column_angle(lattice.p, j).sin_cos();
            let x = centre[0] + r * ct * ck;
            let y = centre[1] + r * st;
            let z = centre[2] - r * ct * sk;
            frame[v as usize] = [cp * x - sp * y, sp * x + cp * y, z];
        }
    }
    frame
}
