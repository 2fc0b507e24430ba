//! `polytube theory …`: the paper's phenomenological models from the command
//! line. The checks, the numbers and both outputs come from
//! `polytube_analysis::theory::report` (shared with the Python package); this file only
//! parses flags and prints either the readable table or, with `--json`, the JSON object.

use anyhow::Result;
use clap::{Args, Subcommand, ValueEnum};
use polytube_analysis::theory::{
    hinge::HingeSplit,
    report::{
        Coefficients, HingeRequest, KinkDeflectionRequest, KinkDensityRequest, KinkRequest, Naming,
        Report, RotorRequest, Scan, ThreeCircleRequest,
    },
};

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
    #[arg(
        long = "points-per-d",
        default_value_t = 1,
        allow_negative_numbers = true
    )]
    pub points_per_d: i64,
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
    let out = report(&args.cmd)
        .map_err(|e| polytube_io::error::InputError::new(polytube_io::error::one_line(&e)))?;
    print!("{out}");
    Ok(())
}

/// The subcommand's output: its report, or its JSON object and a newline.
fn report(cmd: &TheoryCmd) -> Result<String> {
    let n = Naming::Flags;
    let (r, json): (Box<dyn Report>, bool) = match cmd {
        TheoryCmd::ThreeCircle(a) => {
            let request = ThreeCircleRequest {
                mu_s: a.mu_s,
                p: a.p.into(),
                hinge: a.hinge.coefficients(),
                scan: a.scan.clone().map(Scan::Text),
                log: a.log,
            };
            (Box::new(request.evaluate(n)?), a.json)
        }
        TheoryCmd::Kink(a) => {
            let request = KinkRequest {
                cp: a.cp,
                w: a.w,
                length: a.length,
                p: a.p.into(),
                profile: a.profile.then_some(a.points),
            };
            (Box::new(request.evaluate(n)?), a.json)
        }
        TheoryCmd::KinkDensity(a) => {
            let request = KinkDensityRequest {
                p: a.probability,
                barrier: a.barrier,
                sections: a.sections,
                temperature: a.temperature,
            };
            (Box::new(request.evaluate(n)?), a.json)
        }
        TheoryCmd::Rotor(a) => {
            let request = RotorRequest {
                kappa: a.kappa,
                sections: a.sections,
                temperature: a.temperature,
                barrier: a.barrier,
                p: a.p.into(),
                gamma: a.gamma,
                mass: a.mass,
                from_arc: a.from_arc,
                clamp_rings: a.clamp_rings.into(),
            };
            (Box::new(request.evaluate(n)?), a.json)
        }
        TheoryCmd::KinkDeflection(a) => {
            let request = KinkDeflectionRequest {
                kappa: a.kappa,
                sections: a.sections,
                p: a.p.into(),
                points_per_d: a.points_per_d,
            };
            (Box::new(request.evaluate(n)?), a.json)
        }
        TheoryCmd::Hinge(a) => {
            let split = match a.diagonals {
                DiagonalsArg::Crossed => HingeSplit::Crossed,
                DiagonalsArg::Zigzag => HingeSplit::Zigzag,
                DiagonalsArg::Uniform => HingeSplit::Uniform,
            };
            let request = HingeRequest {
                hinge: a.hinge.coefficients(),
                split,
            };
            (Box::new(request.evaluate(n)?), a.json)
        }
    };
    Ok(if json {
        format!("{}\n", serde_json::to_string_pretty(&r.to_json())?)
    } else {
        r.to_text()
    })
}

impl HingeCoeffs {
    fn coefficients(&self) -> Coefficients {
        Coefficients {
            a: self.a,
            b: self.b,
            c: self.c,
        }
    }
}
