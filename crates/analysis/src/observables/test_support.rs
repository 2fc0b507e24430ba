//! Synthetic lattices with known geometry for the tests.

use super::geometry::LatticeShape;

/// A frame whose centerline is the exact circular arc x(s) = (1 − cos κs)/κ,
/// z(s) = sin(κs)/κ in the xz plane, moved out of plane by `y_extra(s)`, then rotated
/// about Z by `big_phi`. Ring k sits in the plane normal to the arc at s = k, so its mean
/// is exactly the arc point.
pub(crate) fn arc_frame(
    shape: &LatticeShape,
    kappa: f64,
    big_phi: f64,
    y_extra: impl Fn(f64) -> f64,
) -> Vec<[f64; 3]> {
    let r = shape.radius();
    let (sp, cp) = big_phi.sin_cos();
    let mut frame = Vec::with_capacity(shape.vertices());
    for k in 0..shape.rings() {
        let s = k as f64;
        let (sk, ck) = (kappa * s).sin_cos();
        let centre = [(1.0 - ck) / kappa, y_extra(s), sk / kappa];
        // In-plane normal e1 = (cos κs, 0, −sin κs), binormal e2 = (0, 1, 0).
        for j in 0..shape.p() {
            let (st, ct) = shape.theta(j).sin_cos();
            let x = centre[0] + r * ct * ck;
            let y = centre[1] + r * st;
            let z = centre[2] - r * ct * sk;
            frame.push([cp * x - sp * y, sp * x + cp * y, z]);
        }
    }
    frame
}
