//! The fast energy-and-force kernel, generic over the lane type ([`Real`]): `f64` for one
//! replica ([`crate::ForceField::compute`]), [`crate::lanes::Pack`] for several replicas
//! in SIMD lanes ([`crate::ensemble::Ensemble`]). One source, so every lane computes
//! exactly what the scalar kernel computes.
//!
//! One call flows in four passes over flat index tables built once ([`Topology`]):
//! 1. stretching: every edge's length ℓ and 1/ℓ (kept in [`Work`], since every bending
//!    edge is also a stretching edge and needs both) and, where the term is on, its
//!    spring force ½ μ (ℓ − ℓ0)²;
//! 2. normals: every triangle's unit normal n̂ and 1/|N| (N the unnormalised normal),
//!    each shared by the three edges of the triangle;
//! 3. harmonic bending of the B1, B3, B4 edges of each mesh: the sine
//!    s = (n̂a × n̂b)·ê, its gradient and the scatter of −dE/ds ∂s/∂x in one go;
//! 4. hinges of each mesh: first the sine and the gradient factors of every hinge
//!    (cooperativity couples consecutive hinges of a protofilament, the lateral coupling
//!    neighbouring hinges of a ring), then dE/ds of the double well plus the couplings,
//!    and the scatter.
//!
//! The gradient of s (docs/model.md): with θ the dihedral angle, s = sin θ, c = cos θ = n̂a·n̂b,
//! ∂θ/∂wa = −ℓ N̂a/|Na| for the wing vertex wa (and likewise wb); the edge ends take the
//! rest in the proportions t = (w − u)·e/ℓ² so that the gradient is free of net force
//! and torque. The force on wa is then dE/ds · c ℓ/|Na| · n̂a, stored as the factor
//! `qa = c ℓ/|Na|`.
//!
//! Energies are accumulated per term as sums of squares and scaled once per list, in
//! [`Real::Wide`] (double precision also when the kernel runs in single, [`crate::mixed`]);
//! the order of every operation is fixed by this source, so results are reproducible
//! bit for bit and independent of how replicas are grouped into lanes.

use crate::lanes::v::{add, add_to, cross, dot, scale, sub, sub_from};
use crate::lanes::Real;
use crate::lattice::{BendEdge, HingeNeighbours, Lattice};
use crate::laws::Hinge;
use crate::params::ModelParams;
use crate::terms::Term;
use std::collections::HashMap;

/// A bending edge by flat indices: vertices u → v with wings wa, wb, its triangles (in
/// the flat triangle table of all meshes) and its stretching edge.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BendIdx {
    u: u32,
    v: u32,
    wa: u32,
    wb: u32,
    ta: u32,
    tb: u32,
    e: u32,
}

/// One mesh's bending edges by type.
#[derive(Debug, Clone)]
struct MeshIdx {
    b1: Vec<BendIdx>,
    b2: Vec<BendIdx>,
    b3: Vec<BendIdx>,
    b4: Vec<BendIdx>,
}

/// Flat index tables of the lattice, built once.
#[derive(Debug, Clone)]
pub(crate) struct Topology {
    nv: usize,
    /// Hinges per mesh, N·P.
    np: usize,
    /// The neighbours of every hinge (indices within a mesh's hinges).
    hinge_nb: Vec<HingeNeighbours>,
    /// Every stretching edge: B1, B2, B3, B4 lists one after the other.
    edges: Vec<[u32; 2]>,
    /// End of each type's run in `edges`.
    class_end: [usize; 4],
    /// The rest lengths of `edges` in runs of one value: (end of the run in `edges`, rest
    /// length), each type's runs ending at its `class_end`.
    rest_runs: Vec<(usize, f64)>,
    /// Every triangle of every mesh, mesh after mesh.
    tris: Vec<[u32; 3]>,
    meshes: Vec<MeshIdx>,
}

impl Topology {
    pub(crate) fn new(lat: &Lattice) -> Topology {
        let mut edges = Vec::new();
        let mut class_end = [0; 4];
        for (c, list) in [&lat.b1, &lat.b2, &lat.b3, &lat.b4].into_iter().enumerate() {
            edges.extend_from_slice(list);
            class_end[c] = edges.len();
        }
        let rest = lat.rest_lengths();
        let mut rest_runs: Vec<(usize, f64)> = Vec::new();
        let mut begin = 0;
        for &end in &class_end {
            for i in begin..end {
                match rest_runs.last_mut() {
                    Some((e, l0)) if *e > begin && *l0 == rest[i] => *e = i + 1,
                    _ => rest_runs.push((i + 1, rest[i])),
                }
            }
            begin = end;
        }
        let mut edge_of: HashMap<(u32, u32), u32> = HashMap::new();
        for (i, &[a, b]) in edges.iter().enumerate() {
            edge_of.entry((a.min(b), a.max(b))).or_insert(i as u32);
        }
        let mut tris = Vec::new();
        let mut meshes = Vec::new();
        for mesh in &lat.meshes {
            let base = tris.len() as u32;
            tris.extend_from_slice(&mesh.triangles);
            let flat = |list: &[BendEdge]| -> Vec<BendIdx> {
                list.iter()
                    .map(|b| BendIdx {
                        u: b.u,
                        v: b.v,
                        wa: b.wa,
                        wb: b.wb,
                        ta: base + b.ta,
                        tb: base + b.tb,
                        e: edge_of[&(b.u.min(b.v), b.u.max(b.v))],
                    })
                    .collect()
            };
            meshes.push(MeshIdx {
                b1: flat(&mesh.b1),
                b2: flat(&mesh.b2),
                b3: flat(&mesh.b3),
                b4: flat(&mesh.b4),
            });
        }
        Topology {
            nv: lat.vertex_count(),
            np: lat.hinge_count(),
            hinge_nb: lat.hinge_neighbours.clone(),
            edges,
            class_end,
            rest_runs,
            tris,
            meshes,
        }
    }
}

/// The stretching terms of the B1 … B4 edge lists.
const STRETCH: [Term; 4] = [
    Term::StretchB1,
    Term::StretchB2,
    Term::StretchB3,
    Term::StretchB4,
];

/// The harmonic bending terms of a mesh's B1, B3, B4 edge lists.
const BEND: [Term; 3] = [Term::BendB1, Term::BendB3, Term::BendB4];

/// The coefficients of the terms, and which terms are evaluated.
#[derive(Debug, Clone)]
pub(crate) struct Coeffs {
    /// Stretching rigidity of B1…B4 (the rest lengths are the lattice's, in [`Topology`]).
    mu_s: [f64; 4],
    /// Bending rigidity and reference sine of B1, B3, B4.
    mu_b: [f64; 3],
    s0: [f64; 3],
    a: f64,
    b: f64,
    c: f64,
    mu_c: f64,
    mu_l: f64,
    /// Evaluated terms, indexed by [`Term`].
    pub(crate) on: [bool; Term::COUNT],
}

impl Coeffs {
    pub(crate) fn new(p: &ModelParams, s30: f64, on: [bool; Term::COUNT]) -> Coeffs {
        Coeffs {
            mu_s: [p.mu_s, p.mu_s, p.mu_s, p.mu_s4],
            mu_b: [p.mu_b1, p.mu_b3, p.mu_b4],
            s0: [0.0, s30, 0.0],
            a: p.a,
            b: p.b,
            c: p.c,
            mu_c: p.mu_c,
            mu_l: p.mu_l,
            on,
        }
    }
}

/// The geometry of one bending edge that its scatter needs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Geom<R> {
    s: R,
    /// c ℓ/|Na| and c ℓ/|Nb|: the wing forces per unit dE/ds, along n̂a and n̂b.
    qa: R,
    qb: R,
    /// Projections (w − u)·e/ℓ² of the wings on the edge.
    ta: R,
    tb: R,
}

/// Reusable buffers of the kernel (no allocation after the first call).
#[derive(Debug, Clone, Default)]
pub(crate) struct Work<R> {
    /// Per triangle: unit normal and 1/|N|.
    tri: Vec<[R; 4]>,
    /// Per stretching edge: ℓ and 1/ℓ.
    el: Vec<[R; 2]>,
    /// Per hinge of the current mesh.
    hinge: Vec<Geom<R>>,
}

/// Energy (per term, in [`Term`] order) and forces (overwriting `f`) at `x`; the
/// hinge sines, mesh after mesh, into `hinge_s`. Always inlined, so that the ensemble's
/// step compiles it for the instruction set it is dispatched to.
#[inline(always)]
pub(crate) fn compute<R: Real>(
    t: &Topology,
    k: &Coeffs,
    x: &[[R; 3]],
    f: &mut [[R; 3]],
    w: &mut Work<R>,
    hinge_s: &mut Vec<R>,
) -> [R::Wide; Term::COUNT] {
    assert_eq!(x.len(), t.nv, "position count");
    assert_eq!(f.len(), t.nv, "force count");
    let z = R::splat(0.0);
    let zw = <R::Wide as Real>::splat(0.0);
    f.fill([z; 3]);
    let mut en = [zw; Term::COUNT];

    // 1. Stretching, and every edge's length for the bending terms.
    w.el.resize(t.edges.len(), [z; 2]);
    let (mut start, mut runs) = (0, t.rest_runs.iter().peekable());
    for (c, term) in STRETCH.into_iter().enumerate() {
        let end = t.class_end[c];
        let mut sum = <R::Wide as Real>::splat(0.0);
        // The type's runs of one rest length, summed into one sum of squares.
        while let Some(&(run_end, l0)) = runs.next_if(|r| r.0 <= end) {
            let (edges, el) = (&t.edges[start..run_end], &mut w.el[start..run_end]);
            if k.on[term as usize] {
                stretch::<R, true>(x, f, edges, el, &mut sum, k.mu_s[c], l0);
            } else {
                stretch::<R, false>(x, f, edges, el, &mut sum, k.mu_s[c], l0);
            }
            start = run_end;
        }
        if k.on[term as usize] {
            en[term as usize] = <R::Wide as Real>::splat(0.5 * k.mu_s[c]) * sum;
        }
        start = end;
    }

    // 2. Unit normals of every triangle.
    w.tri.resize(t.tris.len(), [z; 4]);
    let one = R::splat(1.0);
    for (tri, out) in t.tris.iter().zip(w.tri.iter_mut()) {
        let a = x[tri[0] as usize];
        let nrm = cross(sub(x[tri[1] as usize], a), sub(x[tri[2] as usize], a));
        let inv = one / dot(nrm, nrm).sqrt();
        *out = [nrm[0] * inv, nrm[1] * inv, nrm[2] * inv, inv];
    }

    let np = t.np;
    hinge_s.resize(np * t.meshes.len(), z);
    w.hinge.resize(
        np,
        Geom {
            s: z,
            qa: z,
            qb: z,
            ta: z,
            tb: z,
        },
    );
    for (m, mesh) in t.meshes.iter().enumerate() {
        // 3. Harmonic bending.
        for (i, list) in [&mesh.b1, &mesh.b3, &mesh.b4].into_iter().enumerate() {
            let term = BEND[i] as usize;
            if k.on[term] {
                let e = bend_harmonic(x, f, &w.tri, &w.el, list, k.mu_b[i], k.s0[i]);
                en[term] += e;
            }
        }
        // 4. Hinges: every sine first, then the forces.
        let hs = &mut hinge_s[m * np..(m + 1) * np];
        for ((e, g), s) in mesh.b2.iter().zip(w.hinge.iter_mut()).zip(hs.iter_mut()) {
            *g = geom(x, &w.tri, &w.el, e).0;
            *s = g.s;
        }
        let on = |t: Term| k.on[t as usize];
        let (hinge_on, coop_on, lateral_on) = (on(Term::Hinge), on(Term::Coop), on(Term::Lateral));
        if !(hinge_on || coop_on || lateral_on) {
            continue;
        }
        let hs = &hinge_s[m * np..(m + 1) * np];
        let law = Hinge::<R>::new(k.a, k.b, k.c);
        let mu2 = R::splat(2.0 * k.mu_c);
        let mu2l = R::splat(2.0 * k.mu_l);
        let (mut e_h, mut e_c, mut e_l) = (zw, zw, zw);
        for ((e, g), (&s, nbr)) in mesh
            .b2
            .iter()
            .zip(&w.hinge[..np])
            .zip(hs.iter().zip(&t.hinge_nb))
        {
            let mut de = z;
            if hinge_on {
                let (eh, dh) = law.eval(s);
                e_h += eh.widen();
                de += dh;
            }
            if coop_on {
                // Pair (hinge, above) counted once, from its lower hinge.
                if let Some(a) = nbr.above {
                    let ds = s - hs[a as usize];
                    e_c += (ds * ds).widen();
                    de += mu2 * ds;
                }
                if let Some(b) = nbr.below {
                    de -= mu2 * (hs[b as usize] - s);
                }
            }
            if lateral_on {
                // Pair (hinge, right) counted once, from its left hinge.
                if let Some(r) = nbr.right {
                    let ds = s - hs[r as usize];
                    e_l += (ds * ds).widen();
                    de += mu2l * ds;
                }
                if let Some(l) = nbr.left {
                    de -= mu2l * (hs[l as usize] - s);
                }
            }
            let (na, nb) = (normal(&w.tri, e.ta), normal(&w.tri, e.tb));
            scatter(f, e, na, nb, g, de);
        }
        if hinge_on {
            en[Term::Hinge as usize] += e_h;
        }
        if coop_on {
            en[Term::Coop as usize] += <R::Wide as Real>::splat(k.mu_c) * e_c;
        }
        if lateral_on {
            en[Term::Lateral as usize] += <R::Wide as Real>::splat(k.mu_l) * e_l;
        }
    }
    en
}

/// The stretching of one edge list of rest length `l0`; always stores ℓ and 1/ℓ, adds
/// forces and (ℓ − ℓ0)² to `sum` (in [`Real::Wide`]) if `FORCES`.
#[inline(always)]
fn stretch<R: Real, const FORCES: bool>(
    x: &[[R; 3]],
    f: &mut [[R; 3]],
    edges: &[[u32; 2]],
    el: &mut [[R; 2]],
    sum: &mut R::Wide,
    mu: f64,
    l0: f64,
) {
    let (mu_r, l0_r, one) = (R::splat(mu), R::splat(l0), R::splat(1.0));
    for (&[a, b], out) in edges.iter().zip(el.iter_mut()) {
        let (a, b) = (a as usize, b as usize);
        let d = sub(x[b], x[a]);
        let len = dot(d, d).sqrt();
        let inv = one / len;
        *out = [len, inv];
        if FORCES {
            let dx = len - l0_r;
            *sum += (dx * dx).widen();
            let kd = scale(mu_r * dx * inv, d);
            add_to(&mut f[a], kd);
            sub_from(&mut f[b], kd);
        }
    }
}

#[inline(always)]
fn normal<R: Real>(tri: &[[R; 4]], t: u32) -> [R; 3] {
    let n = tri[t as usize];
    [n[0], n[1], n[2]]
}

/// Sine and gradient factors of a bending edge, with the two unit normals.
#[inline(always)]
fn geom<R: Real>(
    x: &[[R; 3]],
    tri: &[[R; 4]],
    el: &[[R; 2]],
    e: &BendIdx,
) -> (Geom<R>, [R; 3], [R; 3]) {
    let u = x[e.u as usize];
    let ed = sub(x[e.v as usize], u);
    let [len, inv] = el[e.e as usize];
    let (ta4, tb4) = (tri[e.ta as usize], tri[e.tb as usize]);
    let na = [ta4[0], ta4[1], ta4[2]];
    let nb = [tb4[0], tb4[1], tb4[2]];
    let s = dot(cross(na, nb), ed) * inv;
    let cl = dot(na, nb) * len;
    let inv2 = inv * inv;
    let ta = dot(sub(x[e.wa as usize], u), ed) * inv2;
    let tb = dot(sub(x[e.wb as usize], u), ed) * inv2;
    let g = Geom {
        s,
        qa: cl * ta4[3],
        qb: cl * tb4[3],
        ta,
        tb,
    };
    (g, na, nb)
}

/// Adds −dE/ds ∂s/∂x to the four vertices of the edge.
#[inline(always)]
fn scatter<R: Real>(f: &mut [[R; 3]], e: &BendIdx, na: [R; 3], nb: [R; 3], g: &Geom<R>, de: R) {
    let fa = scale(de * g.qa, na);
    let fb = scale(de * g.qb, nb);
    let fv = add(scale(g.ta, fa), scale(g.tb, fb));
    add_to(&mut f[e.wa as usize], fa);
    add_to(&mut f[e.wb as usize], fb);
    sub_from(&mut f[e.v as usize], fv);
    sub_from(&mut f[e.u as usize], sub(add(fa, fb), fv));
}

/// Harmonic bending ½ μ (s − s0)² over one edge list; returns its energy.
#[inline(always)]
fn bend_harmonic<R: Real>(
    x: &[[R; 3]],
    f: &mut [[R; 3]],
    tri: &[[R; 4]],
    el: &[[R; 2]],
    list: &[BendIdx],
    mu: f64,
    s0: f64,
) -> R::Wide {
    let (mu_r, s0_r) = (R::splat(mu), R::splat(s0));
    let mut sum = <R::Wide as Real>::splat(0.0);
    for e in list {
        let (g, na, nb) = geom(x, tri, el, e);
        let ds = g.s - s0_r;
        sum += (ds * ds).widen();
        scatter(f, e, na, nb, &g, mu_r * ds);
    }
    <R::Wide as Real>::splat(0.5 * mu) * sum
}
