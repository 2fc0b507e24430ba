//! The straightforward implementation of the energy and its forces, kept as the check of
//! the fast kernel (`kernel.rs`, behind [`ForceField::compute`]): the terms of
//! docs/model.md's energy evaluated one list at a time as the formulas read, with the
//! unnormalised triangle normals and the dihedral-angle gradient of each bending edge. Tests
//! compare the fast kernel against it (energies to 1e-12 relative, forces to rounding); it is
//! also what [`ForceField::sines`] uses. Slow and allocating: not for production runs.

use crate::bend::{bend_geometry, BendGeom};
use crate::energy::ForceField;
use crate::lattice::BendEdge;
use crate::laws;
use crate::terms::{EnergyTerms, Term};
use crate::vec3::{add_scaled, cross, norm2, sub, V3};

/// Adds −dE/ds · ∂s/∂x to the four vertices of the edge.
#[inline(always)]
pub(crate) fn scatter(f: &mut [V3], e: &BendEdge, g: &BendGeom, de_ds: f64) {
    let k = -de_ds * g.c;
    add_scaled(&mut f[e.wa as usize], k, g.ga);
    add_scaled(&mut f[e.wb as usize], k, g.gb);
    add_scaled(&mut f[e.u as usize], -k * (1.0 - g.ta), g.ga);
    add_scaled(&mut f[e.u as usize], -k * (1.0 - g.tb), g.gb);
    add_scaled(&mut f[e.v as usize], -k * g.ta, g.ga);
    add_scaled(&mut f[e.v as usize], -k * g.tb, g.gb);
}

/// Energy and forces (−∇E, overwriting `forces`) at positions `x`, computed term by term
/// as the formulas read (see the module doc).
pub fn compute(ff: &ForceField, x: &[V3], forces: &mut [V3]) -> EnergyTerms {
    let lat = ff.lattice();
    let p = ff.params();
    let hinge_law = laws::Hinge::<f64>::new(p.a, p.b, p.c);
    assert_eq!(x.len(), lat.vertex_count(), "position count");
    assert_eq!(forces.len(), x.len(), "force count");
    forces.iter_mut().for_each(|f| *f = [0.0; 3]);
    let mut en = EnergyTerms::default();

    let rest = lat.rest_lengths();
    let mut first = 0;
    for (term, list, mu) in [
        (Term::StretchB1, &lat.b1, p.mu_s),
        (Term::StretchB2, &lat.b2, p.mu_s),
        (Term::StretchB3, &lat.b3, p.mu_s),
        (Term::StretchB4, &lat.b4, p.mu_s4),
    ] {
        let l0s = &rest[first..first + list.len()];
        first += list.len();
        if !ff.is_on(term) {
            continue;
        }
        let mut sum = 0.0;
        for (&[a, b], &l0) in list.iter().zip(l0s) {
            let d = sub(x[b as usize], x[a as usize]);
            let len = norm2(d).sqrt();
            let (e, de) = laws::harmonic(mu, len, l0);
            sum += e;
            let k = de / len;
            add_scaled(&mut forces[a as usize], k, d);
            add_scaled(&mut forces[b as usize], -k, d);
        }
        en.add(term, sum);
    }

    let np = lat.hinge_count();
    let mut hinge_s = vec![0.0; np * lat.meshes.len()];
    let mut tri_n: Vec<V3> = Vec::new();
    let mut tri_inv2: Vec<f64> = Vec::new();
    let mut hinge: Vec<BendGeom> = Vec::new();
    for (m, mesh) in lat.meshes.iter().enumerate() {
        let nt = mesh.triangles.len();
        tri_n.resize(nt, [0.0; 3]);
        tri_inv2.resize(nt, 0.0);
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let a = x[tri[0] as usize];
            let nrm = cross(sub(x[tri[1] as usize], a), sub(x[tri[2] as usize], a));
            tri_n[t] = nrm;
            tri_inv2[t] = 1.0 / norm2(nrm);
        }
        let (tn, ti) = (&tri_n[..], &tri_inv2[..]);
        for (term, list, mu, s0) in [
            (Term::BendB1, &mesh.b1, p.mu_b1, 0.0),
            (Term::BendB3, &mesh.b3, p.mu_b3, ff.s30()),
            (Term::BendB4, &mesh.b4, p.mu_b4, 0.0),
        ] {
            if !ff.is_on(term) {
                continue;
            }
            let mut sum = 0.0;
            for e in list.iter() {
                let g = bend_geometry(x, tn, ti, e);
                let (en_e, de) = laws::harmonic(mu, g.s, s0);
                sum += en_e;
                scatter(forces, e, &g, de);
            }
            en.add(term, sum);
        }
        // Hinges: the sine of every hinge first, since cooperativity couples them.
        hinge.resize(np, BendGeom::default());
        for (i, e) in mesh.b2.iter().enumerate() {
            let g = bend_geometry(x, tn, ti, e);
            hinge_s[m * np + i] = g.s;
            hinge[i] = g;
        }
        let hs = &hinge_s[m * np..(m + 1) * np];
        let (hinge_on, coop_on) = (ff.is_on(Term::Hinge), ff.is_on(Term::Coop));
        let lateral_on = ff.is_on(Term::Lateral);
        let (mut e_h, mut e_c, mut e_l) = (0.0, 0.0, 0.0);
        for (i, e) in mesh.b2.iter().enumerate() {
            let s = hs[i];
            let nb = lat.hinge_neighbours[i];
            let mut de = 0.0;
            if hinge_on {
                let (eh, dh) = hinge_law.eval(s);
                e_h += eh;
                de += dh;
            }
            if coop_on {
                // Pair (hinge, above) counted once, from its lower hinge.
                if let Some(a) = nb.above {
                    let (ec, dc) = laws::coop(p.mu_c, s, hs[a as usize]);
                    e_c += ec;
                    de += dc;
                }
                if let Some(b) = nb.below {
                    let (_, dc) = laws::coop(p.mu_c, hs[b as usize], s);
                    de -= dc;
                }
            }
            if lateral_on {
                // Pair (hinge, right) counted once, from its left hinge.
                if let Some(r) = nb.right {
                    let (el, dl) = laws::lateral(p.mu_l, s, hs[r as usize]);
                    e_l += el;
                    de += dl;
                }
                if let Some(l) = nb.left {
                    let (_, dl) = laws::lateral(p.mu_l, hs[l as usize], s);
                    de -= dl;
                }
            }
            if hinge_on || coop_on || lateral_on {
                scatter(forces, e, &hinge[i], de);
            }
        }
        if hinge_on {
            en.add(Term::Hinge, e_h);
        }
        if coop_on {
            en.add(Term::Coop, e_c);
        }
        if lateral_on {
            en.add(Term::Lateral, e_l);
        }
    }
    en.finish();
    en
}

/// Energy and forces by [`compute`], allocating the force array.
pub fn energy_forces(ff: &ForceField, x: &[V3]) -> (EnergyTerms, Vec<V3>) {
    let mut f = vec![[0.0; 3]; x.len()];
    let e = compute(ff, x, &mut f);
    (e, f)
}
