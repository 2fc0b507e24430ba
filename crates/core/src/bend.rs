//! The geometry of a bending edge (docs/model.md, *Bending angle and its sign*): its sine
//! and the gradient of its dihedral angle, from the unnormalised triangle normals, as the
//! reference implementation and [`crate::ForceField::sines`] evaluate it.

use crate::lattice::BendEdge;
use crate::vec3::{cross, dot, norm2, sub, V3};

/// The geometry of one bending edge: its sine and the gradient of the dihedral angle θ
/// (s = sin θ) with respect to the four vertices.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct BendGeom {
    pub(crate) s: f64,
    /// cos θ = na·nb, so that ∂s/∂x = cos θ ∂θ/∂x.
    pub(crate) c: f64,
    /// ∂θ/∂wa = −|e| Na / |Na|².
    pub(crate) ga: V3,
    /// ∂θ/∂wb = −|e| Nb / |Nb|².
    pub(crate) gb: V3,
    /// Projection parameters of wa and wb on the edge, (w − u)·e/|e|².
    pub(crate) ta: f64,
    pub(crate) tb: f64,
}

/// Sine and angle gradient of an interior edge. Rotating wa about the edge by δ turns na
/// by δ and so θ (the angle from na to nb about e) by −δ; wa moves by δ·ha, ha = |Na|/|e|,
/// which gives ∂θ/∂wa = −(e/|e| × (wa−u))/ha² = −|e| Na/|Na|², and likewise for wb.
/// The edge vertices take the rest so that the gradient is invariant under translations
/// and rotations (the projections ta, tb share it out).
#[inline(always)]
pub(crate) fn bend_geometry(x: &[V3], tn: &[V3], tinv2: &[f64], e: &BendEdge) -> BendGeom {
    let u = x[e.u as usize];
    let v = x[e.v as usize];
    let ed = sub(v, u);
    let l2 = norm2(ed);
    let inv_l = 1.0 / l2.sqrt();
    let na = tn[e.ta as usize];
    let nb = tn[e.tb as usize];
    let ia2 = tinv2[e.ta as usize];
    let ib2 = tinv2[e.tb as usize];
    let inv_ab = (ia2 * ib2).sqrt();
    let s = dot(cross(na, nb), ed) * inv_l * inv_ab;
    let c = dot(na, nb) * inv_ab;
    let l = l2 * inv_l;
    let ga = [-l * ia2 * na[0], -l * ia2 * na[1], -l * ia2 * na[2]];
    let gb = [-l * ib2 * nb[0], -l * ib2 * nb[1], -l * ib2 * nb[2]];
    let inv_l2 = inv_l * inv_l;
    let ta = dot(sub(x[e.wa as usize], u), ed) * inv_l2;
    let tb = dot(sub(x[e.wb as usize], u), ed) * inv_l2;
    BendGeom {
        s,
        c,
        ga,
        gb,
        ta,
        tb,
    }
}
