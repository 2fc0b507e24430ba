//! `polytube theory …`: the paper's phenomenological models from the command
//! line. Every number comes from `polytube_analysis::theory`, where it is tested; this file
//! only parses flags, checks them (naming the flag in the error) and prints either a
//! readable table or, with `--json`, one JSON object.

use anyhow::{bail, Result};
use clap::{Args, Subcommand, ValueEnum};
use polytube_analysis::theory::{
    hinge::{self, HingeSplit},
    kink::{self, KinkParams, KinkRegime},
    kink_deflection, kink_density,
    rotor::{self, RotorParams},
    three_circle::{self, MuGrid, ThreeCircleParams},
};
use serde_json::{json, Value};

/// `polytube theory`: the phenomenological models.
#[derive(Args, Debug, Clone)]
pub struct TheoryArgs {
    /// Which model.
    #[command(subcommand)]
    pub cmd: TheoryCmd,
}

/// The models.
#[derive(Subcommand, Debug, Clone)]
pub enum TheoryCmd {
    /// Three-circle model of one section: ΔR, ΔX, energy and state at μs, or a μs scan (Fig. 4).
    ThreeCircle(ThreeCircleArgs),
    /// Confostack kink at the barrier: ℓ, regime, m, ΔE, profile.
    Kink(KinkArgs),
    /// Kink density: P1 and ΔE from P, or P1 and P from ΔE.
    KinkDensity(KinkDensityArgs),
    /// Rigid-rotor diffusion D_φ0, D_φ, D̃, and the bead model's friction of the arc.
    Rotor(RotorArgs),
    /// Single short kink model: √⟨y²(s)⟩ over the kink positions.
    KinkDeflection(KinkDeflectionArgs),
    /// Derived figures of the hinge double well A s⁴ + B s³ + C s².
    Hinge(HingeArgs),
}

/// The hinge potential A s⁴ + B s³ + C s² (the model's default values by default).
#[derive(Args, Debug, Clone)]
pub struct HingeCoeffs {
    /// Hinge coefficient A (kB·T0).
    #[arg(long = "A", default_value_t = 3350.0, allow_negative_numbers = true)]
    pub a: f64,
    /// Hinge coefficient B (kB·T0).
    #[arg(long = "B", default_value_t = 2960.0, allow_negative_numbers = true)]
    pub b: f64,
    /// Hinge coefficient C (kB·T0).
    #[arg(long = "C", default_value_t = 290.0, allow_negative_numbers = true)]
    pub c: f64,
}

/// Flags of `theory three-circle`.
#[derive(Args, Debug, Clone)]
pub struct ThreeCircleArgs {
    /// Stretching rigidity μs (kB·T0/d²) of the middle circle.
    #[arg(long = "mu-s", allow_negative_numbers = true)]
    pub mu_s: Option<f64>,
    /// Protofilaments.
    #[arg(long = "P", default_value_t = 13)]
    pub p: u32,
    /// The hinge's double well.
    #[command(flatten)]
    pub hinge: HingeCoeffs,
    /// Scan μs over FROM:TO:STEPS (STEPS ≥ 2 values, inclusive).
    #[arg(long = "scan")]
    pub scan: Option<String>,
    /// Space the scan evenly in ln μs instead of μs.
    #[arg(long = "log")]
    pub log: bool,
    /// Print one JSON object.
    #[arg(long = "json")]
    pub json: bool,
}

/// Flags of `theory kink`.
#[derive(Args, Debug, Clone)]
pub struct KinkArgs {
    /// Polymorphic stiffness Cp (kB·T0·d).
    #[arg(long = "cp", allow_negative_numbers = true)]
    pub cp: f64,
    /// Barrier density W (kB·T0/d).
    #[arg(long = "w", allow_negative_numbers = true)]
    pub w: f64,
    /// Confostack length L (d); L = 2N for N sections.
    #[arg(long = "length", allow_negative_numbers = true)]
    pub length: f64,
    /// Protofilaments.
    #[arg(long = "P", default_value_t = 13)]
    pub p: u32,
    /// Also print the profile φ(s) on s ∈ [−L/2, L/2].
    #[arg(long = "profile")]
    pub profile: bool,
    /// Number of profile points.
    #[arg(long = "points", default_value_t = 201)]
    pub points: usize,
    /// Print one JSON object.
    #[arg(long = "json")]
    pub json: bool,
}

/// Flags of `theory kink-density`.
#[derive(Args, Debug, Clone)]
pub struct KinkDensityArgs {
    /// Probability P of at least one kink on the tube, in (0, 1).
    #[arg(
        long = "p",
        value_name = "P",
        allow_negative_numbers = true,
        conflicts_with = "barrier",
        required_unless_present = "barrier"
    )]
    pub probability: Option<f64>,
    /// Barrier ΔE (kB·T0), instead of --p.
    #[arg(long = "barrier", allow_negative_numbers = true)]
    pub barrier: Option<f64>,
    /// Number of segments N.
    #[arg(long = "sections", allow_negative_numbers = true)]
    pub sections: i64,
    /// Temperature T (T0).
    #[arg(long = "temperature", allow_negative_numbers = true)]
    pub temperature: f64,
    /// Print one JSON object.
    #[arg(long = "json")]
    pub json: bool,
}

/// Flags of `theory rotor`.
#[derive(Args, Debug, Clone)]
pub struct RotorArgs {
    /// Arc curvature κ (1/d).
    #[arg(long = "kappa", allow_negative_numbers = true)]
    pub kappa: f64,
    /// Sections N (L = 2N d).
    #[arg(long = "sections", allow_negative_numbers = true)]
    pub sections: i64,
    /// Temperature T (T0).
    #[arg(long = "temperature", allow_negative_numbers = true)]
    pub temperature: f64,
    /// Barrier ΔE (kB·T0) of V = (ΔE/2) cos(Pφ).
    #[arg(long = "barrier", default_value_t = 0.0, allow_negative_numbers = true)]
    pub barrier: f64,
    /// Protofilaments.
    #[arg(long = "P", default_value_t = 13)]
    pub p: u32,
    /// Bead damping γ (1/τ).
    #[arg(long = "gamma", default_value_t = 1.0, allow_negative_numbers = true)]
    pub gamma: f64,
    /// Bead mass m.
    #[arg(long = "mass", default_value_t = 1.0, allow_negative_numbers = true)]
    pub mass: f64,
    /// Also build the bead arc and give its exact friction and D beside the continuum.
    #[arg(long = "from-arc")]
    pub from_arc: bool,
    /// Rings left out of the bead friction (clamped), from ring 0 up; with --from-arc.
    #[arg(long = "clamp-rings", default_value_t = 0)]
    pub clamp_rings: u32,
    /// Print one JSON object.
    #[arg(long = "json")]
    pub json: bool,
}

/// Flags of `theory kink-deflection`.
#[derive(Args, Debug, Clone)]
pub struct KinkDeflectionArgs {
    /// Confostack curvature κ (1/d).
    #[arg(long = "kappa", allow_negative_numbers = true)]
    pub kappa: f64,
    /// Sections N (kink positions n = 1 … N, L = 2N d).
    #[arg(long = "sections", allow_negative_numbers = true)]
    pub sections: i64,
    /// Protofilaments (the kink's jump is 2π/P).
    #[arg(long = "P", default_value_t = 13)]
    pub p: u32,
    /// Grid points per d (1: the rings s = k d).
    #[arg(long = "points-per-d", default_value_t = 1)]
    pub points_per_d: u32,
    /// Print one JSON object.
    #[arg(long = "json")]
    pub json: bool,
}

/// How the lattice's squares are split into triangles.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiagonalsArg {
    /// Both diagonals: each hinge counted twice.
    Crossed,
    /// Alternating single diagonals: each hinge once.
    Zigzag,
    /// Rising diagonals: each hinge once.
    Uniform,
}

/// Flags of `theory hinge`.
#[derive(Args, Debug, Clone)]
pub struct HingeArgs {
    /// The hinge's double well.
    #[command(flatten)]
    pub hinge: HingeCoeffs,
    /// The lattice's split, which sets how often each hinge is counted.
    #[arg(long = "diagonals", value_enum, default_value_t = DiagonalsArg::Crossed)]
    pub diagonals: DiagonalsArg,
    /// Print one JSON object.
    #[arg(long = "json")]
    pub json: bool,
}

/// Runs one `theory` subcommand, printing to stdout.
pub fn run(args: &TheoryArgs) -> Result<()> {
    // Every failure of a theory command is a bad flag value: exit status 2.
    run_cmd(args)
        .map_err(|e| polytube_io::error::InputError::new(polytube_io::error::one_line(&e)).into())
}

fn run_cmd(args: &TheoryArgs) -> Result<()> {
    let out = match &args.cmd {
        TheoryCmd::ThreeCircle(a) => three_circle_cmd(a)?,
        TheoryCmd::Kink(a) => kink_cmd(a)?,
        TheoryCmd::KinkDensity(a) => kink_density_cmd(a)?,
        TheoryCmd::Rotor(a) => rotor_cmd(a)?,
        TheoryCmd::KinkDeflection(a) => kink_deflection_cmd(a)?,
        TheoryCmd::Hinge(a) => hinge_cmd(a)?,
    };
    match out {
        Output::Json(v) => println!("{}", serde_json::to_string_pretty(&v)?),
        Output::Text(t) => print!("{t}"),
    }
    Ok(())
}

enum Output {
    Json(Value),
    Text(String),
}

fn finite(flag: &str, v: f64) -> Result<()> {
    if !v.is_finite() {
        bail!("{flag} must be a finite number, got {v}");
    }
    Ok(())
}

/// The most beads `theory rotor --from-arc` places (48 MB of positions).
const MAX_BEADS: u64 = 2_000_000;
/// The most points of `theory kink-deflection`'s profile.
const MAX_DEFLECTION_POINTS: u64 = 10_000_000;
/// The most (kink, point) evaluations of `theory kink-deflection`.
const MAX_DEFLECTION_WORK: u64 = 50_000_000;

fn positive(flag: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v > 0.0) {
        bail!("{flag} must be positive, got {v}");
    }
    Ok(())
}

fn nonnegative(flag: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v >= 0.0) {
        bail!("{flag} must be non-negative, got {v}");
    }
    Ok(())
}

fn sections(flag: &str, n: i64) -> Result<u32> {
    if n < 1 {
        bail!("{flag} must be at least 1, got {n}");
    }
    u32::try_from(n).map_err(|_| anyhow::anyhow!("{flag} is too large: {n}"))
}

fn protofilaments(p: u32, min: u32) -> Result<()> {
    if p < min {
        bail!("--P must be at least {min}, got {p}");
    }
    Ok(())
}

/// Parses FROM:TO:STEPS.
fn parse_scan(s: &str, log: bool) -> Result<MuGrid> {
    let usage = || {
        format!("--scan expects FROM:TO:STEPS with 0 ≤ FROM < TO and STEPS ≥ 2 (e.g. 100:100000:200), got '{s}'")
    };
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() != 3 {
        bail!(usage());
    }
    let (Ok(from), Ok(to), Ok(steps)) = (
        parts[0].trim().parse::<f64>(),
        parts[1].trim().parse::<f64>(),
        parts[2].trim().parse::<usize>(),
    ) else {
        bail!(usage());
    };
    if !(from.is_finite() && to.is_finite() && from >= 0.0 && to > from && steps >= 2) {
        bail!(usage());
    }
    if log && from <= 0.0 {
        bail!("--scan with --log needs FROM > 0, got '{s}'");
    }
    Ok(MuGrid {
        from,
        to,
        steps,
        log,
    })
}

fn three_circle_cmd(a: &ThreeCircleArgs) -> Result<Output> {
    let h = &a.hinge;
    protofilaments(a.p, 1)?;
    positive("--A", h.a)?;
    finite("--B", h.b)?;
    finite("--C", h.c)?;
    if let Some(mu) = a.mu_s {
        nonnegative("--mu-s", mu)?;
    }
    let grid = a
        .scan
        .as_deref()
        .map(|s| parse_scan(s, a.log))
        .transpose()?;
    if a.mu_s.is_none() && grid.is_none() {
        bail!("three-circle needs --mu-s X or --scan FROM:TO:STEPS");
    }
    let base = ThreeCircleParams {
        mu_s: a.mu_s.unwrap_or(0.0),
        p: a.p,
        a: h.a,
        b: h.b,
        c: h.c,
    };
    let minimum = a.mu_s.map(|_| three_circle::minimise(&base)).transpose()?;
    let scan = grid.map(|g| three_circle::scan(&base, &g)).transpose()?;
    if a.json {
        let mut v = json!({ "P": a.p, "A": h.a, "B": h.b, "C": h.c });
        if let Some(m) = &minimum {
            v["mu_s"] = json!(base.mu_s);
            v["delta_r"] = json!(m.delta_r);
            v["delta_x"] = json!(m.delta_x);
            v["energy"] = json!(m.energy);
            v["state"] = json!(m.state.as_str());
        }
        if let Some(s) = &scan {
            v["scan"] = serde_json::to_value(s)?;
        }
        return Ok(Output::Json(v));
    }
    let mut t = format!(
        "three-circle model  P = {}  A = {}  B = {}  C = {}\n",
        a.p, h.a, h.b, h.c
    );
    if let Some(m) = &minimum {
        t += &format!(
            "mu_s = {} kB·T0/d²\n  delta_r = {:.8} d\n  delta_x = {:.8} d\n  energy  = {:.8} kB·T0\n  state   = {}\n",
            base.mu_s,
            m.delta_r,
            m.delta_x,
            m.energy,
            m.state.as_str()
        );
    }
    if let Some(s) = &scan {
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
    Ok(Output::Text(t))
}

fn kink_cmd(a: &KinkArgs) -> Result<Output> {
    positive("--cp", a.cp)?;
    positive("--w", a.w)?;
    positive("--length", a.length)?;
    protofilaments(a.p, 1)?;
    if a.profile && a.points < 2 {
        bail!("--points must be at least 2, got {}", a.points);
    }
    let sol = kink::solve_kink(&KinkParams {
        cp: a.cp,
        w: a.w,
        length: a.length,
        p: a.p,
    })?;
    let regime = match sol.regime {
        KinkRegime::Uniform => "uniform",
        KinkRegime::Kink => "kink",
    };
    let profile = a.profile.then(|| sol.profile(a.points));
    if a.json {
        let mut v = json!({
            "cp": a.cp, "w": a.w, "length": a.length, "P": a.p,
            "ell": sol.ell, "cp_tilde": sol.cp_tilde, "critical_length": sol.critical_length,
            "regime": regime, "m": sol.m, "m_complement": sol.m_complement,
            "barrier": sol.barrier, "barrier_closed_form": sol.barrier_closed_form,
            "barrier_uniform": sol.barrier_uniform, "barrier_plateau": sol.barrier_plateau,
        });
        if let Some(p) = &profile {
            v["profile"] = json!({ "s": p.s, "phi": p.phi });
        }
        return Ok(Output::Json(v));
    }
    let mut t = format!(
        "confostack kink  Cp = {} kB·T0·d  W = {} kB·T0/d  L = {} d  P = {}\n  ell             = {:.10} d\n  pi*ell          = {:.10} d  (the length where the kink appears)\n  regime          = {}\n",
        a.cp, a.w, a.length, a.p, sol.ell, sol.critical_length, regime
    );
    if let (Some(m), Some(m1)) = (sol.m, sol.m_complement) {
        t += &format!("  m               = {m:.12}\n  (m-1)/m         = {m1:.6e}\n");
    }
    t += &format!(
        "  barrier         = {:.10} kB·T0  (integrated along the profile)\n  closed form     = {:.10} kB·T0  (the paper's approximate closed form of the barrier)\n  W L             = {:.10} kB·T0  (the uniform state)\n  8 Cp~/ell       = {:.10} kB·T0  (the infinite-length plateau)\n",
        sol.barrier, sol.barrier_closed_form, sol.barrier_uniform, sol.barrier_plateau
    );
    if let Some(p) = &profile {
        t += &format!("{:>14} {:>16}\n", "s", "phi");
        for (s, phi) in p.s.iter().zip(&p.phi) {
            t += &format!("{s:>14.6} {phi:>16.10}\n");
        }
    }
    Ok(Output::Text(t))
}

fn kink_density_cmd(a: &KinkDensityArgs) -> Result<Output> {
    let n = sections("--sections", a.sections)?;
    positive("--temperature", a.temperature)?;
    let d = match (a.probability, a.barrier) {
        (Some(p), None) => {
            if !(p > 0.0 && p < 1.0) {
                bail!("--p must be strictly between 0 and 1, got {p}");
            }
            kink_density::from_probability(p, n, a.temperature)?
        }
        (None, Some(de)) => {
            finite("--barrier", de)?;
            kink_density::from_barrier(de, n, a.temperature)?
        }
        _ => bail!("kink-density needs exactly one of --p or --barrier"),
    };
    if a.json {
        return Ok(Output::Json(serde_json::to_value(d)?));
    }
    Ok(Output::Text(format!(
        "kink density  N = {}  T = {} T0\n  P          = {:.10}  (probability of at least one kink)\n  P1         = {:.10}  (probability of a kink per section)\n  barrier    = {:.10} kB·T0\n  N*P1       = {:.10}  (mean number of kinks)\n",
        d.sections, d.temperature, d.p, d.p1, d.barrier, d.mean_kinks
    )))
}

fn rotor_cmd(a: &RotorArgs) -> Result<Output> {
    positive("--kappa", a.kappa)?;
    let n = sections("--sections", a.sections)?;
    positive("--temperature", a.temperature)?;
    nonnegative("--barrier", a.barrier)?;
    protofilaments(a.p, if a.from_arc { 3 } else { 1 })?;
    if a.from_arc {
        // The arc's beads are held in memory: (2N + 1)·P positions of 24 bytes.
        let beads = (2 * u64::from(n) + 1) * u64::from(a.p);
        if beads > MAX_BEADS {
            bail!(
                "--sections {n} with --P {} and --from-arc: (2N+1)·P = {beads} beads (about {:.1} GB); at most {MAX_BEADS} (about {:.2} GB)",
                a.p,
                beads as f64 * 24.0 / 1e9,
                MAX_BEADS as f64 * 24.0 / 1e9
            );
        }
    }
    positive("--gamma", a.gamma)?;
    positive("--mass", a.mass)?;
    if a.clamp_rings > 2 * n {
        bail!(
            "--clamp-rings must be fewer than the 2N + 1 = {} rings, got {}",
            2 * n + 1,
            a.clamp_rings
        );
    }
    let params = RotorParams {
        kappa: a.kappa,
        sections: n,
        temperature: a.temperature,
        barrier: a.barrier,
        p: a.p,
        gamma: a.gamma,
        mass: a.mass,
    };
    let r = rotor::rotor_diffusion(&params)?;
    let arc = if a.from_arc {
        Some(rotor::arc_friction(&params, a.clamp_rings)?)
    } else {
        None
    };
    if a.json {
        let mut v = serde_json::to_value(r)?;
        if let Some(f) = &arc {
            v["arc"] = serde_json::to_value(f)?;
        }
        return Ok(Output::Json(v));
    }
    let mut t = format!(
        "rigid rotor  kappa = {} 1/d  N = {}  T = {} T0  barrier = {} kB·T0  P = {}  gamma = {} 1/τ  m = {}\n  xi_perp  = {:.8e} kB·T0·τ/d³  (friction per length)\n  xi_phi0  = {:.8e} kB·T0·τ/rad²  (rotational friction)\n  D_phi0   = {:.8e} rad²/τ\n  I0(dE/2kT) = {:.8e}\n  D_phi    = {:.8e} rad²/τ\n  D_tilde  = {:.8e} rad² τ⁻¹ (kB·T0)⁻¹\n",
        a.kappa, n, a.temperature, a.barrier, a.p, a.gamma, a.mass,
        r.xi_perp, r.xi_phi0, r.d_phi0, r.i0, r.d_phi, r.d_tilde
    );
    if let Some(f) = &arc {
        t += &format!(
            "bead arc (clamped rings left out: {}; xi in kB·T0·τ/rad², D in rad²/τ)\n{:>14} {:>16} {:>16}\n{:>14} {:>16.8e} {:>16.8e}\n{:>14} {:>16.8e} {:>16.8e}\n{:>14} {:>16.8e} {:>16.8e}\n",
            f.clamp_rings, "", "xi", "D = kT/xi",
            "beads", f.xi_beads, f.d_beads,
            "centerline", f.xi_centerline, f.d_centerline,
            "continuum", f.xi_continuum, f.d_continuum
        );
    }
    Ok(Output::Text(t))
}

fn kink_deflection_cmd(a: &KinkDeflectionArgs) -> Result<Output> {
    nonnegative("--kappa", a.kappa)?;
    let n = sections("--sections", a.sections)?;
    protofilaments(a.p, 1)?;
    if a.points_per_d < 1 {
        bail!("--points-per-d must be at least 1, got {}", a.points_per_d);
    }
    // N kinks, each evaluated at 2N·points_per_d + 1 points: O(N²) work.
    let points = 2 * u64::from(n) * u64::from(a.points_per_d) + 1;
    let work = u64::from(n) * points;
    if points > MAX_DEFLECTION_POINTS || work > MAX_DEFLECTION_WORK {
        bail!(
            "--sections {n} with --points-per-d {}: {points} points × {n} kinks = {work} evaluations; at most {MAX_DEFLECTION_POINTS} points and {MAX_DEFLECTION_WORK} evaluations (about a second)",
            a.points_per_d
        );
    }
    let d = kink_deflection::kink_deflection(a.kappa, n, a.p, a.points_per_d)?;
    if a.json {
        return Ok(Output::Json(json!({
            "kappa": d.kappa, "sections": d.sections, "P": d.p,
            "kink_positions": d.kink_positions,
            "s": d.s, "rms_y": d.rms_y, "max": d.max, "s_at_max": d.s_at_max,
        })));
    }
    let mut t = format!(
        "single short kink model  kappa = {} 1/d  N = {}  P = {}\n{:>10} {:>16}\n",
        d.kappa, d.sections, d.p, "s (d)", "rms_y (d)"
    );
    for (s, y) in d.s.iter().zip(&d.rms_y) {
        t += &format!("{s:>10.4} {y:>16.8e}\n");
    }
    t += &format!("max rms_y = {:.8e} d at s = {} d\n", d.max, d.s_at_max);
    Ok(Output::Text(t))
}

fn hinge_cmd(a: &HingeArgs) -> Result<Output> {
    let h = &a.hinge;
    positive("--A", h.a)?;
    finite("--B", h.b)?;
    positive("--C", h.c)?;
    let split = match a.diagonals {
        DiagonalsArg::Crossed => HingeSplit::Crossed,
        DiagonalsArg::Zigzag => HingeSplit::Zigzag,
        DiagonalsArg::Uniform => HingeSplit::Uniform,
    };
    let one = hinge::hinge_figures(h.a, h.b, h.c, 1)
        .map_err(|e| anyhow::anyhow!("--A {} --B {} --C {}: {e}", h.a, h.b, h.c))?;
    let lattice = hinge::hinge_figures_for(h.a, h.b, h.c, split)?;
    if a.json {
        return Ok(Output::Json(json!({
            "diagonals": split,
            "per_hinge": one,
            "lattice": lattice,
        })));
    }
    let angle = |f: &hinge::HingeFigures| {
        f.free_dimer_angle_deg
            .map_or_else(|| "none".to_string(), |x| format!("{x:.4}"))
    };
    let mut t = format!(
        "hinge A s^4 + B s^3 + C s^2  A = {}  B = {}  C = {}  diagonals = {:?} (multiplicity {})\n",
        h.a, h.b, h.c, a.diagonals, lattice.multiplicity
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
        angle(&one),
        angle(&lattice)
    );
    Ok(Output::Text(t))
}
