//! Umbrella sampling along the end's azimuth φ: a plan of windows, run as a sweep over
//! `bias.phi0`, and joined by WHAM into V(φ) ([`polytube_analysis::observables::wham`]).
//!
//! # The plan file
//!
//! ```toml
//! version = 1               # optional; the only version read is 1
//! name = "umbrella-N8"      # optional (default: the file's stem)
//! base = "wobble"           # a preset, or base_config = "path.toml" (relative to the plan)
//! replicas = 1              # optional, default 1: runs per window
//! seed = 0                  # optional, default 0: the plan's seed
//! windows = 16              # number of windows (≥ 2)
//! range = "period"          # "period" (default): windows over one period 2π/P from
//!                           # `start`; "circle": around the whole circle, V folded onto
//!                           # one period; "turn": around the whole circle, V over the
//!                           # whole turn with its P wells and saddles (S-start lattices)
//! start = 0.0               # optional, rad: where the period starts (range = "period")
//! k = 300.0                 # the windows' stiffness, kB·T0/rad²
//! steps = 100000            # optional: dynamics.steps of every window
//! discard = 0.1             # optional, default 0.1: the fraction of each window's
//!                           # samples dropped as equilibration
//! bins = 50                 # optional, default 50: WHAM bins per period
//! [set]                     # fixed overrides of every window, as in a sweep
//! "model.N" = 8
//! "dynamics.T" = 3.0
//! ```
//!
//! Window i restrains φ about φ0_i ([`window_centres`]: `period`, φ0_i = start + (i + ½)
//! (2π/P)/W; `circle` and `turn`, φ0_i = 2π i/W). The plan becomes an ordinary sweep plan
//! ([`UmbrellaPlan::sweep_text`]) whose `[set]` holds the plan's `[set]`, `bias.kind`,
//! `bias.k` and `dynamics.steps`, and whose `[grid]` is `bias.phi0` = the centres: the
//! windows are the sweep's points (run directories under `DIR/points/`), run by the sweep
//! machinery (locally on all cores, windows sharing SIMD lanes; or, from the written
//! `DIR/plan.toml`, as a job array with `polytube sweep DIR/plan.toml --emit-slurm`). The
//! folder also keeps the umbrella plan as `DIR/umbrella.toml`, from which [`analyze`]
//! reads the settings of the join.
//!
//! # The join
//!
//! [`analyze`] reads every window's `config.toml` (its φ0, k, T and P) and the `phi`
//! column of its replicas' `timeseries.csv`, drops the first `discard` of each series,
//! and runs WHAM; given plain (unbiased) run directories it also estimates V(φ) from
//! their histogram ([`polytube_analysis::observables::barrier`]), with bootstrap blocks
//! of 5 integrated autocorrelation times of cos(Pφ), for comparison (over the turn too
//! when the plan's range is `turn`). The result is [`UmbrellaReport`], written as
//! `umbrella.json`; with `range = "turn"` its `wham` (and the plain estimate) holds V on
//! all P·B bins of [0, 2π) and the `wells` and `saddles` of the turn.

use crate::progress::ProgressFactory;
use crate::sweep::{Base, Plan, RunReport, Sweep};
use anyhow::{Context, Result};
use polytube_analysis::observables::barrier::{
    barrier_from_series, BarrierEstimate, BarrierOptions,
};
use polytube_analysis::observables::stats::{se_keys, Measured};
use polytube_analysis::observables::wham::{
    integrated_autocorrelation_time, wham, window_centres, UmbrellaWindow, WhamEstimate,
    WhamOptions, WhamRange,
};
use polytube_core::bias::Umbrella;
use polytube_core::Lattice;
use polytube_io::config::RunConfig;
use polytube_io::error::InputError;
use polytube_io::fsio::write_atomic;
use polytube_io::run_files::names;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The format version of `umbrella.json`.
pub const UMBRELLA_FORMAT: u32 = 1;

/// The names of the umbrella files of an output folder.
pub mod files {
    /// The copy of the umbrella plan.
    pub const PLAN: &str = "umbrella.toml";
    /// The joined profile.
    pub const REPORT: &str = "umbrella.json";
}

/// The bias a run configuration asks for, on its lattice (`None` without `[bias]`).
pub fn bias_of(config: &RunConfig) -> Result<Option<Umbrella>, InputError> {
    let Some(b) = &config.bias else {
        return Ok(None);
    };
    Umbrella::new(b, &Lattice::of_model(&config.model)).map_err(|e| InputError::new(e.to_string()))
}

/// Appends the `bias` column to a time-series header (which ends in a newline).
pub fn add_bias_column(header: &mut String) {
    let had_newline = header.ends_with('\n');
    if had_newline {
        header.pop();
    }
    header.push_str(",bias");
    if had_newline {
        header.push('\n');
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlan {
    version: Option<u32>,
    name: Option<String>,
    base: Option<String>,
    base_config: Option<String>,
    replicas: Option<u64>,
    seed: Option<u64>,
    windows: u64,
    range: Option<String>,
    start: Option<f64>,
    k: f64,
    steps: Option<u64>,
    discard: Option<f64>,
    bins: Option<u64>,
    set: Option<toml::Table>,
}

/// An umbrella plan (see the module's description).
#[derive(Debug, Clone, PartialEq)]
pub struct UmbrellaPlan {
    /// Where it was read from, for errors.
    pub origin: String,
    /// The folder `base_config` is relative to.
    pub folder: PathBuf,
    /// The plan's text.
    pub text: String,
    /// Its name (the default output folder is `sweeps/NAME`).
    pub name: String,
    /// Where the windows' configurations start from.
    pub base: Base,
    /// Runs per window.
    pub replicas: u64,
    /// The plan's seed.
    pub seed: u64,
    /// Number of windows.
    pub windows: usize,
    /// What the windows cover.
    pub range: WhamRange,
    /// Stiffness of every window, kB·T0/rad².
    pub k: f64,
    /// `dynamics.steps` of every window, if set.
    pub steps: Option<u64>,
    /// Fraction of each series dropped as equilibration.
    pub discard: f64,
    /// WHAM bins per period.
    pub bins: usize,
    /// Fixed overrides, `table.key` → value.
    pub set: Vec<(String, toml::Value)>,
}

fn plan_err(origin: &str, msg: impl std::fmt::Display) -> InputError {
    InputError::new(format!("{origin}: {msg}"))
}

fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) => flatten(&key, sub, out),
            _ => out.push((key, v.clone())),
        }
    }
}

impl UmbrellaPlan {
    /// Reads and checks a plan file.
    pub fn from_file(path: &Path) -> Result<UmbrellaPlan, InputError> {
        let f = crate::sweep::PlanFile::read(path, "umbrella")
            .map_err(|why| plan_err(&path.display().to_string(), format!("cannot read: {why}")))?;
        UmbrellaPlan::from_text(&f.text, &f.origin, &f.folder, &f.stem)
    }

    /// Parses and checks plan text; `origin` names it in errors, `folder` is where
    /// `base_config` is looked for, `stem` the default name.
    pub fn from_text(
        text: &str,
        origin: &str,
        folder: &Path,
        stem: &str,
    ) -> Result<UmbrellaPlan, InputError> {
        let plan = UmbrellaPlan::parse(text, origin, folder, stem)?;
        // Every point is checked here: a bad key or value is refused before anything runs.
        plan.sweep_plan()?;
        Ok(plan)
    }

    /// The plan's own keys, checked; the windows' configurations are not resolved (the
    /// join reads them from the windows' `config.toml`).
    fn parse(
        text: &str,
        origin: &str,
        folder: &Path,
        stem: &str,
    ) -> Result<UmbrellaPlan, InputError> {
        let raw: RawPlan = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| {
                text.as_bytes()[..s.start.min(text.len())]
                    .iter()
                    .filter(|&&b| b == b'\n')
                    .count()
                    + 1
            });
            let at = line.map_or(origin.to_string(), |l| format!("{origin}:{l}"));
            let msg = polytube_io::config::one_line(e.message());
            let msg = match msg.strip_prefix("unknown field ") {
                Some(rest) => format!(
                    "unknown plan key {}; expected version, name, base, base_config, replicas, seed, windows, range, start, k, steps, discard, bins, [set]",
                    rest.split(',').next().unwrap_or(rest)
                ),
                None => msg,
            };
            InputError::new(format!("{at}: {msg}"))
        })?;
        let err = |m: String| plan_err(origin, m);
        if raw.version.is_some_and(|v| v != 1) {
            return Err(err(
                "version: expected 1 (the only umbrella plan version)".into()
            ));
        }
        if !(2..=10_000).contains(&raw.windows) {
            return Err(err(format!(
                "windows = {}: expected 2 to 10000 windows",
                raw.windows
            )));
        }
        if !(raw.k.is_finite() && raw.k > 0.0) {
            return Err(err(format!(
                "k = {}: expected a finite stiffness > 0 (kB·T0/rad²)",
                raw.k
            )));
        }
        let range = match raw.range.as_deref().unwrap_or("period") {
            "period" => WhamRange::Period {
                start: raw.start.unwrap_or(0.0),
            },
            name @ ("circle" | "turn") => {
                if raw.start.is_some() {
                    return Err(err("start: only with range = \"period\"".into()));
                }
                if name == "turn" {
                    WhamRange::Turn
                } else {
                    WhamRange::Circle
                }
            }
            other => {
                return Err(err(format!(
                    "range = \"{other}\": expected \"period\", \"circle\" or \"turn\""
                )))
            }
        };
        if let WhamRange::Period { start } = range {
            if !start.is_finite() {
                return Err(err("start: expected a finite angle (rad)".into()));
            }
        }
        let discard = raw.discard.unwrap_or(0.1);
        if !(0.0..0.9).contains(&discard) {
            return Err(err(format!(
                "discard = {discard}: expected a fraction from 0 to below 0.9"
            )));
        }
        let bins = raw.bins.unwrap_or(50);
        if !(7..=100_000).contains(&bins) {
            return Err(err(format!(
                "bins = {bins}: expected 7 to 100000 bins per period"
            )));
        }
        if raw.steps == Some(0) {
            return Err(err("steps = 0: expected at least one step".into()));
        }
        let base = match (raw.base, raw.base_config) {
            (Some(_), Some(_)) => {
                return Err(err(
                    "give either `base` (a preset) or `base_config` (a file), not both".into(),
                ))
            }
            (Some(p), None) => Base::Preset(p),
            (None, Some(c)) => Base::Config(PathBuf::from(c)),
            (None, None) => Base::Preset(polytube_io::presets::DEFAULT_PRESET.to_string()),
        };
        let mut set = Vec::new();
        if let Some(t) = &raw.set {
            flatten("", t, &mut set);
        }
        for (k, _) in &set {
            if k.starts_with("bias.") || (k == "dynamics.steps" && raw.steps.is_some()) {
                return Err(err(format!(
                    "[set] {k}: set by the umbrella plan itself (windows, k, steps)"
                )));
            }
        }
        let plan = UmbrellaPlan {
            origin: origin.to_string(),
            folder: folder.to_path_buf(),
            text: text.to_string(),
            name: raw.name.unwrap_or_else(|| stem.to_string()),
            base,
            replicas: raw.replicas.unwrap_or(1),
            seed: raw.seed.unwrap_or(0),
            windows: raw.windows as usize,
            range,
            k: raw.k,
            steps: raw.steps,
            discard,
            bins: bins as usize,
            set,
        };
        Ok(plan)
    }

    /// The number of protofilaments P of the windows (from the base and `[set]`).
    fn p(&self) -> Result<usize, InputError> {
        let sets: Vec<String> = self
            .set
            .iter()
            .filter(|(k, _)| k == "model.P")
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        let c = match &self.base {
            Base::Preset(name) => RunConfig::resolve_text(None, Some(name), &sets),
            Base::Config(path) => RunConfig::resolve(Some(&self.folder.join(path)), None, &sets),
        }
        .map_err(|e| plan_err(&self.origin, e))?;
        Ok(c.model.p)
    }

    /// The windows' centres φ0_i, rad.
    pub fn centres(&self) -> Result<Vec<f64>, InputError> {
        Ok(window_centres(self.windows, self.p()?, self.range))
    }

    /// The equivalent sweep plan, as text.
    pub fn sweep_text(&self) -> Result<String, InputError> {
        use std::fmt::Write as _;
        let mut t = String::new();
        let q = |s: &str| toml::Value::String(s.to_string()).to_string();
        let _ = writeln!(t, "# The windows of umbrella plan {}.", q(&self.name));
        let _ = writeln!(t, "version = 1\nname = {}", q(&self.name));
        match &self.base {
            Base::Preset(p) => {
                let _ = writeln!(t, "base = {}", q(p));
            }
            Base::Config(p) => {
                let abs = std::path::absolute(self.folder.join(p))
                    .unwrap_or_else(|_| self.folder.join(p));
                let _ = writeln!(t, "base_config = {}", q(&abs.display().to_string()));
            }
        }
        let _ = writeln!(
            t,
            "replicas = {}\nseed = {}\n[set]",
            self.replicas, self.seed
        );
        for (k, v) in &self.set {
            let _ = writeln!(t, "{} = {v}", q(k));
        }
        let _ = writeln!(t, "\"bias.kind\" = \"umbrella\"");
        let _ = writeln!(t, "\"bias.k\" = {}", toml::Value::Float(self.k));
        if let Some(s) = self.steps {
            let _ = writeln!(t, "\"dynamics.steps\" = {s}");
        }
        let centres: Vec<String> = self
            .centres()?
            .iter()
            .map(|c| toml::Value::Float(*c).to_string())
            .collect();
        let _ = writeln!(t, "[grid]\n\"bias.phi0\" = [{}]", centres.join(", "));
        Ok(t)
    }

    /// The equivalent sweep plan (every point resolved and checked).
    pub fn sweep_plan(&self) -> Result<Plan, InputError> {
        let text = self.sweep_text()?;
        Plan::from_text(&text, &self.origin, &self.folder, &self.name)
    }
}

/// Sets up the output folder `out` (default `sweeps/NAME`) of an umbrella plan: the sweep
/// folder with its `plan.toml`, and `umbrella.toml`. Returns the sweep.
pub fn setup(plan: &UmbrellaPlan, out: Option<&Path>) -> Result<Sweep> {
    let sweep = Sweep::new(plan.sweep_plan()?, out)?;
    sweep.setup()?;
    write_atomic(&sweep.out.join(files::PLAN), plan.text.as_bytes())?;
    Ok(sweep)
}

/// Runs every window of a set-up sweep (finished windows are skipped, started ones
/// continued).
pub fn run_windows(
    sweep: &Sweep,
    threads: Option<usize>,
    progress: &dyn ProgressFactory,
) -> Result<RunReport> {
    let tasks: Vec<usize> = (0..sweep.points.len()).collect();
    sweep.run_tasks(&tasks, threads, progress)
}

/// One window as the join saw it.
#[derive(Debug, Clone, Serialize)]
pub struct WindowInfo {
    /// Its run directory.
    pub dir: PathBuf,
    /// The restraint's centre φ0, rad.
    pub phi0: f64,
    /// Its stiffness k, kB·T0/rad².
    pub k: f64,
    /// Samples used (after the discarded start), all replicas.
    pub samples: usize,
    /// Steps run, all replicas.
    pub steps: u64,
}

/// The plain histogram estimate of the same V(φ), for comparison.
#[derive(Debug, Clone, Serialize)]
pub struct PlainInfo {
    /// The run directories (replicas).
    pub dirs: Vec<PathBuf>,
    /// Steps run, all replicas.
    pub steps: u64,
    /// The bootstrap block length used, samples (5 τ_int of cos(Pφ)).
    pub block_len: usize,
    /// The estimate, or why there is none.
    pub estimate: Option<BarrierEstimate>,
    /// Why there is no estimate (e.g. an empty bin: the histogram starved).
    pub unavailable: Option<String>,
}

/// `umbrella.json`: V(φ) from the windows, ΔE and its extremes, and what they cost.
#[derive(Debug, Clone, Serialize)]
pub struct UmbrellaReport {
    /// [`UMBRELLA_FORMAT`].
    pub format: u32,
    /// Protofilaments P.
    pub p: usize,
    /// Sections N.
    pub n: usize,
    /// Temperature T of the windows (kB·T0).
    pub t: f64,
    /// Fraction of each series discarded.
    pub discard: f64,
    /// The windows.
    pub windows: Vec<WindowInfo>,
    /// Steps of all windows and replicas together: the cost of the estimate.
    pub steps_total: u64,
    /// ΔE = max V − min V and its bootstrap SE, kB·T0 (= `wham.delta_e`; keys `delta_e`,
    /// `delta_e_se`).
    #[serde(flatten, with = "se_keys::delta_e")]
    pub delta_e: Measured,
    /// The WHAM estimate (profile, extremes, window free energies).
    pub wham: WhamEstimate,
    /// The plain histogram estimate, when plain runs were given.
    pub plain: Option<PlainInfo>,
}

impl UmbrellaReport {
    /// The plain histogram's variance of ΔE over the windows', (SE_plain / SE_umbrella)²;
    /// `None` without a plain estimate.
    pub fn variance_ratio(&self) -> Option<f64> {
        let plain = self.plain.as_ref()?.estimate.as_ref()?;
        Some((plain.delta_e.se_or_nan() / self.delta_e.se_or_nan().max(1e-300)).powi(2))
    }
}

/// The `phi` column of a time series, and its `step` column's last value.
pub fn read_phi(path: &Path) -> Result<(Vec<f64>, u64), InputError> {
    read_column(path, "phi")
}

/// The column `name` of a time series, and its `step` column's last value.
pub fn read_column(path: &Path, name: &str) -> Result<(Vec<f64>, u64), InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(format!("cannot read `{}`: {e}", path.display())))?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("");
    let cols: Vec<&str> = header.split(',').collect();
    let find = |col: &str| {
        cols.iter()
            .position(|c| *c == col)
            .ok_or_else(|| InputError::new(format!("`{}` has no `{col}` column", path.display())))
    };
    let (ip, is) = (find(name)?, find("step")?);
    let mut phi = Vec::new();
    let mut last = 0;
    for (n, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let bad = || {
            InputError::new(format!(
                "`{}`:{}: not a row of numbers",
                path.display(),
                n + 2
            ))
        };
        phi.push(f.get(ip).and_then(|v| v.parse().ok()).ok_or_else(bad)?);
        last = f.get(is).and_then(|v| v.parse().ok()).ok_or_else(bad)?;
    }
    Ok((phi, last))
}

/// The replica directories of a run directory: itself when it holds a time series, else
/// its `replica-NNN` folders that do.
fn replicas_of(dir: &Path) -> Result<Vec<PathBuf>, InputError> {
    if dir.join(names::TIMESERIES).is_file() {
        return Ok(vec![dir.to_path_buf()]);
    }
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| InputError::new(format!("cannot read `{}`: {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("replica-"))
                && p.join(names::TIMESERIES).is_file()
        })
        .collect();
    out.sort();
    if out.is_empty() {
        return Err(InputError::new(format!(
            "`{}` holds no {} (neither itself nor replica-NNN/): is it a run directory?",
            dir.display(),
            names::TIMESERIES
        )));
    }
    Ok(out)
}

fn config_of(dir: &Path) -> Result<RunConfig, InputError> {
    let path = dir.join(names::CONFIG);
    RunConfig::from_file(&path).map_err(|e| InputError::new(e.to_string()))
}

fn discarded(phi: &[f64], discard: f64) -> Vec<f64> {
    let skip = (phi.len() as f64 * discard) as usize;
    phi[skip..].to_vec()
}

/// The plain histogram's V(φ) from unbiased run directories `dirs` (each with replicas),
/// dropping the first `discard` of each series, with `bins` bins per period; over the
/// whole turn when `turn`.
pub fn plain_estimate(
    dirs: &[PathBuf],
    discard: f64,
    bins: usize,
    turn: bool,
) -> Result<PlainInfo> {
    let mut series = Vec::new();
    let mut steps = 0;
    let mut first: Option<RunConfig> = None;
    let mut used = Vec::new();
    for d in dirs {
        let cfg = config_of(d)?;
        if cfg.bias.is_some() {
            return Err(InputError::new(format!(
                "`{}` is a biased run: the plain histogram needs unbiased runs",
                d.display()
            ))
            .into());
        }
        if let Some(f) = &first {
            if f.model.p != cfg.model.p || f.dynamics.t != cfg.dynamics.t {
                return Err(InputError::new(format!(
                    "`{}` has another P or T than `{}`",
                    d.display(),
                    dirs[0].display()
                ))
                .into());
            }
        }
        for r in replicas_of(d)? {
            let (phi, last) = read_phi(&r.join(names::TIMESERIES))?;
            steps += last;
            series.push(discarded(&phi, discard));
            used.push(r);
        }
        first.get_or_insert(cfg);
    }
    let cfg = first.ok_or_else(|| InputError::new("no plain run given"))?;
    let p = cfg.model.p;
    // Blocks of 5 τ_int of cos(Pφ), the slowest observable of the histogram.
    let tau = series
        .iter()
        .map(|s| {
            let c: Vec<f64> = s.iter().map(|x| (p as f64 * x).cos()).collect();
            integrated_autocorrelation_time(&c)
        })
        .fold(1.0f64, f64::max);
    let shortest = series.iter().map(Vec::len).min().unwrap_or(0);
    let block_len = ((5.0 * tau).ceil() as usize).clamp(1, (shortest / 10).max(1));
    let mut opts = BarrierOptions::new(p, cfg.dynamics.t);
    opts.bins = bins;
    opts.block_len = block_len;
    opts.turn = turn;
    let (estimate, unavailable) = match barrier_from_series(&series, opts) {
        Ok(e) => (Some(e), None),
        Err(e) => (None, Some(e.to_string())),
    };
    Ok(PlainInfo {
        dirs: used,
        steps,
        block_len,
        estimate,
        unavailable,
    })
}

/// Joins the windows of an umbrella output folder `dir` by WHAM (settings from its
/// `umbrella.toml`), with the plain histogram of the unbiased runs `plain`, if any.
pub fn analyze(dir: &Path, plain: &[PathBuf]) -> Result<UmbrellaReport> {
    let plan_path = dir.join(files::PLAN);
    let plan = polytube_io::fsio::read_text_limited(&plan_path, polytube_io::fsio::MAX_TEXT_BYTES)
        .map_err(|e| InputError::new(format!("cannot read `{}`: {e}", plan_path.display())))
        .and_then(|text| {
            UmbrellaPlan::parse(&text, &plan_path.display().to_string(), dir, "umbrella")
        })
        .map_err(|e| {
            InputError::new(format!(
                "`{}` is not an umbrella folder ({e})",
                dir.display()
            ))
        })?;
    let points = dir.join(crate::sweep::files::POINTS);
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&points)
        .with_context(|| format!("cannot read `{}`", points.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    let mut windows = Vec::new();
    let mut infos = Vec::new();
    let mut first: Option<RunConfig> = None;
    let mut steps_total = 0;
    for d in &dirs {
        let cfg = config_of(d)?;
        let Some(b) = cfg.bias.clone() else {
            return Err(InputError::new(format!("`{}` has no [bias]", d.display())).into());
        };
        if let Some(f) = &first {
            if f.model != cfg.model || f.dynamics.t != cfg.dynamics.t {
                return Err(InputError::new(format!(
                    "`{}`: the windows must share the model and T",
                    d.display()
                ))
                .into());
            }
        }
        let mut info = WindowInfo {
            dir: d.clone(),
            phi0: b.phi0,
            k: b.k,
            samples: 0,
            steps: 0,
        };
        for r in replicas_of(d)? {
            let (phi, last) = read_phi(&r.join(names::TIMESERIES))?;
            let s = discarded(&phi, plan.discard);
            info.samples += s.len();
            info.steps += last;
            windows.push(UmbrellaWindow {
                phi0: b.phi0,
                k: b.k,
                samples: s,
            });
        }
        steps_total += info.steps;
        infos.push(info);
        first.get_or_insert(cfg);
    }
    let cfg = first.ok_or_else(|| {
        InputError::new(format!(
            "`{}` holds no windows: run them first",
            points.display()
        ))
    })?;
    let mut opts = WhamOptions::new(cfg.model.p, cfg.dynamics.t, plan.range);
    opts.bins_per_period = plan.bins;
    let est = wham(&windows, &opts)
        .map_err(|e| InputError::new(format!("WHAM of `{}`: {e}", dir.display())))?;
    let plain = if plain.is_empty() {
        None
    } else {
        Some(plain_estimate(
            plain,
            plan.discard,
            plan.bins,
            plan.range == WhamRange::Turn,
        )?)
    };
    Ok(UmbrellaReport {
        format: UMBRELLA_FORMAT,
        p: cfg.model.p,
        n: cfg.model.n,
        t: cfg.dynamics.t,
        discard: plan.discard,
        windows: infos,
        steps_total,
        delta_e: est.delta_e,
        wham: est,
        plain,
    })
}

/// Writes `umbrella.json` into `dir`; returns its path.
pub fn write_report(dir: &Path, report: &UmbrellaReport) -> Result<PathBuf> {
    let path = dir.join(files::REPORT);
    let json = serde_json::to_string_pretty(report)?;
    write_atomic(&path, json.as_bytes())?;
    Ok(path)
}
