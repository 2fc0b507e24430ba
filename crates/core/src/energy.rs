//! The energy of the polymorphic tube and its exact forces (docs/model.md, paper Sec. II).
//!
//! E = Σ stretching + Σ harmonic bending + Σ hinge + Σ cooperativity + Σ lateral:
//! - stretching of every edge of type i: ½ μsi (|d| − di0)² (paper eq. 1), with
//!   μs1 = μs2 = μs3 = `mu_s`, μs4 = `mu_s4`, d10 = d20 = d30 = d, d40 = √2 d;
//! - harmonic bending of every interior B1, B3, B4 edge: ½ μbi (s − si0)² (paper eq. 2),
//!   s10 = s40 = 0, s30 = sin(2π/P);
//! - the hinge double well of every B2 edge: A s⁴ + B s³ + C s² (paper eq. 3);
//! - cooperativity of consecutive hinges of a protofilament: μc (s2(n, j) − s2(n+1, j))²
//!   (paper eq. 4, every pair once);
//! - lateral coupling of the hinges of neighbouring protofilaments in a hinge ring:
//!   μl (s2(n, j) − s2(n, j+1))², j + 1 taken around the tube, every pair once (not in the
//!   paper; μl = 0 by default).
//!
//! Each bending, hinge, cooperativity and lateral term is applied once per mesh (twice with
//! the `crossed` split). s is the bending sine (docs/model.md), s = (na × nb)·(v − u)/|v − u|.
//!
//! [`ForceField::compute`] runs the fast kernel (`kernel.rs`, generic over the lane type so
//! that the same source serves one replica and SIMD ensembles): edge lengths once for
//! stretching and bending, every triangle's unit normal once (shared by its three edges),
//! then every interior edge's sine with its gradient, which the term's law dE/ds turns
//! into forces. The scalar laws live in [`laws`]; the kernel evaluates the hinge's law
//! itself ([`laws::Hinge`], generic over the lane type) and the harmonic ones in fused form
//! (sums of squares scaled once per list). [`crate::reference`] keeps the
//! straightforward term-by-term implementation that tests check the kernel against.
//!
//! The terms are one table ([`TERMS`], written once in `energy_terms!`: the [`Term`], its
//! key, the `[model]` parameters that switch it on, where it is listed). To add a term:
//! its row there (and its parameters' rows in [`crate::params::REAL_PARAMS`]), its law in
//! [`laws`], its loop in the kernel and in the reference.

use crate::bend::bend_geometry;
use crate::kernel::{self, Coeffs, Topology, Work};
use crate::lanes::Real;
use crate::lattice::Lattice;
pub use crate::laws;
use crate::params::{ModelParams, ParamError};
pub use crate::terms::{EnergyTerms, Listed, Term, TermInfo, TERMS};
use crate::vec3::{cross, norm2, sub, V3};

/// Reusable buffers of [`ForceField::compute`]; after a call they hold that
/// configuration's triangle normals and hinge sines.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    work: Work<f64>,
    /// Hinge sines of the last call, mesh by mesh: `hinge_s[m·N·P + n·P + j]`.
    pub hinge_s: Vec<f64>,
}

/// The model's energy over its lattice: parameters and topology, immutable.
#[derive(Debug, Clone)]
pub struct ForceField {
    lattice: Lattice,
    params: ModelParams,
    s30: f64,
    topo: Topology,
    coeffs: Coeffs,
    /// The centroid of the reference cylinder, the origin of mixed precision's rounding.
    centroid: [f64; 3],
}

impl ForceField {
    /// Builds the lattice and the energy for valid parameters.
    pub fn new(params: &ModelParams) -> Result<ForceField, ParamError> {
        params.validate()?;
        let lattice = Lattice::of_model(params);
        // A term whose coefficients are all zero contributes nothing: skip its loop.
        let enabled = Term::ALL.map(|t| t.is_on(params));
        let s30 = (2.0 * std::f64::consts::PI / params.p as f64).sin();
        let nv = lattice.reference.len() as f64;
        let centroid = lattice
            .reference
            .iter()
            .fold([0.0; 3], |c, p| [c[0] + p[0], c[1] + p[1], c[2] + p[2]])
            .map(|c| c / nv);
        Ok(ForceField {
            centroid,
            s30,
            topo: Topology::new(&lattice),
            coeffs: Coeffs::new(params, s30, enabled),
            lattice,
            params: params.clone(),
        })
    }

    /// The same energy restricted to the given terms (for tests and breakdowns); a term
    /// listed here is evaluated even if its coefficients are zero.
    pub fn with_terms(mut self, terms: &[Term]) -> ForceField {
        let mut on = [false; Term::COUNT];
        for &t in terms {
            on[t as usize] = true;
        }
        self.coeffs.on = on;
        self
    }

    /// The lattice.
    pub fn lattice(&self) -> &Lattice {
        &self.lattice
    }

    /// The parameters.
    pub fn params(&self) -> &ModelParams {
        &self.params
    }

    /// The B3 reference sine sin(2π/P).
    pub fn s30(&self) -> f64 {
        self.s30
    }

    /// Whether term `t` is evaluated.
    pub(crate) fn is_on(&self, t: Term) -> bool {
        self.coeffs.on[t as usize]
    }

    /// Energy and forces (−∇E, overwriting `forces`) at positions `x`, in one pass of
    /// the fast kernel (`kernel.rs`); `scratch` keeps the buffers between calls
    /// and receives the hinge sines.
    pub fn compute(&self, x: &[V3], forces: &mut [V3], scratch: &mut Scratch) -> EnergyTerms {
        let e = kernel::compute(
            &self.topo,
            &self.coeffs,
            x,
            forces,
            &mut scratch.work,
            &mut scratch.hinge_s,
        );
        EnergyTerms::from_terms(e)
    }

    /// The kernel on any lane type (for the ensemble): per-term energies, forces into
    /// `forces`, hinge sines into `hinge_s`.
    #[inline(always)]
    pub(crate) fn compute_lanes<R: Real>(
        &self,
        x: &[[R; 3]],
        forces: &mut [[R; 3]],
        work: &mut Work<R>,
        hinge_s: &mut Vec<R>,
    ) -> [R::Wide; Term::COUNT] {
        kernel::compute(&self.topo, &self.coeffs, x, forces, work, hinge_s)
    }

    /// The centroid of the reference cylinder.
    pub(crate) fn centroid(&self) -> [f64; 3] {
        self.centroid
    }

    /// The energy alone (allocates; for reports and tests).
    pub fn energy(&self, x: &[V3]) -> EnergyTerms {
        let mut f = vec![[0.0; 3]; x.len()];
        self.compute(x, &mut f, &mut Scratch::default())
    }

    /// Energy and forces (allocates; for reports and tests).
    pub fn energy_forces(&self, x: &[V3]) -> (EnergyTerms, Vec<V3>) {
        let mut f = vec![[0.0; 3]; x.len()];
        let e = self.compute(x, &mut f, &mut Scratch::default());
        (e, f)
    }

    /// The sine of every interior edge of every mesh, by type: (B1, B2, B3, B4) lists,
    /// each mesh after the other.
    pub fn sines(&self, x: &[V3]) -> [Vec<f64>; 4] {
        let mut out: [Vec<f64>; 4] = Default::default();
        let mut tn = Vec::new();
        let mut ti = Vec::new();
        for mesh in &self.lattice.meshes {
            tn.clear();
            ti.clear();
            for tri in &mesh.triangles {
                let a = x[tri[0] as usize];
                let nrm = cross(sub(x[tri[1] as usize], a), sub(x[tri[2] as usize], a));
                tn.push(nrm);
                ti.push(1.0 / norm2(nrm));
            }
            for (slot, list) in [&mesh.b1, &mesh.b2, &mesh.b3, &mesh.b4].iter().enumerate() {
                out[slot].extend(list.iter().map(|e| bend_geometry(x, &tn, &ti, e).s));
            }
        }
        out
    }

    /// One sine per hinge, `n·P + j`: the mean over the meshes (docs/model.md).
    pub fn hinge_sines(&self, x: &[V3]) -> Vec<f64> {
        let all = &self.sines(x)[1];
        mean_over_meshes(all, self.lattice.hinge_count())
    }

    /// A hinge sine per vertex, for trajectories and pictures: on a hinge ring the mean
    /// of the two hinges that meet at the vertex (the one hinge there where the other
    /// across the last protofilament is missing: S odd, or past the tube's end); on a
    /// boundary ring the mean of the values of the same column on the neighbouring hinge
    /// rings; on column 0's rings above 2N (S > 0) the value of the vertex across the last
    /// protofilament, whose right partner it is.
    pub fn vertex_hinge_sines(&self, hinge_s: &[f64]) -> Vec<f64> {
        let lat = &self.lattice;
        let mut out = vec![0.0; lat.vertex_count()];
        // The mean of the hinge of column j and its left neighbour's, in ring n.
        let at = |h: u32| match lat.hinge_neighbours[h as usize].left {
            Some(left) => 0.5 * (hinge_s[h as usize] + hinge_s[left as usize]),
            None => hinge_s[h as usize],
        };
        for (k, ring) in lat.rings_iter().enumerate() {
            for (j, &v) in ring.iter().enumerate() {
                let hinge_at = |nn: usize| at(lat.hinge_ring(nn)[j]);
                out[v as usize] = if k % 2 == 1 {
                    hinge_at(k / 2)
                } else {
                    let below = (k >= 2).then(|| hinge_at(k / 2 - 1));
                    let above = (k / 2 < lat.n).then(|| hinge_at(k / 2));
                    match (below, above) {
                        (Some(a), Some(b)) => 0.5 * (a + b),
                        (Some(a), None) | (None, Some(a)) => a,
                        (None, None) => 0.0,
                    }
                };
            }
        }
        for k in lat.rings()..lat.rings() + lat.start {
            let v = lat.vertex(k, 0);
            out[v] = out[lat.vertex(k - lat.start, lat.p - 1)];
        }
        out
    }
}

/// Averages per-mesh values laid out mesh after mesh, `np` values a mesh.
pub fn mean_over_meshes(all: &[f64], np: usize) -> Vec<f64> {
    let meshes = all.len() / np.max(1);
    (0..np)
        .map(|i| (0..meshes).map(|m| all[m * np + i]).sum::<f64>() / meshes as f64)
        .collect()
}
