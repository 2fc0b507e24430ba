//! The one table of energy terms (docs/model.md, *Energy*): [`Term`], its row of [`TERMS`]
//! (key, the parameters that switch it on, where it is listed), written once in
//! `energy_terms!`, and [`EnergyTerms`], the energy broken down by term. The kernel, the
//! reference implementation and the force field all take the terms from here.

use crate::params::{ModelParams, RealParam};
use serde::{Deserialize, Serialize};

/// What a term is: its key, the parameters that switch it on, and where it is listed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TermInfo {
    /// The term.
    pub term: Term,
    /// Its key in breakdowns, time series and Python's dicts (`stretch_b1`, …).
    pub key: &'static str,
    /// What it is, in a few words.
    pub what: &'static str,
    /// The `[model]` keys of its coefficients: the term is evaluated when one is not 0.
    pub params: &'static [&'static str],
    /// Where the term is a column of the run's time series and summary.
    pub listed: Listed,
}

/// Where a term is a column of `timeseries.csv` and `summary.json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Listed {
    /// In every run.
    Always,
    /// In the runs whose model switches it on (a coefficient not 0): a term that came
    /// after the time series' columns were fixed, so that the files of models without it
    /// stay as they were.
    WhenOn,
}

macro_rules! energy_terms {
    ($($(#[$doc:meta])* $variant:ident $key:ident [$($param:literal),*] $listed:ident $what:literal),* $(,)?) => {
        /// The energy terms, for masks and breakdowns, in breakdown order.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum Term {
            $($(#[$doc])* $variant),*
        }

        impl Term {
            /// How many terms there are.
            pub const COUNT: usize = [$(Term::$variant),*].len();
            /// Every term, in breakdown order.
            pub const ALL: [Term; Term::COUNT] = [$(Term::$variant),*];
        }

        /// The table of terms, in [`Term`] order.
        pub const TERMS: [TermInfo; Term::COUNT] = [$(TermInfo {
            term: Term::$variant,
            key: stringify!($key),
            what: $what,
            params: &[$($param),*],
            listed: Listed::$listed,
        }),*];

        impl EnergyTerms {
            /// The keys, in order: every term's, then `total`.
            pub const KEYS: [&'static str; Term::COUNT + 1] = [$(stringify!($key),)* "total"];

            $(
                #[doc = concat!("The energy of ", $what, ".")]
                pub fn $key(&self) -> f64 {
                    self.terms[Term::$variant as usize]
                }
            )*
        }
    };
}

energy_terms! {
    /// Stretching of B1 edges.
    StretchB1 stretch_b1 ["mu_s"] Always "the stretching of the B1 edges",
    /// Stretching of B2 edges.
    StretchB2 stretch_b2 ["mu_s"] Always "the stretching of the B2 edges",
    /// Stretching of B3 edges.
    StretchB3 stretch_b3 ["mu_s"] Always "the stretching of the B3 edges",
    /// Stretching of B4 edges.
    StretchB4 stretch_b4 ["mu_s4"] Always "the stretching of the B4 edges",
    /// Harmonic bending across B1 edges.
    BendB1 bend_b1 ["mu_b1"] Always "the harmonic bending across the B1 edges",
    /// Harmonic bending across B3 edges.
    BendB3 bend_b3 ["mu_b3"] Always "the harmonic bending across the B3 edges",
    /// Harmonic bending across B4 edges.
    BendB4 bend_b4 ["mu_b4"] Always "the harmonic bending across the B4 edges",
    /// The hinge double well on B2 edges.
    Hinge hinge ["A", "B", "C"] Always "the hinge double well",
    /// Cooperativity between consecutive hinges of a protofilament.
    Coop coop ["mu_c"] Always "the cooperativity along the protofilaments",
    /// Lateral coupling between the hinges of neighbouring protofilaments in a ring.
    Lateral lateral ["mu_l"] WhenOn "the lateral coupling of the hinges in a ring",
}

impl Term {
    /// The term's row of [`TERMS`].
    pub fn info(self) -> &'static TermInfo {
        &TERMS[self as usize]
    }

    /// The term's key in breakdowns (`stretch_b1`, …, `lateral`).
    pub fn key(self) -> &'static str {
        self.info().key
    }

    /// Whether the term contributes under `m`: one of its coefficients is not 0.
    pub fn is_on(self, m: &ModelParams) -> bool {
        self.info().params.iter().any(|k| {
            let r = RealParam::of(k).expect("a term's parameters are model parameters");
            (r.get)(m) != 0.0
        })
    }

    /// Whether the term is a column of the time series and summary of a run of `m`.
    pub fn is_listed(self, m: &ModelParams) -> bool {
        match self.info().listed {
            Listed::Always => true,
            Listed::WhenOn => self.is_on(m),
        }
    }
}

/// The energy broken down by term ([`Term`] indexes it; every term has a named accessor);
/// `total` is their sum. In kB·T0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnergyTerms {
    terms: [f64; Term::COUNT],
    /// The sum of the terms.
    pub total: f64,
}

impl std::ops::Index<Term> for EnergyTerms {
    type Output = f64;
    fn index(&self, t: Term) -> &f64 {
        &self.terms[t as usize]
    }
}

impl EnergyTerms {
    /// The values in the order of [`EnergyTerms::KEYS`].
    pub fn values(&self) -> [f64; Term::COUNT + 1] {
        std::array::from_fn(|i| self.terms.get(i).copied().unwrap_or(self.total))
    }

    /// The value of one term.
    pub fn get(&self, term: Term) -> f64 {
        self[term]
    }

    /// The (key, value) pairs of the terms listed for a run of `m` ([`Term::is_listed`]),
    /// then `total`: the energy columns of its time series and summary.
    pub fn listed(&self, m: &ModelParams) -> Vec<(&'static str, f64)> {
        Term::ALL
            .iter()
            .filter(|t| t.is_listed(m))
            .map(|&t| (t.key(), self[t]))
            .chain([("total", self.total)])
            .collect()
    }

    /// The keys of [`EnergyTerms::listed`] for a run of `m`.
    pub fn listed_keys(m: &ModelParams) -> Vec<&'static str> {
        EnergyTerms::default()
            .listed(m)
            .into_iter()
            .map(|(k, _)| k)
            .collect()
    }

    /// The breakdown of per-term energies (in [`Term`] order), with their total.
    pub fn from_terms(terms: [f64; Term::COUNT]) -> EnergyTerms {
        let mut en = EnergyTerms { terms, total: 0.0 };
        en.finish();
        en
    }

    pub(crate) fn add(&mut self, term: Term, e: f64) {
        self.terms[term as usize] += e;
    }

    pub(crate) fn finish(&mut self) {
        self.total = self.terms.iter().sum();
    }
}

/// As a map of [`EnergyTerms::KEYS`] to the values.
impl Serialize for EnergyTerms {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(EnergyTerms::KEYS.len()))?;
        for (k, v) in EnergyTerms::KEYS.iter().zip(self.values()) {
            m.serialize_entry(k, &v)?;
        }
        m.end()
    }
}

/// From a map of [`EnergyTerms::KEYS`] to values; a term missing from it is 0.
impl<'de> Deserialize<'de> for EnergyTerms {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<EnergyTerms, D::Error> {
        let map = std::collections::HashMap::<String, f64>::deserialize(d)?;
        let at = |k: &str| map.get(k).copied().unwrap_or(0.0);
        Ok(EnergyTerms {
            terms: Term::ALL.map(|t| at(t.key())),
            total: at("total"),
        })
    }
}
