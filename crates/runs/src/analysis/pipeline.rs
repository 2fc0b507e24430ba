//! [`analyze`], cut into its steps: the setup, the time series, D_φ, V(φ), the frame pass,
//! the transition states, κ, the deflection, then the sub-reports and the checks
//! (`checks`: warnings about numbers the data cannot support).

use super::checks;
use super::discover::RunSet;
use super::frames::{FramePass, KymoAcc};
use super::report::*;
use super::subreports::{
    conformation_report, counted_kinks_report, kink_density_report, rotor_report, scaled_report,
};
use super::timeseries::{last_recorded_step, read_timeseries, Timeseries};
use super::{
    input_err, thin_vec, AnalysisOptions, BLOCKS_PER_REPLICA, DEFAULT_SKIP_FRACTION, FORMAT,
    KINK_TRACK_FRAMES, PLOT_CIRCLES,
};
use anyhow::Result;
use polytube_analysis::observables::stats::BlockedStats;
use polytube_analysis::observables::{
    angular_diffusion, barrier_from_series, log_lag_grid, msd_at_lags, BarrierEstimate,
    BarrierOptions, ConfostackAccumulator, CurvatureAccumulator, DeflectionAccumulator,
    DeflectionProfile, DiffusionEstimate, DiffusionOptions, KinkAccumulator, TRANSITION_HALF_WIDTH,
};
use polytube_analysis::theory::kink_deflection;
use polytube_core::ForceField;
use polytube_io::error::InputError;
use polytube_io::run_files::{names, PHI_MIN_RHO};
use polytube_io::xyz::{is_cut_tail, ExpectedCount, FrameReader};

const DIFFUSION_SE: &str = "blocks: every replica cut into 10 consecutive blocks, D fitted \
                            in each on the same lags, SE = sd/sqrt(blocks)";
const BARRIER_SE: &str = "block bootstrap of per-block histograms (blocks never span two \
                          replicas), SE = sd of the replicates";
const FRAME_SE: &str = "batch means over blocks of consecutive frames (about 10 blocks per \
                        replica)";
const DEFLECTION_SE: &str = "SE(<y^2>)/(2 sqrt<y^2>), SE(<y^2>) from batch means over blocks \
                             of consecutive frames (all frames) and of consecutive transition \
                             frames (transition states), about 10 blocks per replica each";

/// The period 2π/P of the lattice in the azimuth.
fn period(p: usize) -> f64 {
    std::f64::consts::TAU / p as f64
}

/// What every step needs from the configuration.
struct Setup<'a> {
    model: &'a polytube_core::ModelParams,
    dynamics: &'a polytube_core::DynamicsParams,
    ts_every: u64,
    traj_every: u64,
    sample_dt: f64,
    frame_dt: Option<f64>,
    kt: f64,
    /// The model's force field, and with it its lattice.
    ff: ForceField,
    s_curved: Option<f64>,
}

/// Every replica's time series, read once.
pub(super) struct Rows {
    /// Per replica, in the order of [`RunSet::runs`].
    pub(super) replicas: Vec<ReplicaReport>,
    pub(super) series: Vec<Timeseries>,
    row_block: usize,
    /// Rows used, all replicas.
    pub(super) rows_total: usize,
    /// Rows of the shortest replica that has any.
    rows_min: usize,
    end_point: Option<EndPointReport>,
}

impl Rows {
    /// The φ series of the replicas that have rows (replicas left without rows add
    /// nothing, and must not shorten the MSD's blocks).
    pub(super) fn phis(&self) -> Vec<&[f64]> {
        self.series
            .iter()
            .map(|s| s.phi.as_slice())
            .filter(|p| !p.is_empty())
            .collect()
    }
}

/// Reads the run directories of `set` and computes every observable (module doc).
///
/// Bad input (a malformed time series or trajectory) is an [`InputError`]; an estimate
/// the data do not support is `null` in the report with its reason.
pub fn analyze(set: &RunSet, opts: &AnalysisOptions) -> Result<Analysis> {
    opts.validate()?;
    let mut notes = Notes::default();
    let setup = setup(set, opts, &mut notes)?;
    let mut rows = read_rows(set, opts, &setup, &mut notes)?;
    let phis = rows.phis();
    let mut plots = PlotData {
        phi_t: rows
            .series
            .iter()
            .map(|s| s.plot_phi.points.clone())
            .collect(),
        endpoint: rows
            .series
            .iter()
            .map(|s| s.plot_xy.points.clone())
            .collect(),
        ..PlotData::default()
    };
    let diffusion_report = diffusion(&phis, rows.rows_min, &setup, opts, &mut plots, &mut notes);
    let (barrier, barrier_report) =
        barrier(&phis, rows.rows_min, &setup, opts, &mut plots, &mut notes);
    let barrier_turn = barrier_turn(&phis, rows.rows_min, &setup, opts, &mut notes);
    let ts_transition_rows: usize = barrier
        .as_ref()
        .map(|b| {
            phis.iter()
                .map(|s| b.transition_indices(s, TRANSITION_HALF_WIDTH).len())
                .sum()
        })
        .unwrap_or(0);
    drop(phis);
    let (mut pass, blocks) = frame_pass(
        set,
        opts,
        &setup,
        &mut rows,
        barrier.as_ref(),
        ts_transition_rows,
        &mut plots,
        &mut notes,
    )?;
    let frames = pass.frames;
    let transitions_report = transitions(
        barrier.as_ref(),
        &pass,
        ts_transition_rows,
        rows.rows_total,
        &mut notes,
    );
    let curvature_report = curvature(&pass, &mut notes);
    let kappa = curvature_report.as_ref().and_then(|c| c.kappa);
    let deflection_report = deflection(&pass, barrier.is_some(), kappa, &setup, &mut notes);
    let model = setup.model;
    let kt = setup.kt;
    let kink_report = kink_density_report(&deflection_report, model.n, kt, &mut notes);
    let counted_kinks = counted_kinks_report(&pass, kt, opts, &mut notes);
    let conformation_report = conformation(setup.s_curved, &pass, &mut notes);
    let barrier_de = barrier_report.as_ref().and_then(|b| b.delta_e);
    let rotor_report = rotor_report(model, setup.dynamics, kappa, barrier_de, &mut notes);
    let scaled = scaled_report(
        diffusion_report.as_ref().and_then(|d| d.d_phi),
        barrier_de,
        kt,
        rotor_report.as_ref().and_then(|r| r.d_tilde0),
        &mut notes,
    );

    notes.warnings.extend(checks::warnings(&checks::Evidence {
        bias: set.config.bias.as_ref(),
        replicas: &rows.replicas,
        series: rows
            .series
            .iter()
            .map(|s| (s.phi.as_slice(), s.energy.as_slice()))
            .collect(),
        p: model.p,
        period: period(model.p),
        sample_dt: setup.sample_dt,
        phase_min: barrier.as_ref().map(|b| b.phase_min.value),
        diffusion: diffusion_report.as_ref(),
        conformation: conformation_report.as_ref(),
        replica_kinds: &pass.replica_kinds,
    }));

    plots.transitions = thin_vec(&pass.transitions, PLOT_CIRCLES);
    plots.kink_marks = std::mem::take(&mut pass.kink_marks);
    plots.kink_track_frames = pass.first_replica_frames.min(KINK_TRACK_FRAMES);

    let report = Report {
        format: FORMAT,
        inputs: Inputs {
            given: set.given.iter().map(|p| p.display().to_string()).collect(),
            replicas: rows.replicas,
            model: model.clone(),
            dynamics: setup.dynamics.clone(),
            timeseries_every: setup.ts_every,
            trajectory_every: setup.traj_every,
            sample_dt: setup.sample_dt,
            frame_dt: setup.frame_dt,
            options: opts.clone(),
            s_curved: setup.s_curved,
        },
        samples: Samples {
            timeseries: rows.rows_total,
            frames,
            row_block_len: rows.row_block,
            frame_block_len: blocks.frame,
            transition_block_len: blocks.transition,
        },
        end_point: rows.end_point,
        diffusion: diffusion_report,
        barrier: barrier_report,
        barrier_turn,
        transitions: transitions_report,
        curvature: curvature_report,
        deflection: deflection_report,
        kink_density: kink_report,
        kinks: counted_kinks,
        conformation: conformation_report,
        rotor: rotor_report,
        scaled_mobility: scaled,
        plots: Vec::new(),
        unavailable: notes.unavailable,
        warnings: notes.warnings,
    };
    Ok(Analysis { report, plots })
}

/// Step 1: the configuration's numbers, and the notes about options left at their
/// defaults and about an unclamped tube.
fn setup<'a>(set: &'a RunSet, opts: &AnalysisOptions, notes: &mut Notes) -> Result<Setup<'a>> {
    let cfg = &set.config;
    let model = &cfg.model;
    let dynamics = &cfg.dynamics;
    let ts_every = cfg.output.timeseries_every;
    let traj_every = cfg.output.trajectory_every;
    if ts_every == 0 {
        return Err(input_err(format!(
            "`{}`: output.timeseries_every = 0, so the run has no time series to analyse",
            set.runs[0].config_path.display()
        )));
    }
    let sample_dt = ts_every as f64 * dynamics.dt;
    let frame_dt = (traj_every > 0).then_some(traj_every as f64 * dynamics.dt);
    if frame_dt.is_none() {
        notes.miss(
            "inputs.frame_dt",
            "output.trajectory_every = 0: no trajectory",
        );
    }
    let kt = dynamics.t;
    let ff = ForceField::new(model).map_err(|e| input_err(e.to_string()))?;
    let s_curved = polytube_core::ground_state::curved_minimum(model.a, model.b, model.c);
    if opts.skip.is_none() {
        notes.miss(
            "inputs.options.skip",
            "not given: 10 % of the last step each time series records (see inputs.replicas)",
        );
    }
    if opts.fit_range.is_none() {
        notes.miss(
            "inputs.options.fit_range",
            "not given: the library's default (see diffusion.fit_t_min, fit_t_max)",
        );
    }
    if s_curved.is_none() {
        notes.miss(
            "inputs.s_curved",
            "the hinge potential has no curved minimum",
        );
    }
    if dynamics.clamp_rings == 0 {
        notes.warnings.push(
            "the tube is not clamped (dynamics.clamp_rings = 0): the arc fit and the co-moving \
             frame assume a tube clamped along Z at s = 0"
                .into(),
        );
    }
    Ok(Setup {
        model,
        dynamics,
        ts_every,
        traj_every,
        sample_dt,
        frame_dt,
        kt,
        ff,
        s_curved,
    })
}

/// The rows where φ is undefined (ρ < [`PHI_MIN_RHO`]): each replica's `phi_change` is
/// missing when it has no other, and a replica with some is warned about (unless the
/// whole pool stays on the axis, `pooled_on_axis`, which has its own warning). They stay
/// in D_φ and V(φ), which need evenly spaced rows.
fn on_axis_rows(
    replicas: &[ReplicaReport],
    series: &[Timeseries],
    pooled_on_axis: bool,
    notes: &mut Notes,
) {
    for (r, ts) in replicas.iter().zip(series) {
        let (count, last) = ts.on_axis;
        if ts.first_defined.is_none() && !ts.phi.is_empty() {
            notes.miss(
                "inputs.replicas.phi_change",
                format!(
                    "`{}`: the end never left the axis (rho < {PHI_MIN_RHO:e} d) in the rows \
                     used, so phi is undefined",
                    r.dir
                ),
            );
        }
        if count == 0 || pooled_on_axis {
            continue;
        }
        let remedy = match (ts.first_defined, last) {
            (Some((_, first)), Some(last)) if last < first => {
                format!("; --skip {first} leaves them out")
            }
            _ => String::new(),
        };
        notes.warnings.push(format!(
            "`{}`: {count} of {} rows used have the end on the axis (rho < {PHI_MIN_RHO:e} d), \
             where phi is rounding noise; D_phi and V(phi) include them{remedy}",
            r.dir,
            ts.phi.len()
        ));
    }
}

/// Step 2: the time series. The last steps first (from the files' tails), for the default
/// skip and the block length of the row averages, then one pass over each file; the end
/// point's report.
fn read_rows(
    set: &RunSet,
    opts: &AnalysisOptions,
    setup: &Setup,
    notes: &mut Notes,
) -> Result<Rows> {
    let ts_every = setup.ts_every;
    let mut skips = Vec::new();
    let mut rows_est = usize::MAX;
    for r in &set.runs {
        let last = last_recorded_step(&r.dir.join(names::TIMESERIES))?.unwrap_or(0);
        let skip = opts
            .skip
            .unwrap_or_else(|| (DEFAULT_SKIP_FRACTION * last as f64).round() as u64);
        if last >= skip {
            rows_est = rows_est.min(((last - skip) / ts_every).saturating_add(1) as usize);
        }
        skips.push(skip);
    }
    let row_block = (rows_est / BLOCKS_PER_REPLICA).max(1);
    let mut rho = BlockedStats::new(row_block).map_err(|e| input_err(e.to_string()))?;
    let mut z = BlockedStats::new(row_block).map_err(|e| input_err(e.to_string()))?;
    let mut series = Vec::new();
    let mut replicas = Vec::new();
    for (r, &skip) in set.runs.iter().zip(&skips) {
        let path = r.dir.join(names::TIMESERIES);
        let ts = read_timeseries(
            &path,
            ts_every,
            setup.dynamics.dt,
            skip,
            &mut rho,
            &mut z,
            notes,
        )?;
        replicas.push(ReplicaReport {
            dir: r.dir.display().to_string(),
            skip_steps: skip,
            rows_total: ts.rows_total,
            rows_used: ts.phi.len(),
            first_step: ts.first_step,
            last_step: ts.last_step,
            frames_used: 0,
            phi_change: ts.phi_change(),
        });
        series.push(ts);
    }
    let rows_total: usize = series.iter().map(|s| s.phi.len()).sum();
    if rows_total == 0 {
        return Err(input_err(format!(
            "no time-series rows left after skipping the equilibration ({} steps in `{}`): \
             pass a smaller --skip",
            replicas[0].skip_steps, replicas[0].dir
        )));
    }
    for r in replicas.iter().filter(|r| r.rows_used == 0) {
        let why = format!(
            "`{}` has no row after its {} skipped steps: it adds nothing",
            r.dir, r.skip_steps
        );
        for k in ["first_step", "last_step", "phi_change"] {
            notes.miss(&format!("inputs.replicas.{k}"), &why);
        }
        notes.warnings.push(why);
    }
    let rows_min = series
        .iter()
        .map(|s| s.phi.len())
        .filter(|&n| n > 0)
        .min()
        .unwrap_or(0);
    let row_se = "fewer than two complete blocks of rows";
    let on_axis = rho.plain_mean() < PHI_MIN_RHO;
    if on_axis {
        notes.warnings.push(format!(
            "the end point stays on the axis (<rho> = {:.3e} d): its azimuth phi is rounding \
             noise, and so are D_phi and V(phi)",
            rho.plain_mean()
        ));
    }
    on_axis_rows(&replicas, &series, on_axis, notes);
    let end_point = Some(EndPointReport {
        rho: notes.checked("end_point.rho", rho.measured(), row_se),
        z: notes.checked("end_point.z", z.measured(), row_se),
        samples: rows_total,
    });
    Ok(Rows {
        replicas,
        series,
        row_block,
        rows_total,
        rows_min,
        end_point,
    })
}

/// Step 3: D_φ from the MSD of the pooled φ series (and the bare MSD curve for the figure
/// when no D can be fitted).
fn diffusion(
    phis: &[&[f64]],
    rows_min: usize,
    setup: &Setup,
    opts: &AnalysisOptions,
    plots: &mut PlotData,
    notes: &mut Notes,
) -> Option<DiffusionReport> {
    let sample_dt = setup.sample_dt;
    let kt = setup.kt;
    let diffusion_opts = DiffusionOptions {
        dt: sample_dt,
        fit_range: opts.fit_range,
        ..DiffusionOptions::default()
    };
    let d: DiffusionEstimate = match angular_diffusion(phis, &diffusion_opts) {
        Ok(d) => d,
        Err(e) => {
            notes.miss("diffusion", e);
            let max_lag = (rows_min / 3).max(1);
            let grid = log_lag_grid(max_lag, 10);
            plots.msd_without_fit = msd_at_lags(phis, &grid, sample_dt)
                .into_iter()
                .filter(|p| p.msd.is_finite())
                .map(|p| MsdRow {
                    t: p.t,
                    msd: p.msd,
                    pairs: p.pairs,
                })
                .collect();
            return None;
        }
    };
    let d_phi = notes.checked("diffusion.d_phi", d.d, "fewer than two blocks");
    let mobility = if kt > 0.0 {
        notes.checked("diffusion.mobility", d.d.over(kt), "fewer than two blocks")
    } else {
        notes.miss("diffusion.mobility", "T = 0: D_phi/kT is undefined");
        None
    };
    Some(DiffusionReport {
        d_phi,
        mobility,
        intercept: d.intercept,
        fit_t_min: d.fit_t_min,
        fit_t_max: d.fit_t_max,
        fit_range_source: if opts.fit_range.is_some() {
            "given (--t-min, --t-max)"
        } else {
            "default: 1 % to 10 % of the block length"
        },
        fit_lags: d.fit_lags.len(),
        blocks: d.block_d.len(),
        se_method: DIFFUSION_SE,
        curve: d
            .curve
            .iter()
            .filter(|p| p.msd.is_finite())
            .map(|p| MsdRow {
                t: p.t,
                msd: p.msd,
                pairs: p.pairs,
            })
            .collect(),
    })
}

/// Step 4: V(φ) and ΔE from the histogram of φ mod 2π/P (the histogram goes to the
/// figure even without an estimate).
fn barrier(
    phis: &[&[f64]],
    rows_min: usize,
    setup: &Setup,
    opts: &AnalysisOptions,
    plots: &mut PlotData,
    notes: &mut Notes,
) -> (Option<BarrierEstimate>, Option<BarrierReport>) {
    let kt = setup.kt;
    let period = period(setup.model.p);
    plots.histogram = vec![0; opts.bins];
    for s in phis {
        for &p in s.iter() {
            let u = p.rem_euclid(period);
            let b = ((u / period * opts.bins as f64) as usize).min(opts.bins - 1);
            plots.histogram[b] += 1;
        }
    }
    let barrier_block = (rows_min / BLOCKS_PER_REPLICA).clamp(1, 1000);
    let barrier: Option<BarrierEstimate> = if kt > 0.0 {
        let bopts = BarrierOptions {
            bins: opts.bins,
            block_len: barrier_block,
            ..BarrierOptions::new(setup.model.p, kt)
        };
        match barrier_from_series(phis, bopts) {
            Ok(b) => Some(b),
            Err(e) => {
                notes.miss("barrier", e);
                None
            }
        }
    } else {
        notes.miss(
            "barrier",
            "T = 0: the run is deterministic, V(phi)/kT is undefined",
        );
        None
    };
    let report = barrier.as_ref().map(|b| {
        let se = "fewer than two bootstrap replicates";
        BarrierReport {
            delta_e_kt: notes.checked("barrier.delta_e_kt", b.delta_e_kt, se),
            delta_e: notes.checked("barrier.delta_e", b.delta_e, se),
            phase_min: notes.checked("barrier.phase_min", b.phase_min, se),
            phase_max: notes.checked("barrier.phase_max", b.phase_max, se),
            phase_min_periods: notes.checked(
                "barrier.phase_min_periods",
                b.phase_min.over(b.period),
                se,
            ),
            phase_max_periods: notes.checked(
                "barrier.phase_max_periods",
                b.phase_max.over(b.period),
                se,
            ),
            period: b.period,
            bins: opts.bins,
            block_len: barrier_block,
            blocks: b.blocks,
            bootstrap_used: b.bootstrap_used,
            samples: b.samples,
            se_method: BARRIER_SE,
            bin_centres: b.bin_centres.clone(),
            v_kt: b.v_kt.clone(),
            counts: b.counts.clone(),
        }
    });
    (barrier, report)
}

/// Step 4b, S-start lattices only (`model.start` > 0): V(φ) over the whole turn, whose P
/// wells the seam makes unequal, from the histogram of φ mod 2π (P·`bins` bins, the same
/// blocks as step 4).
fn barrier_turn(
    phis: &[&[f64]],
    rows_min: usize,
    setup: &Setup,
    opts: &AnalysisOptions,
    notes: &mut Notes,
) -> Option<TurnBarrierReport> {
    if setup.model.start == 0 || setup.kt <= 0.0 {
        return None;
    }
    let block_len = (rows_min / BLOCKS_PER_REPLICA).clamp(1, 1000);
    let bopts = BarrierOptions {
        bins: opts.bins,
        block_len,
        turn: true,
        ..BarrierOptions::new(setup.model.p, setup.kt)
    };
    let b = match barrier_from_series(phis, bopts) {
        Ok(b) => b,
        Err(e) => {
            notes.miss("barrier_turn", e);
            return None;
        }
    };
    let se = "fewer than two bootstrap replicates";
    Some(TurnBarrierReport {
        delta_e_kt: notes.checked("barrier_turn.delta_e_kt", b.delta_e_kt, se),
        delta_e: notes.checked("barrier_turn.delta_e", b.delta_e, se),
        wells: b.wells,
        saddles: b.saddles,
        bins: opts.bins,
        block_len,
        bootstrap_used: b.bootstrap_used,
        samples: b.samples,
        se_method: BARRIER_SE,
        bin_centres: b.bin_centres,
        v_kt: b.v_kt,
        counts: b.counts,
    })
}

/// Block lengths of the frame averages.
struct FrameBlocks {
    frame: usize,
    transition: usize,
}

/// Step 5: every trajectory frame after the skip through the [`FramePass`]; the
/// kymograph of the first replica into `plots`.
fn frame_pass(
    set: &RunSet,
    opts: &AnalysisOptions,
    setup: &Setup,
    rows: &mut Rows,
    barrier: Option<&BarrierEstimate>,
    ts_transition_rows: usize,
    plots: &mut PlotData,
    notes: &mut Notes,
) -> Result<(FramePass, FrameBlocks)> {
    let (model, s_curved) = (setup.model, setup.s_curved);
    let lattice = setup.ff.lattice();
    let (ts_every, traj_every) = (setup.ts_every, setup.traj_every);
    let frames_est = rows
        .series
        .iter()
        .zip(&rows.replicas)
        .map(|(s, r)| match (s.last_step, traj_every) {
            (Some(last), e) if e > 0 => {
                (last.saturating_sub(r.skip_steps) / e).saturating_add(1) as usize
            }
            _ => 0,
        })
        .min()
        .unwrap_or(0);
    let frame_block = (frames_est / BLOCKS_PER_REPLICA).max(1);
    // Transition frames come in bursts (one crossing spans several frames): batch them
    // too, about 10 blocks per replica, the expected count following the rows' fraction.
    let ts_fraction = ts_transition_rows as f64 / rows.rows_total as f64;
    let transition_block =
        ((frames_est as f64 * ts_fraction / BLOCKS_PER_REPLICA as f64).round() as usize).max(1);
    let block_err = |e: polytube_analysis::observables::ObservablesError| input_err(e.to_string());
    let mut pass = FramePass {
        ff: setup.ff.clone(),
        curvature: CurvatureAccumulator::new(lattice, frame_block).map_err(block_err)?,
        deflection_all: DeflectionAccumulator::new(lattice, frame_block).map_err(block_err)?,
        deflection_ts: DeflectionAccumulator::new(lattice, transition_block).map_err(block_err)?,
        stack: match s_curved {
            Some(_) => Some(ConfostackAccumulator::new(lattice, frame_block).map_err(block_err)?),
            None => None,
        },
        kinks_all: match s_curved {
            Some(_) => Some(
                KinkAccumulator::new(lattice, opts.kink_threshold, frame_block)
                    .map_err(block_err)?,
            ),
            None => None,
        },
        kinks_ts: match s_curved {
            Some(_) => Some(
                KinkAccumulator::new(lattice, opts.kink_threshold, transition_block)
                    .map_err(block_err)?,
            ),
            None => None,
        },
        kink_orientation: opts.kink_orientation,
        s_curved,
        kink_marks: Vec::new(),
        first_replica_frames: 0,
        kinds: std::array::from_fn(|_| BlockedStats::new(frame_block).expect("block ≥ 1")),
        curved_per_ring: BlockedStats::new(frame_block).map_err(block_err)?,
        handedness: [0; 3],
        frames: 0,
        transitions: Vec::new(),
        kymo: None,
        replica_kinds: Vec::new(),
    };
    let expected = ExpectedCount::for_model(model);
    for (i, (r, ts)) in set.runs.iter().zip(&rows.series).enumerate() {
        let path = r.dir.join(names::TRAJECTORY);
        if traj_every == 0 {
            break;
        }
        if !path.is_file() {
            notes.warnings.push(format!(
                "`{}` is missing: this replica adds no frames",
                path.display()
            ));
            continue;
        }
        if i == 0 {
            pass.kymo = Some(KymoAcc::new(lattice.hinge_count()));
        } else if let Some(k) = pass.kymo.take() {
            // The kymograph shows the first replica only.
            plots.kymograph = k.finish(setup.frame_dt.unwrap_or(1.0));
        }
        let reader = FrameReader::open(&path, Some(expected.clone())).map_err(InputError::from)?;
        let before = pass.frames;
        let skip = rows.replicas[i].skip_steps;
        for (k, frame) in reader.enumerate() {
            let frame = match frame {
                Ok(f) => f,
                Err(e) if k > 0 && is_cut_tail(&e, &path, expected.vertices) => {
                    notes.warnings.push(format!(
                        "{e}: the last frame is incomplete (a run stopped while writing it); ignored"
                    ));
                    break;
                }
                Err(e) => return Err(InputError::from(e).into()),
            };
            let step = frame.step.unwrap_or((k as u64).saturating_mul(traj_every));
            if step < skip {
                continue;
            }
            if frame.positions.iter().flatten().any(|v| !v.is_finite()) {
                return Err(input_err(format!(
                    "`{}`: frame {k} (step {step}) has a non-finite position",
                    path.display()
                )));
            }
            let t = frame.time.unwrap_or(step as f64 * setup.dynamics.dt);
            let phi_ref = ts.first_step.and_then(|first| {
                let idx = (step.saturating_sub(first) / ts_every) as usize;
                ts.phi.get(idx.min(ts.phi.len().saturating_sub(1))).copied()
            });
            let origin = format!("`{}` frame {k} (step {step})", path.display());
            pass.push(i, &frame.positions, t, phi_ref, barrier, &origin)?;
        }
        rows.replicas[i].frames_used = pass.frames - before;
    }
    if let Some(k) = pass.kymo.take() {
        plots.kymograph = k.finish(setup.frame_dt.unwrap_or(1.0));
    }
    if traj_every == 0 {
        notes.miss(
            "frames",
            "output.trajectory_every = 0: the run wrote no trajectory",
        );
    } else if pass.frames == 0 {
        notes.miss(
            "frames",
            "no trajectory frame after the skipped equilibration",
        );
    }
    Ok((
        pass,
        FrameBlocks {
            frame: frame_block,
            transition: transition_block,
        },
    ))
}

const FRAMES_REASON: &str = "no trajectory frames (see unavailable.frames)";
const SE_BLOCKS: &str = "fewer than two complete blocks of frames";

/// Step 6: the transition states (frames and rows within the window around a maximum of V).
fn transitions(
    barrier: Option<&BarrierEstimate>,
    pass: &FramePass,
    ts_transition_rows: usize,
    rows_total: usize,
    notes: &mut Notes,
) -> Option<TransitionReport> {
    let frames = pass.frames;
    let report = match barrier {
        None => {
            notes.miss(
                "transitions",
                "needs the barrier V(phi) (see unavailable.barrier)",
            );
            None
        }
        Some(_) => Some(TransitionReport {
            half_width: TRANSITION_HALF_WIDTH,
            frames: pass.transitions.len(),
            frame_fraction: (frames > 0).then(|| pass.transitions.len() as f64 / frames as f64),
            timeseries_rows: ts_transition_rows,
            row_fraction: Some(ts_transition_rows as f64 / rows_total as f64),
            phi_source: "each frame's own end point, unwrapped against the time-series row at \
                         or before its step",
        }),
    };
    if report.as_ref().is_some_and(|t| t.frame_fraction.is_none()) {
        notes.miss("transitions.frame_fraction", FRAMES_REASON);
    }
    report
}

/// Step 7: κ of the arc fits.
fn curvature(pass: &FramePass, notes: &mut Notes) -> Option<CurvatureReport> {
    let kappa_summary = if pass.frames > 0 {
        pass.curvature.summary().ok()
    } else {
        None
    };
    match &kappa_summary {
        None => {
            notes.miss("curvature", FRAMES_REASON);
            None
        }
        Some(k) => Some(CurvatureReport {
            kappa: notes.checked("curvature.kappa", k.kappa, SE_BLOCKS),
            kappa_quadratic: notes.checked(
                "curvature.kappa_quadratic",
                k.kappa_quadratic,
                SE_BLOCKS,
            ),
            frames: k.frames,
            se_method: FRAME_SE,
        }),
    }
}

/// One √⟨y²(s)⟩ profile's report, under `key`.
fn profile(notes: &mut Notes, key: &str, p: &DeflectionProfile, se_reason: &str) -> ProfileReport {
    let (imax, &max) = p
        .rms
        .iter()
        .enumerate()
        .fold((0, &0.0), |b, (i, v)| if *v > *b.1 { (i, v) } else { b });
    let max_se = p.rms_se.as_ref().map(|s| s[imax]);
    if p.rms_se.is_none() {
        notes.miss(&format!("{key}.se"), se_reason);
    }
    ProfileReport {
        rms: p.rms.clone(),
        se: p.rms_se.clone(),
        max: notes.measured(&format!("{key}.max"), max, max_se, se_reason),
        s_at_max: p.s[imax],
        frames: p.frames,
    }
}

/// Step 8: √⟨y²(s)⟩ over all frames and over the transition states, and the single-kink
/// model curve for the measured κ.
fn deflection(
    pass: &FramePass,
    has_barrier: bool,
    kappa: Option<Measured>,
    setup: &Setup,
    notes: &mut Notes,
) -> Option<DeflectionReport> {
    if pass.frames == 0 {
        notes.miss("deflection", FRAMES_REASON);
        return None;
    }
    let all = match pass.deflection_all.profile() {
        Err(e) => {
            notes.miss("deflection", e);
            return None;
        }
        Ok(all) => all,
    };
    let all_r = profile(notes, "deflection.all", &all, SE_BLOCKS);
    let transition = if !has_barrier {
        notes.miss(
            "deflection.transition",
            "needs the barrier (see unavailable.barrier)",
        );
        None
    } else if pass.deflection_ts.frames() == 0 {
        notes.miss(
            "deflection.transition",
            "no trajectory frame lies within 0.05 rad of a maximum of V",
        );
        None
    } else {
        pass.deflection_ts.profile().ok().map(|p| {
            profile(
                notes,
                "deflection.transition",
                &p,
                "fewer than two complete blocks of transition frames",
            )
        })
    };
    let model_r = kink_model(kappa, setup, notes);
    Some(DeflectionReport {
        s: all.s.clone(),
        all: all_r,
        transition,
        model: model_r,
        se_method: DEFLECTION_SE,
    })
}

/// The single short kink model for the measured κ, with the SE of its maximum from κ's.
fn kink_model(
    kappa: Option<Measured>,
    setup: &Setup,
    notes: &mut Notes,
) -> Option<ModelProfileReport> {
    let n_u32 = u32::try_from(setup.model.n).unwrap_or(u32::MAX);
    let p_u32 = u32::try_from(setup.model.p).unwrap_or(u32::MAX);
    let model_max = |k: f64| -> Option<f64> {
        kink_deflection::kink_deflection(k, n_u32, p_u32, 1)
            .ok()
            .map(|m| m.max)
            .filter(|m| m.is_finite())
    };
    match kappa {
        None => {
            notes.miss(
                "deflection.model",
                "needs kappa (see unavailable.curvature)",
            );
            None
        }
        Some(k) if k.value <= 0.0 => {
            notes.miss(
                "deflection.model",
                format!("the measured kappa = {} is not positive", k.value),
            );
            None
        }
        Some(k) => match kink_deflection::kink_deflection(k.value, n_u32, p_u32, 1) {
            Err(e) => {
                notes.miss("deflection.model", e);
                None
            }
            Ok(m) => {
                let se = k.se.and_then(|s| {
                    let hi = model_max(k.value + s)?;
                    let lo = model_max((k.value - s).max(0.0))?;
                    let width = (k.value + s) - (k.value - s).max(0.0);
                    (width > 0.0).then(|| (hi - lo).abs() / width * s)
                });
                Some(ModelProfileReport {
                    max: notes.measured("deflection.model.max", m.max, se, "kappa has no SE"),
                    rms: m.rms_y,
                    s_at_max: m.s_at_max,
                    kappa: k.value,
                })
            }
        },
    }
}

/// Step 9: the conformational state (the stack accumulator exists exactly when the hinge
/// has a curved minimum).
fn conformation(
    s_curved: Option<f64>,
    pass: &FramePass,
    notes: &mut Notes,
) -> Option<ConformationReport> {
    match (s_curved, &pass.stack) {
        (Some(sc), Some(stack)) if pass.frames > 0 => match stack.summary() {
            Err(e) => {
                notes.miss("conformation", e);
                None
            }
            Ok(s) => Some(conformation_report(sc, &s, pass, notes)),
        },
        (Some(_), _) => {
            notes.miss("conformation", FRAMES_REASON);
            None
        }
        (None, _) => {
            notes.miss(
                "conformation",
                "the hinge potential has no curved minimum: no hinge can be curved",
            );
            None
        }
    }
}
