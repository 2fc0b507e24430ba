//! Watching a run: the one run loop, and the hook through which writers, analyses,
//! progress bars and stop requests see it.
//!
//! An [`Observer`] has a small life cycle (lumol's `Output`): [`Observer::setup`] once
//! with the state the run starts from, [`Observer::observe`] every
//! [`Observer::interval`] steps with a [`Frame`] (a view of one replica: a
//! [`Simulation`](crate::Simulation), or one lane of an [`Ensemble`](crate::Ensemble)), and [`Observer::finish`] once with the
//! state the run ends in. [`Simulation::run_observed`](crate::Simulation::run_observed) and [`Ensemble::run_observed`](crate::Ensemble::run_observed) take
//! a list of observers; they advance exactly as [`Simulation::run`](crate::Simulation::run) and
//! [`Ensemble::run`](crate::Ensemble::run) do (which are the same loop with no observers), so watching a run
//! never changes its bits.
//!
//! Which steps are seen: step `t` is observed when `t` is a multiple of the interval, after
//! the step that reached it. The state a run starts from is observed too when it is step
//! 0 (a fresh run); a run that continues an earlier one (a second call, or a run from a
//! [`crate::Checkpoint`]) does not observe its first state again, so over a chain of calls
//! every multiple of the interval is seen exactly once. An interval of 0 never observes
//! (`setup` and `finish` are still called).
//!
//! Stopping: [`Observer::observe`] returns [`Flow::Stop`] to end the run after the current
//! step (every observer due at that step still sees it, then every observer's `finish`);
//! the run returns [`RunEnd::Stopped`]. [`StopFlag`] stops a run when another thread (a
//! Ctrl-C handler) raises a flag. An error, from an observer or from the dynamics (a
//! blow-up), ends the run at once and is returned; `finish` is not called, so an observer
//! keeps the state of the last good step (a writer, its last checkpoint).
//!
//! In an ensemble every observer sees every replica's frame (replica after replica,
//! [`Frame::index`] telling which); [`OnReplica`] restricts one to a single replica, e.g.
//! the writer of that replica's run directory.
//!
//! ```
//! use polytube_core::observe::{every, Flow, Frame, Observer};
//! use polytube_core::{DynamicsError, DynamicsParams, ModelParams, Simulation};
//!
//! let model = ModelParams { n: 2, ..ModelParams::default() };
//! let dynamics = DynamicsParams { t: 3.0, ..DynamicsParams::default() };
//! let mut sim = Simulation::new(&model, &dynamics, 0, None)?;
//! let mut energies = Vec::new();
//! // The energy at steps 0, 10, 20 and 30, and a stop at step 20.
//! let mut watch = every(10, |frame: &Frame| {
//!     energies.push((frame.step(), frame.energy().total));
//!     Ok::<_, DynamicsError>(if frame.step() == 20 { Flow::Stop } else { Flow::Continue })
//! });
//! let end = sim.run_observed(35, &mut [&mut watch as &mut dyn Observer<DynamicsError>])?;
//! assert!(end.stopped());
//! assert_eq!(sim.steps_done(), 20);
//! assert_eq!(energies.iter().map(|e| e.0).collect::<Vec<_>>(), [0, 10, 20]);
//! # Ok::<(), DynamicsError>(())
//! ```

use crate::checkpoint::Checkpoint;
use crate::energy::{EnergyTerms, ForceField};
use crate::error::DynamicsError;
use crate::params::DynamicsParams;
use crate::vec3::V3;
use std::borrow::Cow;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// Whether a run goes on after an observation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// End the run after this step.
    Stop,
}

/// How an observed run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunEnd {
    /// Every step asked for was taken.
    Completed,
    /// An observer stopped the run at this step (steps taken in all).
    Stopped {
        /// The step the run stopped at.
        step: u64,
    },
}

impl RunEnd {
    /// Whether an observer stopped the run early.
    pub fn stopped(self) -> bool {
        matches!(self, RunEnd::Stopped { .. })
    }
}

/// One replica's state at one step, as an observer sees it: of a [`Simulation`](crate::Simulation)
/// ([`Simulation::frame`](crate::Simulation::frame)), or of one lane of an [`Ensemble`](crate::Ensemble) ([`Ensemble::frame`](crate::Ensemble::frame), whose
/// positions and velocities are copied out of the lanes when asked for). What a writer of
/// a run directory reads: step, time, positions, velocities, forces, energies, kinetic
/// temperature, hinge sines, the checkpoint, the force field and the dynamics.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    view: &'a dyn View,
    r: usize,
}

/// What a [`Frame`] reads of the replicas it views (a simulation, or the lanes of an
/// ensemble), `r` the replica's index among them.
pub(crate) trait View: std::fmt::Debug {
    fn replica(&self, r: usize) -> u64;
    fn steps_done(&self) -> u64;
    fn time(&self) -> f64;
    fn positions(&self, r: usize) -> Cow<'_, [V3]>;
    fn velocities(&self, r: usize) -> Cow<'_, [V3]>;
    fn forces(&self, r: usize) -> Cow<'_, [V3]>;
    fn energy(&self, r: usize) -> EnergyTerms;
    fn kinetic_temperature(&self, r: usize) -> f64;
    fn hinge_sines(&self, r: usize) -> Vec<f64>;
    fn hinge_sines_per_mesh(&self, r: usize) -> Cow<'_, [f64]>;
    fn bias_energy(&self, r: usize) -> Option<f64>;
    fn checkpoint(&self, r: usize) -> Checkpoint;
    fn force_field(&self) -> &ForceField;
    fn dynamics(&self, r: usize) -> &DynamicsParams;
    fn free_start(&self) -> usize;
}

impl<'a> Frame<'a> {
    /// The frame of replica `r` of `view` (0 for a simulation).
    pub(crate) fn new(view: &'a dyn View, r: usize) -> Frame<'a> {
        Frame { view, r }
    }

    /// The replica's index among those observed: 0 for a simulation, its index in the
    /// ensemble for a lane.
    pub fn index(&self) -> usize {
        self.r
    }

    /// The replica's noise-stream index ([`Simulation::replica`](crate::Simulation::replica), [`Ensemble::replicas`](crate::Ensemble::replicas)).
    pub fn replica(&self) -> u64 {
        self.view.replica(self.r)
    }

    /// Steps taken.
    pub fn step(&self) -> u64 {
        self.view.steps_done()
    }

    /// Time elapsed, step·Δt.
    pub fn time(&self) -> f64 {
        self.view.time()
    }

    /// Positions (borrowed from a simulation, copied out of an ensemble's lanes).
    pub fn positions(&self) -> Cow<'a, [V3]> {
        self.view.positions(self.r)
    }

    /// Velocities.
    pub fn velocities(&self) -> Cow<'a, [V3]> {
        self.view.velocities(self.r)
    }

    /// Forces at the current positions.
    pub fn forces(&self) -> Cow<'a, [V3]> {
        self.view.forces(self.r)
    }

    /// The energy at the current positions, by term.
    pub fn energy(&self) -> EnergyTerms {
        self.view.energy(self.r)
    }

    /// Kinetic temperature of the free vertices ([`Simulation::kinetic_temperature`](crate::Simulation::kinetic_temperature)).
    pub fn kinetic_temperature(&self) -> f64 {
        self.view.kinetic_temperature(self.r)
    }

    /// One hinge sine per hinge `n·P + j`: the mean over meshes.
    pub fn hinge_sines(&self) -> Vec<f64> {
        self.view.hinge_sines(self.r)
    }

    /// Hinge sines, mesh after mesh ([`Simulation::hinge_sines_per_mesh`](crate::Simulation::hinge_sines_per_mesh)).
    pub fn hinge_sines_per_mesh(&self) -> Cow<'a, [f64]> {
        self.view.hinge_sines_per_mesh(self.r)
    }

    /// The energy of the bias on φ at this step (kB·T0), `None` for a run without one.
    pub fn bias_energy(&self) -> Option<f64> {
        self.view.bias_energy(self.r)
    }

    /// The replica's state as a checkpoint, which [`Simulation::from_checkpoint`](crate::Simulation::from_checkpoint)
    /// continues bit for bit.
    pub fn checkpoint(&self) -> Checkpoint {
        self.view.checkpoint(self.r)
    }

    /// The force field (model and lattice).
    pub fn force_field(&self) -> &'a ForceField {
        self.view.force_field()
    }

    /// The replica's dynamics parameters.
    pub fn dynamics(&self) -> &'a DynamicsParams {
        self.view.dynamics(self.r)
    }

    /// Index of the first free vertex (clamp_rings·P).
    pub fn free_start(&self) -> usize {
        self.view.free_start()
    }
}

/// Something that watches a run (module doc): a writer, an analysis, a progress report,
/// a stop request. `E` is the error type of the run it watches, which must take the
/// dynamics' errors (`From<DynamicsError>`): [`DynamicsError`] itself, `anyhow::Error`, a
/// binding's error type.
pub trait Observer<E> {
    /// Observe every this many steps (0: never). Read once, when the run starts (after
    /// `setup`). The default is every step.
    fn interval(&self) -> u64 {
        1
    }

    /// Called once per replica with the state the run starts from, before any step.
    fn setup(&mut self, _frame: &Frame) -> Result<(), E> {
        Ok(())
    }

    /// Called at every step that is a multiple of the interval (module doc), once per
    /// replica; [`Flow::Stop`] ends the run after this step.
    fn observe(&mut self, frame: &Frame) -> Result<Flow, E>;

    /// Called once per replica with the state the run ends in, when it completed or was
    /// stopped (not after an error).
    fn finish(&mut self, _frame: &Frame) -> Result<(), E> {
        Ok(())
    }
}

/// A closure called every `interval` steps, as an [`Observer`] ([`every`]).
#[derive(Debug, Clone)]
pub struct Every<F> {
    interval: u64,
    f: F,
}

/// An observer that calls `f` with every `interval`-th frame (0: never).
pub fn every<F>(interval: u64, f: F) -> Every<F> {
    Every { interval, f }
}

impl<E, F: FnMut(&Frame) -> Result<Flow, E>> Observer<E> for Every<F> {
    fn interval(&self) -> u64 {
        self.interval
    }
    fn observe(&mut self, frame: &Frame) -> Result<Flow, E> {
        (self.f)(frame)
    }
}

/// An observer of one replica of an ensemble only: `inner` sees the frames of replica
/// `index` (index in the ensemble, [`Frame::index`]; 0 for a simulation) and no other.
#[derive(Debug, Clone)]
pub struct OnReplica<O> {
    /// The replica's index.
    pub index: usize,
    /// The observer.
    pub inner: O,
}

impl<O> OnReplica<O> {
    /// `inner`, restricted to replica `index`.
    pub fn new(index: usize, inner: O) -> OnReplica<O> {
        OnReplica { index, inner }
    }
}

impl<E, O: Observer<E>> Observer<E> for OnReplica<O> {
    fn interval(&self) -> u64 {
        self.inner.interval()
    }
    fn setup(&mut self, frame: &Frame) -> Result<(), E> {
        if frame.index() == self.index {
            self.inner.setup(frame)?;
        }
        Ok(())
    }
    fn observe(&mut self, frame: &Frame) -> Result<Flow, E> {
        if frame.index() == self.index {
            self.inner.observe(frame)
        } else {
            Ok(Flow::Continue)
        }
    }
    fn finish(&mut self, frame: &Frame) -> Result<(), E> {
        if frame.index() == self.index {
            self.inner.finish(frame)?;
        }
        Ok(())
    }
}

/// A request to stop, shared between clones: 0 while the runs should go on, else the
/// reason (≥ 1; the number of the signal that asked, or 1). As an [`Observer`] it stops a
/// run at the first step at which the flag is raised (checked every step): the hook for
/// Ctrl-C, from a signal handler or another thread. The run directories of
/// `polytube-runs` read one such flag per process (`polytube_runs::rundir::stop_flag`),
/// which the `polytube` binary's signal handlers set through [`StopFlag::handle`].
#[derive(Debug, Clone, Default)]
pub struct StopFlag(Arc<AtomicUsize>);

impl StopFlag {
    /// A lowered flag.
    pub fn new() -> StopFlag {
        StopFlag::default()
    }

    /// Raises the flag (reason 1): the run stops after the step it is taking.
    pub fn raise(&self) {
        self.request(1);
    }

    /// Raises the flag with a reason ≥ 1 (a signal number; 0 counts as 1).
    pub fn request(&self, reason: usize) {
        self.0.store(reason.max(1), Ordering::SeqCst);
    }

    /// Whether the flag is raised.
    pub fn is_raised(&self) -> bool {
        self.requested().is_some()
    }

    /// The reason of a pending stop request, if any.
    pub fn requested(&self) -> Option<usize> {
        match self.0.load(Ordering::Relaxed) {
            0 => None,
            r => Some(r),
        }
    }

    /// Lowers the flag: withdraws a stop request.
    pub fn clear(&self) {
        self.0.store(0, Ordering::SeqCst);
    }

    /// The shared counter itself, for a signal handler that stores the signal number in it
    /// (`signal_hook::flag::register_usize`).
    pub fn handle(&self) -> Arc<AtomicUsize> {
        Arc::clone(&self.0)
    }
}

impl<E> Observer<E> for StopFlag {
    fn observe(&mut self, _frame: &Frame) -> Result<Flow, E> {
        Ok(if self.is_raised() {
            Flow::Stop
        } else {
            Flow::Continue
        })
    }
}

/// What the run loop needs of the thing it advances (a simulation, an ensemble).
pub(crate) trait Advance {
    fn advance(&mut self) -> Result<(), DynamicsError>;
    fn steps_done(&self) -> u64;
    /// Number of replicas.
    fn replica_count(&self) -> usize;
    fn frame(&self, r: usize) -> Frame<'_>;
}

/// The run loop (module doc): `steps` steps of `run`, watched by `observers`.
pub(crate) fn run<A: Advance, E: From<DynamicsError>>(
    run: &mut A,
    steps: u64,
    observers: &mut [&mut dyn Observer<E>],
) -> Result<RunEnd, E> {
    let each = |run: &A, o: &mut dyn Observer<E>, what: Call| -> Result<Flow, E> {
        let mut flow = Flow::Continue;
        for r in 0..run.replica_count() {
            let frame = run.frame(r);
            match what {
                Call::Setup => o.setup(&frame)?,
                Call::Observe => {
                    if o.observe(&frame)? == Flow::Stop {
                        flow = Flow::Stop;
                    }
                }
                Call::Finish => o.finish(&frame)?,
            }
        }
        Ok(flow)
    };
    for o in observers.iter_mut() {
        each(run, &mut **o, Call::Setup)?;
    }
    let intervals: Vec<u64> = observers.iter().map(|o| o.interval()).collect();
    let due = |k: u64, step: u64| k > 0 && step.is_multiple_of(k);
    let mut flow = Flow::Continue;
    let start = run.steps_done();
    if start == 0 {
        for (o, &k) in observers.iter_mut().zip(&intervals) {
            if due(k, 0) && each(run, &mut **o, Call::Observe)? == Flow::Stop {
                flow = Flow::Stop;
            }
        }
    }
    let mut taken = 0;
    while flow == Flow::Continue && taken < steps {
        run.advance()?;
        taken += 1;
        let step = run.steps_done();
        for (o, &k) in observers.iter_mut().zip(&intervals) {
            if due(k, step) && each(run, &mut **o, Call::Observe)? == Flow::Stop {
                flow = Flow::Stop;
            }
        }
    }
    for o in observers.iter_mut() {
        each(run, &mut **o, Call::Finish)?;
    }
    Ok(match flow {
        Flow::Stop => RunEnd::Stopped {
            step: run.steps_done(),
        },
        Flow::Continue => RunEnd::Completed,
    })
}

#[derive(Clone, Copy)]
enum Call {
    Setup,
    Observe,
    Finish,
}
