//! The state that continues a run bit for bit ([`Checkpoint`]), its binary layout and its
//! format numbers; [`crate::Simulation::checkpoint`] and [`crate::Ensemble::checkpoint`]
//! write one, [`crate::Simulation::from_checkpoint`] continues it.

use crate::error::DynamicsError;
use crate::noise::NoiseRng;
use crate::params::{DynamicsParams, IntegratorKind, ModelParams, Precision};
use crate::vec3::V3;
use serde::{Deserialize, Serialize};

/// Everything needed to continue a run bit for bit.
///
/// Its binary encoding is the fields in order; with a format that has later parameters
/// ([`CHECKPOINT_FORMAT_LATER`], [`CHECKPOINT_FORMAT_MIXED_LATER`]) they are followed by
/// the model's later parameters that are not 0 ([`ModelParams::later_values`]: key and
/// value), which the binary encoding of [`ModelParams`] leaves out.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// Format version of this struct ([`checkpoint_format`]): [`CHECKPOINT_FORMAT`], or
    /// [`CHECKPOINT_FORMAT_MIXED`] for a run in mixed precision (the same fields; the
    /// binary encoding of [`DynamicsParams`] leaves its precision out, so the format number
    /// carries it); [`CHECKPOINT_FORMAT_LATER`] or [`CHECKPOINT_FORMAT_MIXED_LATER`] when
    /// the model has a later parameter that is not 0.
    pub format: u32,
    /// The model.
    pub model: ModelParams,
    /// The dynamics.
    pub dynamics: DynamicsParams,
    /// Replica index (selects the noise stream).
    pub replica: u64,
    /// Steps taken.
    pub step: u64,
    /// Positions.
    pub x: Vec<V3>,
    /// Velocities.
    pub v: Vec<V3>,
    /// The noise force Γn+1 waiting for the next step (bbk only; empty otherwise).
    pub pending: Vec<V3>,
    /// The noise stream.
    pub rng: NoiseRng,
}

/// The names of [`Checkpoint`]'s fields in its encoding, the later parameters last.
const CHECKPOINT_FIELDS: [&str; 10] = [
    "format", "model", "dynamics", "replica", "step", "x", "v", "pending", "rng", "later",
];

/// Whether a checkpoint of format `format` carries the list of later parameters.
fn has_later(format: u32) -> bool {
    matches!(
        format,
        CHECKPOINT_FORMAT_LATER | CHECKPOINT_FORMAT_MIXED_LATER
    )
}

impl Serialize for Checkpoint {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let later = has_later(self.format);
        let mut st = s.serialize_struct("Checkpoint", 9 + usize::from(later))?;
        st.serialize_field("format", &self.format)?;
        st.serialize_field("model", &self.model)?;
        st.serialize_field("dynamics", &self.dynamics)?;
        st.serialize_field("replica", &self.replica)?;
        st.serialize_field("step", &self.step)?;
        st.serialize_field("x", &self.x)?;
        st.serialize_field("v", &self.v)?;
        st.serialize_field("pending", &self.pending)?;
        st.serialize_field("rng", &self.rng)?;
        if later {
            st.serialize_field("later", &self.model.later_values())?;
        }
        st.end()
    }
}

impl<'de> Deserialize<'de> for Checkpoint {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Checkpoint, D::Error> {
        d.deserialize_struct("Checkpoint", &CHECKPOINT_FIELDS, CheckpointVisitor)
    }
}

struct CheckpointVisitor;

impl<'de> serde::de::Visitor<'de> for CheckpointVisitor {
    type Value = Checkpoint;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a checkpoint")
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Checkpoint, A::Error> {
        fn next<'de, A: serde::de::SeqAccess<'de>, T: Deserialize<'de>>(
            seq: &mut A,
            i: usize,
        ) -> Result<T, A::Error> {
            seq.next_element()?
                .ok_or_else(|| serde::de::Error::invalid_length(i, &"a checkpoint"))
        }
        let format: u32 = next(&mut seq, 0)?;
        let mut model: ModelParams = next(&mut seq, 1)?;
        let mut dynamics: DynamicsParams = next(&mut seq, 2)?;
        let (replica, step) = (next(&mut seq, 3)?, next(&mut seq, 4)?);
        let (x, v, pending) = (next(&mut seq, 5)?, next(&mut seq, 6)?, next(&mut seq, 7)?);
        let rng = next(&mut seq, 8)?;
        if has_later(format) {
            let later: Vec<(String, f64)> = next(&mut seq, 9)?;
            for (key, value) in later {
                model
                    .set_later(&key, value)
                    .map_err(serde::de::Error::custom)?;
            }
        }
        if matches!(
            format,
            CHECKPOINT_FORMAT_MIXED | CHECKPOINT_FORMAT_MIXED_LATER
        ) {
            dynamics.precision = Precision::Mixed;
        }
        Ok(Checkpoint {
            format,
            model,
            dynamics,
            replica,
            step,
            x,
            v,
            pending,
            rng,
        })
    }
}

/// The format number a checkpoint of a run of `model` in `precision` carries.
pub fn checkpoint_format(precision: Precision, model: &ModelParams) -> u32 {
    match (precision, model.later_values().is_empty()) {
        (Precision::F64, true) => CHECKPOINT_FORMAT,
        (Precision::Mixed, true) => CHECKPOINT_FORMAT_MIXED,
        (Precision::F64, false) => CHECKPOINT_FORMAT_LATER,
        (Precision::Mixed, false) => CHECKPOINT_FORMAT_MIXED_LATER,
    }
}

impl Checkpoint {
    /// Checks the fields against each other, before anything is built from them: the
    /// format (and its agreement with the precision), the parameters' ranges, the lengths
    /// of `x`, `v` and `pending` against the
    /// lattice of the model (`pending` holds one noise vector per vertex for bbk and is
    /// empty otherwise), finite numbers, a noise stream that is not the all-zero state
    /// (which xoshiro never leaves) and `step ≤ dynamics.steps`.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        let expected = checkpoint_format(self.dynamics.precision, &self.model);
        if self.format != expected {
            return Err(DynamicsError::Format {
                found: self.format,
                expected,
            });
        }
        self.model.validate()?;
        self.dynamics.validate(&self.model)?;
        let bad = |m: String| Err(DynamicsError::Checkpoint(m));
        let nv = self.model.vertex_count();
        for (name, list) in [("x", &self.x), ("v", &self.v)] {
            if list.len() != nv {
                return bad(format!(
                    "{name} has {} vertices, the lattice {nv}",
                    list.len()
                ));
            }
        }
        let want = if self.dynamics.integrator == IntegratorKind::Bbk {
            nv
        } else {
            0
        };
        if self.pending.len() != want {
            return bad(format!(
                "pending noise has {} vectors, the {} integrator {want}",
                self.pending.len(),
                self.dynamics.integrator.name()
            ));
        }
        for (name, list) in [("x", &self.x), ("v", &self.v), ("pending", &self.pending)] {
            if let Some(i) = list.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
                return bad(format!("{name}[{i}] is not finite"));
            }
        }
        let mut probe = self.rng.clone();
        if (0..4).all(|_| rand_core::RngCore::next_u64(&mut probe) == 0) {
            return bad("the noise stream is in the all-zero state".to_string());
        }
        if self.step > self.dynamics.steps {
            return bad(format!(
                "step {} is past dynamics.steps = {}",
                self.step, self.dynamics.steps
            ));
        }
        Ok(())
    }
}

/// The checkpoint format this build writes and reads.
pub const CHECKPOINT_FORMAT: u32 = 1;

/// The format of a checkpoint of a run in mixed precision: [`CHECKPOINT_FORMAT`]'s fields.
pub const CHECKPOINT_FORMAT_MIXED: u32 = 2;

/// The format of a checkpoint in double precision whose model has a later parameter that is
/// not 0: [`CHECKPOINT_FORMAT`]'s fields, then the list of later parameters.
pub const CHECKPOINT_FORMAT_LATER: u32 = 3;

/// [`CHECKPOINT_FORMAT_LATER`] for a run in mixed precision.
pub const CHECKPOINT_FORMAT_MIXED_LATER: u32 = 4;
