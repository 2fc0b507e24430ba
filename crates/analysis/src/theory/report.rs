//! The theory's models as the command line (`polytube theory …`) and the Python package
//! (`polytube.theory`) give them: one request per model with the arguments as a user
//! types them, the checks of those arguments (naming the argument the way its caller
//! spells it, [`Naming`]), the computation, and the result both as the JSON object
//! (`--json`, and what Python returns) and as the readable report.
//!
//! Every number comes from the models' modules; this one only checks, calls and formats.

use super::{
    hinge::{self, HingeFigures, HingeSplit},
    kink::{self, KinkParams, KinkProfile, KinkRegime, KinkSolution},
    kink_deflection::{self, KinkDeflection},
    kink_density::{self, KinkDensity},
    rotor::{self, ArcFriction, RotorDiffusion, RotorParams},
    three_circle::{self, MuGrid, ThreeCircleMinimum, ThreeCircleParams, ThreeCircleScan},
};
use serde_json::{json, Value};
use std::fmt::Display;

/// The most beads `rotor` with the bead arc places (48 MB of positions, on a lattice of
/// some 300 bytes a vertex).
pub const MAX_BEADS: u64 = 2_000_000;
/// The most points of `kink-deflection`'s profile.
pub const MAX_DEFLECTION_POINTS: u64 = 10_000_000;
/// The most (kink, point) evaluations of `kink-deflection`.
pub const MAX_DEFLECTION_WORK: u64 = 50_000_000;
/// The most points of `kink`'s profile φ(s).
pub const MAX_PROFILE_POINTS: u64 = 1_000_000;
/// The most μs values of `three-circle`'s scan.
pub const MAX_SCAN_STEPS: u64 = 100_000;

/// A model's result as the command line prints it.
pub trait Report {
    /// The JSON object (`--json`; Python's dict).
    fn to_json(&self) -> Value;
    /// The readable report, lines ending in a newline.
    fn to_text(&self) -> String;
}

/// A bad argument, with a one-line message naming it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ArgumentError(pub String);

impl From<super::TheoryError> for ArgumentError {
    fn from(e: super::TheoryError) -> Self {
        ArgumentError(e.to_string())
    }
}

/// Shorthand for results of this module.
pub type Result<T> = std::result::Result<T, ArgumentError>;

fn fail<T>(message: impl Into<String>) -> Result<T> {
    Err(ArgumentError(message.into()))
}

/// How error messages name the arguments: the command line's flags (`--mu-s`, `--P`) or
/// Python's keywords (`mu_s`, `P`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Naming {
    /// `--mu-s 5`, `kink-density`.
    Flags,
    /// `mu_s = 5`, `kink_density`.
    Keywords,
}

impl Naming {
    /// The argument `key` (a Python keyword, `points_per_d`) as this caller spells it.
    pub fn name(self, key: &str) -> String {
        match self {
            Naming::Flags => format!("--{}", key.replace('_', "-")),
            Naming::Keywords => key.to_string(),
        }
    }

    /// The argument `key` with a value: `--sections 5` or `sections = 5`.
    fn with(self, key: &str, value: impl Display) -> String {
        match self {
            Naming::Flags => format!("{} {value}", self.name(key)),
            Naming::Keywords => format!("{key} = {value}"),
        }
    }

    /// A model's name: `kink-density` or `kink_density`.
    fn model(self, model: &str) -> String {
        match self {
            Naming::Flags => model.to_string(),
            Naming::Keywords => model.replace('-', "_"),
        }
    }

    fn finite(self, key: &str, v: f64) -> Result<()> {
        if !v.is_finite() {
            return fail(format!(
                "{} must be a finite number, got {v}",
                self.name(key)
            ));
        }
        Ok(())
    }

    fn positive(self, key: &str, v: f64) -> Result<()> {
        if !(v.is_finite() && v > 0.0) {
            return fail(format!("{} must be positive, got {v}", self.name(key)));
        }
        Ok(())
    }

    fn nonnegative(self, key: &str, v: f64) -> Result<()> {
        if !(v.is_finite() && v >= 0.0) {
            return fail(format!("{} must be non-negative, got {v}", self.name(key)));
        }
        Ok(())
    }

    fn sections(self, key: &str, n: i64) -> Result<u32> {
        if n < 1 {
            return fail(format!("{} must be at least 1, got {n}", self.name(key)));
        }
        u32::try_from(n).or_else(|_| fail(format!("{} is too large: {n}", self.name(key))))
    }

    fn protofilaments(self, p: i64, min: u32) -> Result<u32> {
        match u32::try_from(p) {
            Ok(p) if p >= min => Ok(p),
            _ => fail(format!(
                "{} must be at least {min}, got {p}",
                self.name("P")
            )),
        }
    }
}

/// What is wrong with a μs grid, if anything.
fn grid_problem(from: f64, to: f64, steps: usize, log: bool) -> Option<GridProblem> {
    if !(from.is_finite()
        && to.is_finite()
        && from >= 0.0
        && to > from
        && steps >= 2
        && steps as u64 <= MAX_SCAN_STEPS)
    {
        Some(GridProblem::Range)
    } else if log && from <= 0.0 {
        Some(GridProblem::LogFrom)
    } else {
        None
    }
}

enum GridProblem {
    /// Not 0 ≤ from < to with steps ≥ 2.
    Range,
    /// A log grid from 0.
    LogFrom,
}

/// A μs grid as the user gives it.
#[derive(Debug, Clone, PartialEq)]
pub enum Scan {
    /// The command line's `--scan FROM:TO:STEPS`.
    Text(String),
    /// Python's `scan=(from, to, steps)`.
    Range(f64, f64, i64),
}

impl Scan {
    /// The grid, evenly in ln μs with `log`.
    pub fn grid(&self, log: bool) -> Result<MuGrid> {
        match self {
            Scan::Text(s) => parse_scan(s, log),
            &Scan::Range(from, to, steps) => scan_grid(from, to, steps, log),
        }
    }
}

/// The command line's `--scan FROM:TO:STEPS` (with `--log`: evenly in ln μs).
fn parse_scan(s: &str, log: bool) -> Result<MuGrid> {
    let usage = || {
        ArgumentError(format!(
            "--scan expects FROM:TO:STEPS with 0 ≤ FROM < TO and STEPS from 2 to {MAX_SCAN_STEPS} (e.g. 100:100000:200), got '{s}'"
        ))
    };
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() != 3 {
        return Err(usage());
    }
    let (Ok(from), Ok(to), Ok(steps)) = (
        parts[0].trim().parse::<f64>(),
        parts[1].trim().parse::<f64>(),
        parts[2].trim().parse::<usize>(),
    ) else {
        return Err(usage());
    };
    match grid_problem(from, to, steps, log) {
        Some(GridProblem::Range) => Err(usage()),
        Some(GridProblem::LogFrom) => fail(format!("--scan with --log needs FROM > 0, got '{s}'")),
        None => Ok(MuGrid {
            from,
            to,
            steps,
            log,
        }),
    }
}

/// Python's `scan=(from, to, steps)` (with `log=True`: evenly in ln μs).
fn scan_grid(from: f64, to: f64, steps: i64, log: bool) -> Result<MuGrid> {
    let usage = || {
        ArgumentError(format!(
            "scan expects (from, to, steps) with 0 ≤ from < to and steps from 2 to {MAX_SCAN_STEPS}, got ({from}, {to}, {steps})"
        ))
    };
    let steps = usize::try_from(steps).map_err(|_| usage())?;
    match grid_problem(from, to, steps, log) {
        Some(GridProblem::Range) => Err(usage()),
        Some(GridProblem::LogFrom) => {
            fail(format!("scan with log=True needs from > 0, got {from}"))
        }
        None => Ok(MuGrid {
            from,
            to,
            steps,
            log,
        }),
    }
}

/// The hinge double well A s⁴ + B s³ + C s² (kB·T0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// A.
    pub a: f64,
    /// B.
    pub b: f64,
    /// C.
    pub c: f64,
}

impl Default for Coefficients {
    /// The model's default hinge: 3350, 2960, 290.
    fn default() -> Self {
        Coefficients {
            a: 3350.0,
            b: 2960.0,
            c: 290.0,
        }
    }
}

impl Coefficients {
    /// The checks of `theory hinge`: A and C positive, B finite.
    pub fn check_hinge(&self, naming: Naming) -> Result<()> {
        naming.positive("A", self.a)?;
        naming.finite("B", self.b)?;
        naming.positive("C", self.c)
    }
}

/// `theory three-circle`: the three-circle model of one section at `mu_s` and/or along a
/// μs grid.
#[derive(Debug, Clone, PartialEq)]
pub struct ThreeCircleRequest {
    /// Stretching rigidity μs (kB·T0/d²) of the one minimum.
    pub mu_s: Option<f64>,
    /// Protofilaments.
    pub p: i64,
    /// The hinge.
    pub hinge: Coefficients,
    /// The scan over μs.
    pub scan: Option<Scan>,
    /// The scan evenly in ln μs rather than μs.
    pub log: bool,
}

/// The result of a [`ThreeCircleRequest`].
#[derive(Debug, Clone, PartialEq)]
pub struct ThreeCircleReport {
    /// The model's parameters (`mu_s`: the request's, or 0 without one).
    pub params: ThreeCircleParams,
    /// The minimum at the request's `mu_s`.
    pub minimum: Option<ThreeCircleMinimum>,
    /// The scan.
    pub scan: Option<ThreeCircleScan>,
}

impl ThreeCircleRequest {
    /// Checks the arguments and computes.
    pub fn evaluate(&self, naming: Naming) -> Result<ThreeCircleReport> {
        let h = &self.hinge;
        let p = naming.protofilaments(self.p, 1)?;
        naming.positive("A", h.a)?;
        naming.finite("B", h.b)?;
        naming.finite("C", h.c)?;
        if let Some(mu) = self.mu_s {
            naming.nonnegative("mu_s", mu)?;
        }
        let grid = self.scan.as_ref().map(|s| s.grid(self.log)).transpose()?;
        if self.mu_s.is_none() && grid.is_none() {
            return fail(match naming {
                Naming::Flags => "three-circle needs --mu-s X or --scan FROM:TO:STEPS",
                Naming::Keywords => "three_circle needs mu_s or scan=(from, to, steps)",
            });
        }
        let params = ThreeCircleParams {
            mu_s: self.mu_s.unwrap_or(0.0),
            p,
            a: h.a,
            b: h.b,
            c: h.c,
        };
        let minimum = self
            .mu_s
            .map(|_| three_circle::minimise(&params))
            .transpose()?;
        let scan = grid.map(|g| three_circle::scan(&params, &g)).transpose()?;
        Ok(ThreeCircleReport {
            params,
            minimum,
            scan,
        })
    }
}

impl Report for ThreeCircleReport {
    fn to_json(&self) -> Value {
        let q = &self.params;
        let mut v = json!({ "P": q.p, "A": q.a, "B": q.b, "C": q.c });
        if let Some(m) = &self.minimum {
            v["mu_s"] = json!(q.mu_s);
            v["delta_r"] = json!(m.delta_r);
            v["delta_x"] = json!(m.delta_x);
            v["energy"] = json!(m.energy);
            v["state"] = json!(m.state.as_str());
        }
        if let Some(s) = &self.scan {
            v["scan"] = json!(s);
        }
        v
    }

    fn to_text(&self) -> String {
        let q = &self.params;
        let mut t = format!(
            "three-circle model  P = {}  A = {}  B = {}  C = {}\n",
            q.p, q.a, q.b, q.c
        );
        if let Some(m) = &self.minimum {
            t += &format!(
                "mu_s = {} kB·T0/d²\n  delta_r = {:.8} d\n  delta_x = {:.8} d\n  energy  = {:.8} kB·T0\n  state   = {}\n",
                q.mu_s,
                m.delta_r,
                m.delta_x,
                m.energy,
                m.state.as_str()
            );
        }
        if let Some(s) = &self.scan {
            t += "mu_s in kB·T0/d², energies in kB·T0, delta_r and delta_x in d\n";
            t += &format!(
                "{:>14} {:>14} {:>14} {:>14} {:>12} {:>12}  state\n",
                "mu_s", "E_cylinder", "E_full", "E_global", "delta_r", "delta_x"
            );
            for i in 0..s.mu_s.len() {
                t += &format!(
                    "{:>14.6e} {:>14.6e} {:>14.6e} {:>14.6e} {:>12.6} {:>12.6}  {}\n",
                    s.mu_s[i],
                    s.cylinder[i],
                    s.full[i],
                    s.global[i],
                    s.delta_r[i],
                    s.delta_x[i],
                    s.state[i].as_str()
                );
            }
            if s.transitions.is_empty() {
                t += "no change of state on this grid\n";
            }
            for tr in &s.transitions {
                t += &format!(
                    "transition {} -> {} at mu_s = {:.10e} kB·T0/d²\n",
                    tr.from.as_str(),
                    tr.to.as_str(),
                    tr.mu_s
                );
            }
        }
        t
    }
}

/// `theory kink`: the confostack kink at the barrier.
#[derive(Debug, Clone, PartialEq)]
pub struct KinkRequest {
    /// Polymorphic stiffness Cp (kB·T0·d).
    pub cp: f64,
    /// Barrier density W (kB·T0/d).
    pub w: f64,
    /// Confostack length L (d).
    pub length: f64,
    /// Protofilaments.
    pub p: i64,
    /// The profile φ(s) on this many points of [−L/2, L/2].
    pub profile: Option<usize>,
}

/// The result of a [`KinkRequest`].
#[derive(Debug, Clone, PartialEq)]
pub struct KinkReport {
    /// The model's parameters.
    pub params: KinkParams,
    /// The solution.
    pub solution: KinkSolution,
    /// The profile, if asked for.
    pub profile: Option<KinkProfile>,
}

impl KinkRequest {
    /// Checks the arguments and computes.
    pub fn evaluate(&self, naming: Naming) -> Result<KinkReport> {
        naming.positive("cp", self.cp)?;
        naming.positive("w", self.w)?;
        naming.positive("length", self.length)?;
        let p = naming.protofilaments(self.p, 1)?;
        if let Some(points) = self
            .profile
            .filter(|&n| n < 2 || n as u64 > MAX_PROFILE_POINTS)
        {
            return fail(format!(
                "{} must be an integer from 2 to {MAX_PROFILE_POINTS}, got {points}",
                naming.name("points")
            ));
        }
        let params = KinkParams {
            cp: self.cp,
            w: self.w,
            length: self.length,
            p,
        };
        let solution = kink::solve_kink(&params)?;
        let profile = self.profile.map(|n| solution.profile(n));
        Ok(KinkReport {
            params,
            solution,
            profile,
        })
    }
}

impl KinkReport {
    fn regime(&self) -> &'static str {
        match self.solution.regime {
            KinkRegime::Uniform => "uniform",
            KinkRegime::Kink => "kink",
        }
    }
}

impl Report for KinkReport {
    fn to_json(&self) -> Value {
        let (a, sol) = (&self.params, &self.solution);
        let mut v = json!({
            "cp": a.cp, "w": a.w, "length": a.length, "P": a.p,
            "ell": sol.ell, "cp_tilde": sol.cp_tilde, "critical_length": sol.critical_length,
            "regime": self.regime(), "m": sol.m, "m_complement": sol.m_complement,
            "barrier": sol.barrier, "barrier_closed_form": sol.barrier_closed_form,
            "barrier_uniform": sol.barrier_uniform, "barrier_plateau": sol.barrier_plateau,
        });
        if let Some(p) = &self.profile {
            v["profile"] = json!({ "s": p.s, "phi": p.phi });
        }
        v
    }

    fn to_text(&self) -> String {
        let (a, sol) = (&self.params, &self.solution);
        let mut t = format!(
            "confostack kink  Cp = {} kB·T0·d  W = {} kB·T0/d  L = {} d  P = {}\n  ell             = {:.10} d\n  pi*ell          = {:.10} d  (the length where the kink appears)\n  regime          = {}\n",
            a.cp, a.w, a.length, a.p, sol.ell, sol.critical_length, self.regime()
        );
        if let (Some(m), Some(m1)) = (sol.m, sol.m_complement) {
            t += &format!("  m               = {m:.12}\n  (m-1)/m         = {m1:.6e}\n");
        }
        t += &format!(
            "  barrier         = {:.10} kB·T0  (integrated along the profile)\n  closed form     = {:.10} kB·T0  (the paper's approximate closed form of the barrier)\n  W L             = {:.10} kB·T0  (the uniform state)\n  8 Cp~/ell       = {:.10} kB·T0  (the infinite-length plateau)\n",
            sol.barrier, sol.barrier_closed_form, sol.barrier_uniform, sol.barrier_plateau
        );
        if let Some(p) = &self.profile {
            t += &format!("{:>14} {:>16}\n", "s", "phi");
            for (s, phi) in p.s.iter().zip(&p.phi) {
                t += &format!("{s:>14.6} {phi:>16.10}\n");
            }
        }
        t
    }
}

/// `theory kink-density`: from the probability `p` of a kink on the tube, or from a
/// `barrier` (exactly one of them).
#[derive(Debug, Clone, PartialEq)]
pub struct KinkDensityRequest {
    /// Probability of at least one kink on the tube, in (0, 1).
    pub p: Option<f64>,
    /// Barrier ΔE (kB·T0).
    pub barrier: Option<f64>,
    /// Sections N.
    pub sections: i64,
    /// Temperature T (T0).
    pub temperature: f64,
}

impl KinkDensityRequest {
    /// Checks the arguments and computes.
    pub fn evaluate(&self, naming: Naming) -> Result<KinkDensity> {
        let n = naming.sections("sections", self.sections)?;
        naming.positive("temperature", self.temperature)?;
        Ok(match (self.p, self.barrier) {
            (Some(p), None) => {
                if !(p > 0.0 && p < 1.0) {
                    return fail(format!(
                        "{} must be strictly between 0 and 1, got {p}",
                        naming.name("p")
                    ));
                }
                kink_density::from_probability(p, n, self.temperature)?
            }
            (None, Some(de)) => {
                naming.finite("barrier", de)?;
                kink_density::from_barrier(de, n, self.temperature)?
            }
            _ => {
                return fail(format!(
                    "{} needs exactly one of {} or {}",
                    naming.model("kink-density"),
                    naming.name("p"),
                    naming.name("barrier")
                ))
            }
        })
    }
}

impl Report for KinkDensity {
    fn to_json(&self) -> Value {
        json!(self)
    }

    fn to_text(&self) -> String {
        let d = self;
        format!(
        "kink density  N = {}  T = {} T0\n  P          = {:.10}  (probability of at least one kink)\n  P1         = {:.10}  (probability of a kink per section)\n  barrier    = {:.10} kB·T0\n  N*P1       = {:.10}  (mean number of kinks)\n",
        d.sections, d.temperature, d.p, d.p1, d.barrier, d.mean_kinks
    )
    }
}

/// `theory rotor`: rigid-rotor diffusion, and with `from_arc` the bead arc's exact friction.
#[derive(Debug, Clone, PartialEq)]
pub struct RotorRequest {
    /// Arc curvature κ (1/d).
    pub kappa: f64,
    /// Sections N.
    pub sections: i64,
    /// Temperature T (T0).
    pub temperature: f64,
    /// Barrier ΔE (kB·T0) of V = (ΔE/2) cos(Pφ).
    pub barrier: f64,
    /// Protofilaments.
    pub p: i64,
    /// Bead damping γ (1/τ).
    pub gamma: f64,
    /// Bead mass m.
    pub mass: f64,
    /// Also the bead arc's friction.
    pub from_arc: bool,
    /// Rings left out of the bead friction, from ring 0 up.
    pub clamp_rings: i64,
}

/// The result of a [`RotorRequest`].
#[derive(Debug, Clone, PartialEq)]
pub struct RotorReport {
    /// The model's parameters.
    pub params: RotorParams,
    /// The continuum rotor.
    pub diffusion: RotorDiffusion,
    /// The bead arc, if asked for.
    pub arc: Option<ArcFriction>,
}

impl RotorRequest {
    /// Checks the arguments and computes.
    pub fn evaluate(&self, naming: Naming) -> Result<RotorReport> {
        naming.positive("kappa", self.kappa)?;
        let n = naming.sections("sections", self.sections)?;
        naming.positive("temperature", self.temperature)?;
        naming.nonnegative("barrier", self.barrier)?;
        let p = naming.protofilaments(self.p, if self.from_arc { 3 } else { 1 })?;
        if self.from_arc {
            // The arc's beads are held in memory: (2N + 1)·P positions of 24 bytes (and the
            // lattice they are the vertices of).
            let beads = (2 * u64::from(n) + 1) * u64::from(p);
            if beads > MAX_BEADS {
                let size = match naming {
                    Naming::Flags => format!(
                        " (about {:.1} GB); at most {MAX_BEADS} (about {:.2} GB)",
                        beads as f64 * 24.0 / 1e9,
                        MAX_BEADS as f64 * 24.0 / 1e9
                    ),
                    Naming::Keywords => format!("; at most {MAX_BEADS}"),
                };
                return fail(format!(
                    "{} with {} and {}: (2N+1)·P = {beads} beads{size}",
                    naming.with("sections", n),
                    naming.with("P", p),
                    naming.name("from_arc")
                ));
            }
        }
        naming.positive("gamma", self.gamma)?;
        naming.positive("mass", self.mass)?;
        let clamp = u32::try_from(self.clamp_rings)
            .ok()
            .filter(|&c| c <= 2 * n)
            .ok_or_else(|| {
                ArgumentError(format!(
                    "{} must be {}fewer than the 2N + 1 = {} rings, got {}",
                    naming.name("clamp_rings"),
                    if naming == Naming::Keywords {
                        "from 0 to "
                    } else {
                        ""
                    },
                    2 * n + 1,
                    self.clamp_rings
                ))
            })?;
        let params = RotorParams {
            kappa: self.kappa,
            sections: n,
            temperature: self.temperature,
            barrier: self.barrier,
            p,
            gamma: self.gamma,
            mass: self.mass,
        };
        let diffusion = rotor::rotor_diffusion(&params)?;
        let arc = self
            .from_arc
            .then(|| rotor::arc_friction(&params, clamp))
            .transpose()?;
        Ok(RotorReport {
            params,
            diffusion,
            arc,
        })
    }
}

impl Report for RotorReport {
    fn to_json(&self) -> Value {
        let mut v = json!(self.diffusion);
        if let Some(f) = &self.arc {
            v["arc"] = json!(f);
        }
        v
    }

    fn to_text(&self) -> String {
        let (a, r) = (&self.params, &self.diffusion);
        let mut t = format!(
            "rigid rotor  kappa = {} 1/d  N = {}  T = {} T0  barrier = {} kB·T0  P = {}  gamma = {} 1/τ  m = {}\n  xi_perp  = {:.8e} kB·T0·τ/d³  (friction per length)\n  xi_phi0  = {:.8e} kB·T0·τ/rad²  (rotational friction)\n  D_phi0   = {:.8e} rad²/τ\n  I0(dE/2kT) = {:.8e}\n  D_phi    = {:.8e} rad²/τ\n  D_tilde  = {:.8e} rad² τ⁻¹ (kB·T0)⁻¹\n",
            a.kappa, a.sections, a.temperature, a.barrier, a.p, a.gamma, a.mass,
            r.xi_perp, r.xi_phi0, r.d_phi0, r.i0, r.d_phi, r.d_tilde
        );
        if let Some(f) = &self.arc {
            t += &format!(
                "bead arc (clamped rings left out: {}; xi in kB·T0·τ/rad², D in rad²/τ)\n{:>14} {:>16} {:>16}\n{:>14} {:>16.8e} {:>16.8e}\n{:>14} {:>16.8e} {:>16.8e}\n{:>14} {:>16.8e} {:>16.8e}\n",
                f.clamp_rings, "", "xi", "D = kT/xi",
                "beads", f.xi_beads, f.d_beads,
                "centerline", f.xi_centerline, f.d_centerline,
                "continuum", f.xi_continuum, f.d_continuum
            );
        }
        t
    }
}

/// `theory kink-deflection`: the single short kink model √⟨y²(s)⟩ over the kink positions.
#[derive(Debug, Clone, PartialEq)]
pub struct KinkDeflectionRequest {
    /// Confostack curvature κ (1/d).
    pub kappa: f64,
    /// Sections N.
    pub sections: i64,
    /// Protofilaments.
    pub p: i64,
    /// Grid points per d.
    pub points_per_d: i64,
}

impl KinkDeflectionRequest {
    /// Checks the arguments and computes.
    pub fn evaluate(&self, naming: Naming) -> Result<KinkDeflection> {
        naming.nonnegative("kappa", self.kappa)?;
        let n = naming.sections("sections", self.sections)?;
        let p = naming.protofilaments(self.p, 1)?;
        if self.points_per_d < 1 {
            return fail(format!(
                "{} must be at least 1, got {}",
                naming.name("points_per_d"),
                self.points_per_d
            ));
        }
        // N kinks, each evaluated at 2N·points_per_d + 1 points: O(N²) work (in u128, so
        // that no product overflows before it is compared with the limits).
        let ppd = self.points_per_d as u128;
        let points = 2 * u128::from(n) * ppd + 1;
        let work = u128::from(n) * points;
        if points > u128::from(MAX_DEFLECTION_POINTS) || work > u128::from(MAX_DEFLECTION_WORK) {
            return fail(format!(
                "{} with {}: {points} points × {n} kinks = {work} evaluations; at most {MAX_DEFLECTION_POINTS} points and {MAX_DEFLECTION_WORK} evaluations{}",
                naming.with("sections", n),
                naming.with("points_per_d", ppd),
                if naming == Naming::Flags { " (about a second)" } else { "" }
            ));
        }
        let ppd = u32::try_from(ppd).expect("below the limit on points");
        Ok(kink_deflection::kink_deflection(self.kappa, n, p, ppd)?)
    }
}

impl Report for KinkDeflection {
    fn to_json(&self) -> Value {
        let d = self;
        json!({
            "kappa": d.kappa, "sections": d.sections, "P": d.p,
            "kink_positions": d.kink_positions,
            "s": d.s, "rms_y": d.rms_y, "max": d.max, "s_at_max": d.s_at_max,
        })
    }

    fn to_text(&self) -> String {
        let d = self;
        let mut t = format!(
            "single short kink model  kappa = {} 1/d  N = {}  P = {}\n{:>10} {:>16}\n",
            d.kappa, d.sections, d.p, "s (d)", "rms_y (d)"
        );
        for (s, y) in d.s.iter().zip(&d.rms_y) {
            t += &format!("{s:>10.4} {y:>16.8e}\n");
        }
        t += &format!("max rms_y = {:.8e} d at s = {} d\n", d.max, d.s_at_max);
        t
    }
}

/// `theory hinge`: the derived figures of the hinge double well, per hinge and for the
/// lattice's split.
#[derive(Debug, Clone, PartialEq)]
pub struct HingeRequest {
    /// The hinge.
    pub hinge: Coefficients,
    /// The lattice's split.
    pub split: HingeSplit,
}

/// The result of a [`HingeRequest`].
#[derive(Debug, Clone, PartialEq)]
pub struct HingeReport {
    /// The lattice's split.
    pub split: HingeSplit,
    /// One hinge counted once.
    pub per_hinge: HingeFigures,
    /// The hinge counted as often as the split counts it.
    pub lattice: HingeFigures,
}

impl HingeRequest {
    /// Checks the arguments and computes.
    pub fn evaluate(&self, naming: Naming) -> Result<HingeReport> {
        let h = &self.hinge;
        h.check_hinge(naming)?;
        let per_hinge = hinge::hinge_figures(h.a, h.b, h.c, 1).map_err(|e| {
            let sep = if naming == Naming::Flags { " " } else { ", " };
            ArgumentError(format!(
                "{}{sep}{}{sep}{}: {e}",
                naming.with("A", h.a),
                naming.with("B", h.b),
                naming.with("C", h.c)
            ))
        })?;
        let lattice = hinge::hinge_figures_for(h.a, h.b, h.c, self.split)?;
        Ok(HingeReport {
            split: self.split,
            per_hinge,
            lattice,
        })
    }
}

impl Report for HingeReport {
    fn to_json(&self) -> Value {
        json!({
            "diagonals": self.split,
            "per_hinge": self.per_hinge,
            "lattice": self.lattice,
        })
    }

    fn to_text(&self) -> String {
        let (one, lattice) = (&self.per_hinge, &self.lattice);
        let angle = |f: &HingeFigures| {
            f.free_dimer_angle_deg
                .map_or_else(|| "none".to_string(), |x| format!("{x:.4}"))
        };
        let mut t = format!(
            "hinge A s^4 + B s^3 + C s^2  A = {}  B = {}  C = {}  diagonals = {:?} (multiplicity {})\n",
            one.a, one.b, one.c, self.split, lattice.multiplicity
        );
        t += &format!("{:>26} {:>16} {:>16}\n", "", "per hinge", "this split");
        let rows: [(&str, f64, f64); 6] = [
            ("curved minimum s*", one.s_min, lattice.s_min),
            ("depth dG (kB·T0)", one.depth, lattice.depth),
            ("barrier position s_b", one.s_barrier, lattice.s_barrier),
            ("barrier dG_b (kB·T0)", one.barrier, lattice.barrier),
            (
                "curvature E''(s*) (kB·T0)",
                one.curvature,
                lattice.curvature,
            ),
            ("mu_b2 (kB·T0)", one.mu_b2, lattice.mu_b2),
        ];
        for (name, x, y) in rows {
            t += &format!("{name:>26} {x:>16.6} {y:>16.6}\n");
        }
        t += &format!(
            "{:>26} {:>16} {:>16}\n",
            "free dimer angle (deg)",
            angle(one),
            angle(lattice)
        );
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arguments_are_named_as_their_caller_spells_them() {
        assert_eq!(Naming::Flags.name("points_per_d"), "--points-per-d");
        assert_eq!(Naming::Keywords.name("points_per_d"), "points_per_d");
        let request = KinkDensityRequest {
            p: None,
            barrier: None,
            sections: 3,
            temperature: 1.0,
        };
        assert_eq!(
            request.evaluate(Naming::Flags).unwrap_err().0,
            "kink-density needs exactly one of --p or --barrier"
        );
        assert_eq!(
            request.evaluate(Naming::Keywords).unwrap_err().0,
            "kink_density needs exactly one of p or barrier"
        );
    }

    #[test]
    fn a_scan_is_checked_in_either_spelling() {
        let text = Scan::Text("1:2".into()).grid(false).unwrap_err().0;
        assert!(text.starts_with("--scan expects FROM:TO:STEPS"), "{text}");
        let range = Scan::Range(0.0, 10.0, 5).grid(true).unwrap_err().0;
        assert_eq!(range, "scan with log=True needs from > 0, got 0");
        let g = Scan::Text("100:1000:3".into()).grid(true).unwrap();
        assert_eq!((g.from, g.to, g.steps, g.log), (100.0, 1000.0, 3, true));
        assert_eq!(Scan::Range(100.0, 1000.0, 3).grid(true).unwrap(), g);
    }

    #[test]
    fn the_json_object_and_the_report_hold_the_same_numbers() {
        let d = KinkDensityRequest {
            p: Some(0.5),
            barrier: None,
            sections: 20,
            temperature: 1.0,
        }
        .evaluate(Naming::Flags)
        .unwrap();
        let v = d.to_json();
        assert_eq!(v["p1"].as_f64(), Some(d.p1));
        assert!(d.to_text().contains(&format!("{:.10}", d.p1)));
    }
}
