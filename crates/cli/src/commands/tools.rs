//! `polytube energy`, `minimize`, `ground-state` and `presets`: zero-temperature tools.
//! The frames and their model come from `polytube_io::frames`, the results from
//! `polytube_runs::statics`; this file parses the arguments and prints.

use anyhow::{Context, Result};
use clap::Args;
use polytube_core::energy::ForceField;
use polytube_core::ground_state::{search, SearchOptions};
use polytube_core::minimize::MinimizeOptions;
use polytube_io::config::RunConfig;
use polytube_io::error::InputError;
use polytube_io::frames::{frame_config, read_positions, write_positions};
use polytube_io::fsio::write_atomic;
use polytube_runs::statics::{self, looser_ftol, unconverged_path};
use std::path::{Path, PathBuf};

/// Where the model comes from: a config file, a preset, overrides.
#[derive(Debug, Args, Clone)]
pub struct ModelSource {
    /// Configuration file (TOML); without one, the preset (default: `wobble`), or, for
    /// `energy --xyz` and `minimize --xyz`, the config.toml of the frame's run directory.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Start from this preset (see `polytube presets`).
    #[arg(long)]
    pub preset: Option<String>,
    /// Override a key: `--set model.mu_s=2e4` (repeatable).
    #[arg(long = "set", value_name = "TABLE.KEY=VALUE")]
    pub set: Vec<String>,
}

impl ModelSource {
    /// The resolved configuration for a frame: as [`ModelSource::resolve`], except that
    /// without `--config` and `--preset` the frame's run directory configuration is used
    /// when the frame is in one.
    pub fn resolve_for_frame(&self, frame: &Path) -> Result<RunConfig> {
        Ok(frame_config(
            frame,
            self.config.as_deref(),
            self.preset.as_deref(),
            &self.set,
        )?)
    }

    /// The resolved configuration.
    pub fn resolve(&self) -> Result<RunConfig> {
        Ok(
            RunConfig::resolve(self.config.as_deref(), self.preset.as_deref(), &self.set)
                .map_err(InputError::from)?,
        )
    }
}

/// Arguments of `polytube energy`.
#[derive(Debug, Args)]
pub struct EnergyArgs {
    /// The model.
    #[command(flatten)]
    pub source: ModelSource,
    /// The frame: plain or extended XYZ with the vertices in the program's order, ring by
    /// ring (docs/model.md); the last frame of a multi-frame file unless --frame K.
    #[arg(long)]
    pub xyz: PathBuf,
    /// Frame number K (from 0) of a multi-frame file.
    #[arg(long)]
    pub frame: Option<usize>,
    /// Also print the forces `[[fx, fy, fz], ...]` in vertex order.
    #[arg(long)]
    pub forces: bool,
}

/// Runs `polytube energy`.
pub fn energy(args: &EnergyArgs) -> Result<()> {
    let cfg = args.source.resolve_for_frame(&args.xyz)?;
    let x = read_positions(&args.xyz, args.frame, &cfg.model)?;
    let out = statics::frame_energy(&cfg, &x, args.forces, &args.xyz)?;
    println!("{}", serde_json::to_string(&out)?);
    Ok(())
}

/// Iterations `polytube minimize` allows by default: a few seconds for N = 20.
pub const MINIMIZE_DEFAULT_STEPS: usize = 50_000;

/// Arguments of `polytube minimize`.
#[derive(Debug, Args)]
pub struct MinimizeArgs {
    /// The model (without --config or --preset, the run directory's config.toml when the
    /// --xyz frame is in one).
    #[command(flatten)]
    pub source: ModelSource,
    /// Start from this frame (default: the reference cylinder).
    #[arg(long)]
    pub xyz: Option<PathBuf>,
    /// Frame number K (from 0) of a multi-frame file.
    #[arg(long)]
    pub frame: Option<usize>,
    /// Converged when every force component is below this, kB·T0/d.
    #[arg(long, default_value_t = 1e-6)]
    pub ftol: f64,
    /// Largest number of iterations (about 60 µs each for N = 20).
    #[arg(long, default_value_t = MINIMIZE_DEFAULT_STEPS)]
    pub max_steps: usize,
    /// Write the minimised frame here (extended XYZ, full precision); only when it
    /// converged.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// When it does not converge, write the last (finite) frame to OUT.unconverged.xyz
    /// (next to --out) instead of nothing.
    #[arg(long, requires = "out")]
    pub write_unconverged: bool,
    /// Replace --out if it exists.
    #[arg(long)]
    pub force: bool,
}

fn check_out(path: &Path, force: bool) -> Result<()> {
    if path.exists() && !force {
        return Err(InputError::new(format!(
            "`{}` exists: pass --force to replace it",
            path.display()
        ))
        .into());
    }
    Ok(())
}

fn minimize_options(ftol: f64, max_steps: usize) -> Result<MinimizeOptions> {
    if !(ftol.is_finite() && ftol > 0.0) {
        return Err(InputError::new(format!("--ftol {ftol}: expected a number > 0")).into());
    }
    Ok(MinimizeOptions {
        ftol,
        max_steps,
        ..MinimizeOptions::default()
    })
}

/// Runs `polytube minimize`.
pub fn minimize_cmd(args: &MinimizeArgs) -> Result<()> {
    use std::io::IsTerminal;
    let cfg = match &args.xyz {
        Some(p) => args.source.resolve_for_frame(p)?,
        None => args.source.resolve()?,
    };
    if let Some(o) = &args.out {
        check_out(o, args.force)?;
        if args.write_unconverged {
            check_out(&unconverged_path(o), args.force)?;
        }
    }
    let opts = minimize_options(args.ftol, args.max_steps)?;
    let ff = ForceField::new(&cfg.model).map_err(|e| InputError::new(e.to_string()))?;
    let mut x = match &args.xyz {
        Some(p) => read_positions(p, args.frame, &cfg.model)?,
        None => ff.lattice().reference.clone(),
    };
    let fixed = ff.lattice().clamped(cfg.dynamics.clamp_rings);
    // Progress on a terminal: every 2 s the iteration and the largest force.
    let tty = std::io::stderr().is_terminal();
    let start = std::time::Instant::now();
    let mut last = start;
    let mut shown = false;
    let mut observe = |steps: usize, fmax: f64| {
        if tty && last.elapsed().as_secs_f64() >= 2.0 {
            last = std::time::Instant::now();
            shown = true;
            eprint!(
                "\rminimize: iteration {steps} of at most {}, largest force {fmax:.3e} (tolerance {:.1e}), {:.0} s   ",
                opts.max_steps,
                opts.ftol,
                start.elapsed().as_secs_f64()
            );
        }
    };
    let rep = polytube_core::minimize::minimize_observed(&ff, &mut x, fixed, &opts, &mut observe);
    if shown {
        eprintln!();
    }
    let finite = x.iter().flatten().all(|v| v.is_finite());
    let out = statics::minimize_json(&cfg, &ff, &rep, &x);
    println!("{}", serde_json::to_string_pretty(&out)?);
    if rep.converged && finite {
        if let Some(o) = &args.out {
            write_positions(o, &ff, &x, fixed)?;
        }
        return Ok(());
    }
    let mut written = String::new();
    if let Some(o) = &args.out {
        if args.write_unconverged && finite {
            let u = unconverged_path(o);
            write_positions(&u, &ff, &x, fixed)?;
            written = format!("; the last frame is in `{}`", u.display());
        } else {
            written = format!(
                "; `{}` not written{}",
                o.display(),
                if finite {
                    " (--write-unconverged writes the last frame to OUT.unconverged.xyz)"
                } else {
                    ""
                }
            );
        }
    }
    if !finite || !rep.max_force.is_finite() {
        anyhow::bail!(
            "minimisation failed after {} iterations: the positions or forces are not finite \
             (a blow-up; start from a better frame, or check the model){written}",
            rep.steps
        );
    }
    anyhow::bail!(
        "not converged after {} iterations: largest force {:.3e} (tolerance {:.1e}); try \
         --max-steps {} or a looser --ftol {}{written}",
        rep.steps,
        rep.max_force,
        args.ftol,
        rep.steps.saturating_mul(10).max(10),
        looser_ftol(rep.max_force)
    )
}

/// Arguments of `polytube ground-state`.
#[derive(Debug, Args)]
pub struct GroundStateArgs {
    /// The model (e.g. `--preset ring --set model.mu_s=2e4`).
    #[command(flatten)]
    pub source: ModelSource,
    /// Random starts besides the systematic ones.
    #[arg(long, default_value_t = 4)]
    pub random: usize,
    /// Seed of the random starts.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Converged when every force component is below this.
    #[arg(long, default_value_t = 1e-6)]
    pub ftol: f64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write `best.xyz` and `candidates.json` into this directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `polytube ground-state`.
pub fn ground_state(args: &GroundStateArgs) -> Result<()> {
    let cfg = args.source.resolve()?;
    let opts = SearchOptions {
        random_starts: args.random,
        seed: args.seed,
        clamp_rings: cfg.dynamics.clamp_rings,
        minimize: minimize_options(args.ftol, 2_000_000)?,
    };
    let gs = search(&cfg.model, &opts).map_err(|e| InputError::new(e.to_string()))?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&gs)?);
    } else {
        print!("{}", statics::ground_state_table(&cfg, &gs));
    }
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create `{}`", dir.display()))?;
        let ff = ForceField::new(&cfg.model).map_err(|e| InputError::new(e.to_string()))?;
        write_positions(
            &dir.join("best.xyz"),
            &ff,
            &gs.best().positions,
            ff.lattice().clamped(opts.clamp_rings),
        )?;
        write_atomic(
            &dir.join("candidates.json"),
            serde_json::to_string_pretty(&gs)?.as_bytes(),
        )?;
    }
    Ok(())
}

/// Arguments of `polytube presets`.
#[derive(Debug, Args)]
pub struct PresetsArgs {
    /// Print this preset's full configuration as TOML, every key's unit and meaning in a
    /// comment (a file that `polytube run` accepts).
    #[arg(long)]
    pub show: Option<String>,
}

/// Runs `polytube presets`.
pub fn presets(args: &PresetsArgs) -> Result<()> {
    if let Some(name) = &args.show {
        let cfg = polytube_io::presets::preset(name).map_err(InputError::from)?;
        print!(
            "{}",
            polytube_io::presets::annotated_toml(&cfg).map_err(InputError::from)?
        );
        return Ok(());
    }
    for p in polytube_io::presets::all() {
        let d = if p.name == polytube_io::presets::DEFAULT_PRESET {
            " (default)"
        } else {
            ""
        };
        println!("{:<18} {}{d}", p.name, p.description);
    }
    Ok(())
}
