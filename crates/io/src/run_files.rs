//! The files of a run directory: their names, the checkpoint format and the header of
//! the time series.
//!
//! A checkpoint file is the [`crate::checkpoint`] container of a [`RunState`]: an 8-byte
//! magic that names its format, the payload and the FNV-1a hash of the payload (little
//! endian), so a cut or altered file is refused. Written: `PTUBECK2` for a run without a
//! bias, the payload in postcard 1's documented, stable wire format (f64 as their eight
//! little-endian bytes, so a resumed run continues bit for bit); `PTUBECK3` for a run
//! under a `[bias]`, the same payload followed by the bias's `BiasParams` (its kind, k and
//! φ0), so that `--resume` refuses a changed restraint. A `PTUBECK2` file reads as a run
//! without a bias. Still read: `PTUBECK1`, the payload in bincode 1 (checkpoints of
//! earlier versions resume, as runs without a bias). A golden test pins the bytes of a
//! known state, so a dependency that changed the encoding would fail it.

use crate::checkpoint::{self, OpenError, PayloadError};
use anyhow::{anyhow, Context, Result};
use polytube_core::bias::BiasParams;
use polytube_core::dynamics::Checkpoint;
use polytube_core::energy::EnergyTerms;
use polytube_core::ModelParams;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Magic bytes that open a checkpoint file of a run without a bias (postcard 1).
const MAGIC: &[u8; 8] = b"PTUBECK2";

/// Magic bytes that open a checkpoint file of a run under a bias: the payload of
/// [`MAGIC`] followed by the [`BiasParams`].
const MAGIC_BIASED: &[u8; 8] = b"PTUBECK3";

/// Magic bytes of the first format (bincode 1), still read.
const MAGIC_V1: &[u8; 8] = b"PTUBECK1";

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
    /// The first defined unwrapped azimuth of the run: φ of the first time-series row
    /// whose ρ is at least [`PHI_MIN_RHO`] (`None` while the end has not left the axis).
    /// Checkpoints written before this rule hold the φ of the first row instead, whatever
    /// its ρ; they resume all the same, and a resumed run reads the value from the rows of
    /// `timeseries.csv` when it can.
    pub phi_first: Option<f64>,
    /// Sum and count of the kinetic temperatures of the rows written, for the summary.
    pub tkin: (f64, u64),
    /// The bias the run is under (`None`: no `[bias]`, or `kind = "none"`). Not part of
    /// the payload of a `PTUBECK2` file: [`RunState::encode`] writes it after the state,
    /// behind `PTUBECK3`, so that a run without a bias keeps its bytes.
    #[serde(skip)]
    pub bias: Option<BiasParams>,
}

impl RunState {
    /// Encodes as magic, postcard payload, FNV-1a hash of the payload: `PTUBECK2` and the
    /// state without a bias, `PTUBECK3` and the state followed by its bias with one.
    pub fn encode(&self) -> Result<Vec<u8>> {
        match &self.bias {
            None => checkpoint::seal(MAGIC, self),
            Some(b) => checkpoint::seal(MAGIC_BIASED, &(self, b)),
        }
        .context("cannot encode the checkpoint")
    }

    /// Decodes what [`RunState::encode`] wrote; an error names the file if it is not a
    /// checkpoint or is corrupt.
    pub fn decode(bytes: &[u8], origin: &Path) -> Result<RunState> {
        let o = origin.display();
        let (magic, payload) =
            checkpoint::open(bytes, &[MAGIC, MAGIC_BIASED, MAGIC_V1]).map_err(|e| match e {
                OpenError::NotACheckpoint => anyhow!("`{o}` is not a polytube checkpoint"),
                OpenError::Checksum => anyhow!("`{o}` is corrupt (checksum mismatch)"),
            })?;
        if &magic == MAGIC_V1 {
            return bincode::deserialize(payload)
                .with_context(|| format!("`{o}` cannot be decoded"));
        }
        let cannot = |e| match e {
            PayloadError::Decode(e) => {
                anyhow::Error::new(e).context(format!("`{o}` cannot be decoded"))
            }
            PayloadError::Trailing(n) => {
                anyhow!("`{o}` cannot be decoded: {n} bytes after the state")
            }
        };
        if &magic == MAGIC_BIASED {
            let (mut state, bias): (RunState, BiasParams) =
                checkpoint::from_payload(payload).map_err(cannot)?;
            state.bias = Some(bias);
            return Ok(state);
        }
        checkpoint::from_payload(payload).map_err(cannot)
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

/// The distance ρ of the end point from the axis, in d, below which its azimuth φ is
/// undefined. From the straight cylinder the end sits on the axis to rounding (ρ ≈ 1e-16 d),
/// and φ = atan2(Y, X) of that rounding noise means nothing: the summary's Δφ
/// (`phi_change`) starts from the first time-series row with ρ ≥ this, and `analyze` warns
/// about rows below it. The `phi` column of `timeseries.csv` is written for every row
/// (unwrapped through them all), so it is meaningless while ρ is below this.
pub const PHI_MIN_RHO: f64 = 1e-6;

/// The header of `timeseries.csv` of a run of `model`: the energy columns are the terms
/// listed for it ([`EnergyTerms::listed`]) and `total`.
pub fn timeseries_header(model: &ModelParams) -> String {
    let mut h = String::from("step,time");
    for k in EnergyTerms::listed_keys(model) {
        h.push(',');
        h.push_str(k);
    }
    h.push_str(",T_kin,X,Y,Z,phi,rho\n");
    h
}

/// Whether `line` (without its newline) is a header [`timeseries_header`] writes for some
/// model, with or without the `bias` column: every term listed always, each term listed
/// only when on present or not, in the table's order.
pub fn is_timeseries_header(line: &str) -> bool {
    let line = line.strip_suffix(",bias").unwrap_or(line);
    let Some(energies) = line
        .strip_prefix("step,time,")
        .and_then(|l| l.strip_suffix(",T_kin,X,Y,Z,phi,rho"))
    else {
        return false;
    };
    let mut cols = energies.split(',').peekable();
    for t in polytube_core::Term::ALL {
        let here = cols.peek() == Some(&t.key());
        match t.info().listed {
            polytube_core::energy::Listed::Always if !here => return false,
            _ if here => {
                cols.next();
            }
            _ => {}
        }
    }
    cols.next() == Some("total") && cols.next().is_none()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fsio::fnv1a;
    use polytube_core::{DynamicsParams, ModelParams, Simulation};

    fn state() -> RunState {
        let model = ModelParams {
            n: 1,
            p: 5,
            ..ModelParams::default()
        };
        let dynamics = DynamicsParams {
            t: 3.0,
            seed: 7,
            ..DynamicsParams::default()
        };
        let mut sim = Simulation::new(&model, &dynamics, 2, None).unwrap();
        for _ in 0..10 {
            sim.step().unwrap();
        }
        RunState {
            sim: sim.checkpoint(),
            trajectory_len: 1234,
            timeseries_len: 5678,
            phi_last: Some(-0.25),
            phi_first: None,
            tkin: (29.5, 10),
            bias: None,
        }
    }

    fn same(a: &RunState, b: &RunState) {
        assert_eq!(
            postcard::to_stdvec(a).unwrap(),
            postcard::to_stdvec(b).unwrap()
        );
    }

    #[test]
    fn a_later_parameter_is_carried_by_the_checkpoint_and_only_when_not_zero() {
        use polytube_core::dynamics::{
            CHECKPOINT_FORMAT, CHECKPOINT_FORMAT_LATER, CHECKPOINT_FORMAT_MIXED_LATER,
        };
        let base = state();
        assert_eq!(base.sim.format, CHECKPOINT_FORMAT);
        for (precision, format) in [
            (polytube_core::Precision::F64, CHECKPOINT_FORMAT_LATER),
            (
                polytube_core::Precision::Mixed,
                CHECKPOINT_FORMAT_MIXED_LATER,
            ),
        ] {
            let model = ModelParams {
                mu_l: 12.5,
                ..base.sim.model.clone()
            };
            let mut d = base.sim.dynamics.clone();
            d.precision = precision;
            let mut sim = Simulation::new(&model, &d, 2, None).unwrap();
            sim.run(5).unwrap();
            let s = RunState {
                sim: sim.checkpoint(),
                ..base.clone()
            };
            assert_eq!(s.sim.format, format);
            let back = RunState::decode(&s.encode().unwrap(), Path::new("c")).unwrap();
            assert_eq!(back.sim, s.sim);
            assert_eq!(back.sim.model.mu_l, 12.5);
            back.sim.validate().unwrap();
            // Continued from the checkpoint, the run is the uninterrupted one.
            let mut resumed = Simulation::from_checkpoint(back.sim).unwrap();
            resumed.run(5).unwrap();
            sim.run(5).unwrap();
            assert_eq!(resumed.positions(), sim.positions());
        }
        // The time series has the term's column only where it is on.
        let on = ModelParams {
            mu_l: 1.0,
            ..ModelParams::default()
        };
        assert!(!timeseries_header(&ModelParams::default()).contains("lateral"));
        for m in [&ModelParams::default(), &on] {
            let h = timeseries_header(m);
            assert!(is_timeseries_header(h.trim_end()), "{h}");
            assert!(is_timeseries_header(&h.replace('\n', ",bias")), "{h}");
            assert!(!is_timeseries_header(&h.replace(",coop", "")), "{h}");
            assert!(
                !is_timeseries_header(&h.replace(",total", ",total,x")),
                "{h}"
            );
        }
        assert!(timeseries_header(&on).contains(",coop,lateral,total,"));
    }

    #[test]
    fn the_start_number_is_carried_by_the_checkpoint_and_only_when_not_zero() {
        use polytube_core::dynamics::{CHECKPOINT_FORMAT_LATER, CHECKPOINT_FORMAT_MIXED_LATER};
        let base = state();
        for (precision, format) in [
            (polytube_core::Precision::F64, CHECKPOINT_FORMAT_LATER),
            (
                polytube_core::Precision::Mixed,
                CHECKPOINT_FORMAT_MIXED_LATER,
            ),
        ] {
            for mu_l in [0.0, 3.5] {
                let model = ModelParams {
                    start: 2,
                    mu_l,
                    ..base.sim.model.clone()
                };
                let mut d = base.sim.dynamics.clone();
                d.precision = precision;
                let mut sim = Simulation::new(&model, &d, 2, None).unwrap();
                sim.run(5).unwrap();
                let s = RunState {
                    sim: sim.checkpoint(),
                    ..base.clone()
                };
                assert_eq!(s.sim.format, format);
                assert_eq!(s.sim.x.len(), 3 * 5 + 2);
                let back = RunState::decode(&s.encode().unwrap(), Path::new("c")).unwrap();
                assert_eq!(back.sim, s.sim);
                assert_eq!((back.sim.model.start, back.sim.model.mu_l), (2, mu_l));
                back.sim.validate().unwrap();
                let mut resumed = Simulation::from_checkpoint(back.sim.clone()).unwrap();
                resumed.run(5).unwrap();
                sim.run(5).unwrap();
                assert_eq!(resumed.positions(), sim.positions());
                // A checkpoint whose start number does not fit its positions is refused.
                let mut wrong = back.sim;
                wrong.model.start = 1;
                assert!(wrong.validate().is_err());
            }
        }
        // The start number takes no bytes in the model's layout (the list of later
        // parameters carries it), so that a model at S = 0 encodes as it always did.
        let m = ModelParams {
            start: 3,
            ..base.sim.model.clone()
        };
        assert_eq!(
            postcard::to_stdvec(&m).unwrap(),
            postcard::to_stdvec(&base.sim.model).unwrap()
        );
    }

    #[test]
    fn a_mixed_precision_checkpoint_keeps_its_precision_in_the_format_number() {
        let mut s = state();
        let mut d = s.sim.dynamics.clone();
        d.precision = polytube_core::Precision::Mixed;
        let sim = Simulation::new(&s.sim.model, &d, 2, None).unwrap();
        s.sim = sim.checkpoint();
        assert_eq!(
            s.sim.format,
            polytube_core::dynamics::CHECKPOINT_FORMAT_MIXED
        );
        // The payload has the double-precision layout: against the same state of a run
        // in double precision, only the format number differs (one byte).
        let twin = Simulation::new(&s.sim.model, &state().sim.dynamics, 2, None).unwrap();
        let f64_payload = postcard::to_stdvec(&twin.checkpoint()).unwrap();
        let mixed_payload = postcard::to_stdvec(&s.sim).unwrap();
        assert_eq!(f64_payload.len(), mixed_payload.len());
        let differ: Vec<usize> = (0..f64_payload.len())
            .filter(|&i| f64_payload[i] != mixed_payload[i])
            .collect();
        assert_eq!(differ, vec![0]);
        assert_eq!((f64_payload[0], mixed_payload[0]), (1, 2));
        let back = RunState::decode(&s.encode().unwrap(), Path::new("c")).unwrap();
        assert_eq!(back.sim.dynamics.precision, polytube_core::Precision::Mixed);
        assert_eq!(back.sim, s.sim);
        back.sim.validate().unwrap();
        // A format number that disagrees with the precision is refused.
        let mut wrong = back.sim.clone();
        wrong.dynamics.precision = polytube_core::Precision::F64;
        assert!(wrong.validate().unwrap_err().to_string().contains("format"));
    }

    #[test]
    fn checkpoints_round_trip_and_old_ones_still_read() {
        let s = state();
        let bytes = s.encode().unwrap();
        assert_eq!(&bytes[..8], b"PTUBECK2");
        same(&RunState::decode(&bytes, Path::new("c")).unwrap(), &s);
        // A checkpoint of the first format (bincode 1) still decodes to the same state.
        let payload = bincode::serialize(&s).unwrap();
        let mut old = MAGIC_V1.to_vec();
        old.extend_from_slice(&payload);
        old.extend_from_slice(&fnv1a(&payload).to_le_bytes());
        same(&RunState::decode(&old, Path::new("c")).unwrap(), &s);
        // Cut, altered or padded files are refused.
        let e = RunState::decode(&bytes[..bytes.len() - 1], Path::new("c")).unwrap_err();
        assert!(e.to_string().contains("corrupt"), "{e}");
        let mut bad = bytes.clone();
        bad[20] ^= 1;
        assert!(RunState::decode(&bad, Path::new("c")).is_err());
        let mut padded = MAGIC.to_vec();
        let mut payload = postcard::to_stdvec(&s).unwrap();
        payload.push(0);
        padded.extend_from_slice(&payload);
        padded.extend_from_slice(&fnv1a(&payload).to_le_bytes());
        let e = RunState::decode(&padded, Path::new("c")).unwrap_err();
        assert!(e.to_string().contains("after the state"), "{e}");
    }

    #[test]
    fn a_biased_run_keeps_its_bias_and_an_unbiased_one_its_bytes() {
        let mut s = state();
        let plain = s.encode().unwrap();
        assert_eq!(&plain[..8], b"PTUBECK2");
        assert!(RunState::decode(&plain, Path::new("c"))
            .unwrap()
            .bias
            .is_none());
        s.bias = Some(BiasParams {
            k: 40.0,
            phi0: 0.25,
            ..BiasParams::default()
        });
        let biased = s.encode().unwrap();
        assert_eq!(&biased[..8], b"PTUBECK3");
        let back = RunState::decode(&biased, Path::new("c")).unwrap();
        assert_eq!(back.bias, s.bias);
        same(&back, &s);
        // The state's bytes are those of the unbiased file, the bias after them.
        assert_eq!(biased[8..plain.len() - 8], plain[8..plain.len() - 8]);
        let e = RunState::decode(&biased[..biased.len() - 1], Path::new("c")).unwrap_err();
        assert!(e.to_string().contains("corrupt"), "{e}");
    }

    /// The bytes of a known state, pinned: a change of the encoding (a dependency's
    /// upgrade) fails here before it orphans anyone's checkpoints.
    #[test]
    fn the_encoding_of_a_known_state_is_pinned() {
        let bytes = state().encode().unwrap();
        assert_eq!((bytes.len(), fnv1a(&bytes)), (GOLDEN_LEN, GOLDEN_HASH));
    }

    const GOLDEN_LEN: usize = 1278;
    const GOLDEN_HASH: u64 = 12_049_753_721_404_178_915;
}
