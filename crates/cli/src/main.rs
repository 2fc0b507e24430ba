//! polytube: the command-line program. On the `config` branch this is a minimal driver
//! for the configuration, preset and XYZ modules (their unit tests are the point); the
//! full program replaces it at merge.
//!
//! `polytube presets` lists the presets; `polytube config [FILE] [--preset NAME]
//! [--set table.key=value]...` prints the resolved configuration.

// This driver uses only part of the modules' API; the full program uses the rest.
#![allow(dead_code)]

mod config;
mod presets;
mod xyz;

use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("config") => {
            let (mut file, mut preset, mut sets) = (None, None, Vec::new());
            let mut rest = args[1..].iter();
            while let Some(a) = rest.next() {
                match a.as_str() {
                    "--preset" => preset = rest.next().cloned(),
                    "--set" => sets.extend(rest.next().cloned()),
                    _ => file = Some(PathBuf::from(a)),
                }
            }
            let c = config::RunConfig::resolve(file.as_deref(), preset.as_deref(), &sets)?;
            print!("{}", c.to_toml_string()?);
        }
        _ => {
            for p in presets::all() {
                println!("{:<18} {}", p.name, p.description);
            }
        }
    }
    Ok(())
}
