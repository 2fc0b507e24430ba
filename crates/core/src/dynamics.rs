//! Langevin dynamics of the beads (docs/model.md, paper Appendix A): m r̈ = f − mγṙ + Γ.
//!
//! A [`Simulation`] owns the state (positions, velocities, forces, the pending noise and
//! the noise stream) and advances it with one of three integrators, each a fixed sequence
//! of half-steps documented on [`IntegratorKind`]'s variants and in [`Simulation::step`]:
//!
//! - `bbk` (the paper's): v½ = v + (f − mγv + Γn) Δt/2m; r' = r + v½ Δt;
//!   v' = (v½ + (f' + Γn+1) Δt/2m)/(1 + γΔt/2), with Γ of variance 2 kB T m γ/Δt per
//!   component and Γn+1 kept for the next step's first half-kick.
//! - `baoab` (Leimkuhler–Matthews): B v += f Δt/2m; A r += v Δt/2;
//!   O v = e^(−γΔt) v + √((1 − e^(−2γΔt)) kB T/m) ξ; A r += v Δt/2; (forces); B v += f Δt/2m.
//! - `gjf` (Grønbech-Jensen–Farago 2013), with b = 1/(1 + γΔt/2), a = (1 − γΔt/2) b and
//!   β of variance 2 m γ kB T Δt: r' = r + bΔt v + bΔt²/(2m) f + bΔt/(2m) β;
//!   v' = a v + Δt/(2m) (a f + f') + (b/m) β.
//!
//! The half-steps themselves live in `integrate.rs`, generic over the lane type, so that
//! [`crate::Ensemble`] runs the very same operations on SIMD lanes of replicas.
//!
//! The first `clamp_rings` rings never move. Noise comes from one xoshiro256++ stream per
//! replica, derived from (seed, replica) alone, drawn in vertex order: a run is the same
//! whatever the thread count, and a [`Checkpoint`] (which holds the stream's state and the
//! pending noise) continues it bit for bit. At T = 0 no noise is drawn: the run is
//! deterministic.

use crate::bias::Umbrella;
pub use crate::checkpoint::{
    checkpoint_format, Checkpoint, CHECKPOINT_FORMAT, CHECKPOINT_FORMAT_LATER,
    CHECKPOINT_FORMAT_MIXED, CHECKPOINT_FORMAT_MIXED_LATER,
};
use crate::energy::{EnergyTerms, ForceField, Scratch};
pub use crate::error::DynamicsError;
use crate::integrate::{self, StepConsts};
use crate::mixed::Mixed;
use crate::noise::fill_normal;
use crate::noise::NoiseRng;
use crate::observe::{self, Advance, Frame, Observer, RunEnd, View};
use crate::params::{DynamicsParams, IntegratorKind, ModelParams, Precision};
use crate::seeding;
use crate::vec3::{norm2, sub, V3};
use rand::SeedableRng;
use std::borrow::Cow;

/// The noise stream of replica `replica` of a run with seed `seed`: seeded by SplitMix64 of
/// the pair ([`crate::seeding::mix`]), so that streams of different replicas are unrelated.
pub fn noise_stream(seed: u64, replica: u64) -> NoiseRng {
    NoiseRng::seed_from_u64(seeding::mix(seed, replica.wrapping_add(seeding::GAMMA)))
}

/// A run: the force field, the dynamics parameters and the state.
#[derive(Debug, Clone)]
pub struct Simulation {
    ff: ForceField,
    dynamics: DynamicsParams,
    replica: u64,
    step: u64,
    x: Vec<V3>,
    v: Vec<V3>,
    f: Vec<V3>,
    pending: Vec<V3>,
    rng: NoiseRng,
    energy: EnergyTerms,
    scratch: Scratch,
    free_start: usize,
    /// The integrator's constants, from `dynamics`.
    consts: StepConsts,
    /// This step's noise (baoab and gjf), free vertices only.
    noise: Vec<V3>,
    /// The bias on φ, if any ([`crate::bias`]); its forces are in `f`.
    bias: Option<Umbrella>,
    /// The bias energy at the current positions (0 without a bias), kB·T0.
    bias_energy: f64,
    /// The single-precision buffers of a run in mixed precision ([`crate::mixed`]).
    mixed: Option<Box<Mixed<f64>>>,
}

impl Simulation {
    /// A run from `initial` positions (the reference cylinder if `None`), at rest.
    pub fn new(
        model: &ModelParams,
        dynamics: &DynamicsParams,
        replica: u64,
        initial: Option<Vec<V3>>,
    ) -> Result<Simulation, DynamicsError> {
        let ff = ForceField::new(model)?;
        dynamics.validate(model)?;
        let nv = ff.lattice().vertex_count();
        let x = match initial {
            Some(x) if x.len() != nv => {
                return Err(DynamicsError::Shape {
                    expected: nv,
                    got: x.len(),
                })
            }
            Some(mut x) => {
                // Clamped rings sit at their reference positions, whatever was given.
                let c = ff.lattice().clamped(dynamics.clamp_rings);
                x[..c].copy_from_slice(&ff.lattice().reference[..c]);
                x
            }
            None => {
                let mut x =
                    crate::ground_state::initial_shape(&ff, dynamics.initial, dynamics.seed);
                let c = ff.lattice().clamped(dynamics.clamp_rings);
                x[..c].copy_from_slice(&ff.lattice().reference[..c]);
                x
            }
        };
        let mut sim = Simulation {
            free_start: ff.lattice().clamped(dynamics.clamp_rings),
            v: vec![[0.0; 3]; nv],
            f: vec![[0.0; 3]; nv],
            pending: Vec::new(),
            rng: noise_stream(dynamics.seed, replica),
            energy: EnergyTerms::default(),
            scratch: Scratch::default(),
            consts: StepConsts::new(dynamics),
            noise: Vec::new(),
            bias: None,
            bias_energy: 0.0,
            mixed: (dynamics.precision == Precision::Mixed).then(Box::default),
            dynamics: dynamics.clone(),
            replica,
            step: 0,
            x,
            ff,
        };
        sim.compute_forces();
        if sim.dynamics.integrator == IntegratorKind::Bbk {
            sim.pending = vec![[0.0; 3]; nv];
            let sigma = sim.bbk_sigma();
            sim.draw_pending(sigma);
        }
        sim.check(false)?;
        Ok(sim)
    }

    /// A new run with the bias `bias` on φ (or none, then exactly [`Simulation::new`] from
    /// the configured initial shape). With a bias, the initial shape is first bent
    /// towards φ₀ ([`crate::bias::bend_towards`]) so that the end point is off the axis.
    pub fn new_biased(
        model: &ModelParams,
        dynamics: &DynamicsParams,
        replica: u64,
        bias: Option<Umbrella>,
    ) -> Result<Simulation, DynamicsError> {
        let Some(b) = bias else {
            return Simulation::new(model, dynamics, replica, None);
        };
        let ff = ForceField::new(model)?;
        dynamics.validate(model)?;
        let mut x = crate::ground_state::initial_shape(&ff, dynamics.initial, dynamics.seed);
        let c = ff.lattice().clamped(dynamics.clamp_rings);
        x[..c].copy_from_slice(&ff.lattice().reference[..c]);
        crate::bias::bend_towards(&mut x, ff.lattice(), dynamics.clamp_rings, b.phi0);
        Simulation::new(model, dynamics, replica, Some(x))?.with_bias(Some(b))
    }

    /// The same run with the bias `bias` on φ (or none): the forces at the current
    /// positions are recomputed with it. Without a bias the run is bit for bit the
    /// unbiased one. A checkpoint does not hold the bias: give it again on resuming.
    pub fn with_bias(mut self, bias: Option<Umbrella>) -> Result<Simulation, DynamicsError> {
        self.bias = bias;
        self.compute_forces();
        self.apply_bias()?;
        Ok(self)
    }

    /// The energy and the forces (without the bias) at the current positions, in the
    /// run's precision.
    #[inline]
    fn compute_forces(&mut self) {
        self.energy = match &mut self.mixed {
            None => self.ff.compute(&self.x, &mut self.f, &mut self.scratch),
            Some(m) => EnergyTerms::from_terms(m.compute(
                &self.ff,
                &self.x,
                &mut self.f,
                &mut self.scratch.hinge_s,
            )),
        };
    }

    /// Adds the bias forces at the current positions to `f` and records its energy.
    #[inline]
    fn apply_bias(&mut self) -> Result<(), DynamicsError> {
        if let Some(b) = &self.bias {
            self.bias_energy =
                b.apply(&self.x, &mut self.f)
                    .map_err(|source| DynamicsError::Bias {
                        step: self.step,
                        source,
                    })?;
        }
        Ok(())
    }

    /// The bias on φ, if any.
    pub fn bias(&self) -> Option<&Umbrella> {
        self.bias.as_ref()
    }

    /// The bias energy ½ k (wrap(φ − φ₀))² at the current positions (kB·T0), `None`
    /// without a bias. Not part of [`Simulation::energy`], whose `total` is the lattice's.
    pub fn bias_energy(&self) -> Option<f64> {
        self.bias.map(|_| self.bias_energy)
    }

    /// Continues a run from its checkpoint.
    pub fn from_checkpoint(cp: Checkpoint) -> Result<Simulation, DynamicsError> {
        cp.validate()?;
        let mut sim = Simulation::new(&cp.model, &cp.dynamics, cp.replica, Some(cp.x))?;
        let nv = sim.x.len();
        if cp.v.len() != nv || (!cp.pending.is_empty() && cp.pending.len() != nv) {
            return Err(DynamicsError::Shape {
                expected: nv,
                got: cp.v.len(),
            });
        }
        sim.v = cp.v;
        sim.pending = cp.pending;
        sim.rng = cp.rng;
        sim.step = cp.step;
        Ok(sim)
    }

    /// The state as a checkpoint.
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            format: checkpoint_format(self.dynamics.precision, self.ff.params()),
            model: self.ff.params().clone(),
            dynamics: self.dynamics.clone(),
            replica: self.replica,
            step: self.step,
            x: self.x.clone(),
            v: self.v.clone(),
            pending: self.pending.clone(),
            rng: self.rng.clone(),
        }
    }

    fn bbk_sigma(&self) -> f64 {
        StepConsts::new(&self.dynamics).sigma
    }

    fn draw_pending(&mut self, sigma: f64) {
        if sigma == 0.0 {
            self.pending.iter_mut().for_each(|g| *g = [0.0; 3]);
            return;
        }
        let fs = self.free_start;
        fill_normal(&mut self.rng, sigma, &mut self.pending[fs..]);
    }

    /// Advances one step of the chosen integrator; an error if the run blew up.
    pub fn step(&mut self) -> Result<(), DynamicsError> {
        let k = self.consts;
        let fs = self.free_start;
        match self.dynamics.integrator {
            IntegratorKind::Bbk => {
                let (x, v) = (&mut self.x[fs..], &mut self.v[fs..]);
                integrate::bbk_first(&k, x, v, &self.f[fs..], &self.pending[fs..]);
                self.compute_forces();
                self.apply_bias()?;
                self.draw_pending(k.sigma);
                let v = &mut self.v[fs..];
                integrate::bbk_second(&k, v, &self.f[fs..], &self.pending[fs..]);
            }
            IntegratorKind::Baoab | IntegratorKind::Gjf => {
                self.noise.resize(self.x.len() - fs, [0.0; 3]);
                fill_normal(&mut self.rng, k.sigma, &mut self.noise);
                let (x, v, f) = (&mut self.x[fs..], &mut self.v[fs..], &self.f[fs..]);
                if self.dynamics.integrator == IntegratorKind::Baoab {
                    integrate::baoab_first(&k, x, v, f, &self.noise);
                } else {
                    integrate::gjf_first(&k, x, v, f, &self.noise);
                }
                self.compute_forces();
                self.apply_bias()?;
                integrate::kick(&k, &mut self.v[fs..], &self.f[fs..]);
            }
        }
        self.step += 1;
        self.check(self.step.is_multiple_of(64))
    }

    /// Advances `n` steps.
    pub fn run(&mut self, n: u64) -> Result<(), DynamicsError> {
        self.run_observed::<DynamicsError>(n, &mut []).map(|_| ())
    }

    /// Advances up to `n` steps watched by `observers` ([`crate::observe`]): the same
    /// steps as [`Simulation::run`], bit for bit, until an observer stops the run or an
    /// error (the dynamics' or an observer's) ends it.
    pub fn run_observed<E: From<DynamicsError>>(
        &mut self,
        n: u64,
        observers: &mut [&mut dyn Observer<E>],
    ) -> Result<RunEnd, E> {
        observe::run(self, n, observers)
    }

    /// The current state as an observer's [`Frame`].
    pub fn frame(&self) -> Frame<'_> {
        Frame::new(self, 0)
    }

    fn check(&self, edges: bool) -> Result<(), DynamicsError> {
        if !self.energy.total.is_finite() {
            return Err(DynamicsError::BlowUp {
                step: self.step,
                reason: format!("the energy is {}", self.energy.total),
            });
        }
        if edges {
            if let Some(r) = self.overstretched() {
                return Err(DynamicsError::BlowUp {
                    step: self.step,
                    reason: r,
                });
            }
        }
        Ok(())
    }

    /// An edge with a stretching rigidity that is longer than twice its rest length (or
    /// not a number), if any, described.
    pub fn overstretched(&self) -> Option<String> {
        overstretched(&self.ff, &self.x)
    }

    /// The force field.
    pub fn force_field(&self) -> &ForceField {
        &self.ff
    }

    /// The dynamics parameters.
    pub fn dynamics(&self) -> &DynamicsParams {
        &self.dynamics
    }

    /// Replica index.
    pub fn replica(&self) -> u64 {
        self.replica
    }

    /// Steps taken.
    pub fn steps_done(&self) -> u64 {
        self.step
    }

    /// Time elapsed, step·Δt.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dynamics.dt
    }

    /// Positions.
    pub fn positions(&self) -> &[V3] {
        &self.x
    }

    /// Velocities.
    pub fn velocities(&self) -> &[V3] {
        &self.v
    }

    /// Forces at the current positions.
    pub fn forces(&self) -> &[V3] {
        &self.f
    }

    /// The energy at the current positions, by term.
    pub fn energy(&self) -> &EnergyTerms {
        &self.energy
    }

    /// Hinge sines at the current positions, mesh after mesh (see [`Scratch::hinge_s`]).
    pub fn hinge_sines_per_mesh(&self) -> &[f64] {
        &self.scratch.hinge_s
    }

    /// One hinge sine per hinge `n·P + j`: the mean over meshes.
    pub fn hinge_sines(&self) -> Vec<f64> {
        let lat = self.ff.lattice();
        crate::energy::mean_over_meshes(&self.scratch.hinge_s, lat.hinge_count())
    }

    /// Index of the first free vertex (clamp_rings·P).
    pub fn free_start(&self) -> usize {
        self.free_start
    }

    /// Kinetic temperature Σ m v² / (3 kB n_free) over the free vertices.
    pub fn kinetic_temperature(&self) -> f64 {
        kinetic_temperature(self.dynamics.m, &self.v[self.free_start..])
    }
}

/// An edge of `x` with a stretching rigidity that is longer than twice its rest length
/// (or not a number), if any, described.
pub(crate) fn overstretched(ff: &ForceField, x: &[V3]) -> Option<String> {
    let lat = ff.lattice();
    let p = ff.params();
    for ((kind, [a, b]), &l0) in lat.edges().zip(lat.rest_lengths()) {
        let mu = match kind {
            crate::lattice::EdgeKind::B4 => p.mu_s4,
            _ => p.mu_s,
        };
        if mu == 0.0 {
            continue;
        }
        let len = norm2(sub(x[b as usize], x[a as usize])).sqrt();
        if len.is_nan() || len > 2.0 * l0 {
            return Some(format!(
                "{kind:?} edge {a}–{b} has length {len:.3} (rest length {l0:.3})"
            ));
        }
    }
    None
}

/// Kinetic temperature Σ m v² / (3 kB n_free) of the free velocities `free`.
pub(crate) fn kinetic_temperature(m: f64, free: &[V3]) -> f64 {
    if free.is_empty() {
        return 0.0;
    }
    let s: f64 = free.iter().map(|v| norm2(*v)).sum();
    m * s / (3.0 * free.len() as f64)
}

impl Advance for Simulation {
    fn advance(&mut self) -> Result<(), DynamicsError> {
        self.step()
    }
    fn steps_done(&self) -> u64 {
        Simulation::steps_done(self)
    }
    fn replica_count(&self) -> usize {
        1
    }
    fn frame(&self, _r: usize) -> Frame<'_> {
        Frame::new(self, 0)
    }
}

impl View for Simulation {
    fn replica(&self, _r: usize) -> u64 {
        Simulation::replica(self)
    }
    fn steps_done(&self) -> u64 {
        Simulation::steps_done(self)
    }
    fn time(&self) -> f64 {
        Simulation::time(self)
    }
    fn positions(&self, _r: usize) -> Cow<'_, [V3]> {
        Cow::Borrowed(Simulation::positions(self))
    }
    fn velocities(&self, _r: usize) -> Cow<'_, [V3]> {
        Cow::Borrowed(Simulation::velocities(self))
    }
    fn forces(&self, _r: usize) -> Cow<'_, [V3]> {
        Cow::Borrowed(Simulation::forces(self))
    }
    fn energy(&self, _r: usize) -> EnergyTerms {
        *Simulation::energy(self)
    }
    fn kinetic_temperature(&self, _r: usize) -> f64 {
        Simulation::kinetic_temperature(self)
    }
    fn hinge_sines(&self, _r: usize) -> Vec<f64> {
        Simulation::hinge_sines(self)
    }
    fn hinge_sines_per_mesh(&self, _r: usize) -> Cow<'_, [f64]> {
        Cow::Borrowed(Simulation::hinge_sines_per_mesh(self))
    }
    fn bias_energy(&self, _r: usize) -> Option<f64> {
        Simulation::bias_energy(self)
    }
    fn checkpoint(&self, _r: usize) -> Checkpoint {
        Simulation::checkpoint(self)
    }
    fn force_field(&self) -> &ForceField {
        Simulation::force_field(self)
    }
    fn dynamics(&self, _r: usize) -> &DynamicsParams {
        Simulation::dynamics(self)
    }
    fn free_start(&self) -> usize {
        Simulation::free_start(self)
    }
}
