//! Model and dynamics parameters (docs/configuration.md), with their defaults and validation.
//!
//! Every field is in the units of docs/model.md: lengths in d, energies in kB·T0, masses in m,
//! time in τ. The structs derive serde with `deny_unknown_fields`, so any format the
//! caller chooses (the CLI reads TOML) rejects misspelt keys; every field has a default,
//! so an empty table is valid. The real-valued parameters of the model are listed once, in
//! [`REAL_PARAMS`] (key, range, field), from which `validate`, the configuration's keys and
//! Python's keywords are derived. To add one: the field with its doc and default, and its
//! row in [`REAL_PARAMS`]; a parameter added after the checkpoint layout was fixed is
//! marked `later` there, kept out of that layout (`#[serde(with = "later")]`) and carried
//! by the checkpoint's list of later parameters.

use serde::{Deserialize, Serialize};

/// How each square of the lattice is split into triangles (docs/model.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, Hash)]
#[serde(rename_all = "lowercase")]
pub enum Diagonals {
    /// Both diagonals in every square: two triangulated meshes (rising and falling), summed.
    /// The only split symmetric under both mirrors; the default.
    #[default]
    Crossed,
    /// Rising diagonal in the lower square of a dimer (even k), falling in the upper one.
    Zigzag,
    /// Rising diagonal in every square: a chiral lattice.
    Uniform,
}

impl Diagonals {
    /// The name used in configuration files.
    pub fn name(self) -> &'static str {
        match self {
            Diagonals::Crossed => "crossed",
            Diagonals::Zigzag => "zigzag",
            Diagonals::Uniform => "uniform",
        }
    }

    /// How many triangulated meshes the split carries (2 for crossed, else 1): the number
    /// of times each bending, hinge and cooperativity term is counted.
    pub fn meshes(self) -> usize {
        match self {
            Diagonals::Crossed => 2,
            _ => 1,
        }
    }
}

/// The lattice and its energy: the `[model]` table of docs/configuration.md, with exactly
/// its names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelParams {
    /// Number of protofilaments P (≥ 5).
    #[serde(rename = "P")]
    pub p: usize,
    /// Number of sections (dimer rings) N (≥ 1); the tube has 2N+1 vertex rings.
    #[serde(rename = "N")]
    pub n: usize,
    /// The helical start number S (0 ≤ S < P, S ≤ 2N): going once around the tube along
    /// the lateral bonds climbs S monomers; with S odd the lattice has a seam
    /// (docs/model.md). Written to a configuration only when it is not 0, so that the
    /// files of the symmetric lattice stay as they were.
    #[serde(with = "later", skip_serializing_if = "later::is_zero")]
    pub start: usize,
    /// How the squares are split into triangles.
    pub diagonals: Diagonals,
    /// Stretching rigidity μs = μs1 = μs2 = μs3 of the B1, B2, B3 edges, in kB·T0/d².
    pub mu_s: f64,
    /// Stretching rigidity μs4 of the B4 diagonals, in kB·T0/d².
    pub mu_s4: f64,
    /// Bending rigidity μb1 across the B1 edges, in kB·T0.
    pub mu_b1: f64,
    /// Bending rigidity μb3 across the B3 edges, in kB·T0.
    pub mu_b3: f64,
    /// Bending rigidity μb4 across the B4 diagonals, in kB·T0.
    pub mu_b4: f64,
    /// Quartic coefficient A of the hinge potential A s⁴ + B s³ + C s², in kB·T0.
    #[serde(rename = "A")]
    pub a: f64,
    /// Cubic coefficient B of the hinge potential, in kB·T0.
    #[serde(rename = "B")]
    pub b: f64,
    /// Quadratic coefficient C of the hinge potential, in kB·T0.
    #[serde(rename = "C")]
    pub c: f64,
    /// Cooperativity μc between consecutive hinges of a protofilament, in kB·T0.
    pub mu_c: f64,
    /// Lateral coupling μl between the hinges of neighbouring protofilaments in one hinge
    /// ring, in kB·T0. Written to a configuration only when it is not 0, so that the
    /// files of a model without it stay as they were.
    #[serde(with = "later", skip_serializing_if = "later::is_zero")]
    pub mu_l: f64,
}

impl Default for ModelParams {
    fn default() -> Self {
        ModelParams {
            p: 13,
            n: 20,
            start: 0,
            diagonals: Diagonals::Crossed,
            mu_s: 4.0e4,
            mu_s4: 1000.0,
            mu_b1: 0.0,
            mu_b3: 1500.0,
            mu_b4: 500.0,
            a: 3350.0,
            b: 2960.0,
            c: 290.0,
            mu_c: 50.0,
            mu_l: 0.0,
        }
    }
}

/// The range a real-valued parameter must lie in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Range {
    /// A finite number ≥ 0.
    NonNegative,
    /// Any finite number.
    Finite,
}

/// One real-valued parameter of `[model]`: its key, its range and its field.
#[derive(Debug, Clone, Copy)]
pub struct RealParam {
    /// The key in the `[model]` table (and Python's keyword).
    pub key: &'static str,
    /// What the value must be.
    pub range: Range,
    /// Its symbol, meaning and unit, in a few words.
    pub note: &'static str,
    /// Whether the parameter came after the checkpoint layout was fixed: kept out of that
    /// layout and written in the checkpoint's list of later parameters when it is not 0.
    pub later: bool,
    /// The value in a parameter set.
    pub get: fn(&ModelParams) -> f64,
    /// The field in a parameter set.
    pub field: fn(&mut ModelParams) -> &mut f64,
}

impl RealParam {
    /// Checks `m`'s value against the range; the error names `model.KEY`.
    pub fn check(&self, m: &ModelParams) -> Result<(), ParamError> {
        let x = (self.get)(m);
        let key = format!("model.{}", self.key);
        match self.range {
            Range::NonNegative => finite_nonneg(x, &key),
            Range::Finite => check(x.is_finite(), &key, x, "a finite number"),
        }
    }

    /// The parameter of key `key`.
    pub fn of(key: &str) -> Option<&'static RealParam> {
        REAL_PARAMS.iter().find(|r| r.key == key)
    }
}

macro_rules! real_params {
    ($($key:literal $field:ident $range:ident $later:literal $note:literal),* $(,)?) => {
        /// The real-valued parameters of `[model]`, in the order of docs/configuration.md.
        pub const REAL_PARAMS: &[RealParam] = &[$(RealParam {
            key: $key,
            range: Range::$range,
            note: $note,
            later: $later,
            get: |m| m.$field,
            field: |m| &mut m.$field,
        }),*];
    };
}

real_params! {
    "mu_s" mu_s NonNegative false
        "μs, stretching rigidity of B1–B3 edges, kB·T0/d²",
    "mu_s4" mu_s4 NonNegative false
        "μs4, stretching rigidity of the B4 diagonals, kB·T0/d²",
    "mu_b1" mu_b1 NonNegative false
        "μb1, bending rigidity across B1 edges, kB·T0",
    "mu_b3" mu_b3 NonNegative false
        "μb3, bending rigidity across B3 edges, kB·T0",
    "mu_b4" mu_b4 NonNegative false
        "μb4, bending rigidity across B4 diagonals, kB·T0",
    "A" a NonNegative false
        "A, quartic coefficient of the hinge potential A s⁴ + B s³ + C s², kB·T0",
    "B" b Finite false
        "B, cubic coefficient of the hinge potential, kB·T0",
    "C" c Finite false
        "C, quadratic coefficient of the hinge potential, kB·T0",
    "mu_c" mu_c NonNegative false
        "μc, cooperativity of consecutive hinges of a protofilament, kB·T0",
    "mu_l" mu_l NonNegative true
        "μl, lateral coupling of the hinges of neighbouring protofilaments in a ring, kB·T0",
}

/// A parameter outside its range: the key (as written in the configuration) and what was
/// expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{key}` = {value}: expected {expected}")]
pub struct ParamError {
    /// The parameter's name in the configuration (`model.P`, `dynamics.dt`, ...).
    pub key: String,
    /// The offending value, as text.
    pub value: String,
    /// What the value must be.
    pub expected: String,
}

fn check(ok: bool, key: &str, value: impl ToString, expected: &str) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        Err(ParamError {
            key: key.to_string(),
            value: value.to_string(),
            expected: expected.to_string(),
        })
    }
}

fn finite_nonneg(x: f64, key: &str) -> Result<(), ParamError> {
    check(x.is_finite() && x >= 0.0, key, x, "a finite number ≥ 0")
}

/// The range of `model.P`, as every message states it.
pub const P_RANGE: &str =
    "an integer from 5 to 1000 (for P ≤ 4 the B3 reference angle 2π/P is 90° or more)";

/// The range of `model.N`, as every message states it.
pub const N_RANGE: &str = "an integer from 1 to 100000";

/// The key of the helical start number in `[model]` (and in a checkpoint's list of
/// later parameters).
pub const START_KEY: &str = "start";

/// The range of `model.start`, as every message states it (with the model's bound where it
/// is known: [`start_range`]).
pub const START_RANGE: &str = "an integer from 0 to P−1 and at most 2N";

/// The range of `model.start` for a lattice of `p` protofilaments and `n` sections.
pub fn start_range(p: usize, n: usize) -> String {
    format!(
        "an integer from 0 to {} (0 ≤ S < P = {p} and S ≤ 2N = {})",
        (p - 1).min(2 * n),
        2 * n
    )
}

impl ModelParams {
    /// Checks every range of docs/configuration.md: P ≥ 5, N ≥ 1, 0 ≤ start < P and
    /// start ≤ 2N, rigidities finite and ≥ 0,
    /// hinge coefficients finite, A ≥ 0 (s is a sine, so the energy is bounded whatever A).
    pub fn validate(&self) -> Result<(), ParamError> {
        check((5..=1000).contains(&self.p), "model.P", self.p, P_RANGE)?;
        check((1..=100_000).contains(&self.n), "model.N", self.n, N_RANGE)?;
        check(
            self.start < self.p && self.start <= 2 * self.n,
            "model.start",
            self.start,
            &start_range(self.p, self.n),
        )?;
        for r in REAL_PARAMS {
            r.check(self)?;
        }
        Ok(())
    }

    /// The keys of the `[model]` table, in the order of docs/configuration.md: `P`, `N`,
    /// `start`, `diagonals`, then [`REAL_PARAMS`].
    pub fn keys() -> impl Iterator<Item = &'static str> {
        ["P", "N", START_KEY, "diagonals"]
            .into_iter()
            .chain(REAL_PARAMS.iter().map(|r| r.key))
    }

    /// The later parameters whose value is not 0, with their values: the real ones
    /// ([`RealParam::later`]) in table order, then the start number ([`START_KEY`]).
    pub fn later_values(&self) -> Vec<(String, f64)> {
        REAL_PARAMS
            .iter()
            .filter(|r| r.later && (r.get)(self) != 0.0)
            .map(|r| (r.key.to_string(), (r.get)(self)))
            .chain((self.start != 0).then(|| (START_KEY.to_string(), self.start as f64)))
            .collect()
    }

    /// Sets the later parameter `key` (one of [`ModelParams::later_values`]'s) to `value`;
    /// an error naming the key when it is not one, or the start number is not a whole
    /// number ≥ 0 (its range is [`ModelParams::validate`]'s).
    pub fn set_later(&mut self, key: &str, value: f64) -> Result<(), String> {
        if key == START_KEY {
            if !(value.fract() == 0.0 && (0.0..=u32::MAX as f64).contains(&value)) {
                return Err(format!(
                    "later parameter `{key}` = {value}: expected {START_RANGE}"
                ));
            }
            self.start = value as usize;
            return Ok(());
        }
        let r = RealParam::of(key)
            .filter(|r| r.later)
            .ok_or_else(|| format!("unknown later parameter `{key}`"))?;
        *(r.field)(self) = value;
        Ok(())
    }

    /// Number of vertices, (2N+1)·P + S.
    pub fn vertex_count(&self) -> usize {
        (2 * self.n + 1) * self.p + self.start
    }
}

/// The binary encoding of a later parameter ([`RealParam::later`], and the start number):
/// nothing, so that the checkpoint layout of the parameters before it stays as it was (the
/// checkpoint carries the value in its list of later parameters); in a configuration file,
/// the value.
pub(crate) mod later {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Whether the value is 0, and so left out of a configuration (in the binary encoding
    /// the parameter takes no bytes either way).
    pub(crate) fn is_zero<T: Default + PartialEq>(x: &T) -> bool {
        *x == T::default()
    }

    pub(crate) fn serialize<T: Serialize, S: Serializer>(x: &T, s: S) -> Result<S::Ok, S::Error> {
        if s.is_human_readable() {
            x.serialize(s)
        } else {
            s.serialize_unit()
        }
    }

    pub(crate) fn deserialize<'de, T: Deserialize<'de> + Default, D: Deserializer<'de>>(
        d: D,
    ) -> Result<T, D::Error> {
        if d.is_human_readable() {
            T::deserialize(d)
        } else {
            <()>::deserialize(d)?;
            Ok(T::default())
        }
    }
}

/// The Langevin integrator (docs/model.md, *Dynamics*).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, Hash)]
#[serde(rename_all = "lowercase")]
pub enum IntegratorKind {
    /// The paper's velocity Verlet with friction and noise (Brünger–Brooks–Karplus form,
    /// Appendix A); runs cool by 1/(1 + γΔt/2).
    #[default]
    Bbk,
    /// Leimkuhler–Matthews BAOAB splitting: exact configurational sampling to O(Δt²).
    Baoab,
    /// Grønbech-Jensen–Farago: correct diffusion and configurational sampling.
    Gjf,
}

impl IntegratorKind {
    /// The name used in configuration files.
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::Bbk => "bbk",
            IntegratorKind::Baoab => "baoab",
            IntegratorKind::Gjf => "gjf",
        }
    }
}

/// The shape a run starts from (at rest). The straight cylinder is a local minimum: from
/// it, confoplexes must nucleate, which strong cooperativity can make too rare to see.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, Hash)]
#[serde(rename_all = "lowercase")]
pub enum InitialShape {
    /// The reference cylinder.
    #[default]
    Cylinder,
    /// Every hinge pulled towards the curved state (full confoplexes).
    Full,
    /// Half of each ring's hinges pulled curved, the same columns in every ring (an arc).
    Arc,
    /// Half of each ring's hinges curved, alternating sides ring by ring (a zigzag).
    Zigzag,
    /// Half of each ring's hinges curved, turning by one column per ring (a helix).
    Helix,
    /// Each hinge pulled by a random fraction of the curved fold (from the run's seed).
    Random,
}

impl InitialShape {
    /// The name used in configuration files.
    pub fn name(self) -> &'static str {
        match self {
            InitialShape::Cylinder => "cylinder",
            InitialShape::Full => "full",
            InitialShape::Arc => "arc",
            InitialShape::Zigzag => "zigzag",
            InitialShape::Helix => "helix",
            InitialShape::Random => "random",
        }
    }
}

/// The arithmetic of the force kernel ([`crate::mixed`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum Precision {
    /// Everything in double precision (the default; the reference).
    #[default]
    F64,
    /// Forces in single precision over twice the lanes; positions, velocities, noise,
    /// integrator and energy sums in double.
    Mixed,
}

impl Precision {
    /// The name used in configuration files: `f64` or `mixed`.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F64 => "f64",
            Precision::Mixed => "mixed",
        }
    }
}

/// In a configuration file, the name. In the binary checkpoints nothing: their layout
/// predates the option, and a checkpoint records its precision in its format number
/// ([`crate::dynamics::Checkpoint::format`]).
impl Serialize for Precision {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if s.is_human_readable() {
            s.serialize_str(self.name())
        } else {
            s.serialize_unit()
        }
    }
}

impl<'de> Deserialize<'de> for Precision {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Precision, D::Error> {
        if !d.is_human_readable() {
            <()>::deserialize(d)?;
            return Ok(Precision::F64);
        }
        let name = String::deserialize(d)?;
        match name.as_str() {
            "f64" => Ok(Precision::F64),
            "mixed" => Ok(Precision::Mixed),
            other => Err(serde::de::Error::invalid_value(
                serde::de::Unexpected::Str(other),
                &"\"f64\" or \"mixed\"",
            )),
        }
    }
}

/// The dynamics: the `[dynamics]` table of docs/configuration.md.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicsParams {
    /// Temperature T in units of T0 (the thermal energy is kB·T = T). 0 runs deterministic.
    #[serde(rename = "T")]
    pub t: f64,
    /// Damping rate γ, in 1/τ (≥ 0; 0 gives Newtonian dynamics).
    pub gamma: f64,
    /// Bead mass m, in units of m (> 0).
    pub m: f64,
    /// Time step Δt, in τ (> 0).
    pub dt: f64,
    /// Which integrator advances the beads.
    pub integrator: IntegratorKind,
    /// Seed of the noise stream; a run is a function of its seed alone.
    pub seed: u64,
    /// Rings held at their reference positions, from ring 0 up (0 = free tube; ≤ 2N+1).
    pub clamp_rings: usize,
    /// Number of steps of a run.
    pub steps: u64,
    /// The shape the run starts from.
    pub initial: InitialShape,
    /// The force kernel's arithmetic: `f64` (the default) or `mixed` ([`crate::mixed`]).
    pub precision: Precision,
}

impl Default for DynamicsParams {
    fn default() -> Self {
        DynamicsParams {
            t: 3.0,
            gamma: 1.0,
            m: 1.0,
            dt: 0.001,
            integrator: IntegratorKind::Bbk,
            seed: 1,
            clamp_rings: 0,
            steps: 100_000,
            initial: InitialShape::Cylinder,
            precision: Precision::F64,
        }
    }
}

impl DynamicsParams {
    /// Checks the ranges of docs/configuration.md against the model (clamp_rings ≤ 2N+1:
    /// the clamped vertices are those with k < clamp_rings in every column).
    pub fn validate(&self, model: &ModelParams) -> Result<(), ParamError> {
        finite_nonneg(self.t, "dynamics.T")?;
        finite_nonneg(self.gamma, "dynamics.gamma")?;
        check(
            self.m.is_finite() && self.m > 0.0,
            "dynamics.m",
            self.m,
            "a finite number > 0",
        )?;
        check(
            self.dt.is_finite() && self.dt > 0.0,
            "dynamics.dt",
            self.dt,
            "a finite number > 0",
        )?;
        check(
            self.clamp_rings <= 2 * model.n + 1,
            "dynamics.clamp_rings",
            self.clamp_rings,
            &format!("an integer ≤ 2N+1 = {}", 2 * model.n + 1),
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_spec() {
        let m = ModelParams::default();
        m.validate().unwrap();
        assert_eq!((m.p, m.n, m.mu_s, m.mu_c), (13, 20, 4.0e4, 50.0));
        DynamicsParams::default().validate(&m).unwrap();
    }

    #[test]
    fn ranges_are_enforced() {
        let m = ModelParams {
            p: 4,
            ..ModelParams::default()
        };
        assert_eq!(m.validate().unwrap_err().key, "model.P");
        let m = ModelParams {
            mu_b3: -1.0,
            ..ModelParams::default()
        };
        assert_eq!(m.validate().unwrap_err().key, "model.mu_b3");
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            let m = ModelParams {
                mu_l: bad,
                ..ModelParams::default()
            };
            assert_eq!(m.validate().unwrap_err().key, "model.mu_l");
        }
        let d = DynamicsParams {
            clamp_rings: 41,
            ..DynamicsParams::default()
        };
        assert!(d.validate(&ModelParams::default()).is_ok());
        let d = DynamicsParams {
            clamp_rings: 42,
            ..DynamicsParams::default()
        };
        assert_eq!(
            d.validate(&ModelParams::default()).unwrap_err().key,
            "dynamics.clamp_rings"
        );
        let d = DynamicsParams {
            dt: 0.0,
            ..DynamicsParams::default()
        };
        assert_eq!(
            d.validate(&ModelParams::default()).unwrap_err().key,
            "dynamics.dt"
        );
    }
}
