//! The files of a run directory: their names, the checkpoint format and the header of
//! the time series.
//!
//! A checkpoint file is the magic `PTUBECK1`, a bincode payload of [`RunState`] and the
//! FNV-1a hash of the payload (little endian), so a cut or altered file is refused.

use crate::fsio::fnv1a;
use anyhow::{bail, Context, Result};
use polytube_core::dynamics::Checkpoint;
use polytube_core::energy::EnergyTerms;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Magic bytes that open a checkpoint file.
const MAGIC: &[u8; 8] = b"PTUBECK1";

/// What a checkpoint file holds: the simulation state and the output state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunState {
    /// The simulation's state.
    pub sim: Checkpoint,
    /// Length of `trajectory.xyz` at this checkpoint, in bytes.
    pub trajectory_len: u64,
    /// Length of `timeseries.csv` at this checkpoint, in bytes.
    pub timeseries_len: u64,
    /// The last unwrapped azimuth written, to continue the unwrapping.
    pub phi_last: Option<f64>,
    /// The first unwrapped azimuth of the run.
    pub phi_first: Option<f64>,
    /// Sum and count of the kinetic temperatures of the rows written, for the summary.
    pub tkin: (f64, u64),
}

impl RunState {
    /// Encodes as magic, bincode payload, FNV-1a hash of the payload.
    pub fn encode(&self) -> Result<Vec<u8>> {
        let payload = bincode::serialize(self).context("cannot encode the checkpoint")?;
        let mut out = Vec::with_capacity(payload.len() + 16);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&payload);
        out.extend_from_slice(&fnv1a(&payload).to_le_bytes());
        Ok(out)
    }

    /// Decodes what [`RunState::encode`] wrote; an error names the file if it is not a
    /// checkpoint or is corrupt.
    pub fn decode(bytes: &[u8], origin: &Path) -> Result<RunState> {
        let o = origin.display();
        if bytes.len() < 16 || &bytes[..8] != MAGIC {
            bail!("`{o}` is not a polytube checkpoint");
        }
        let (payload, tail) = bytes[8..].split_at(bytes.len() - 16);
        let hash = u64::from_le_bytes(tail.try_into().expect("8 bytes"));
        if fnv1a(payload) != hash {
            bail!("`{o}` is corrupt (checksum mismatch)");
        }
        bincode::deserialize(payload).with_context(|| format!("`{o}` cannot be decoded"))
    }

    /// Reads a checkpoint file.
    pub fn read(path: &Path) -> Result<RunState> {
        let bytes =
            std::fs::read(path).with_context(|| format!("cannot read `{}`", path.display()))?;
        RunState::decode(&bytes, path)
    }
}

/// The names of the files of a run directory.
pub mod names {
    /// Fully resolved configuration.
    pub const CONFIG: &str = "config.toml";
    /// Extended XYZ trajectory.
    pub const TRAJECTORY: &str = "trajectory.xyz";
    /// Time series.
    pub const TIMESERIES: &str = "timeseries.csv";
    /// Checkpoint.
    pub const CHECKPOINT: &str = "checkpoint.bin";
    /// Last positions, full precision.
    pub const FINAL: &str = "final.xyz";
    /// Summary of the run.
    pub const SUMMARY: &str = "summary.json";
}

/// The header of `timeseries.csv`.
pub fn timeseries_header() -> String {
    let mut h = String::from("step,time");
    for k in EnergyTerms::KEYS {
        h.push(',');
        h.push_str(k);
    }
    h.push_str(",T_kin,X,Y,Z,phi,rho\n");
    h
}
