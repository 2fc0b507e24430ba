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
use polytube_core::dynamics::{Checkpoint, Simulation};
use polytube_core::energy::{EnergyTerms, ForceField};
use polytube_core::ensemble::Ensemble;
use polytube_core::vec3::V3;
use polytube_io::config::RunConfig;
use polytube_io::fsio::{open_truncated, write_atomic};
use polytube_io::run_files::{names, timeseries_header, RunState};
use polytube_io::xyz::{format_frame, FrameOut, Precision, Species};
use serde::Serialize;
use std::borrow::Cow;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The centerline: the ring means c_k, k = 0 … 2N (SPEC §7).
pub fn centerline(x: &[[f64; 3]], p: usize) -> Vec<[f64; 3]> {
    x.chunks(p)
        .map(|ring| {
            let mut c = [0.0; 3];
            for v in ring {
                for i in 0..3 {
                    c[i] += v[i];
                }
            }
            c.map(|s| s / ring.len() as f64)
        })
        .collect()
}

/// Unwraps an azimuth against the previous unwrapped value.
pub fn unwrap_next(prev: Option<f64>, raw: f64) -> f64 {
    match prev {
        None => raw,
        Some(p) => {
            let tau = std::f64::consts::TAU;
            raw + tau * ((p - raw) / tau).round()
        }
    }
}

/// What the outputs read of one replica: a [`Simulation`], or one lane of an
/// [`Ensemble`] ([`Lane`]).
pub trait ReplicaView {
    /// Steps taken.
    fn steps_done(&self) -> u64;
    /// Time elapsed, τ.
    fn time(&self) -> f64;
    /// Positions.
    fn positions(&self) -> Cow<'_, [V3]>;
    /// The force field.
    fn force_field(&self) -> &ForceField;
    /// Index of the first free vertex.
    fn free_start(&self) -> usize;
    /// One hinge sine per hinge `n·P + j`.
    fn hinge_sines(&self) -> Vec<f64>;
    /// The energy by term.
    fn energy(&self) -> EnergyTerms;
    /// Kinetic temperature of the free vertices.
    fn kinetic_temperature(&self) -> f64;
    /// The state as a checkpoint.
    fn checkpoint(&self) -> Checkpoint;
    /// The bias energy on φ (kB·T0), `None` without a bias.
    fn bias_energy(&self) -> Option<f64> {
        None
    }
}

impl ReplicaView for Simulation {
    fn steps_done(&self) -> u64 {
        Simulation::steps_done(self)
    }
    fn time(&self) -> f64 {
        Simulation::time(self)
    }
    fn positions(&self) -> Cow<'_, [V3]> {
        Cow::Borrowed(Simulation::positions(self))
    }
    fn force_field(&self) -> &ForceField {
        Simulation::force_field(self)
    }
    fn free_start(&self) -> usize {
        Simulation::free_start(self)
    }
    fn hinge_sines(&self) -> Vec<f64> {
        Simulation::hinge_sines(self)
    }
    fn energy(&self) -> EnergyTerms {
        *Simulation::energy(self)
    }
    fn kinetic_temperature(&self) -> f64 {
        Simulation::kinetic_temperature(self)
    }
    fn checkpoint(&self) -> Checkpoint {
        Simulation::checkpoint(self)
    }
    fn bias_energy(&self) -> Option<f64> {
        Simulation::bias_energy(self)
    }
}

/// Replica `r` of an ensemble.
pub struct Lane<'a> {
    /// The ensemble.
    pub ens: &'a Ensemble,
    /// The replica's index in it.
    pub r: usize,
}

impl ReplicaView for Lane<'_> {
    fn steps_done(&self) -> u64 {
        self.ens.steps_done()
    }
    fn time(&self) -> f64 {
        self.ens.time()
    }
    fn positions(&self) -> Cow<'_, [V3]> {
        Cow::Owned(self.ens.positions(self.r))
    }
    fn force_field(&self) -> &ForceField {
        self.ens.force_field()
    }
    fn free_start(&self) -> usize {
        self.ens.free_start()
    }
    fn hinge_sines(&self) -> Vec<f64> {
        self.ens.hinge_sines(self.r)
    }
    fn energy(&self) -> EnergyTerms {
        self.ens.energy(self.r)
    }
    fn kinetic_temperature(&self) -> f64 {
        self.ens.kinetic_temperature(self.r)
    }
    fn checkpoint(&self) -> Checkpoint {
        self.ens.checkpoint(self.r)
    }
    fn bias_energy(&self) -> Option<f64> {
        self.ens.bias_energy(self.r)
    }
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
    /// The first azimuth of the run.
    phi_first: Option<f64>,
}

impl Outputs {
    /// Starts the files of a new run in `dir` (which exists and is empty of run files).
    pub fn create(dir: &Path, config: &RunConfig) -> Result<Outputs> {
        let open = |name: &str| -> Result<BufWriter<File>> {
            let p = dir.join(name);
            let f = File::create(&p).with_context(|| format!("cannot create `{}`", p.display()))?;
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
        };
        let mut header = timeseries_header();
        if config.bias.is_some() {
            crate::umbrella::add_bias_column(&mut header);
        }
        out.timeseries.write_all(header.as_bytes())?;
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
            phi_first: state.phi_first,
        })
    }

    /// Writes what is due at the simulation's current step (step 0 included).
    pub fn record<V: ReplicaView>(&mut self, sim: &V) -> Result<()> {
        let step = sim.steps_done();
        let (ts_every, traj_every) = (
            self.config.output.timeseries_every,
            self.config.output.trajectory_every,
        );
        if ts_every > 0 && step.is_multiple_of(ts_every) {
            let row = self.timeseries_row(sim);
            self.timeseries.write_all(row.as_bytes())?;
            self.timeseries_len += row.len() as u64;
        }
        if traj_every > 0 && step.is_multiple_of(traj_every) {
            let text = frame_text(sim, Precision::Decimals(6))?;
            self.trajectory.write_all(text.as_bytes())?;
            self.trajectory_len += text.len() as u64;
        }
        Ok(())
    }

    fn timeseries_row<V: ReplicaView>(&mut self, sim: &V) -> String {
        use std::fmt::Write as _;
        let p = sim.force_field().lattice().p;
        let e = *centerline(&sim.positions(), p)
            .last()
            .expect("a tube has rings");
        let phi = unwrap_next(self.phi_last, e[1].atan2(e[0]));
        self.phi_last = Some(phi);
        if self.phi_first.is_none() {
            self.phi_first = Some(phi);
        }
        let tk = sim.kinetic_temperature();
        self.tkin.0 += tk;
        self.tkin.1 += 1;
        let mut row = format!("{},{:?}", sim.steps_done(), sim.time());
        for v in sim.energy().values() {
            let _ = write!(row, ",{v:?}");
        }
        let rho = (e[0] * e[0] + e[1] * e[1]).sqrt();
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

    /// Whether a checkpoint is due at this step (interval in steps, or wall time).
    pub fn checkpoint_due(&self, step: u64) -> bool {
        let o = &self.config.output;
        (o.checkpoint_every > 0 && step.is_multiple_of(o.checkpoint_every))
            || (o.checkpoint_seconds > 0
                && self.last_checkpoint.elapsed().as_secs() >= o.checkpoint_seconds)
    }

    /// Syncs the appended files and writes the checkpoint atomically.
    pub fn checkpoint<V: ReplicaView>(&mut self, sim: &V) -> Result<()> {
        self.trajectory.flush()?;
        self.timeseries.flush()?;
        self.trajectory.get_ref().sync_data()?;
        self.timeseries.get_ref().sync_data()?;
        let state = RunState {
            sim: sim.checkpoint(),
            trajectory_len: self.trajectory_len,
            timeseries_len: self.timeseries_len,
            phi_last: self.phi_last,
            phi_first: self.phi_first,
            tkin: self.tkin,
        };
        write_atomic(&self.dir.join(names::CHECKPOINT), &state.encode()?)?;
        self.last_checkpoint = Instant::now();
        Ok(())
    }

    /// The final checkpoint, `final.xyz` and `summary.json`.
    pub fn finish<V: ReplicaView>(&mut self, sim: &V, summary: &Summary) -> Result<()> {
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

    /// Net change of the unwrapped azimuth over the whole run.
    pub fn phi_change(&self) -> Option<f64> {
        Some(self.phi_last? - self.phi_first?)
    }
}

/// One extended XYZ frame of the simulation's positions, species `B` for the clamped
/// vertices and `C` for the free ones, with the hinge sine of each vertex.
pub fn frame_text<V: ReplicaView>(sim: &V, precision: Precision) -> Result<String> {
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
        step: sim.steps_done(),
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
    /// Net rotation of the end's azimuth over the whole run, rad.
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
pub fn ring_counts<V: ReplicaView>(sim: &V) -> RingCounts {
    use polytube_core::ground_state::{classify_rings, curved_minimum, RingState};
    let p = sim.force_field().params();
    let sc = curved_minimum(p.a, p.b, p.c);
    let mut c = RingCounts::default();
    for r in classify_rings(&sim.hinge_sines(), p.p, sc) {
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
            "{head}{} steps (t = {:.3} τ) in {:.2} s, {:.0} steps/s → {}\n{head}E = {:.4} (stretch {:.3}, bend {:.3}, hinge {:.3}, coop {:.3}); ⟨T_kin⟩ = {}; Δφ = {}; rings: {} cylinder, {} partial, {} full",
            self.steps,
            self.time,
            self.wall_seconds,
            self.steps_per_second,
            dir.display(),
            e.total,
            e.stretch_b1 + e.stretch_b2 + e.stretch_b3 + e.stretch_b4,
            e.bend_b1 + e.bend_b3 + e.bend_b4,
            e.hinge,
            e.coop,
            self.mean_kinetic_temperature
                .map(|t| format!("{t:.4}"))
                .unwrap_or_else(|| "–".into()),
            self.phi_change
                .map(|t| format!("{t:.4} rad"))
                .unwrap_or_else(|| "–".into()),
            self.rings.cylinder,
            self.rings.partial,
            self.rings.full
        )
    }
}

/// Reports progress: a callback with (steps done in this process, steps to do).
pub type Progress<'a> = &'a (dyn Fn(u64) + Sync);

/// Runs one simulation to `dynamics.steps`, writing into `dir`: a new run from `sim` (at
/// step 0) when `outputs` was created, or a resumed one. On a blow-up the last good
/// checkpoint stays and the error names the step.
pub fn run_loop(
    sim: &mut Simulation,
    outputs: &mut Outputs,
    progress: Progress,
) -> Result<Summary> {
    let target = sim.dynamics().steps;
    let start = Instant::now();
    let first = sim.steps_done();
    if first == 0 {
        outputs.record(sim)?;
    }
    let mut reported = 0u64;
    while sim.steps_done() < target {
        sim.step()?;
        outputs.record(sim)?;
        let step = sim.steps_done();
        if outputs.checkpoint_due(step) && step < target {
            outputs.checkpoint(sim)?;
        }
        let done = step - first;
        if done - reported >= 1000 || step == target {
            progress(done - reported);
            reported = done;
        }
    }
    let summary = summary_of(sim, outputs, first, start.elapsed().as_secs_f64());
    outputs.finish(sim, &summary)?;
    Ok(summary)
}

fn summary_of<V: ReplicaView>(sim: &V, outputs: &Outputs, first: u64, wall: f64) -> Summary {
    Summary {
        steps: sim.steps_done(),
        time: sim.time(),
        wall_seconds: wall,
        steps_per_second: (sim.steps_done() - first) as f64 / wall.max(1e-9),
        energy: sim.energy(),
        mean_kinetic_temperature: outputs.mean_tkin(),
        phi_change: outputs.phi_change(),
        rings: ring_counts(sim),
    }
}

/// Whether `replicas` on one thread run faster as one ensemble than one by one: a group
/// of `LANES` lanes costs `LANES`·c single steps, with c the cost of a lane-step relative
/// to a single step measured by `cargo run --release -p polytube-core --example
/// step_profile` (N = 20, zigzag and crossed alike): 0.47 on AVX-512, 0.57 on AVX2, 0.71
/// on the baseline target.
pub fn lanes_pay_off(replicas: usize) -> bool {
    use polytube_core::Simd;
    let c = match Simd::detect() {
        Simd::Avx512 => 0.47,
        Simd::Avx2 => 0.57,
        Simd::Baseline => 0.71,
    };
    replicas as f64 > polytube_core::ensemble::LANES as f64 * c
}

/// Whether runs of `a` and `b` can share an ensemble's lanes ([`run_ensemble`]): the same
/// model and number of steps, dynamics that differ at most in T and seed.
pub fn can_share_lanes(a: &RunConfig, b: &RunConfig) -> bool {
    a.model == b.model
        && a.dynamics.steps == b.dynamics.steps
        && polytube_core::ensemble::lane_compatible(&a.dynamics, &b.dynamics)
}

/// Runs new replicas `(dir, replica, config)` together in SIMD lanes (one
/// [`Ensemble`]), each writing its own run directory: the same files, bit for bit, as
/// running each replica alone. Every configuration must [`can_share_lanes`] with the
/// first. `progress` gets replica-steps.
pub fn run_ensemble(
    jobs: &[(PathBuf, u64, &RunConfig)],
    progress: Progress,
) -> Result<Vec<Summary>> {
    use polytube_io::error::InputError;
    let Some(&(_, _, config)) = jobs.first() else {
        return Ok(Vec::new());
    };
    if let Some((d, _, _)) = jobs.iter().find(|(_, _, c)| !can_share_lanes(config, c)) {
        return Err(InputError::new(format!(
            "`{}` cannot share SIMD lanes with `{}`: the model, the steps and the dynamics but \
             for T and seed must be the same",
            d.display(),
            jobs[0].0.display()
        ))
        .into());
    }
    let runs = jobs
        .iter()
        .map(|(_, r, c)| Ok((c.dynamics.clone(), *r, crate::umbrella::bias_of(c)?)))
        .collect::<Result<Vec<_>>>()?;
    let mut ens = Ensemble::from_biased_runs(&config.model, &runs)
        .map_err(|e| InputError::new(e.to_string()))?;
    let mut outs = jobs
        .iter()
        .map(|(d, _, c)| Outputs::create(d, c))
        .collect::<Result<Vec<Outputs>>>()?;
    let target = config.dynamics.steps;
    let start = Instant::now();
    for (r, o) in outs.iter_mut().enumerate() {
        o.record(&Lane { ens: &ens, r })?;
    }
    let mut reported = 0u64;
    let dirs = || {
        jobs.iter()
            .map(|j| format!("`{}`", j.0.display()))
            .collect::<Vec<_>>()
            .join(", ")
    };
    while ens.steps_done() < target {
        ens.step().with_context(|| {
            format!(
                "runs in {} stopped; their last checkpoints are kept",
                dirs()
            )
        })?;
        let step = ens.steps_done();
        for (r, o) in outs.iter_mut().enumerate() {
            let lane = Lane { ens: &ens, r };
            o.record(&lane)?;
            if o.checkpoint_due(step) && step < target {
                o.checkpoint(&lane)?;
            }
        }
        if step - reported >= 1000 || step == target {
            progress((step - reported) * jobs.len() as u64);
            reported = step;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let mut summaries = Vec::new();
    for (r, o) in outs.iter_mut().enumerate() {
        let lane = Lane { ens: &ens, r };
        let s = summary_of(&lane, o, 0, wall);
        o.finish(&lane, &s)?;
        summaries.push(s);
    }
    Ok(summaries)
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
    use polytube_io::error::InputError;
    let (mut sim, mut outputs) = if resume {
        let path = dir.join(names::CHECKPOINT);
        let st = RunState::read(&path).map_err(|e| InputError::new(format!("{e:#}")))?;
        let mut cp = st.sim.clone();
        if cp.model != config.model || cp.replica != replica {
            return Err(InputError::new(format!(
                "`{}` does not belong to the model and replica of {}",
                path.display(),
                names::CONFIG
            ))
            .into());
        }
        cp.dynamics.steps = config.dynamics.steps;
        let bias = crate::umbrella::bias_of(config)?;
        let sim = Simulation::from_checkpoint(cp)
            .and_then(|s| s.with_bias(bias))
            .map_err(|e| InputError::new(format!("`{}`: {e}", path.display())))?;
        let outputs = Outputs::resume(dir, config, &st)?;
        (sim, outputs)
    } else {
        let bias = crate::umbrella::bias_of(config)?;
        let sim = Simulation::new_biased(&config.model, &config.dynamics, replica, bias)
            .map_err(|e| InputError::new(e.to_string()))?;
        (sim, Outputs::create(dir, config)?)
    };
    run_loop(&mut sim, &mut outputs, progress).with_context(|| {
        format!(
            "run in `{}` stopped; its last checkpoint is kept",
            dir.display()
        )
    })
}
