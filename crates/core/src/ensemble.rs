//! Several replicas of one run advanced together, [`LANES`] to a group ([`LANES_MIXED`] in
//! mixed precision, [`crate::mixed`]), in SIMD lanes:
//! same model, dynamics and topology, each replica with its own noise stream. The
//! replicas may even be runs at different temperatures, from different seeds
//! ([`Ensemble::from_runs`], [`lane_compatible`]): a temperature enters a step only as
//! the width of the noise, which each lane keeps.
//!
//! State is stored structure-of-arrays within each vertex: `x[i][c]` is a
//! [`Pack<LANES>`] holding coordinate `c` of vertex `i` for every replica of the group,
//! so that every load of the force kernel serves all lanes and each arithmetic operation
//! is one packed instruction (or a few, depending on the vector width).
//!
//! One [`Ensemble::step`] does, for each group, exactly what [`Simulation::step`] does for
//! one replica, with the same kernel and integrator source instantiated on lanes
//! ([`crate::lanes`]): the integrator's first half-step, the forces, the noise (each lane
//! from its replica's stream, in vertex and component order, as [`Simulation`] draws it;
//! all lanes at once, [`crate::noise`]), the second half-step, and the blow-up checks.
//! So replica `r` of an ensemble reproduces `Simulation::new(model, dynamics,
//! replicas[r], initial)` bit for bit, whatever the number of replicas, their grouping
//! into lanes, the threads the groups run on or the instruction set ([`Simd`]). A group
//! that is not full carries copies of its first replica in its spare lanes; they are
//! computed and ignored.
//!
//! A group's step is compiled three times, for the baseline target (SSE2 on x86-64), AVX2
//! and AVX-512, and [`Simd::detect`] picks the widest this CPU runs when the ensemble is
//! built, so that one binary runs everywhere and uses what it finds.

use crate::bias::{BiasError, Umbrella};
use crate::dynamics::{kinetic_temperature, overstretched, Checkpoint, DynamicsError};
use crate::energy::{mean_over_meshes, EnergyTerms, ForceField, Term};
use crate::integrate::{self, StepConsts};
use crate::kernel::Work;
use crate::lanes::{Pack, Slab};
use crate::mixed::Mixed;
use crate::noise::{layers, LaneStreams, Layers, NoiseRng};
use crate::observe::{self, Advance, Frame, Observer, RunEnd, View};
use crate::params::{DynamicsParams, IntegratorKind, ModelParams, ParamError, Precision};
use crate::vec3::V3;
use crate::Simulation;
use std::borrow::Cow;

/// Whether runs with dynamics `a` and `b` can share an ensemble: equal but for the
/// temperature, the seed and the number of steps.
pub fn lane_compatible(a: &DynamicsParams, b: &DynamicsParams) -> bool {
    let b_as_a = DynamicsParams {
        t: a.t,
        seed: a.seed,
        steps: a.steps,
        ..b.clone()
    };
    *a == b_as_a
}

/// Replicas per group (lanes of a packed value) in double precision: eight doubles fill
/// an AVX-512 register.
pub const LANES: usize = 8;

/// Replicas per group in mixed precision ([`crate::mixed`]): sixteen singles fill an
/// AVX-512 register.
pub const LANES_MIXED: usize = 16;

/// Replicas per group for a run in `precision`: [`LANES`] or [`LANES_MIXED`].
pub fn lanes_for(precision: Precision) -> usize {
    match precision {
        Precision::F64 => LANES,
        Precision::Mixed => LANES_MIXED,
    }
}

/// How a group computes its forces: the kernel on its own double lanes ([`Work`]), or in
/// single precision on lanes rounded from them ([`Mixed`]).
trait LaneForces<W>: Clone + std::fmt::Debug + Default + Send + Sync + 'static {
    fn compute(
        &mut self,
        ff: &ForceField,
        x: &[[W; 3]],
        f: &mut [[W; 3]],
        hs: &mut Vec<W>,
    ) -> [W; Term::COUNT];
}

impl<const L: usize> LaneForces<Pack<L>> for Work<Pack<L>> {
    #[inline(always)]
    fn compute(
        &mut self,
        ff: &ForceField,
        x: &[[Pack<L>; 3]],
        f: &mut [[Pack<L>; 3]],
        hs: &mut Vec<Pack<L>>,
    ) -> [Pack<L>; Term::COUNT] {
        ff.compute_lanes(x, f, self, hs)
    }
}

impl<const L: usize> LaneForces<Pack<L>> for Mixed<Pack<L>> {
    #[inline(always)]
    fn compute(
        &mut self,
        ff: &ForceField,
        x: &[[Pack<L>; 3]],
        f: &mut [[Pack<L>; 3]],
        hs: &mut Vec<Pack<L>>,
    ) -> [Pack<L>; Term::COUNT] {
        Mixed::compute(self, ff, x, f, hs)
    }
}

/// The buffers of a group's state, in its [`Slab`]: positions, velocities, forces, bbk's
/// Γn+1 (empty for the other integrators) and this step's noise (baoab, gjf; free
/// vertices only, empty for bbk).
const X: usize = 0;
const V: usize = 1;
const F: usize = 2;
const PENDING: usize = 3;

/// Up to `L` replicas in lanes; the lanes past the group's replicas repeat its first.
#[derive(Debug, Clone)]
struct Group<const L: usize, K> {
    /// x, v, f, pending and noise ([`X`], [`V`], [`F`], [`PENDING`], then the noise) in
    /// one allocation.
    state: Slab<[Pack<L>; 3], 5>,
    rng: LaneStreams<L>,
    /// Each lane's noise width (its replica's temperature).
    sigma: [f64; L],
    energy: [EnergyTerms; L],
    kernel: K,
    hinge_s: Vec<Pack<L>>,
    /// Each lane's bias on φ, if any (applied in scalar code after the kernel).
    bias: [Option<Umbrella>; L],
    /// Each lane's bias energy (0 without a bias), kB·T0.
    bias_e: [f64; L],
    /// A lane whose bias could not be evaluated at the last step.
    bias_err: [Option<BiasError>; L],
}

/// Adds each biased lane's bias forces to the group's forces at its positions, exactly
/// as [`Simulation`] does for one replica (the same operations on the lane's values).
#[inline(always)]
fn apply_lane_biases<const L: usize, K>(g: &mut Group<L, K>) {
    let [x, _, f, _, _] = g.state.split();
    for l in 0..L {
        let Some(b) = g.bias[l] else { continue };
        let r = b.vertices();
        // The end point as `bias::end_point` sums it, on this lane's values.
        let mut c = [0.0; 3];
        for q in &x[r.clone()] {
            for i in 0..3 {
                c[i] += q[i].0[l];
            }
        }
        let end = c.map(|s| s / r.len() as f64);
        match b.eval_end(end) {
            Ok(e) => {
                for q in &mut f[r.clone()] {
                    for c in 0..3 {
                        q[c].0[l] += e.force[c];
                    }
                }
                g.bias_e[l] = e.energy;
                g.bias_err[l] = None;
            }
            Err(err) => g.bias_err[l] = Some(err),
        }
    }
}

/// A group seen lane by lane, whatever its width and precision.
trait LaneGroup: std::fmt::Debug + Send + Sync {
    fn advance(&mut self, simd: Simd, cx: &StepCx);
    fn positions(&self, l: usize) -> Vec<V3>;
    fn velocities(&self, l: usize) -> Vec<V3>;
    fn forces(&self, l: usize) -> Vec<V3>;
    fn pending(&self, l: usize) -> Vec<V3>;
    fn energy(&self, l: usize) -> EnergyTerms;
    fn bias(&self, l: usize) -> Option<&Umbrella>;
    fn bias_energy(&self, l: usize) -> f64;
    fn bias_error(&self, l: usize) -> Option<BiasError>;
    fn hinge_sines(&self, l: usize) -> Vec<f64>;
    fn stream(&self, l: usize) -> NoiseRng;
    fn boxed(&self) -> Box<dyn LaneGroup>;
}

impl<const L: usize, K: LaneForces<Pack<L>>> LaneGroup for Group<L, K> {
    fn advance(&mut self, simd: Simd, cx: &StepCx) {
        simd.advance(cx, self)
    }
    fn positions(&self, l: usize) -> Vec<V3> {
        lane(self.state.get(X), l)
    }
    fn velocities(&self, l: usize) -> Vec<V3> {
        lane(self.state.get(V), l)
    }
    fn forces(&self, l: usize) -> Vec<V3> {
        lane(self.state.get(F), l)
    }
    fn pending(&self, l: usize) -> Vec<V3> {
        lane(self.state.get(PENDING), l)
    }
    fn energy(&self, l: usize) -> EnergyTerms {
        self.energy[l]
    }
    fn bias(&self, l: usize) -> Option<&Umbrella> {
        self.bias[l].as_ref()
    }
    fn bias_energy(&self, l: usize) -> f64 {
        self.bias_e[l]
    }
    fn bias_error(&self, l: usize) -> Option<BiasError> {
        self.bias_err[l]
    }
    fn hinge_sines(&self, l: usize) -> Vec<f64> {
        self.hinge_s.iter().map(|s| s.0[l]).collect()
    }
    fn stream(&self, l: usize) -> NoiseRng {
        self.rng.stream(l)
    }
    fn boxed(&self) -> Box<dyn LaneGroup> {
        Box::new(self.clone())
    }
}

impl Clone for Box<dyn LaneGroup> {
    fn clone(&self) -> Self {
        self.boxed()
    }
}

/// The groups of `sims` (`L` replicas each), their forces computed by `K`; the vertices
/// from `free_start` on move.
fn groups<const L: usize, K: LaneForces<Pack<L>>>(
    ff: &ForceField,
    sims: &[Simulation],
    bbk: bool,
    free_start: usize,
) -> Vec<Box<dyn LaneGroup>> {
    let nv = ff.lattice().vertex_count();
    sims.chunks(L)
        .map(|chunk| {
            let xs: Vec<&[V3]> = chunk.iter().map(|s| s.positions()).collect();
            let vs: Vec<&[V3]> = chunk.iter().map(|s| s.velocities()).collect();
            let cps: Vec<Checkpoint> = chunk.iter().map(|s| s.checkpoint()).collect();
            let ps: Vec<&[V3]> = cps.iter().map(|c| &c.pending[..]).collect();
            let nfree = nv - free_start;
            let mut state = Slab::new([
                nv,
                nv,
                nv,
                if bbk { nv } else { 0 },
                if bbk { 0 } else { nfree },
            ]);
            let [x, v, _, pending, _] = state.split();
            pack(x, &xs);
            pack(v, &vs);
            if bbk {
                pack(pending, &ps);
            }
            let mut g = Group::<L, K> {
                state,
                rng: LaneStreams::new(&cps.iter().map(|c| &c.rng).collect::<Vec<_>>()),
                sigma: std::array::from_fn(|l| {
                    StepConsts::new(chunk.get(l).unwrap_or(&chunk[0]).dynamics()).sigma
                }),
                energy: [EnergyTerms::default(); L],
                kernel: K::default(),
                hinge_s: Vec::new(),
                bias: std::array::from_fn(|l| chunk.get(l).unwrap_or(&chunk[0]).bias().copied()),
                bias_e: [0.0; L],
                bias_err: [None; L],
            };
            let [x, _, f, _, _] = g.state.split();
            g.energy = lane_energies(g.kernel.compute(ff, x, f, &mut g.hinge_s));
            apply_lane_biases(&mut g);
            Box::new(g) as Box<dyn LaneGroup>
        })
        .collect()
}

/// Several replicas of one run, advanced together in SIMD lanes.
#[derive(Debug, Clone)]
pub struct Ensemble {
    ff: ForceField,
    /// Per replica: the same but for the temperature, the seed and the run length.
    dynamics: Vec<DynamicsParams>,
    consts: StepConsts,
    free_start: usize,
    step: u64,
    replicas: Vec<u64>,
    /// Replicas per group: [`lanes_for`] the precision.
    lanes: usize,
    groups: Vec<Box<dyn LaneGroup>>,
    simd: Simd,
}

/// Fills `out` with the replicas' `rows`, lane by lane (the spare lanes with the first's).
fn pack<const L: usize>(out: &mut [[Pack<L>; 3]], rows: &[&[V3]]) {
    for (i, q) in out.iter_mut().enumerate() {
        *q = std::array::from_fn(|c| {
            Pack(std::array::from_fn(|l| {
                rows.get(l).map_or(rows[0][i][c], |r| r[i][c])
            }))
        });
    }
}

fn lane<const L: usize>(a: &[[Pack<L>; 3]], l: usize) -> Vec<V3> {
    a.iter()
        .map(|q| [q[0].0[l], q[1].0[l], q[2].0[l]])
        .collect()
}

fn mismatch(what: &str) -> DynamicsError {
    DynamicsError::Param(ParamError {
        key: "checkpoints".into(),
        value: what.into(),
        expected: "the same model and step in every checkpoint of an ensemble".into(),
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
        let runs: Vec<(DynamicsParams, u64)> =
            replicas.iter().map(|&r| (dynamics.clone(), r)).collect();
        Ensemble::from_runs(model, &runs, initial)
    }

    /// Runs of one model whose dynamics may differ in the temperature, the seed and the
    /// run length ([`lane_compatible`]): replica `r` is `Simulation::new(model,
    /// &runs[r].0, runs[r].1, initial)`, all from `initial` (the reference cylinder if
    /// `None`), at rest. The temperatures may differ because they enter a step only
    /// through the noise's width, which each lane keeps for itself.
    pub fn from_runs(
        model: &ModelParams,
        runs: &[(DynamicsParams, u64)],
        initial: Option<Vec<V3>>,
    ) -> Result<Ensemble, DynamicsError> {
        let sims = runs
            .iter()
            .map(|(d, r)| Simulation::new(model, d, *r, initial.clone()))
            .collect::<Result<Vec<_>, _>>()?;
        Ensemble::from_simulations(model, &sims)
    }

    /// Runs as [`Ensemble::from_runs`], each with its own bias on φ (or none): replica `r`
    /// is [`Simulation::new_biased`]`(model, &runs[r].0, runs[r].1, runs[r].2)`, bit for
    /// bit. Lanes of one group may hold
    /// different restraints (umbrella windows share SIMD lanes); the bias is applied to
    /// each lane in scalar code, on its P end vertices, after the kernel.
    pub fn from_biased_runs(
        model: &ModelParams,
        runs: &[(DynamicsParams, u64, Option<Umbrella>)],
    ) -> Result<Ensemble, DynamicsError> {
        let sims = runs
            .iter()
            .map(|(d, r, b)| Simulation::new_biased(model, d, *r, *b))
            .collect::<Result<Vec<_>, _>>()?;
        Ensemble::from_simulations(model, &sims)
    }

    /// Continues several runs from their checkpoints, which must share the model, the
    /// step count and the dynamics but for [`lane_compatible`]'s differences.
    pub fn from_checkpoints(cps: Vec<Checkpoint>) -> Result<Ensemble, DynamicsError> {
        let Some(first) = cps.first() else {
            return Err(mismatch("none"));
        };
        let (model, step) = (first.model.clone(), first.step);
        if cps.iter().any(|c| c.model != model || c.step != step) {
            return Err(mismatch("checkpoints of different runs"));
        }
        let sims = cps
            .into_iter()
            .map(Simulation::from_checkpoint)
            .collect::<Result<Vec<_>, _>>()?;
        Ensemble::from_simulations(&model, &sims)
    }

    /// Replicas already built (new, from checkpoints, biased or not), each continued
    /// exactly as [`Simulation::step`] would continue it: they must share `model`, the
    /// step count and the dynamics but for [`lane_compatible`]'s differences.
    pub fn from_simulations(
        model: &ModelParams,
        sims: &[Simulation],
    ) -> Result<Ensemble, DynamicsError> {
        let Some(first) = sims.first() else {
            return Err(DynamicsError::Param(ParamError {
                key: "replicas".into(),
                value: "none".into(),
                expected: "at least one replica".into(),
            }));
        };
        if sims.iter().any(|s| s.steps_done() != first.steps_done()) {
            return Err(mismatch("replicas at different steps"));
        }
        if sims.iter().any(|s| s.force_field().params() != model) {
            return Err(mismatch("replicas of different models"));
        }
        let dynamics = first.dynamics();
        if let Some(other) = sims
            .iter()
            .find(|s| !lane_compatible(dynamics, s.dynamics()))
        {
            return Err(DynamicsError::Param(ParamError {
                key: "dynamics".into(),
                value: format!("replica {}", other.replica()),
                expected: "the dynamics of the ensemble's first replica but for T, seed and steps"
                    .into(),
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
        let free_start = ff.lattice().clamped(dynamics.clamp_rings);
        let groups = match dynamics.precision {
            Precision::F64 => groups::<LANES, Work<Pack<LANES>>>(&ff, sims, bbk, free_start),
            Precision::Mixed => {
                groups::<LANES_MIXED, Mixed<Pack<LANES_MIXED>>>(&ff, sims, bbk, free_start)
            }
        };
        Ok(Ensemble {
            consts: StepConsts::new(dynamics),
            free_start,
            step: first.steps_done(),
            replicas: sims.iter().map(|s| s.replica()).collect(),
            lanes: lanes_for(dynamics.precision),
            dynamics: sims.iter().map(|s| s.dynamics().clone()).collect(),
            groups,
            ff,
            simd: Simd::detect(),
        })
    }

    /// Advances every replica one step; an error names the first replica that blew up.
    pub fn step(&mut self) -> Result<(), DynamicsError> {
        let cx = StepCx {
            ff: &self.ff,
            k: &self.consts,
            fs: self.free_start,
            kind: self.dynamics[0].integrator,
            layers: layers(),
        };
        for g in &mut self.groups {
            g.advance(self.simd, &cx);
        }
        self.step += 1;
        self.check(self.step.is_multiple_of(64))
    }

    /// The instruction set the steps run on ([`Simd::detect`] unless set).
    pub fn simd(&self) -> Simd {
        self.simd
    }

    /// Runs the steps on `simd`, which must be [`Simd::available`]; the results are the
    /// same bits on every level.
    pub fn set_simd(&mut self, simd: Simd) -> Result<(), DynamicsError> {
        if !simd.available() {
            return Err(DynamicsError::Param(ParamError {
                key: "simd".into(),
                value: simd.name().into(),
                expected: "an instruction set this CPU runs".into(),
            }));
        }
        self.simd = simd;
        Ok(())
    }

    /// Advances `n` steps.
    pub fn run(&mut self, n: u64) -> Result<(), DynamicsError> {
        self.run_observed::<DynamicsError>(n, &mut []).map(|_| ())
    }

    /// Advances up to `n` steps watched by `observers` ([`crate::observe`]; each sees
    /// every replica's frame, [`crate::observe::OnReplica`] one replica's): the same steps
    /// as [`Ensemble::run`], bit for bit, until an observer stops the run or an error ends
    /// it.
    pub fn run_observed<E: From<DynamicsError>>(
        &mut self,
        n: u64,
        observers: &mut [&mut dyn Observer<E>],
    ) -> Result<RunEnd, E> {
        observe::run(self, n, observers)
    }

    /// Replica `r`'s current state as an observer's [`Frame`] (panics if `r` ≥ [`Ensemble::len`]).
    pub fn frame(&self, r: usize) -> Frame<'_> {
        assert!(r < self.len(), "replica {r} of {}", self.len());
        Frame::new(self, r)
    }

    fn check(&self, edges: bool) -> Result<(), DynamicsError> {
        for r in 0..self.len() {
            let total = self.energy(r).total;
            let (g, l) = self.at(r);
            if let Some(source) = g.bias_error(l) {
                return Err(DynamicsError::Bias {
                    step: self.step,
                    source,
                });
            }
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

    fn at(&self, r: usize) -> (&dyn LaneGroup, usize) {
        assert!(r < self.len(), "replica {r} of {}", self.len());
        (&*self.groups[r / self.lanes], r % self.lanes)
    }

    /// Replicas per group of SIMD lanes: [`LANES`] in double precision, [`LANES_MIXED`]
    /// in mixed.
    pub fn lanes(&self) -> usize {
        self.lanes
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

    /// The dynamics parameters of replica 0 (the others differ at most in T, seed and
    /// steps: [`Ensemble::dynamics_of`]).
    pub fn dynamics(&self) -> &DynamicsParams {
        &self.dynamics[0]
    }

    /// The dynamics parameters of replica `r`.
    pub fn dynamics_of(&self, r: usize) -> &DynamicsParams {
        &self.dynamics[r]
    }

    /// Steps taken (the same for every replica).
    pub fn steps_done(&self) -> u64 {
        self.step
    }

    /// Time elapsed, step·Δt.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dynamics[0].dt
    }

    /// Index of the first free vertex (clamp_rings·P).
    pub fn free_start(&self) -> usize {
        self.free_start
    }

    /// Positions of replica `r` (copied out of the lanes).
    pub fn positions(&self, r: usize) -> Vec<V3> {
        let (g, l) = self.at(r);
        g.positions(l)
    }

    /// Velocities of replica `r`.
    pub fn velocities(&self, r: usize) -> Vec<V3> {
        let (g, l) = self.at(r);
        g.velocities(l)
    }

    /// Forces on replica `r` at its current positions.
    pub fn forces(&self, r: usize) -> Vec<V3> {
        let (g, l) = self.at(r);
        g.forces(l)
    }

    /// Energy of replica `r` at its current positions, by term.
    pub fn energy(&self, r: usize) -> EnergyTerms {
        let (g, l) = self.at(r);
        g.energy(l)
    }

    /// The bias energy of replica `r` at its current positions (kB·T0), `None` when it has
    /// no bias (as [`Simulation::bias_energy`]).
    pub fn bias_energy(&self, r: usize) -> Option<f64> {
        let (g, l) = self.at(r);
        g.bias(l).map(|_| g.bias_energy(l))
    }

    /// The bias on φ of replica `r`, if any.
    pub fn bias(&self, r: usize) -> Option<&Umbrella> {
        let (g, l) = self.at(r);
        g.bias(l)
    }

    /// Hinge sines of replica `r`, mesh after mesh (as [`Simulation::hinge_sines_per_mesh`]).
    pub fn hinge_sines_per_mesh(&self, r: usize) -> Vec<f64> {
        let (g, l) = self.at(r);
        g.hinge_sines(l)
    }

    /// One hinge sine per hinge `n·P + j` of replica `r`: the mean over meshes.
    pub fn hinge_sines(&self, r: usize) -> Vec<f64> {
        let lat = self.ff.lattice();
        mean_over_meshes(&self.hinge_sines_per_mesh(r), lat.hinge_count())
    }

    /// Kinetic temperature of replica `r` (as [`Simulation::kinetic_temperature`]).
    pub fn kinetic_temperature(&self, r: usize) -> f64 {
        let v = self.velocities(r);
        kinetic_temperature(self.dynamics[0].m, &v[self.free_start..])
    }

    /// Replica `r` as a checkpoint, which [`Simulation::from_checkpoint`] (or
    /// [`Ensemble::from_checkpoints`]) continues bit for bit.
    pub fn checkpoint(&self, r: usize) -> Checkpoint {
        let (g, l) = self.at(r);
        Checkpoint {
            format: crate::dynamics::checkpoint_format(
                self.dynamics[r].precision,
                self.ff.params(),
            ),
            model: self.ff.params().clone(),
            dynamics: self.dynamics[r].clone(),
            replica: self.replicas[r],
            step: self.step,
            x: g.positions(l),
            v: g.velocities(l),
            pending: g.pending(l),
            rng: g.stream(l),
        }
    }
}

/// What one group's step needs besides the group.
struct StepCx<'a> {
    ff: &'a ForceField,
    k: &'a StepConsts,
    fs: usize,
    kind: IntegratorKind,
    layers: &'static Layers,
}

/// One step of one group: exactly [`Simulation::step`]'s sequence on every lane.
#[inline(always)]
fn advance<const L: usize, K: LaneForces<Pack<L>>>(cx: &StepCx, g: &mut Group<L, K>) {
    let (k, fs) = (cx.k, cx.fs);
    let e = match cx.kind {
        IntegratorKind::Bbk => {
            let [x, v, f, pending, _] = g.state.split();
            integrate::bbk_first(k, &mut x[fs..], &mut v[fs..], &f[fs..], &pending[fs..]);
            let e = g.kernel.compute(cx.ff, x, f, &mut g.hinge_s);
            apply_lane_biases(g);
            let [_, v, f, pending, _] = g.state.split();
            draw(&mut g.rng, cx.layers, &g.sigma, &mut pending[fs..]);
            integrate::bbk_second(k, &mut v[fs..], &f[fs..], &pending[fs..]);
            e
        }
        IntegratorKind::Baoab | IntegratorKind::Gjf => {
            let [x, v, f, _, noise] = g.state.split();
            draw(&mut g.rng, cx.layers, &g.sigma, noise);
            let (xf, vf, ff) = (&mut x[fs..], &mut v[fs..], &f[fs..]);
            if cx.kind == IntegratorKind::Baoab {
                integrate::baoab_first(k, xf, vf, ff, noise);
            } else {
                integrate::gjf_first(k, xf, vf, ff, noise);
            }
            let e = g.kernel.compute(cx.ff, x, f, &mut g.hinge_s);
            apply_lane_biases(g);
            let [_, v, f, _, _] = g.state.split();
            integrate::kick(k, &mut v[fs..], &f[fs..]);
            e
        }
    };
    g.energy = lane_energies(e);
}

/// Noise for every lane from its own stream, scaled by its own width, in vertex and
/// component order (as [`crate::noise::fill_normal`] draws it for one replica); a lane at
/// T = 0 gets zeros and its stream does not move.
#[inline(always)]
fn draw<const L: usize>(
    rng: &mut LaneStreams<L>,
    layers: &Layers,
    sigma: &[f64; L],
    out: &mut [[Pack<L>; 3]],
) {
    let cold = sigma.map(|s| s == 0.0);
    if cold.iter().all(|&c| c) {
        out.fill([Pack::default(); 3]);
        return;
    }
    let kept: [Option<NoiseRng>; L] = std::array::from_fn(|l| cold[l].then(|| rng.stream(l)));
    for c in out.iter_mut().flatten() {
        let xi = rng.normal(layers);
        *c = Pack(std::array::from_fn(|l| sigma[l] * xi[l]));
    }
    if cold.iter().any(|&c| c) {
        for (l, k) in kept.iter().enumerate() {
            if let Some(stream) = k {
                rng.set_stream(l, stream);
                for c in out.iter_mut().flatten() {
                    c.0[l] = 0.0;
                }
            }
        }
    }
}

/// The instruction sets a group's step can be compiled for, chosen at run time.
///
/// Every level runs the same source and gives the same bits: Rust never contracts a
/// multiply and an add into an FMA unless told to, and the packed √ and ÷ are correctly
/// rounded like the scalar ones. Wider vectors only do more lanes per instruction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Simd {
    /// The build's baseline target (SSE2 on x86-64): two lanes per instruction.
    Baseline,
    /// AVX2: four lanes per instruction.
    Avx2,
    /// AVX-512 (F, DQ, VL): eight lanes per instruction.
    Avx512,
}

impl Simd {
    /// Every level, narrowest first.
    pub const ALL: [Simd; 3] = [Simd::Baseline, Simd::Avx2, Simd::Avx512];

    /// The widest level this CPU runs.
    pub fn detect() -> Simd {
        Simd::ALL
            .into_iter()
            .rev()
            .find(|s| s.available())
            .unwrap_or(Simd::Baseline)
    }

    /// Whether this CPU runs this level.
    pub fn available(self) -> bool {
        match self {
            Simd::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512dq")
                    && std::arch::is_x86_feature_detected!("avx512vl")
                    && std::arch::is_x86_feature_detected!("avx2")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// Its name: `baseline`, `avx2` or `avx512`.
    pub fn name(self) -> &'static str {
        match self {
            Simd::Baseline => "baseline",
            Simd::Avx2 => "avx2",
            Simd::Avx512 => "avx512",
        }
    }

    #[allow(unsafe_code)]
    fn advance<const L: usize, K: LaneForces<Pack<L>>>(self, cx: &StepCx, g: &mut Group<L, K>) {
        match self {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: an `Ensemble` only holds a level that `available` confirmed.
            Simd::Avx2 => unsafe { advance_avx2(cx, g) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            Simd::Avx512 => unsafe { advance_avx512(cx, g) },
            _ => advance(cx, g),
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn advance_avx2<const L: usize, K: LaneForces<Pack<L>>>(cx: &StepCx, g: &mut Group<L, K>) {
    advance(cx, g)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2")]
fn advance_avx512<const L: usize, K: LaneForces<Pack<L>>>(cx: &StepCx, g: &mut Group<L, K>) {
    advance(cx, g)
}

fn lane_energies<const L: usize>(e: [Pack<L>; Term::COUNT]) -> [EnergyTerms; L] {
    std::array::from_fn(|l| EnergyTerms::from_terms(std::array::from_fn(|t| e[t].0[l])))
}

impl Advance for Ensemble {
    fn advance(&mut self) -> Result<(), DynamicsError> {
        self.step()
    }
    fn steps_done(&self) -> u64 {
        Ensemble::steps_done(self)
    }
    fn replica_count(&self) -> usize {
        self.len()
    }
    fn frame(&self, r: usize) -> Frame<'_> {
        Frame::new(self, r)
    }
}

impl View for Ensemble {
    fn replica(&self, r: usize) -> u64 {
        self.replicas()[r]
    }
    fn steps_done(&self) -> u64 {
        Ensemble::steps_done(self)
    }
    fn time(&self) -> f64 {
        Ensemble::time(self)
    }
    fn positions(&self, r: usize) -> Cow<'_, [V3]> {
        Cow::Owned(Ensemble::positions(self, r))
    }
    fn velocities(&self, r: usize) -> Cow<'_, [V3]> {
        Cow::Owned(Ensemble::velocities(self, r))
    }
    fn forces(&self, r: usize) -> Cow<'_, [V3]> {
        Cow::Owned(Ensemble::forces(self, r))
    }
    fn energy(&self, r: usize) -> EnergyTerms {
        Ensemble::energy(self, r)
    }
    fn kinetic_temperature(&self, r: usize) -> f64 {
        Ensemble::kinetic_temperature(self, r)
    }
    fn hinge_sines(&self, r: usize) -> Vec<f64> {
        Ensemble::hinge_sines(self, r)
    }
    fn hinge_sines_per_mesh(&self, r: usize) -> Cow<'_, [f64]> {
        Cow::Owned(Ensemble::hinge_sines_per_mesh(self, r))
    }
    fn bias_energy(&self, r: usize) -> Option<f64> {
        Ensemble::bias_energy(self, r)
    }
    fn checkpoint(&self, r: usize) -> Checkpoint {
        Ensemble::checkpoint(self, r)
    }
    fn force_field(&self) -> &ForceField {
        Ensemble::force_field(self)
    }
    fn dynamics(&self, r: usize) -> &DynamicsParams {
        Ensemble::dynamics_of(self, r)
    }
    fn free_start(&self) -> usize {
        Ensemble::free_start(self)
    }
}
