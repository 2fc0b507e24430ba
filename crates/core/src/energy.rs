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

use crate::kernel::{self, Coeffs, Topology, Work};
use crate::lanes::Real;
use crate::lattice::Lattice;
use crate::params::RealParam;
use crate::params::{ModelParams, ParamError};
use crate::reference;
use crate::vec3::{cross, norm2, sub, V3};
use serde::{Deserialize, Serialize};

/// What a term is: its key, the parameters that switch it on, and where it is listed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TermInfo {
    /// The term.
    pub term: Term,
    /// Its key in breakdowns, time series and Python's dicts (`stretch_b1`, …).
    pub key: &'static str,
    /// What it is, in a few words.
    pub what: &'static str,
    /// The `[model]` keys of its coefficients: the term is evaluated when one is not 0.
    pub params: &'static [&'static str],
    /// Where the term is a column of the run's time series and summary.
    pub listed: Listed,
}

/// Where a term is a column of `timeseries.csv` and `summary.json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Listed {
    /// In every run.
    Always,
    /// In the runs whose model switches it on (a coefficient not 0): a term that came
    /// after the time series' columns were fixed, so that the files of models without it
    /// stay as they were.
    WhenOn,
}

macro_rules! energy_terms {
    ($($(#[$doc:meta])* $variant:ident $key:ident [$($param:literal),*] $listed:ident $what:literal),* $(,)?) => {
        /// The energy terms, for masks and breakdowns, in breakdown order.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum Term {
            $($(#[$doc])* $variant),*
        }

        impl Term {
            /// How many terms there are.
            pub const COUNT: usize = [$(Term::$variant),*].len();
            /// Every term, in breakdown order.
            pub const ALL: [Term; Term::COUNT] = [$(Term::$variant),*];
        }

        /// The table of terms, in [`Term`] order.
        pub const TERMS: [TermInfo; Term::COUNT] = [$(TermInfo {
            term: Term::$variant,
            key: stringify!($key),
            what: $what,
            params: &[$($param),*],
            listed: Listed::$listed,
        }),*];

        impl EnergyTerms {
            /// The keys, in order: every term's, then `total`.
            pub const KEYS: [&'static str; Term::COUNT + 1] = [$(stringify!($key),)* "total"];

            $(
                #[doc = concat!("The energy of ", $what, ".")]
                pub fn $key(&self) -> f64 {
                    self.terms[Term::$variant as usize]
                }
            )*
        }
    };
}

energy_terms! {
    /// Stretching of B1 edges.
    StretchB1 stretch_b1 ["mu_s"] Always "the stretching of the B1 edges",
    /// Stretching of B2 edges.
    StretchB2 stretch_b2 ["mu_s"] Always "the stretching of the B2 edges",
    /// Stretching of B3 edges.
    StretchB3 stretch_b3 ["mu_s"] Always "the stretching of the B3 edges",
    /// Stretching of B4 edges.
    StretchB4 stretch_b4 ["mu_s4"] Always "the stretching of the B4 edges",
    /// Harmonic bending across B1 edges.
    BendB1 bend_b1 ["mu_b1"] Always "the harmonic bending across the B1 edges",
    /// Harmonic bending across B3 edges.
    BendB3 bend_b3 ["mu_b3"] Always "the harmonic bending across the B3 edges",
    /// Harmonic bending across B4 edges.
    BendB4 bend_b4 ["mu_b4"] Always "the harmonic bending across the B4 edges",
    /// The hinge double well on B2 edges.
    Hinge hinge ["A", "B", "C"] Always "the hinge double well",
    /// Cooperativity between consecutive hinges of a protofilament.
    Coop coop ["mu_c"] Always "the cooperativity along the protofilaments",
    /// Lateral coupling between the hinges of neighbouring protofilaments in a ring.
    Lateral lateral ["mu_l"] WhenOn "the lateral coupling of the hinges in a ring",
}

impl Term {
    /// The term's row of [`TERMS`].
    pub fn info(self) -> &'static TermInfo {
        &TERMS[self as usize]
    }

    /// The term's key in breakdowns (`stretch_b1`, …, `lateral`).
    pub fn key(self) -> &'static str {
        self.info().key
    }

    /// Whether the term contributes under `m`: one of its coefficients is not 0.
    pub fn is_on(self, m: &ModelParams) -> bool {
        self.info().params.iter().any(|k| {
            let r = RealParam::of(k).expect("a term's parameters are model parameters");
            (r.get)(m) != 0.0
        })
    }

    /// Whether the term is a column of the time series and summary of a run of `m`.
    pub fn is_listed(self, m: &ModelParams) -> bool {
        match self.info().listed {
            Listed::Always => true,
            Listed::WhenOn => self.is_on(m),
        }
    }
}

/// The energy broken down by term ([`Term`] indexes it; every term has a named accessor);
/// `total` is their sum. In kB·T0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnergyTerms {
    terms: [f64; Term::COUNT],
    /// The sum of the terms.
    pub total: f64,
}

impl std::ops::Index<Term> for EnergyTerms {
    type Output = f64;
    fn index(&self, t: Term) -> &f64 {
        &self.terms[t as usize]
    }
}

impl EnergyTerms {
    /// The values in the order of [`EnergyTerms::KEYS`].
    pub fn values(&self) -> [f64; Term::COUNT + 1] {
        std::array::from_fn(|i| self.terms.get(i).copied().unwrap_or(self.total))
    }

    /// The value of one term.
    pub fn get(&self, term: Term) -> f64 {
        self[term]
    }

    /// The (key, value) pairs of the terms listed for a run of `m` ([`Term::is_listed`]),
    /// then `total`: the energy columns of its time series and summary.
    pub fn listed(&self, m: &ModelParams) -> Vec<(&'static str, f64)> {
        Term::ALL
            .iter()
            .filter(|t| t.is_listed(m))
            .map(|&t| (t.key(), self[t]))
            .chain([("total", self.total)])
            .collect()
    }

    /// The keys of [`EnergyTerms::listed`] for a run of `m`.
    pub fn listed_keys(m: &ModelParams) -> Vec<&'static str> {
        EnergyTerms::default()
            .listed(m)
            .into_iter()
            .map(|(k, _)| k)
            .collect()
    }

    /// The breakdown of per-term energies (in [`Term`] order), with their total.
    pub fn from_terms(terms: [f64; Term::COUNT]) -> EnergyTerms {
        let mut en = EnergyTerms { terms, total: 0.0 };
        en.finish();
        en
    }

    pub(crate) fn add(&mut self, term: Term, e: f64) {
        self.terms[term as usize] += e;
    }

    pub(crate) fn finish(&mut self) {
        self.total = self.terms.iter().sum();
    }
}

/// As a map of [`EnergyTerms::KEYS`] to the values.
impl Serialize for EnergyTerms {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(EnergyTerms::KEYS.len()))?;
        for (k, v) in EnergyTerms::KEYS.iter().zip(self.values()) {
            m.serialize_entry(k, &v)?;
        }
        m.end()
    }
}

/// From a map of [`EnergyTerms::KEYS`] to values; a term missing from it is 0.
impl<'de> Deserialize<'de> for EnergyTerms {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<EnergyTerms, D::Error> {
        let map = std::collections::HashMap::<String, f64>::deserialize(d)?;
        let at = |k: &str| map.get(k).copied().unwrap_or(0.0);
        Ok(EnergyTerms {
            terms: Term::ALL.map(|t| at(t.key())),
            total: at("total"),
        })
    }
}

/// The scalar laws of the terms: energy and its derivative, returned together.
pub mod laws {
    use crate::lanes::Real;

    /// Harmonic spring ½ μ (x − x0)²: returns (energy, dE/dx).
    #[inline(always)]
    pub fn harmonic(mu: f64, x: f64, x0: f64) -> (f64, f64) {
        let dx = x - x0;
        (0.5 * mu * dx * dx, mu * dx)
    }

    /// The hinge double well of a B2 edge, E₂(s) = A s⁴ + B s³ + C s² (paper eq. 3; A, B, C
    /// in kB·T0, no factor ½), of its bending sine s: the one law of the hinge, which the
    /// kernel evaluates on lanes ([`Real`]: `f64`, or `Pack<8>` for eight replicas), and the
    /// reference, the ground states and the theory on `f64`. An evaluator in HOOMD-blue's
    /// manner: the coefficients once, then [`Hinge::eval`] per hinge.
    ///
    /// Its stationary points are s = 0 and the roots of E₂′/s = 4A s² + 3B s + 2C,
    /// s± = (−3B ± √(9B² − 32AC))/(8A): the curved minimum (the root of larger magnitude)
    /// and the barrier between it and the straight state ([`Hinge::stationary`]).
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Hinge<R> {
        a: R,
        b: R,
        c: R,
        /// 4A, 3B, 2C: the coefficients of E₂′/s.
        a4: R,
        b3: R,
        c2: R,
    }

    /// The stationary points of the hinge double well besides s = 0.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Stationary {
        /// The curved minimum s* (a sine; E₂″ > 0 there).
        pub curved: f64,
        /// The barrier s_b between the straight state and s* (E₂″ < 0 there).
        pub barrier: f64,
    }

    impl<R: Real> Hinge<R> {
        /// The law of coefficients A, B, C (kB·T0).
        pub fn new(a: f64, b: f64, c: f64) -> Hinge<R> {
            Hinge {
                a: R::splat(a),
                b: R::splat(b),
                c: R::splat(c),
                a4: R::splat(4.0 * a),
                b3: R::splat(3.0 * b),
                c2: R::splat(2.0 * c),
            }
        }

        /// (E₂(s), dE₂/ds) = (s² (A s² + B s + C), s (4A s² + 3B s + 2C)), in this order of
        /// operations (the kernel's bits depend on it).
        #[inline(always)]
        pub fn eval(&self, s: R) -> (R, R) {
            let s2 = s * s;
            (
                s2 * (self.a * s2 + self.b * s + self.c),
                s * (self.a4 * s2 + self.b3 * s + self.c2),
            )
        }
    }

    impl Hinge<f64> {
        /// E₂(s), kB·T0.
        pub fn energy(&self, s: f64) -> f64 {
            self.eval(s).0
        }

        /// E₂″(s) = 12A s² + 6B s + 2C, kB·T0.
        pub fn curvature(&self, s: f64) -> f64 {
            2.0 * self.c + s * (6.0 * self.b + s * 12.0 * self.a)
        }

        /// 9B² − 32AC: positive when E₂′/s has two real roots.
        pub fn discriminant(&self) -> f64 {
            9.0 * self.b * self.b - 32.0 * self.a * self.c
        }

        /// The curved minimum and the barrier, or `None` when the well has no second
        /// minimum (A ≤ 0, or 9B² − 32AC ≤ 0). The roots are taken in the stable form
        /// q = −(3B + sgn(B) √(9B² − 32AC))/2, s* = q/(4A), s_b = 2C/q.
        pub fn stationary(&self) -> Option<Stationary> {
            let disc = self.discriminant();
            if self.a <= 0.0 || disc <= 0.0 {
                return None;
            }
            let q = -0.5 * (3.0 * self.b + self.b.signum() * disc.sqrt());
            Some(Stationary {
                curved: q / (4.0 * self.a),
                barrier: 2.0 * self.c / q,
            })
        }
    }

    /// Cooperativity μc (s1 − s2)²: returns (energy, dE/ds1); dE/ds2 is its negative.
    #[inline(always)]
    pub fn coop(mu_c: f64, s1: f64, s2: f64) -> (f64, f64) {
        let ds = s1 - s2;
        (mu_c * ds * ds, 2.0 * mu_c * ds)
    }

    /// Lateral coupling μl (s1 − s2)² of two hinges of one ring: returns (energy, dE/ds1);
    /// dE/ds2 is its negative.
    #[inline(always)]
    pub fn lateral(mu_l: f64, s1: f64, s2: f64) -> (f64, f64) {
        let ds = s1 - s2;
        (mu_l * ds * ds, 2.0 * mu_l * ds)
    }
}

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
                out[slot].extend(
                    list.iter()
                        .map(|e| reference::bend_geometry(x, &tn, &ti, e).s),
                );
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
