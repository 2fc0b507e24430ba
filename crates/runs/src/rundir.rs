//! A run directory and the run loop that fills it.
//!
//! Layout: `config.toml` (fully resolved), `trajectory.xyz` (extended XYZ, every
//! `trajectory_every` steps, with each vertex's hinge sine `s2`), `timeseries.csv` (every
//! `timeseries_every` steps: step, time, the ten energy terms, the kinetic temperature, the
//! end point X Y Z, φ unwrapped and ρ), `checkpoint.bin` (every `checkpoint_every` steps and
//! every `checkpoint_seconds` of wall time, and at the end), `final.xyz` (the last positions
//! in full precision) and `summary.json`.
//!
//! Outputs follow a `setup / write / finish` life cycle (lumol's): [`Outputs::create`] or
//! [`Outputs::resume`], [`Outputs::record`] every step, [`Outputs::checkpoint`] and
//! [`Outputs::finish`]. Kill safety: the appended files are synced before a checkpoint,
//! which records their lengths, and is itself written atomically; a resumed run truncates
//! the appended files back to those lengths and, since the dynamics continue bit for bit,
//! writes exactly the frames and rows an uninterrupted run would have.

use anyhow::{Context, Result};
use polytube_analysis::observables::centerline;
use polytube_core::bias::BiasParams;
use polytube_core::dynamics::Simulation;
use polytube_core::energy::EnergyTerms;
use polytube_core::ensemble::Ensemble;
/// The stop request a run reads (the core's, one type for every layer).
pub use polytube_core::observe::StopFlag;
use polytube_core::observe::{Flow, Frame, Observer, OnReplica};
use polytube_io::config::RunConfig;
use polytube_io::error::{InputError, Interrupted};
use polytube_io::fsio::{create_no_follow, open_truncated, write_atomic};
use polytube_io::run_files::{names, timeseries_header, RunState, PHI_MIN_RHO};
use polytube_io::xyz::{format_frame, FrameOut, Precision, Species};
use serde::Serialize;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Instant;

/// The stop flag of this process (the core's [`StopFlag`]), read by [`run_loop`] and
/// [`run_ensemble`] after each step: 0 while the runs should go on, else the reason (the
/// number of the signal that asked). When it is set, a run writes a checkpoint at the step
/// it reached and returns an [`Interrupted`] error, so the directory resumes to the bytes
/// of an uninterrupted run. The library installs no signal handler: a program does (the
/// `polytube` binary sets it on SIGINT, SIGTERM and SIGHUP through [`StopFlag::handle`]),
/// and any caller may [`StopFlag::request`] a stop.
pub fn stop_flag() -> &'static StopFlag {
    static FLAG: OnceLock<StopFlag> = OnceLock::new();
    FLAG.get_or_init(StopFlag::default)
}

/// The error of a run that stopped on request at `step` of `target` in `dirs`.
fn stopped(reason: usize, step: u64, target: u64, dirs: &str) -> anyhow::Error {
    anyhow::Error::new(Interrupted {
        signal: i32::try_from(reason).unwrap_or(1),
        message: format!(
            "stopped at step {step} of {target} in {dirs}, its state saved in {}",
            names::CHECKPOINT
        ),
    })
}

/// The error of a run that a stop request reached before it began: nothing in `dirs` was
/// touched (a checkpoint there still holds the step it held).
fn not_started(reason: usize, dirs: &str) -> anyhow::Error {
    anyhow::Error::new(Interrupted {
        signal: i32::try_from(reason).unwrap_or(1),
        message: format!("not started in {dirs} (stopped before it began; nothing changed)"),
    })
}

/// Unwraps an azimuth against the previous unwrapped value.
pub use polytube_analysis::observables::geometry::unwrap_next;

fn first_defined_phi(path: &Path, len: u64) -> Option<Option<f64>> {
    use std::io::{BufRead, BufReader, Read};
    let reader = BufReader::new(File::open(path).ok()?.take(len));
    let mut lines = reader.lines();
    let header = lines.next()?.ok()?;
    let names: Vec<&str> = header.split(',').collect();
    let phi = names.iter().position(|&n| n == "phi")?;
    let rho = names.iter().position(|&n| n == "rho")?;
    for line in lines {
        let line = line.ok()?;
        let fields: Vec<&str> = line.split(',').collect();
        let num = |i: usize| fields.get(i)?.parse::<f64>().ok();
        if num(rho)? >= PHI_MIN_RHO {
            return Some(Some(num(phi)?));
        }
    }
    Some(None)
}

/// The files of a run being written.
pub struct Outputs {
    dir: PathBuf,
    config: RunConfig,
    trajectory: BufWriter<File>,
    timeseries: BufWriter<File>,
    trajectory_len: u64,
    timeseries_len: u64,
    phi_last: Option<f64>,
    last_checkpoint: Instant,
    /// Sum and count of the kinetic temperature rows, for the summary.
    tkin: (f64, u64),
    /// The first defined azimuth of the run: the unwrapped φ of the first row whose ρ is
    /// at least [`PHI_MIN_RHO`].
    phi_first: Option<f64>,
    /// Whether the files were created by [`Outputs::create`] (a new run, whose step 0 is
    /// still to be recorded), not reopened by [`Outputs::resume`].
    fresh: bool,
}

impl Outputs {
    /// Starts the files of a new run in `dir` (which exists and is empty of run files).
    pub fn create(dir: &Path, config: &RunConfig) -> Result<Outputs> {
        let open = |name: &str| -> Result<BufWriter<File>> {
            let p = dir.join(name);
            let f =
                create_no_follow(&p).with_context(|| format!("cannot create `{}`", p.display()))?;
            Ok(BufWriter::new(f))
        };
        let mut out = Outputs {
            dir: dir.to_path_buf(),
            config: config.clone(),
            trajectory: open(names::TRAJECTORY)?,
            timeseries: open(names::TIMESERIES)?,
            trajectory_len: 0,
            timeseries_len: 0,
            phi_last: None,
            last_checkpoint: Instant::now(),
            tkin: (0.0, 0),
            phi_first: None,
            fresh: true,
        };
        let mut header = timeseries_header(&config.model);
        if config.bias.is_some() {
            crate::umbrella::add_bias_column(&mut header);
        }
        out.timeseries
            .write_all(header.as_bytes())
            .with_context(|| out.cannot_write(names::TIMESERIES))?;
        out.timeseries_len += header.len() as u64;
        Ok(out)
    }

    /// Reopens the files of a run at the state of its checkpoint.
    pub fn resume(dir: &Path, config: &RunConfig, state: &RunState) -> Result<Outputs> {
        let traj = open_truncated(&dir.join(names::TRAJECTORY), state.trajectory_len)?;
        let ts = open_truncated(&dir.join(names::TIMESERIES), state.timeseries_len)?;
        Ok(Outputs {
            dir: dir.to_path_buf(),
            config: config.clone(),
            trajectory: BufWriter::new(traj),
            timeseries: BufWriter::new(ts),
            trajectory_len: state.trajectory_len,
            timeseries_len: state.timeseries_len,
            phi_last: state.phi_last,
            last_checkpoint: Instant::now(),
            tkin: state.tkin,
            // A checkpoint written before φ's first defined row was kept holds the first
            // row's φ instead: take it from the rows themselves.
            phi_first: first_defined_phi(&dir.join(names::TIMESERIES), state.timeseries_len)
                .unwrap_or(state.phi_first),
            fresh: false,
        })
    }

    /// Writes what is due at the simulation's current step (step 0 included).
    pub fn record(&mut self, sim: &Frame) -> Result<()> {
        let step = sim.step();
        let (ts_every, traj_every) = (
            self.config.output.timeseries_every,
            self.config.output.trajectory_every,
        );
        if ts_every > 0 && step.is_multiple_of(ts_every) {
            let row = self.timeseries_row(sim);
            self.timeseries
                .write_all(row.as_bytes())
                .with_context(|| self.cannot_write(names::TIMESERIES))?;
            self.timeseries_len += row.len() as u64;
        }
        if traj_every > 0 && step.is_multiple_of(traj_every) {
            let text = frame_text(sim, Precision::Decimals(6))?;
            self.trajectory
                .write_all(text.as_bytes())
                .with_context(|| self.cannot_write(names::TRAJECTORY))?;
            self.trajectory_len += text.len() as u64;
        }
        Ok(())
    }

    fn timeseries_row(&mut self, sim: &Frame) -> String {
        use std::fmt::Write as _;
        let c = centerline(&sim.positions(), sim.force_field().lattice())
            .expect("a simulation's positions are its lattice's vertices");
        let e = *c.last().expect("a tube has rings");
        let phi = unwrap_next(self.phi_last, e[1].atan2(e[0]));
        self.phi_last = Some(phi);
        let rho = (e[0] * e[0] + e[1] * e[1]).sqrt();
        if self.phi_first.is_none() && rho >= PHI_MIN_RHO {
            self.phi_first = Some(phi);
        }
        let tk = sim.kinetic_temperature();
        self.tkin.0 += tk;
        self.tkin.1 += 1;
        let mut row = format!("{},{:?}", sim.step(), sim.time());
        for (_, v) in sim.energy().listed(sim.force_field().params()) {
            let _ = write!(row, ",{v:?}");
        }
        let _ = write!(
            row,
            ",{tk:?},{:?},{:?},{:?},{phi:?},{rho:?}",
            e[0], e[1], e[2]
        );
        if let Some(b) = sim.bias_energy() {
            let _ = write!(row, ",{b:?}");
        }
        row.push('\n');
        row
    }

    /// "cannot write `DIR/NAME`", the context of a failed write of one of the run's files.
    fn cannot_write(&self, name: &str) -> String {
        format!("cannot write `{}`", self.dir.join(name).display())
    }

    /// Whether a checkpoint is due at this step (interval in steps, or wall time).
    pub fn checkpoint_due(&self, step: u64) -> bool {
        let o = &self.config.output;
        (o.checkpoint_every > 0 && step.is_multiple_of(o.checkpoint_every))
            || (o.checkpoint_seconds > 0
                && self.last_checkpoint.elapsed().as_secs() >= o.checkpoint_seconds)
    }

    /// Syncs the appended files and writes the checkpoint atomically.
    pub fn checkpoint(&mut self, sim: &Frame) -> Result<()> {
        self.trajectory
            .flush()
            .and_then(|()| self.trajectory.get_ref().sync_data())
            .with_context(|| self.cannot_write(names::TRAJECTORY))?;
        self.timeseries
            .flush()
            .and_then(|()| self.timeseries.get_ref().sync_data())
            .with_context(|| self.cannot_write(names::TIMESERIES))?;
        let state = RunState {
            sim: sim.checkpoint(),
            trajectory_len: self.trajectory_len,
            timeseries_len: self.timeseries_len,
            phi_last: self.phi_last,
            phi_first: self.phi_first,
            tkin: self.tkin,
            bias: self.config.bias.clone(),
        };
        write_atomic(&self.dir.join(names::CHECKPOINT), &state.encode()?)?;
        self.last_checkpoint = Instant::now();
        Ok(())
    }

    /// The final checkpoint, `final.xyz` and `summary.json`.
    pub fn finish(&mut self, sim: &Frame, summary: &Summary) -> Result<()> {
        self.checkpoint(sim)?;
        let text = frame_text(sim, Precision::Full)?;
        write_atomic(&self.dir.join(names::FINAL), text.as_bytes())?;
        let json = serde_json::to_string_pretty(summary)?;
        write_atomic(&self.dir.join(names::SUMMARY), json.as_bytes())?;
        Ok(())
    }

    /// Mean kinetic temperature of the time-series rows of the whole run.
    pub fn mean_tkin(&self) -> Option<f64> {
        (self.tkin.1 > 0).then(|| self.tkin.0 / self.tkin.1 as f64)
    }

    /// Net change of the unwrapped azimuth from the first row where it is defined (ρ ≥
    /// [`PHI_MIN_RHO`]) to the last row; `None` when the end never left the axis.
    pub fn phi_change(&self) -> Option<f64> {
        Some(self.phi_last? - self.phi_first?)
    }
}

/// One extended XYZ frame of the simulation's positions, species `B` for the clamped
/// vertices and `C` for the free ones, with the hinge sine of each vertex.
pub fn frame_text(sim: &Frame, precision: Precision) -> Result<String> {
    let ff = sim.force_field();
    let s2 = ff.vertex_hinge_sines(&sim.hinge_sines());
    let x = sim.positions();
    let species: Vec<&str> = (0..x.len())
        .map(|i| if i < sim.free_start() { "B" } else { "C" })
        .collect();
    let frame = FrameOut {
        positions: &x,
        species: Species::PerVertex(&species),
        scalar: Some(("s2", &s2)),
        time: sim.time(),
        step: sim.step(),
    };
    Ok(format_frame(&frame, precision)?)
}

/// The numbers a finished run reports.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Steps done.
    pub steps: u64,
    /// Simulated time, τ.
    pub time: f64,
    /// Wall-clock seconds of this process's part of the run.
    pub wall_seconds: f64,
    /// Steps per second of this process's part.
    pub steps_per_second: f64,
    /// Energy at the end, by term.
    pub energy: EnergyTerms,
    /// Mean kinetic temperature of the time-series rows of the whole run.
    pub mean_kinetic_temperature: Option<f64>,
    /// Net rotation of the end's azimuth, rad, from the first time-series row where it is
    /// defined (ρ ≥ [`PHI_MIN_RHO`]) to the last row; `None` when the end never left the
    /// axis (or the run wrote no rows).
    pub phi_change: Option<f64>,
    /// How many rings are cylinder, partial and full confoplex at the end.
    pub rings: RingCounts,
}

/// Ring state counts.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct RingCounts {
    /// Rings with no curved hinge.
    pub cylinder: usize,
    /// Rings with some curved hinges.
    pub partial: usize,
    /// Rings with every hinge curved.
    pub full: usize,
}

/// Counts the ring states of the simulation's current hinge sines.
pub fn ring_counts(sim: &Frame) -> RingCounts {
    use polytube_core::ground_state::{classify_rings, curved_minimum, RingState};
    let p = sim.force_field().params();
    let sc = curved_minimum(p.a, p.b, p.c);
    let mut c = RingCounts::default();
    for r in classify_rings(&sim.hinge_sines(), sim.force_field().lattice(), sc) {
        match r {
            RingState::Cylinder => c.cylinder += 1,
            RingState::Partial => c.partial += 1,
            RingState::Full => c.full += 1,
        }
    }
    c
}

impl Summary {
    /// Two lines for a person: steps, time and speed, then the energy, ⟨T_kin⟩, Δφ and the
    /// ring states; prefixed by the replica when `many`.
    pub fn text(&self, replica: u64, dir: &Path, many: bool) -> String {
        let head = if many {
            format!("replica {replica}: ")
        } else {
            String::new()
        };
        let e = &self.energy;
        format!(
            "{head}{} steps (t = {:.3} τ) in {:.2} s, {:.0} steps/s → {}\n{head}E = {:.4} (stretch {:.3}, bend {:.3}, hinge {:.3}, coop {:.3}); ⟨T_kin⟩ = {}; Δφ{}; rings: {} cylinder, {} partial, {} full",
            self.steps,
            self.time,
            self.wall_seconds,
            self.steps_per_second,
            dir.display(),
            e.total,
            e.stretch_b1() + e.stretch_b2() + e.stretch_b3() + e.stretch_b4(),
            e.bend_b1() + e.bend_b3() + e.bend_b4(),
            e.hinge(),
            e.coop(),
            self.mean_kinetic_temperature
                .map(|t| format!("{t:.4}"))
                .unwrap_or_else(|| "–".into()),
            match (self.phi_change, self.mean_kinetic_temperature) {
                (Some(t), _) => format!(" = {t:.4} rad"),
                // No ⟨T_kin⟩: the run wrote no time-series row at all.
                (None, None) => " = –".into(),
                (None, Some(_)) => format!(
                    " undefined: the end never left the axis (ρ < {PHI_MIN_RHO:e} d)"
                ),
            },
            self.rings.cylinder,
            self.rings.partial,
            self.rings.full
        )
    }
}

/// Reports progress: a callback with (steps done in this process, steps to do).
pub type Progress<'a> = &'a (dyn Fn(u64) + Sync);

/// The writer of one run directory, an observer of every step of its replica: it records
/// what is due, checkpoints when due (a new run also at step 0, so that it can be resumed
/// from its first moment), reports progress, stops the run at a step when the process's
/// [`stop_flag`] is set (after checkpointing it), and at the end writes the final
/// checkpoint, `final.xyz` and `summary.json`.
struct Writer<'a, 'p> {
    outputs: &'a mut Outputs,
    progress: Progress<'p>,
    target: u64,
    start: Instant,
    first: u64,
    reported: u64,
    /// The reason of the stop request the run stopped on.
    stopped: Option<usize>,
    summary: Option<Summary>,
}

impl<'a, 'p> Writer<'a, 'p> {
    fn new(outputs: &'a mut Outputs, progress: Progress<'p>, target: u64) -> Self {
        Writer {
            outputs,
            progress,
            target,
            start: Instant::now(),
            first: 0,
            reported: 0,
            stopped: None,
            summary: None,
        }
    }
}

impl Observer<anyhow::Error> for Writer<'_, '_> {
    fn setup(&mut self, frame: &Frame) -> Result<()> {
        self.first = frame.step();
        self.start = Instant::now();
        Ok(())
    }

    fn observe(&mut self, frame: &Frame) -> Result<Flow> {
        let step = frame.step();
        if step == self.first {
            // The state the run starts from: a new run records it and checkpoints it; a
            // resumed one has done both already.
            if step == 0 && self.outputs.fresh {
                self.outputs.record(frame)?;
                if self.target > 0 {
                    self.outputs.checkpoint(frame)?;
                }
            }
            return Ok(Flow::Continue);
        }
        self.outputs.record(frame)?;
        if self.outputs.checkpoint_due(step) && step < self.target {
            self.outputs.checkpoint(frame)?;
        }
        let done = step - self.first;
        if let Some(reason) = stop_flag().requested().filter(|_| step < self.target) {
            (self.progress)(done - self.reported);
            self.reported = done;
            self.stopped = Some(reason);
            return Ok(Flow::Stop);
        }
        if done - self.reported >= 1000 || step == self.target {
            (self.progress)(done - self.reported);
            self.reported = done;
        }
        Ok(Flow::Continue)
    }

    fn finish(&mut self, frame: &Frame) -> Result<()> {
        if frame.step() < self.target {
            // Stopped on request (by this writer, or, in an ensemble, by another lane's):
            // the state of this step is saved, and the run resumes from it.
            self.outputs.checkpoint(frame)?;
            self.stopped = self.stopped.or(stop_flag().requested()).or(Some(1));
            return Ok(());
        }
        let wall = self.start.elapsed().as_secs_f64();
        let summary = summary_of(frame, self.outputs, self.first, wall);
        self.outputs.finish(frame, &summary)?;
        self.summary = Some(summary);
        Ok(())
    }
}

/// Runs one simulation to `dynamics.steps`, writing into `dir`: a new run from `sim` (at
/// step 0) when `outputs` was created, or a resumed one, through the core's observer hook
/// ([`Simulation::run_observed`]) with the run directory's writer. A new run writes its
/// first checkpoint at step 0, so that it can be resumed from its first moment. On a
/// blow-up the last good checkpoint stays and the error names the step; when the
/// process's [`stop_flag`] is set, the run checkpoints the step it reached and returns an
/// [`Interrupted`] error.
pub fn run_loop(
    sim: &mut Simulation,
    outputs: &mut Outputs,
    progress: Progress,
) -> Result<Summary> {
    let target = sim.dynamics().steps;
    let dir = format!("`{}`", outputs.dir.display());
    let mut writer = Writer::new(outputs, progress, target);
    let left = target.saturating_sub(sim.steps_done());
    sim.run_observed(left, &mut [&mut writer as &mut dyn Observer<anyhow::Error>])?;
    if let Some(reason) = writer.stopped {
        return Err(stopped(reason, sim.steps_done(), target, &dir));
    }
    writer
        .summary
        .ok_or_else(|| anyhow::anyhow!("the run in {dir} ended before step {target}"))
}

fn summary_of(sim: &Frame, outputs: &Outputs, first: u64, wall: f64) -> Summary {
    Summary {
        steps: sim.step(),
        time: sim.time(),
        wall_seconds: wall,
        steps_per_second: (sim.step() - first) as f64 / wall.max(1e-9),
        energy: sim.energy(),
        mean_kinetic_temperature: outputs.mean_tkin(),
        phi_change: outputs.phi_change(),
        rings: ring_counts(sim),
    }
}

/// Whether `replicas` in `precision` on one thread run faster as one ensemble than one by
/// one: a group of L lanes ([`lanes_for`](polytube_core::ensemble::lanes_for) the
/// precision) costs L·c single steps, with c the cost of a lane-step relative to a single
/// step. In double precision c was measured by `cargo run --release -p polytube-core
/// --example step_profile` (N = 20, zigzag and crossed alike): 0.47 on AVX-512, 0.57 on
/// AVX2, 0.71 on the baseline target. In mixed precision, by `polytube bench` (one
/// replica against 16 in lanes, N = 20; zigzag and crossed, averaged): 0.29 on AVX-512,
/// 0.32 on AVX2, 0.46 on the baseline.
pub fn lanes_pay_off(replicas: usize, precision: polytube_core::Precision) -> bool {
    use polytube_core::Precision;
    use polytube_core::Simd;
    let c = match (precision, Simd::detect()) {
        (Precision::F64, Simd::Avx512) => 0.47,
        (Precision::F64, Simd::Avx2) => 0.57,
        (Precision::F64, Simd::Baseline) => 0.71,
        (Precision::Mixed, Simd::Avx512) => 0.29,
        (Precision::Mixed, Simd::Avx2) => 0.32,
        (Precision::Mixed, Simd::Baseline) => 0.46,
    };
    replicas as f64 > polytube_core::ensemble::lanes_for(precision) as f64 * c
}

/// Whether runs of `a` and `b` can share an ensemble's lanes ([`run_ensemble`]): the same
/// model and number of steps, dynamics that differ at most in T and seed.
pub fn can_share_lanes(a: &RunConfig, b: &RunConfig) -> bool {
    a.model == b.model
        && a.dynamics.steps == b.dynamics.steps
        && polytube_core::ensemble::lane_compatible(&a.dynamics, &b.dynamics)
}

/// Runs replicas `(dir, replica, config)` together in SIMD lanes (one [`Ensemble`]), each
/// writing its own run directory: the same files, bit for bit, as running each replica
/// alone ([`run_replica`]). New replicas when `resume` is false; else each continues from
/// its directory's checkpoint, and all checkpoints must stand at the same step. Every
/// configuration must [`can_share_lanes`] with the first. `progress` gets replica-steps.
pub fn run_ensemble(
    jobs: &[(PathBuf, u64, &RunConfig)],
    resume: bool,
    progress: Progress,
) -> Result<Vec<Summary>> {
    let Some(&(_, _, config)) = jobs.first() else {
        return Ok(Vec::new());
    };
    let stop = stop_flag();
    if let Some((d, _, _)) = jobs.iter().find(|(_, _, c)| !can_share_lanes(config, c)) {
        return Err(InputError::new(format!(
            "`{}` cannot share SIMD lanes with `{}`: the model, the steps and the dynamics but \
             for T and seed must be the same",
            d.display(),
            jobs[0].0.display()
        ))
        .into());
    }
    let dirs = || {
        jobs.iter()
            .map(|j| format!("`{}`", j.0.display()))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if let Some(reason) = stop.requested() {
        return Err(not_started(reason, &dirs()));
    }
    let _locks = jobs
        .iter()
        .map(|j| polytube_io::fsio::DirLock::acquire(&j.0))
        .collect::<Result<Vec<_>>>()?;
    let (sims, mut outs): (Vec<Simulation>, Vec<Outputs>) = jobs
        .iter()
        .map(|(d, r, c)| start(c, d, *r, resume))
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .unzip();
    // The ensemble refuses replicas at different steps or of different models.
    let mut ens = Ensemble::from_simulations(&config.model, &sims)
        .map_err(|e| InputError::new(format!("{}: {e}", dirs())))?;
    drop(sims);
    let target = config.dynamics.steps;
    // One writer per lane, each seeing only its own replica's frames.
    let mut writers: Vec<OnReplica<Writer>> = outs
        .iter_mut()
        .enumerate()
        .map(|(r, o)| OnReplica::new(r, Writer::new(o, progress, target)))
        .collect();
    let mut observers: Vec<&mut dyn Observer<anyhow::Error>> = writers
        .iter_mut()
        .map(|w| w as &mut dyn Observer<anyhow::Error>)
        .collect();
    let left = target.saturating_sub(ens.steps_done());
    ens.run_observed(left, &mut observers).with_context(|| {
        format!(
            "runs in {} stopped; their last checkpoints are kept",
            dirs()
        )
    })?;
    drop(observers);
    if let Some(reason) = writers.iter().find_map(|w| w.inner.stopped) {
        return Err(stopped(reason, ens.steps_done(), target, &dirs()));
    }
    writers
        .into_iter()
        .map(|w| {
            w.inner
                .summary
                .ok_or_else(|| anyhow::anyhow!("the runs in {} ended early", dirs()))
        })
        .collect()
}

/// The simulation and the outputs of replica `replica` of `config` in `dir`: continued
/// from the directory's checkpoint when `resume` (which must belong to this model and
/// replica), else new (files created). The caller holds the directory's lock.
fn start(
    config: &RunConfig,
    dir: &Path,
    replica: u64,
    resume: bool,
) -> Result<(Simulation, Outputs)> {
    let bias = crate::umbrella::bias_of(config)?;
    if resume {
        let path = dir.join(names::CHECKPOINT);
        let st = RunState::read(&path).map_err(|e| InputError::new(format!("{e:#}")))?;
        check_checkpoint(config, &st, replica, &path)?;
        let mut cp = st.sim.clone();
        cp.dynamics.steps = config.dynamics.steps;
        let sim = Simulation::from_checkpoint(cp)
            .and_then(|s| s.with_bias(bias))
            .map_err(|e| InputError::new(format!("`{}`: {e}", path.display())))?;
        let outputs = Outputs::resume(dir, config, &st)?;
        Ok((sim, outputs))
    } else {
        // Planned as fresh (no checkpoint then), but another process may have run it since:
        // under the lock now, a checkpoint means its work, which is never overwritten.
        if dir.join(names::CHECKPOINT).exists() {
            return Err(InputError::new(format!(
                "`{}` was started by another process after this run was planned (it holds {}): \
                 nothing was overwritten; run the command again to resume or skip it",
                dir.display(),
                names::CHECKPOINT
            ))
            .into());
        }
        let sim = Simulation::new_biased(&config.model, &config.dynamics, replica, bias)
            .map_err(|e| InputError::new(e.to_string()))?;
        Ok((sim, Outputs::create(dir, config)?))
    }
}

/// The step at which the checkpoint in `dir` stands, if it can be read (a run that
/// [`run_ensemble`] could resume together with others at the same step).
pub fn checkpoint_step(dir: &Path) -> Option<u64> {
    RunState::read(&dir.join(names::CHECKPOINT))
        .ok()
        .map(|st| st.sim.step)
}

/// Runs replica `replica` of `config` in `dir` to `dynamics.steps`: from its checkpoint when
/// `resume`, else from the start. The checkpoint must belong to this model and replica.
pub fn run_replica(
    config: &RunConfig,
    dir: &Path,
    replica: u64,
    resume: bool,
    progress: Progress,
) -> Result<Summary> {
    if let Some(reason) = stop_flag().requested() {
        return Err(not_started(reason, &format!("`{}`", dir.display())));
    }
    let _lock = polytube_io::fsio::DirLock::acquire(dir)?;
    let (mut sim, mut outputs) = start(config, dir, replica, resume)?;
    run_loop(&mut sim, &mut outputs, progress).map_err(|e| {
        if polytube_io::error::interrupted(&e).is_some() {
            return e;
        }
        let what = if dir.join(names::CHECKPOINT).exists() {
            "its last checkpoint is kept"
        } else {
            "it stopped before its first checkpoint"
        };
        e.context(format!("run in `{}` stopped; {what}", dir.display()))
    })
}

/// The refusal of a change on `--resume`: which values may change.
const MAY_CHANGE: &str = "only dynamics.steps, output.checkpoint_every, output.checkpoint_seconds and output.progress may change on --resume";

/// Checks that the checkpoint at `path` belongs to `config` (every model and dynamics
/// value but `dynamics.steps`, which may grow but not fall below the steps done, and the
/// bias) and to replica `replica`; a difference is refused naming the key and both values.
pub fn check_checkpoint(
    config: &RunConfig,
    state: &RunState,
    replica: u64,
    path: &Path,
) -> Result<(), InputError> {
    let cp = &state.sim;
    let origin = path.with_file_name(names::CONFIG);
    if cp.replica != replica {
        return Err(InputError::new(format!(
            "`{}` is the checkpoint of replica {}, not of replica {replica}",
            path.display(),
            cp.replica
        )));
    }
    let table = |v: Result<toml::Value, toml::ser::Error>| {
        v.ok()
            .and_then(|v| v.as_table().cloned())
            .unwrap_or_default()
    };
    for (section, had, has) in [
        (
            "model",
            table(toml::Value::try_from(&cp.model)),
            table(toml::Value::try_from(&config.model)),
        ),
        (
            "dynamics",
            table(toml::Value::try_from(&cp.dynamics)),
            table(toml::Value::try_from(&config.dynamics)),
        ),
    ] {
        let keys: std::collections::BTreeSet<&String> = had.keys().chain(has.keys()).collect();
        for key in keys {
            if section == "dynamics" && key == "steps" {
                continue;
            }
            let (a, b) = (had.get(key.as_str()), has.get(key.as_str()));
            if a != b {
                let show = |v: Option<&toml::Value>| v.map_or("nothing".into(), |v| v.to_string());
                return Err(InputError::new(format!(
                    "`{}` gives {section}.{key} = {}, but the run was made with {} (its checkpoint `{}`): {MAY_CHANGE}",
                    origin.display(),
                    show(b),
                    show(a),
                    path.display()
                )));
            }
        }
    }
    check_bias(config, state, path)?;
    if cp.model != config.model {
        return Err(InputError::new(format!(
            "`{}` does not belong to the model of `{}`",
            path.display(),
            origin.display()
        )));
    }
    if config.dynamics.steps < cp.step {
        return Err(InputError::new(format!(
            "`{}` gives dynamics.steps = {}, but the run has done {} steps (its checkpoint `{}`): a run cannot be shortened",
            origin.display(),
            config.dynamics.steps,
            cp.step,
            path.display()
        )));
    }
    let mut full = cp.clone();
    full.dynamics.steps = config.dynamics.steps;
    full.validate()
        .map_err(|e| InputError::new(format!("`{}`: {e}", path.display())))
}

/// A bias as the refusals name it: `kind = "umbrella", k = 40, phi0 = 0.25`, or "no bias".
fn show_bias(b: Option<&BiasParams>) -> String {
    b.map_or("no bias".into(), |b| {
        format!(
            "kind = \"{}\", k = {:?}, phi0 = {:?}",
            b.kind.name(),
            b.k,
            b.phi0
        )
    })
}

/// Whether the time series of the run holds a `bias` column: its header, read within its
/// first 4 KiB.
fn has_bias_column(timeseries: &Path) -> bool {
    use std::io::Read;
    let mut head = Vec::new();
    let read = File::open(timeseries).and_then(|f| f.take(4096).read_to_end(&mut head));
    read.is_ok()
        && head
            .split(|&b| b == b'\n')
            .next()
            .is_some_and(|h| h.ends_with(b",bias"))
}

/// Checks that `config`'s `[bias]` is the one the run was made under, which the checkpoint
/// records. A checkpoint of a version that did not record it reads as "no bias"; if the
/// run's time series has a `bias` column all the same, the run was biased and the
/// configuration's bias is taken as the run's (it cannot be checked).
fn check_bias(config: &RunConfig, state: &RunState, path: &Path) -> Result<(), InputError> {
    let (had, has) = (state.bias.as_ref(), config.bias.as_ref());
    if had == has
        || (had.is_none()
            && has.is_some()
            && has_bias_column(&path.with_file_name(names::TIMESERIES)))
    {
        return Ok(());
    }
    let what = match (had, has) {
        (Some(a), Some(b)) => {
            let (a, b) = (toml::Value::try_from(a).ok(), toml::Value::try_from(b).ok());
            let key = ["kind", "k", "phi0"]
                .into_iter()
                .find(|k| a.as_ref().and_then(|t| t.get(k)) != b.as_ref().and_then(|t| t.get(k)))
                .unwrap_or("k");
            let show = |v: &Option<toml::Value>| {
                v.as_ref()
                    .and_then(|t| t.get(key))
                    .map_or("nothing".into(), |v| v.to_string())
            };
            format!(
                "gives bias.{key} = {}, but the run was made with {}",
                show(&b),
                show(&a)
            )
        }
        _ => format!(
            "gives {}, but the run was made with {}",
            show_bias(has),
            show_bias(had)
        ),
    };
    Err(InputError::new(format!(
        "`{}` {what} (its checkpoint `{}`): {MAY_CHANGE}",
        path.with_file_name(names::CONFIG).display(),
        path.display()
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small run of the straight cylinder at temperature `t` in a new directory.
    fn cylinder_run(dir: &Path, t: f64) -> Summary {
        std::fs::create_dir_all(dir).unwrap();
        let text = format!(
            "[model]\nN = 2\n[dynamics]\nT = {t:?}\nclamp_rings = 2\nsteps = 300\nseed = 3\n\
             initial = \"cylinder\"\n[output]\ntrajectory_every = 100\ntimeseries_every = 10\n\
             checkpoint_every = 0\nprogress = false\n"
        );
        let config = RunConfig::from_str(&text, "test.toml").unwrap();
        run_replica(&config, dir, 0, false, &|_| {}).unwrap()
    }

    /// The (φ, ρ) columns of a run's time series.
    fn phi_rho(dir: &Path) -> Vec<(f64, f64)> {
        let text = std::fs::read_to_string(dir.join(names::TIMESERIES)).unwrap();
        text.lines()
            .skip(1)
            .map(|l| {
                let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
                (f[f.len() - 2], f[f.len() - 1])
            })
            .collect()
    }

    #[test]
    fn phi_change_is_undefined_while_the_end_stays_on_the_axis() {
        let d = tempfile::tempdir().unwrap();
        let s = cylinder_run(d.path(), 0.0);
        let rows = phi_rho(d.path());
        // At T = 0 the end stays on the axis to rounding, and the φ column is the
        // unwrapped atan2 of that noise.
        assert!(rows.iter().all(|&(_, rho)| rho < PHI_MIN_RHO), "{rows:?}");
        assert_eq!(s.phi_change, None);
        let text = s.text(0, d.path(), false);
        assert!(
            text.contains("Δφ undefined: the end never left the axis (ρ < 1e-6 d)"),
            "{text}"
        );
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.path().join(names::SUMMARY)).unwrap())
                .unwrap();
        assert!(json["phi_change"].is_null(), "{json}");
    }

    #[test]
    fn a_checkpoint_with_the_old_first_phi_resumes_to_the_new_phi_change() {
        let d = tempfile::tempdir().unwrap();
        let whole = cylinder_run(&d.path().join("whole"), 3.0);
        let part = d.path().join("part");
        let text = |steps: u64| {
            format!(
                "[model]\nN = 2\n[dynamics]\nT = 3.0\nclamp_rings = 2\nsteps = {steps}\n\
                 seed = 3\ninitial = \"cylinder\"\n[output]\ntrajectory_every = 100\n\
                 timeseries_every = 10\ncheckpoint_every = 0\nprogress = false\n"
            )
        };
        let config = |steps| RunConfig::from_str(&text(steps), "test.toml").unwrap();
        std::fs::create_dir(&part).unwrap();
        run_replica(&config(150), &part, 0, false, &|_| {}).unwrap();
        // As written before the first defined φ was kept: the first row's φ, on the axis.
        let path = part.join(names::CHECKPOINT);
        let mut st = RunState::read(&path).unwrap();
        let step0 = phi_rho(&part)[0];
        assert!(step0.1 < PHI_MIN_RHO);
        assert_ne!(st.phi_first, Some(step0.0));
        st.phi_first = Some(step0.0);
        std::fs::write(&path, st.encode().unwrap()).unwrap();
        let resumed = run_replica(&config(300), &part, 0, true, &|_| {}).unwrap();
        assert_eq!(resumed.phi_change, whole.phi_change);
        assert!(whole.phi_change.is_some());
    }

    #[test]
    fn phi_change_starts_at_the_first_row_off_the_axis() {
        let d = tempfile::tempdir().unwrap();
        let s = cylinder_run(d.path(), 3.0);
        let rows = phi_rho(d.path());
        // Step 0 is the cylinder at rest: on the axis.
        assert!(rows[0].1 < PHI_MIN_RHO, "{rows:?}");
        let first = rows.iter().find(|r| r.1 >= PHI_MIN_RHO).unwrap();
        let last = rows.last().unwrap();
        assert_eq!(s.phi_change, Some(last.0 - first.0));
        assert!(s.text(0, d.path(), false).contains(" Δφ = "));
    }
}
