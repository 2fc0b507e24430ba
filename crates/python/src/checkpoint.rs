//! The bytes of `Simulation.checkpoint()` and `Ensemble.checkpoint()`: the core's
//! [`Checkpoint`]s behind a small versioned header of this module's own.
//!
//! Layout (all integers little-endian):
//!
//! | offset | size | content |
//! | --- | --- | --- |
//! | 0 | 8 | magic `b"PTPYCKPT"` |
//! | 8 | 4 | header version, [`VERSION`] (u32) |
//! | 12 | 4 | kind: [`KIND_SIMULATION`] or [`KIND_ENSEMBLE`] (u32) |
//! | 16 | 8 | payload length in bytes (u64) |
//! | 24 | 8 | FNV-1a 64 of the payload (u64) |
//! | 32 | … | payload: bincode 1 (default options) of one `Checkpoint` (simulation) or a `Vec<Checkpoint>` (ensemble, replica order) |
//!
//! Each `Checkpoint` carries the core's own format number, which
//! `Simulation::from_checkpoint` checks. This format is for Python's in-memory
//! snapshots (and files a user writes them to); the run directories' checkpoint files
//! belong to the CLI (later the io crate) and are not read here.

use crate::convert::bad;
use polytube_core::Checkpoint;
use pyo3::PyResult;

/// The magic bytes that open a checkpoint.
pub const MAGIC: &[u8; 8] = b"PTPYCKPT";

/// The header version this build writes and reads.
pub const VERSION: u32 = 1;

/// Kind of a checkpoint of one `Simulation`.
pub const KIND_SIMULATION: u32 = 1;

/// Kind of a checkpoint of an `Ensemble`.
pub const KIND_ENSEMBLE: u32 = 2;

const HEADER: usize = 32;

/// FNV-1a, 64 bits.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn wrap(kind: u32, payload: Vec<u8>) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&kind.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&fnv1a(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

fn kind_name(kind: u32) -> String {
    match kind {
        KIND_SIMULATION => "a Simulation".into(),
        KIND_ENSEMBLE => "an Ensemble".into(),
        k => format!("kind {k}"),
    }
}

fn unwrap(bytes: &[u8], kind: u32) -> PyResult<&[u8]> {
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"));
    let long = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"));
    if bytes.len() < HEADER || &bytes[..8] != MAGIC {
        return Err(bad(
            "checkpoint: not a polytube checkpoint (bad magic bytes)",
        ));
    }
    if word(8) != VERSION {
        return Err(bad(format!(
            "checkpoint: header version {}; this build reads version {VERSION}",
            word(8)
        )));
    }
    if word(12) != kind {
        return Err(bad(format!(
            "checkpoint: a checkpoint of {}, expected one of {}",
            kind_name(word(12)),
            kind_name(kind)
        )));
    }
    let payload = &bytes[HEADER..];
    if payload.len() as u64 != long(16) {
        return Err(bad(format!(
            "checkpoint: {} bytes of payload, the header says {} (truncated?)",
            payload.len(),
            long(16)
        )));
    }
    if fnv1a(payload) != long(24) {
        return Err(bad("checkpoint: checksum mismatch (corrupt)"));
    }
    Ok(payload)
}

fn decode_err(e: bincode::Error) -> pyo3::PyErr {
    bad(format!("checkpoint: cannot decode the payload: {e}"))
}

/// The bytes of one simulation's checkpoint.
pub fn encode_one(cp: &Checkpoint) -> Vec<u8> {
    wrap(
        KIND_SIMULATION,
        bincode::serialize(cp).expect("a checkpoint serialises"),
    )
}

/// One simulation's checkpoint from its bytes.
pub fn decode_one(bytes: &[u8]) -> PyResult<Checkpoint> {
    bincode::deserialize(unwrap(bytes, KIND_SIMULATION)?).map_err(decode_err)
}

/// The bytes of an ensemble's checkpoints, in replica order.
pub fn encode_many(cps: &[Checkpoint]) -> Vec<u8> {
    wrap(
        KIND_ENSEMBLE,
        bincode::serialize(cps).expect("checkpoints serialise"),
    )
}

/// An ensemble's checkpoints from their bytes.
pub fn decode_many(bytes: &[u8]) -> PyResult<Vec<Checkpoint>> {
    bincode::deserialize(unwrap(bytes, KIND_ENSEMBLE)?).map_err(decode_err)
}
