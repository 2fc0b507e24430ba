//! Zero-temperature ground states (docs/model.md; paper Sec. III A 1) and the classification of
//! rings into cylinder, partial and full confoplex.
//!
//! The straight cylinder is itself a local minimum, so a single descent from it never
//! finds a confoplex: [`search`] minimises from several starting shapes and keeps the
//! lowest. The starts pull hinge-ring vertices towards the axis, which folds the hinges
//! between them into the curved state: every hinge of every ring (a full confoplex), a
//! cluster of neighbouring hinges (a partial confoplex, several widths; on a tube of
//! several rings aligned as an arc, alternating as a zigzag, or turning as a helix), and a
//! few random pulls. To add a start: push another (name, positions) pair in
//! [`start_shapes`].

use crate::energy::laws::Hinge;
use crate::energy::{EnergyTerms, ForceField};
use crate::lattice::Lattice;
use crate::minimize::{minimize, MinimizeOptions, MinimizeReport};
use crate::params::{InitialShape, ModelParams, ParamError};
use crate::vec3::V3;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// The state of one ring of dimers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RingState {
    /// No hinge curved: the straight cylinder.
    Cylinder,
    /// Some but not all hinges curved: a partial confoplex (broken cylindrical symmetry).
    Partial,
    /// Every hinge curved: the full, catenoid-like confoplex.
    Full,
}

/// The curved minimum s* < 0 of the hinge double well A s⁴ + B s³ + C s²
/// ([`Hinge::stationary`]); `None` if the well has no second minimum below zero.
pub fn curved_minimum(a: f64, b: f64, c: f64) -> Option<f64> {
    let s = Hinge::<f64>::new(a, b, c).stationary()?.curved;
    (s < 0.0).then_some(s)
}

/// Whether a hinge of sine `s` is curved: nearer the curved minimum than the straight
/// state, |s − s*| < |s| (the one rule, which the analysis of trajectories applies too).
pub fn is_curved(s: f64, s_curved: Option<f64>) -> bool {
    match s_curved {
        Some(sc) => (s - sc).abs() < s.abs(),
        None => false,
    }
}

impl RingState {
    /// The state of a ring of `hinges` hinges of which `curved` are curved: none a
    /// cylinder, all a full confoplex, some a partial one.
    pub fn of_count(curved: usize, hinges: usize) -> RingState {
        if curved == 0 {
            RingState::Cylinder
        } else if curved == hinges {
            RingState::Full
        } else {
            RingState::Partial
        }
    }
}

/// Classifies a ring from its P hinge sines.
pub fn classify_ring(s2: &[f64], s_curved: Option<f64>) -> RingState {
    let curved = s2.iter().filter(|&&s| is_curved(s, s_curved)).count();
    RingState::of_count(curved, s2.len())
}

/// Classifies every hinge ring n = 0…N−1 of `lattice` from its hinge sines (by hinge
/// index, as [`ForceField::hinge_sines`] gives them).
pub fn classify_rings(s2: &[f64], lattice: &Lattice, s_curved: Option<f64>) -> Vec<RingState> {
    lattice
        .hinge_rings()
        .map(|ring| {
            let curved = ring
                .iter()
                .filter(|&&h| is_curved(s2[h as usize], s_curved))
                .count();
            RingState::of_count(curved, ring.len())
        })
        .collect()
}

/// How far a start pulls a hinge-ring vertex towards the axis: the depth that folds each
/// half of a dimer by half the curved angle asin |s*| (s* = −0.5 without a curved minimum).
fn fold_depth(params: &ModelParams) -> f64 {
    let s_star = curved_minimum(params.a, params.b, params.c).unwrap_or(-0.5);
    (0.5 * s_star.abs().min(1.0).asin()).sin()
}

/// Settings of the search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SearchOptions {
    /// How many random starts besides the systematic ones.
    pub random_starts: usize,
    /// Seed of the random starts.
    pub seed: u64,
    /// Rings held at their reference positions.
    pub clamp_rings: usize,
    /// The minimiser's settings.
    pub minimize: MinimizeOptions,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions {
            random_starts: 4,
            seed: 1,
            clamp_rings: 0,
            minimize: MinimizeOptions::default(),
        }
    }
}

/// One minimised start.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    /// The start shape's name.
    pub start: String,
    /// Energy at the minimum.
    pub energy: EnergyTerms,
    /// The minimiser's report.
    pub minimize: MinimizeReport,
    /// State of each ring at the minimum.
    pub rings: Vec<RingState>,
    /// Hinge pattern, one string per ring: `C` curved, `.` straight, by column.
    pub pattern: Vec<String>,
    /// Positions at the minimum.
    #[serde(skip)]
    pub positions: Vec<V3>,
}

/// All candidates, and which is lowest.
#[derive(Debug, Clone, Serialize)]
pub struct GroundState {
    /// Every start, minimised.
    pub candidates: Vec<Candidate>,
    /// Index of the lowest converged candidate (of the lowest of all if none converged).
    pub best: usize,
    /// The curved minimum of the hinge well used to classify.
    pub s_curved: Option<f64>,
}

impl GroundState {
    /// The lowest candidate.
    pub fn best(&self) -> &Candidate {
        &self.candidates[self.best]
    }
}

/// Pulls hinge-ring vertex (2n+1, j) towards the axis by `depth`.
fn pull(ff: &ForceField, x: &mut [V3], n: usize, j: usize, depth: f64) {
    let i = ff.lattice().vertex(2 * n + 1, j);
    let r = x[i];
    let rho = (r[0] * r[0] + r[1] * r[1]).sqrt();
    let k = (rho - depth).max(0.1) / rho;
    x[i] = [r[0] * k, r[1] * k, r[2]];
}

/// The starting shape of a run (see [`InitialShape`]), before the clamped rings are reset.
pub fn initial_shape(ff: &ForceField, shape: InitialShape, seed: u64) -> Vec<V3> {
    let lat = ff.lattice();
    let (p, n) = (lat.p, lat.n);
    let mut x = lat.reference.clone();
    let depth = fold_depth(ff.params());
    let half = p.div_ceil(2);
    let cluster = |x: &mut Vec<V3>, nn: usize, centre: usize| {
        for c in 0..half {
            let j = (centre + p + c - half / 2) % p;
            pull(ff, x, nn, j, depth);
        }
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5EED_0F5A_4E5F_0001);
    for nn in 0..n {
        match shape {
            InitialShape::Cylinder => {}
            InitialShape::Full => (0..p).for_each(|j| pull(ff, &mut x, nn, j, depth)),
            InitialShape::Arc => cluster(&mut x, nn, 0),
            InitialShape::Zigzag => cluster(&mut x, nn, (nn % 2) * (p / 2)),
            InitialShape::Helix => cluster(&mut x, nn, nn % p),
            InitialShape::Random => {
                for j in 0..p {
                    let d: f64 = rng.gen_range(0.0..depth);
                    pull(ff, &mut x, nn, j, d);
                }
            }
        }
    }
    x
}

/// The starting shapes: (name, positions).
pub fn start_shapes(ff: &ForceField, opts: &SearchOptions) -> Vec<(String, Vec<V3>)> {
    let lat = ff.lattice();
    let (p, n) = (lat.p, lat.n);
    let reference = lat.reference.clone();
    let depth = fold_depth(ff.params());
    let mut out = vec![("cylinder".to_string(), reference.clone())];
    let mut full = reference.clone();
    for nn in 0..n {
        for j in 0..p {
            pull(ff, &mut full, nn, j, depth);
        }
    }
    out.push(("full".to_string(), full));
    let mut widths: Vec<usize> = [0.25, 0.4, 0.55, 0.7, 0.85]
        .iter()
        .map(|f| ((f * p as f64).round() as usize).clamp(1, p - 1))
        .collect();
    widths.dedup();
    // (suffix, centre column of ring n's cluster as a function of (n, P)).
    type Pattern = (&'static str, fn(usize, usize) -> usize);
    let patterns: &[Pattern] = if n == 1 {
        &[("", |_, _| 0)]
    } else {
        &[
            ("-arc", |_, _| 0),
            ("-zigzag", |nn, p| (nn % 2) * (p / 2)),
            ("-helix", |nn, _| nn),
        ]
    };
    for &w in &widths {
        for (pname, offset) in patterns {
            let mut x = reference.clone();
            for nn in 0..n {
                let centre = offset(nn, p);
                for c in 0..w {
                    // The cluster's columns, centred on `centre`, pulled with a taper.
                    let j = (centre + p + c - w / 2) % p;
                    let taper = (std::f64::consts::PI * (c as f64 + 0.5) / w as f64).sin();
                    pull(ff, &mut x, nn, j, depth * (0.5 + 0.5 * taper));
                }
            }
            out.push((format!("partial-{w}{pname}"), x));
        }
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(opts.seed);
    for r in 0..opts.random_starts {
        let mut x = reference.clone();
        for nn in 0..n {
            for j in 0..p {
                let d: f64 = rng.gen_range(0.0..depth);
                pull(ff, &mut x, nn, j, d);
            }
        }
        out.push((format!("random-{r}"), x));
    }
    let c = ff.lattice().clamped(opts.clamp_rings);
    for (_, x) in out.iter_mut() {
        x[..c].copy_from_slice(&reference[..c]);
    }
    out
}

/// Minimises from every start shape and reports each candidate, keeping the lowest.
pub fn search(model: &ModelParams, opts: &SearchOptions) -> Result<GroundState, ParamError> {
    let ff = ForceField::new(model)?;
    let s_curved = curved_minimum(model.a, model.b, model.c);
    let fixed = ff.lattice().clamped(opts.clamp_rings);
    let mut candidates = Vec::new();
    for (name, mut x) in start_shapes(&ff, opts) {
        let rep = minimize(&ff, &mut x, fixed, &opts.minimize);
        let s2 = ff.hinge_sines(&x);
        let ring_sines: Vec<Vec<f64>> = ff
            .lattice()
            .hinge_rings()
            .map(|r| r.iter().map(|&h| s2[h as usize]).collect())
            .collect();
        let pattern = ring_sines
            .iter()
            .map(|r| {
                r.iter()
                    .map(|&s| if is_curved(s, s_curved) { 'C' } else { '.' })
                    .collect()
            })
            .collect();
        candidates.push(Candidate {
            start: name,
            energy: rep.energy,
            rings: classify_rings(&s2, ff.lattice(), s_curved),
            pattern,
            minimize: rep,
            positions: x,
        });
    }
    let lowest = |only_converged: bool| {
        candidates
            .iter()
            .enumerate()
            .filter(|(_, c)| !only_converged || c.minimize.converged)
            .filter(|(_, c)| c.energy.total.is_finite())
            .min_by(|a, b| a.1.energy.total.total_cmp(&b.1.energy.total))
            .map(|(i, _)| i)
    };
    let best = lowest(true).or_else(|| lowest(false)).unwrap_or(0);
    Ok(GroundState {
        candidates,
        best,
        s_curved,
    })
}
