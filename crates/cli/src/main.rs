//! `polytube`: simulate polymorphic tubular lattices (Kahraman, Mohrbach, Müller, Kulić,
//! "Confotronic Dynamics of Tubular Lattices"): build the lattice, run Langevin dynamics,
//! find ground states, analyse the runs and compare with the paper's theory.

use polytube::commands;
use polytube_io::error;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Simulate polymorphic tubular lattices: Langevin dynamics, ground states, analysis and
/// the paper's theory.
#[derive(Debug, Parser)]
#[command(name = "polytube", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run Langevin dynamics into a run directory (default: the clamped wobbling tube).
    Run(commands::run::RunArgs),
    /// Print the energy terms (and forces) of one frame as JSON.
    Energy(commands::tools::EnergyArgs),
    /// Minimise the energy at T = 0 (FIRE) from the cylinder or a frame.
    Minimize(commands::tools::MinimizeArgs),
    /// Search the zero-temperature ground state from several starting shapes.
    GroundState(commands::tools::GroundStateArgs),
    /// List the presets of the paper's experiments.
    Presets(commands::tools::PresetsArgs),
    /// Measure steps per second.
    Bench(commands::bench::BenchArgs),
    /// The paper's phenomenological theory: three-circle model, confostack kink, kink
    /// density, rotor diffusion, kink deflection, hinge figures.
    Theory(commands::theory::TheoryArgs),
    /// Reproduce the paper's figures (plots, CSV data and summary.json for each).
    Reproduce(commands::reproduce::ReproduceArgs),
    /// Run a grid of parameter points × replicas (locally, or as cluster tasks), and
    /// `sweep collect DIR` to merge them.
    Sweep(commands::sweep::SweepArgs),
    /// Draw a frame of the lattice in 3D, coloured by hinge sine, to PNG.
    Render(commands::visual::RenderArgs),
    /// Draw many frames of a trajectory with one camera, to PNG pictures for a movie.
    Movie(commands::visual::MovieArgs),
    /// Write a run's trajectory as VTK PolyData frames (.vtp) and a .pvd time series.
    ExportVtk(commands::visual::ExportVtkArgs),
    /// Analyse run directories (replicas pooled): D_phi, V(phi), kinks, conformation, plots.
    Analyze(commands::analyze::AnalyzeArgs),
    /// Umbrella sampling along the end's azimuth phi: run the windows of a plan, join them
    /// by WHAM into V(phi) and its barrier.
    Umbrella(commands::umbrella::UmbrellaArgs),
}

/// A command line that clap refuses, as one line: its error and its tip, without the
/// usage block (`--help` shows that).
fn usage_error(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let lines: Vec<&str> = text
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:"))
        .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
        .map(|l| l.strip_prefix("error: ").unwrap_or(l))
        .collect();
    format!("{} (see --help)", lines.join("; "))
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                e.exit();
            }
            eprintln!("polytube: error: {}", usage_error(&e));
            return ExitCode::from(2);
        }
    };
    if let Err(e) = polytube::signals::catch_file_size_limit() {
        eprintln!("polytube: error: {}", error::one_line(&e));
        return ExitCode::FAILURE;
    }
    let result = match &cli.command {
        Command::Run(a) => commands::run::run(a),
        Command::Energy(a) => commands::tools::energy(a),
        Command::Minimize(a) => commands::tools::minimize_cmd(a),
        Command::GroundState(a) => commands::tools::ground_state(a),
        Command::Presets(a) => commands::tools::presets(a),
        Command::Bench(a) => commands::bench::bench(a),
        Command::Reproduce(a) => commands::reproduce::run(a),
        Command::Sweep(a) => commands::sweep::run(a),
        Command::Render(a) => commands::visual::render(a),
        Command::Movie(a) => commands::visual::movie(a),
        Command::ExportVtk(a) => commands::visual::export_vtk(a),
        Command::Analyze(a) => commands::analyze::analyze(a),
        Command::Theory(a) => commands::theory::run(a),
        Command::Umbrella(a) => commands::umbrella::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("polytube: error: {}", error::one_line(&e));
            ExitCode::from(error::exit_status(&e))
        }
    }
}
