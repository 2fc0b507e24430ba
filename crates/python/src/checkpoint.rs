//! The bytes of `Simulation.checkpoint()` and `Ensemble.checkpoint()`: the core's
//! [`Checkpoint`]s in polytube-io's one checkpoint container
//! ([`polytube_io::checkpoint`]): the magic `PTUBSIM2` (one simulation) or `PTUBENS2` (an
//! ensemble, replica order), the postcard payload and its FNV-1a hash.
//!
//! Each `Checkpoint` carries the core's own format number, which
//! `Simulation::from_checkpoint` checks: 1 for a run in `f64`, 2 for one in `mixed`
//! precision, which the number alone records (the run resumes in that precision). The bytes of [`VERSION`] 1 (`PTPYCKPT`, bincode
//! 1), which a user may have written to files, are still read.

use crate::convert::bad;
use polytube_core::Checkpoint;
use polytube_io::checkpoint::{self, python_v1, Magic, OpenError, ENSEMBLE, SIMULATION};
use pyo3::PyResult;
use serde::de::DeserializeOwned;

/// The version of the bytes this build writes (`CHECKPOINT_VERSION`): 1 was the first
/// format, still read; 2 is polytube-io's container.
pub const VERSION: u32 = 2;

fn kind_name(magic: &Magic) -> String {
    python_v1::kind_name(if magic == SIMULATION {
        python_v1::KIND_SIMULATION
    } else {
        python_v1::KIND_ENSEMBLE
    })
}

/// The value in the container `bytes` of the kind `magic` (the other kind: `other`).
fn decode<T: DeserializeOwned>(bytes: &[u8], magic: &Magic, other: &Magic) -> PyResult<T> {
    let fail = |why: String| bad(format!("checkpoint: {why}"));
    match checkpoint::open(bytes, &[magic, other]) {
        Ok((m, _)) if &m != magic => Err(fail(format!(
            "a checkpoint of {}, expected one of {}",
            kind_name(&m),
            kind_name(magic)
        ))),
        Ok((_, payload)) => checkpoint::from_payload(payload)
            .map_err(|e| fail(format!("cannot decode the payload: {e}"))),
        Err(OpenError::NotACheckpoint) => {
            Err(fail("not a polytube checkpoint (bad magic bytes)".into()))
        }
        Err(OpenError::Checksum) => Err(fail("checksum mismatch (corrupt or truncated)".into())),
    }
}

/// The bytes of one simulation's checkpoint.
pub fn encode_one(cp: &Checkpoint) -> Vec<u8> {
    checkpoint::seal(SIMULATION, cp).expect("a checkpoint serialises")
}

/// One simulation's checkpoint from its bytes (of either version).
pub fn decode_one(bytes: &[u8]) -> PyResult<Checkpoint> {
    if python_v1::is(bytes) {
        return python_v1::simulation(bytes).map_err(|e| bad(format!("checkpoint: {e}")));
    }
    decode(bytes, SIMULATION, ENSEMBLE)
}

/// The bytes of an ensemble's checkpoints, in replica order.
pub fn encode_many(cps: &[Checkpoint]) -> Vec<u8> {
    checkpoint::seal(ENSEMBLE, cps).expect("checkpoints serialise")
}

/// An ensemble's checkpoints from their bytes (of either version).
pub fn decode_many(bytes: &[u8]) -> PyResult<Vec<Checkpoint>> {
    if python_v1::is(bytes) {
        return python_v1::ensemble(bytes).map_err(|e| bad(format!("checkpoint: {e}")));
    }
    decode(bytes, ENSEMBLE, SIMULATION)
}
