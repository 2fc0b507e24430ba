//! The checkpoint container, one for every snapshot polytube writes: a run directory's
//! `checkpoint.bin` ([`crate::run_files::RunState`]) and the bytes of Python's
//! `Simulation.checkpoint()` and `Ensemble.checkpoint()`.
//!
//! A container is 8 magic bytes that name what it holds, the payload in postcard 1's
//! documented, stable wire format (f64 as their eight little-endian bytes, so a
//! continued simulation goes on bit for bit), and the FNV-1a hash of the payload (u64,
//! little endian), so a cut or altered checkpoint is refused:
//!
//! | magic | payload |
//! | --- | --- |
//! | `PTUBECK2` | a run directory's [`crate::run_files::RunState`] |
//! | `PTUBSIM2` ([`SIMULATION`]) | one simulation's core `Checkpoint` |
//! | `PTUBENS2` ([`ENSEMBLE`]) | an ensemble's `Checkpoint`s, in replica order |
//!
//! Older checkpoints are still read: a run state in bincode 1 behind `PTUBECK1`
//! ([`crate::run_files`]), and the first bytes of Python's checkpoints ([`python_v1`]).

use crate::fsio::fnv1a;
use serde::de::DeserializeOwned;
use serde::Serialize;

/// The 8 bytes that open a container.
pub type Magic = [u8; 8];

/// The magic of one simulation's checkpoint (Python's `Simulation.checkpoint()`).
pub const SIMULATION: &Magic = b"PTUBSIM2";

/// The magic of an ensemble's checkpoints (Python's `Ensemble.checkpoint()`).
pub const ENSEMBLE: &Magic = b"PTUBENS2";

/// Why bytes are not a container of the kinds asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum OpenError {
    /// Too short, or opened by another magic.
    #[error("not a polytube checkpoint")]
    NotACheckpoint,
    /// The payload's hash does not match: cut or altered.
    #[error("checksum mismatch")]
    Checksum,
}

/// Why a container's payload does not decode.
#[derive(Debug, thiserror::Error)]
pub enum PayloadError {
    /// Not a value of the type.
    #[error(transparent)]
    Decode(#[from] postcard::Error),
    /// A value, with bytes after it.
    #[error("{0} bytes after the state")]
    Trailing(usize),
}

/// `value` in a container opened by `magic`.
pub fn seal<T: Serialize + ?Sized>(magic: &Magic, value: &T) -> Result<Vec<u8>, postcard::Error> {
    let payload = postcard::to_stdvec(value)?;
    let mut out = Vec::with_capacity(payload.len() + 16);
    out.extend_from_slice(magic);
    out.extend_from_slice(&payload);
    out.extend_from_slice(&fnv1a(&payload).to_le_bytes());
    Ok(out)
}

/// The magic and the payload of a container opened by one of `magics`, after checking the
/// payload's hash.
pub fn open<'a>(bytes: &'a [u8], magics: &[&Magic]) -> Result<(Magic, &'a [u8]), OpenError> {
    let magic: Magic = match bytes.get(..8) {
        Some(m) if bytes.len() >= 16 => m.try_into().expect("8 bytes"),
        _ => return Err(OpenError::NotACheckpoint),
    };
    if !magics.contains(&&magic) {
        return Err(OpenError::NotACheckpoint);
    }
    let (payload, tail) = bytes[8..].split_at(bytes.len() - 16);
    let hash = u64::from_le_bytes(tail.try_into().expect("8 bytes"));
    if fnv1a(payload) != hash {
        return Err(OpenError::Checksum);
    }
    Ok((magic, payload))
}

/// The value a postcard payload holds, the whole payload.
pub fn from_payload<T: DeserializeOwned>(payload: &[u8]) -> Result<T, PayloadError> {
    let (value, rest) = postcard::take_from_bytes::<T>(payload)?;
    if !rest.is_empty() {
        return Err(PayloadError::Trailing(rest.len()));
    }
    Ok(value)
}

/// The first format of Python's checkpoints (`CHECKPOINT_VERSION` 1), still read: a
/// 32-byte header and a bincode 1 payload. All integers little-endian:
///
/// | offset | size | content |
/// | --- | --- | --- |
/// | 0 | 8 | magic `b"PTPYCKPT"` |
/// | 8 | 4 | header version, 1 (u32) |
/// | 12 | 4 | kind: [`KIND_SIMULATION`](python_v1::KIND_SIMULATION) or [`KIND_ENSEMBLE`](python_v1::KIND_ENSEMBLE) (u32) |
/// | 16 | 8 | payload length in bytes (u64) |
/// | 24 | 8 | FNV-1a 64 of the payload (u64) |
/// | 32 | … | payload: bincode 1 (default options) of one `Checkpoint` (simulation) or a `Vec<Checkpoint>` (ensemble, replica order) |
pub mod python_v1 {
    use crate::fsio::fnv1a;
    use polytube_core::Checkpoint;

    /// The magic bytes that open it.
    pub const MAGIC: &[u8; 8] = b"PTPYCKPT";

    /// Kind of a checkpoint of one `Simulation`.
    pub const KIND_SIMULATION: u32 = 1;

    /// Kind of a checkpoint of an `Ensemble`.
    pub const KIND_ENSEMBLE: u32 = 2;

    const VERSION: u32 = 1;
    const HEADER: usize = 32;

    /// Whether `bytes` open with this format's magic.
    pub fn is(bytes: &[u8]) -> bool {
        bytes.starts_with(MAGIC)
    }

    /// "a Simulation", "an Ensemble".
    pub fn kind_name(kind: u32) -> String {
        match kind {
            KIND_SIMULATION => "a Simulation".into(),
            KIND_ENSEMBLE => "an Ensemble".into(),
            k => format!("kind {k}"),
        }
    }

    fn payload(bytes: &[u8], kind: u32) -> Result<&[u8], String> {
        if bytes.len() < HEADER || !is(bytes) {
            return Err("not a polytube checkpoint (bad magic bytes)".into());
        }
        let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"));
        let long = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"));
        if word(8) != VERSION {
            return Err(format!(
                "header version {}; this build reads version {VERSION}",
                word(8)
            ));
        }
        if word(12) != kind {
            return Err(format!(
                "a checkpoint of {}, expected one of {}",
                kind_name(word(12)),
                kind_name(kind)
            ));
        }
        let payload = &bytes[HEADER..];
        if payload.len() as u64 != long(16) {
            return Err(format!(
                "{} bytes of payload, the header says {} (truncated?)",
                payload.len(),
                long(16)
            ));
        }
        if fnv1a(payload) != long(24) {
            return Err("checksum mismatch (corrupt)".into());
        }
        Ok(payload)
    }

    fn decode<T: serde::de::DeserializeOwned>(bytes: &[u8], kind: u32) -> Result<T, String> {
        bincode::deserialize(payload(bytes, kind)?)
            .map_err(|e| format!("cannot decode the payload: {e}"))
    }

    /// One simulation's checkpoint; an error is a one-line reason.
    pub fn simulation(bytes: &[u8]) -> Result<Checkpoint, String> {
        decode(bytes, KIND_SIMULATION)
    }

    /// An ensemble's checkpoints; an error is a one-line reason.
    pub fn ensemble(bytes: &[u8]) -> Result<Vec<Checkpoint>, String> {
        decode(bytes, KIND_ENSEMBLE)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sealed_value_opens_and_a_cut_one_does_not() {
        let bytes = seal(SIMULATION, &vec![1.5f64, -2.0]).unwrap();
        let (magic, payload) = open(&bytes, &[SIMULATION, ENSEMBLE]).unwrap();
        assert_eq!(&magic, SIMULATION);
        assert_eq!(from_payload::<Vec<f64>>(payload).unwrap(), vec![1.5, -2.0]);
        assert_eq!(
            open(&bytes[..bytes.len() - 1], &[SIMULATION]),
            Err(OpenError::Checksum)
        );
        assert_eq!(open(&bytes, &[ENSEMBLE]), Err(OpenError::NotACheckpoint));
        assert_eq!(open(b"", &[SIMULATION]), Err(OpenError::NotACheckpoint));
        assert!(matches!(
            from_payload::<f64>(payload),
            Err(PayloadError::Trailing(_))
        ));
    }

    #[test]
    fn the_first_python_format_still_reads() {
        use polytube_core::params::{DynamicsParams, ModelParams};
        use polytube_core::Simulation;
        let model = ModelParams {
            n: 2,
            p: 5,
            ..ModelParams::default()
        };
        let mut sim = Simulation::new(&model, &DynamicsParams::default(), 0, None).unwrap();
        sim.step().unwrap();
        let cp = sim.checkpoint();
        let payload = bincode::serialize(&cp).unwrap();
        let mut bytes = python_v1::MAGIC.to_vec();
        bytes.extend_from_slice(&1u32.to_le_bytes());
        bytes.extend_from_slice(&python_v1::KIND_SIMULATION.to_le_bytes());
        bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&fnv1a(&payload).to_le_bytes());
        bytes.extend_from_slice(&payload);
        let back = python_v1::simulation(&bytes).unwrap();
        assert_eq!(
            postcard::to_stdvec(&back).unwrap(),
            postcard::to_stdvec(&cp).unwrap()
        );
        let e = python_v1::ensemble(&bytes).unwrap_err();
        assert!(e.contains("expected one of an Ensemble"), "{e}");
        let e = python_v1::simulation(&bytes[..bytes.len() - 3]).unwrap_err();
        assert!(e.contains("truncated"), "{e}");
    }
}
