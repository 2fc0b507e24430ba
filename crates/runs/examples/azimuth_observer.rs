//! A library user's program: build the clamped wobbling tube from a configuration, run it
//! with an observer of one's own (the free end's azimuth every 100 steps), and analyse the
//! azimuth in memory: its angular diffusion D_φ and the lattice barrier V(φ), with errors.
//! No run directory, no files, no command line.
//!
//! ```sh
//! cargo run --release -p polytube-runs --example azimuth_observer
//! ```

use polytube_analysis::observables::barrier::{barrier_from_series, BarrierOptions};
use polytube_analysis::observables::diffusion::{angular_diffusion, DiffusionOptions};
use polytube_analysis::observables::geometry::PhaseUnwrapper;
use polytube_core::observe::{every, Flow, Frame, Observer};
use polytube_core::Simulation;
use polytube_io::config::RunConfig;

/// The configuration: the `wobble` preset (the default) made short and small so the
/// example ends in seconds. Any TOML a run takes works here.
const CONFIG: &str = r#"
version = 1
preset = "wobble"
[model]
N = 8
[dynamics]
initial = "arc"
steps = 200000
"#;

/// Steps between two observations of the azimuth.
const EVERY: u64 = 100;

/// Runs `steps` steps of `sim` watched by `observer` (which is dropped after, giving back
/// what it borrowed).
fn run(
    sim: &mut Simulation,
    steps: u64,
    mut observer: impl Observer<anyhow::Error>,
) -> anyhow::Result<()> {
    sim.run_observed(
        steps,
        &mut [&mut observer as &mut dyn Observer<anyhow::Error>],
    )?;
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let config = RunConfig::from_str(CONFIG, "the example's configuration")?;
    let (model, dynamics) = (&config.model, &config.dynamics);
    let mut sim = Simulation::new(model, dynamics, 0, None)?;

    // The observer: the end of the centerline is the mean of the end ring's vertices; its
    // azimuth φ = atan2(Y, X), unwrapped in time.
    let mut unwrap = PhaseUnwrapper::new();
    let mut phi = Vec::new();
    let azimuth = every(EVERY, |frame: &Frame| {
        let x = frame.positions();
        let end = frame.force_field().lattice().end_ring();
        let (sx, sy) = end.iter().fold((0.0, 0.0), |(a, b), &v| {
            (a + x[v as usize][0], b + x[v as usize][1])
        });
        let (ex, ey) = (sx / end.len() as f64, sy / end.len() as f64);
        phi.push(unwrap.push(ey.atan2(ex)));
        Ok::<_, anyhow::Error>(Flow::Continue)
    });
    run(&mut sim, dynamics.steps, azimuth)?;

    // The analysis, in memory: skip the first tenth (the arc settling), then D_φ from the
    // mean square displacement and V(φ) from the histogram of φ modulo 2π/P.
    let phi = &phi[phi.len() / 10..];
    let dt = EVERY as f64 * dynamics.dt;
    let d = angular_diffusion(
        &[phi],
        &DiffusionOptions {
            dt,
            ..DiffusionOptions::default()
        },
    )?;
    let kt = dynamics.t;
    let opts = BarrierOptions {
        block_len: phi.len() / 10,
        ..BarrierOptions::new(model.p, kt)
    };
    let v = barrier_from_series(&[phi], opts)?;
    println!(
        "{} samples of φ every {dt} τ: net turn {:.3} rad",
        phi.len(),
        phi[phi.len() - 1] - phi[0]
    );
    println!(
        "D_φ = {:.3e} ± {:.1e} rad²/τ (fit over {:.1} … {:.1} τ)",
        d.d.value,
        d.d.se_or_nan(),
        d.fit_t_min,
        d.fit_t_max
    );
    println!(
        "barrier of V(φ): ΔE = {:.2} ± {:.2} kB·T0 (a short run overstates it: see docs/tutorial.md)",
        v.delta_e.value, v.delta_e.se_or_nan()
    );
    Ok(())
}
