//! Several replicas of one run advanced together, [`LANES`] to a group, in SIMD lanes:
//! same model, dynamics and topology, each replica with its own noise stream.
//!
//! State is stored structure-of-arrays within each vertex: `x[i][c]` is a
//! [`Pack<LANES>`] holding coordinate `c` of vertex `i` for every replica of the group,
//! so that every load of the force kernel serves all lanes and each arithmetic operation
//! is one packed instruction (or a few, depending on the target's vector width).
//!
//! One [`Ensemble::step`] does, for each group, exactly what [`Simulation::step`] does for
//! one replica, with the same kernel and integrator source instantiated on lanes
//! ([`crate::lanes`]): the integrator's first half-step, the forces, the noise (drawn
//! replica by replica from each replica's stream, in vertex and component order, as
//! [`Simulation`] draws it), the second half-step, and the blow-up checks. So replica `r`
//! of an ensemble reproduces `Simulation::new(model, dynamics, replicas[r], initial)` bit
//! for bit, whatever the number of replicas, their grouping into lanes or the threads the
//! groups run on. A group that is not full carries copies of its first replica in its
//! spare lanes; they are computed and ignored.

use crate::dynamics::{kinetic_temperature, overstretched, Checkpoint, DynamicsError};
use crate::energy::{mean_over_meshes, EnergyTerms, ForceField};
use crate::integrate::{self, normal, StepConsts};
use crate::kernel::Work;
use crate::lanes::Pack;
use crate::params::{DynamicsParams, IntegratorKind, ModelParams, ParamError};
use crate::vec3::V3;
use crate::Simulation;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Replicas per group (lanes of a packed value): eight doubles fill an AVX-512 register.
pub const LANES: usize = 8;

type P = Pack<LANES>;

/// Up to [`LANES`] replicas in lanes; the lanes past the group's replicas repeat its first.
#[derive(Debug, Clone)]
struct Group {
    x: Vec<[P; 3]>,
    v: Vec<[P; 3]>,
    f: Vec<[P; 3]>,
    /// bbk's Γn+1 (empty for the other integrators).
    pending: Vec<[P; 3]>,
    /// This step's noise (baoab, gjf), free vertices only.
    noise: Vec<[P; 3]>,
    rng: Vec<Xoshiro256PlusPlus>,
    energy: [EnergyTerms; LANES],
    work: Work<P>,
    hinge_s: Vec<P>,
}

/// Several replicas of one run, advanced together in SIMD lanes.
#[derive(Debug, Clone)]
pub struct Ensemble {
    ff: ForceField,
    dynamics: DynamicsParams,
    consts: StepConsts,
    free_start: usize,
    step: u64,
    replicas: Vec<u64>,
    groups: Vec<Group>,
}

fn pack(rows: &[&[V3]], nv: usize) -> Vec<[P; 3]> {
    (0..nv)
        .map(|i| {
            std::array::from_fn(|c| {
                Pack(std::array::from_fn(|l| {
                    rows.get(l).map_or(rows[0][i][c], |r| r[i][c])
                }))
            })
        })
        .collect()
}

fn lane(a: &[[P; 3]], l: usize) -> Vec<V3> {
    a.iter()
        .map(|q| [q[0].0[l], q[1].0[l], q[2].0[l]])
        .collect()
}

fn mismatch(what: &str) -> DynamicsError {
    DynamicsError::Param(ParamError {
        key: "checkpoints".into(),
        value: what.into(),
        expected: "the same model, dynamics and step in every checkpoint of an ensemble".into(),
    })
}

impl Ensemble {
    /// Replicas `replicas` (stream indices, as [`Simulation::new`]'s `replica`) of one run,
    /// all from `initial` positions (the reference cylinder if `None`), at rest.
    pub fn new(
        model: &ModelParams,
        dynamics: &DynamicsParams,
        replicas: &[u64],
        initial: Option<Vec<V3>>,
    ) -> Result<Ensemble, DynamicsError> {
        let sims = replicas
            .iter()
            .map(|&r| Simulation::new(model, dynamics, r, initial.clone()))
            .collect::<Result<Vec<_>, _>>()?;
        Ensemble::from_simulations(model, dynamics, &sims)
    }

    /// Continues several runs from their checkpoints, which must share model, dynamics
    /// and step count (the replicas, positions and streams differ).
    pub fn from_checkpoints(cps: Vec<Checkpoint>) -> Result<Ensemble, DynamicsError> {
        let Some(first) = cps.first() else {
            return Err(mismatch("none"));
        };
        let (model, dynamics, step) = (first.model.clone(), first.dynamics.clone(), first.step);
        if cps
            .iter()
            .any(|c| c.model != model || c.dynamics != dynamics || c.step != step)
        {
            return Err(mismatch("checkpoints of different runs"));
        }
        let sims = cps
            .into_iter()
            .map(Simulation::from_checkpoint)
            .collect::<Result<Vec<_>, _>>()?;
        Ensemble::from_simulations(&model, &dynamics, &sims)
    }

    fn from_simulations(
        model: &ModelParams,
        dynamics: &DynamicsParams,
        sims: &[Simulation],
    ) -> Result<Ensemble, DynamicsError> {
        if sims.is_empty() {
            return Err(DynamicsError::Param(ParamError {
                key: "replicas".into(),
                value: "none".into(),
                expected: "at least one replica".into(),
            }));
        }
        let ff = ForceField::new(model)?;
        let nv = ff.lattice().vertex_count();
        let bbk = dynamics.integrator == IntegratorKind::Bbk;
        for s in sims {
            let pending = s.checkpoint().pending.len();
            if bbk && pending != nv {
                return Err(DynamicsError::Shape {
                    expected: nv,
                    got: pending,
                });
            }
        }
        let groups = sims
            .chunks(LANES)
            .map(|chunk| {
                let xs: Vec<&[V3]> = chunk.iter().map(|s| s.positions()).collect();
                let vs: Vec<&[V3]> = chunk.iter().map(|s| s.velocities()).collect();
                let cps: Vec<Checkpoint> = chunk.iter().map(|s| s.checkpoint()).collect();
                let ps: Vec<&[V3]> = cps.iter().map(|c| &c.pending[..]).collect();
                let mut g = Group {
                    x: pack(&xs, nv),
                    v: pack(&vs, nv),
                    f: vec![[P::default(); 3]; nv],
                    pending: if bbk { pack(&ps, nv) } else { Vec::new() },
                    noise: Vec::new(),
                    rng: (0..LANES)
                        .map(|l| cps.get(l).unwrap_or(&cps[0]).rng.clone())
                        .collect(),
                    energy: [EnergyTerms::default(); LANES],
                    work: Work::default(),
                    hinge_s: Vec::new(),
                };
                g.energy =
                    lane_energies(ff.compute_lanes(&g.x, &mut g.f, &mut g.work, &mut g.hinge_s));
                g
            })
            .collect();
        Ok(Ensemble {
            consts: StepConsts::new(dynamics),
            free_start: dynamics.clamp_rings * model.p,
            step: sims[0].steps_done(),
            replicas: sims.iter().map(|s| s.replica()).collect(),
            dynamics: dynamics.clone(),
            groups,
            ff,
        })
    }

    /// Advances every replica one step; an error names the first replica that blew up.
    pub fn step(&mut self) -> Result<(), DynamicsError> {
        let (k, fs) = (self.consts, self.free_start);
        let kind = self.dynamics.integrator;
        for g in &mut self.groups {
            let nfree = g.x.len() - fs;
            let e = match kind {
                IntegratorKind::Bbk => {
                    integrate::bbk_first(
                        &k,
                        &mut g.x[fs..],
                        &mut g.v[fs..],
                        &g.f[fs..],
                        &g.pending[fs..],
                    );
                    let e = self
                        .ff
                        .compute_lanes(&g.x, &mut g.f, &mut g.work, &mut g.hinge_s);
                    draw(&mut g.rng, k.sigma, &mut g.pending[fs..]);
                    integrate::bbk_second(&k, &mut g.v[fs..], &g.f[fs..], &g.pending[fs..]);
                    e
                }
                IntegratorKind::Baoab => {
                    g.noise.resize(nfree, [P::default(); 3]);
                    draw(&mut g.rng, k.sigma, &mut g.noise);
                    integrate::baoab_first(
                        &k,
                        &mut g.x[fs..],
                        &mut g.v[fs..],
                        &g.f[fs..],
                        &g.noise,
                    );
                    let e = self
                        .ff
                        .compute_lanes(&g.x, &mut g.f, &mut g.work, &mut g.hinge_s);
                    integrate::kick(&k, &mut g.v[fs..], &g.f[fs..]);
                    e
                }
                IntegratorKind::Gjf => {
                    g.noise.resize(nfree, [P::default(); 3]);
                    draw(&mut g.rng, k.sigma, &mut g.noise);
                    integrate::gjf_first(&k, &mut g.x[fs..], &mut g.v[fs..], &g.f[fs..], &g.noise);
                    let e = self
                        .ff
                        .compute_lanes(&g.x, &mut g.f, &mut g.work, &mut g.hinge_s);
                    integrate::kick(&k, &mut g.v[fs..], &g.f[fs..]);
                    e
                }
            };
            g.energy = lane_energies(e);
        }
        self.step += 1;
        self.check(self.step.is_multiple_of(64))
    }

    /// Advances `n` steps.
    pub fn run(&mut self, n: u64) -> Result<(), DynamicsError> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    fn check(&self, edges: bool) -> Result<(), DynamicsError> {
        for r in 0..self.len() {
            let total = self.energy(r).total;
            let reason = if !total.is_finite() {
                Some(format!("the energy is {total}"))
            } else if edges {
                overstretched(&self.ff, &self.positions(r))
            } else {
                None
            };
            if let Some(reason) = reason {
                return Err(DynamicsError::BlowUp {
                    step: self.step,
                    reason: format!("replica {}: {reason}", self.replicas[r]),
                });
            }
        }
        Ok(())
    }

    fn at(&self, r: usize) -> (&Group, usize) {
        assert!(r < self.len(), "replica {r} of {}", self.len());
        (&self.groups[r / LANES], r % LANES)
    }

    /// Number of replicas.
    pub fn len(&self) -> usize {
        self.replicas.len()
    }

    /// Whether there are no replicas (never, once built).
    pub fn is_empty(&self) -> bool {
        self.replicas.is_empty()
    }

    /// The replicas' stream indices; replica `r` of this ensemble has stream `replicas()[r]`.
    pub fn replicas(&self) -> &[u64] {
        &self.replicas
    }

    /// The force field.
    pub fn force_field(&self) -> &ForceField {
        &self.ff
    }

    /// The dynamics parameters.
    pub fn dynamics(&self) -> &DynamicsParams {
        &self.dynamics
    }

    /// Steps taken (the same for every replica).
    pub fn steps_done(&self) -> u64 {
        self.step
    }

    /// Time elapsed, step·Δt.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dynamics.dt
    }

    /// Index of the first free vertex (clamp_rings·P).
    pub fn free_start(&self) -> usize {
        self.free_start
    }

    /// Positions of replica `r` (copied out of the lanes).
    pub fn positions(&self, r: usize) -> Vec<V3> {
        let (g, l) = self.at(r);
        lane(&g.x, l)
    }

    /// Velocities of replica `r`.
    pub fn velocities(&self, r: usize) -> Vec<V3> {
        let (g, l) = self.at(r);
        lane(&g.v, l)
    }

    /// Forces on replica `r` at its current positions.
    pub fn forces(&self, r: usize) -> Vec<V3> {
        let (g, l) = self.at(r);
        lane(&g.f, l)
    }

    /// Energy of replica `r` at its current positions, by term.
    pub fn energy(&self, r: usize) -> EnergyTerms {
        let (g, l) = self.at(r);
        g.energy[l]
    }

    /// Hinge sines of replica `r`, mesh after mesh (as [`Simulation::hinge_sines_per_mesh`]).
    pub fn hinge_sines_per_mesh(&self, r: usize) -> Vec<f64> {
        let (g, l) = self.at(r);
        g.hinge_s.iter().map(|s| s.0[l]).collect()
    }

    /// One hinge sine per hinge `n·P + j` of replica `r`: the mean over meshes.
    pub fn hinge_sines(&self, r: usize) -> Vec<f64> {
        let lat = self.ff.lattice();
        mean_over_meshes(&self.hinge_sines_per_mesh(r), lat.n * lat.p)
    }

    /// Kinetic temperature of replica `r` (as [`Simulation::kinetic_temperature`]).
    pub fn kinetic_temperature(&self, r: usize) -> f64 {
        let v = self.velocities(r);
        kinetic_temperature(self.dynamics.m, &v[self.free_start..])
    }

    /// Replica `r` as a checkpoint, which [`Simulation::from_checkpoint`] (or
    /// [`Ensemble::from_checkpoints`]) continues bit for bit.
    pub fn checkpoint(&self, r: usize) -> Checkpoint {
        let (g, l) = self.at(r);
        Checkpoint {
            format: crate::dynamics::CHECKPOINT_FORMAT,
            model: self.ff.params().clone(),
            dynamics: self.dynamics.clone(),
            replica: self.replicas[r],
            step: self.step,
            x: lane(&g.x, l),
            v: lane(&g.v, l),
            pending: lane(&g.pending, l),
            rng: g.rng[l].clone(),
        }
    }
}

/// Noise for every lane from its own stream, in vertex and component order.
fn draw(rngs: &mut [Xoshiro256PlusPlus], sigma: f64, out: &mut [[P; 3]]) {
    for (l, rng) in rngs.iter_mut().enumerate().take(LANES) {
        if sigma == 0.0 {
            out.iter_mut().flatten().for_each(|p| p.0[l] = 0.0);
            continue;
        }
        for q in out.iter_mut() {
            for c in q.iter_mut() {
                c.0[l] = sigma * normal(rng);
            }
        }
    }
}

fn lane_energies(e: [P; 9]) -> [EnergyTerms; LANES] {
    std::array::from_fn(|l| EnergyTerms::from_terms(std::array::from_fn(|t| e[t].0[l])))
}
