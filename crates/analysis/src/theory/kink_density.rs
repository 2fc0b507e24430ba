//! Kink density from the barrier, and back (paper Sec. IV B 2; docs/theory.md).
//!
//! One segment (n = 1 … N) holds a kink with the two-state probability
//!
//!   P₁ = e^(−ΔE/kT) / (1 + e^(−ΔE/kT)) = 1/(1 + e^(ΔE/kT)),
//!
//! and the tube holds at least one with P = 1 − (1 − P₁)^N. Inverted:
//! P₁ = 1 − (1 − P)^(1/N), ΔE = kT ln((1 − P₁)/P₁). ΔE and kT in kB·T0 (kT = T).
//! Both directions are written with ln1p/expm1 so that tiny P₁ keep their precision.
//!
//! The paper's numbers, P ≈ 0.368 at N = 20, T = 3 "leads to ΔE ≈ 12.5" with
//! "P₁ ≈ 0.018", do not follow from these formulas: P = 0.368 gives P₁ = 0.02268 and
//! ΔE = 11.29, and ΔE = 12.5 gives P₁ = 0.01527, P = 0.265 (see the tests). P₁ ≈ 0.018
//! is P/N, the small-P₁ approximation P ≈ N P₁, which gives ΔE = 3 ln((1−P₁)/P₁) ≈ 11.9.

use super::{require_at_least, require_finite, require_positive, Result, TheoryError};
use serde::Serialize;

/// Kink probabilities and barrier for a tube of N segments at temperature T.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KinkDensity {
    /// The barrier ΔE, kB·T0.
    pub barrier: f64,
    /// The temperature T (kB·T = T), T0.
    pub temperature: f64,
    /// The number N of segments (sections).
    pub sections: u32,
    /// P₁, probability of a kink on one segment.
    pub p1: f64,
    /// P = 1 − (1 − P₁)^N, probability of at least one kink on the tube.
    pub p: f64,
    /// N P₁, the mean number of kinks on the tube.
    pub mean_kinks: f64,
}

impl KinkDensity {
    fn of(barrier: f64, temperature: f64, sections: u32, p1: f64, p: f64) -> KinkDensity {
        KinkDensity {
            barrier,
            temperature,
            sections,
            p1,
            p,
            mean_kinks: f64::from(sections) * p1,
        }
    }
}

fn check(sections: u32, temperature: f64) -> Result<()> {
    require_at_least("sections", sections, 1, "at least 1")?;
    require_positive("temperature", temperature)
}

/// P₁ and P from the barrier ΔE (kB·T0, any finite value) at temperature T > 0 for N ≥ 1
/// segments: P₁ = 1/(1 + e^(ΔE/kT)), P = 1 − (1 − P₁)^N.
pub fn from_barrier(barrier: f64, sections: u32, temperature: f64) -> Result<KinkDensity> {
    require_finite("barrier", barrier)?;
    check(sections, temperature)?;
    let x = barrier / temperature;
    // 1/(1 + e^x) and ln(1 − P₁) = −ln(1 + e^(−x)), both without overflow.
    let (p1, ln_q1) = if x >= 0.0 {
        let e = (-x).exp();
        (e / (1.0 + e), -e.ln_1p())
    } else {
        let e = x.exp();
        (1.0 / (1.0 + e), x - e.ln_1p())
    };
    let p = -(f64::from(sections) * ln_q1).exp_m1();
    Ok(KinkDensity::of(barrier, temperature, sections, p1, p))
}

/// P₁ and ΔE from the probability P ∈ (0, 1) of at least one kink on N ≥ 1 segments at
/// temperature T > 0: P₁ = 1 − (1 − P)^(1/N), ΔE = kT ln((1 − P₁)/P₁), kB·T0.
pub fn from_probability(p: f64, sections: u32, temperature: f64) -> Result<KinkDensity> {
    if !(p > 0.0 && p < 1.0) {
        return Err(TheoryError::InvalidParameter {
            name: "p",
            requirement: "strictly between 0 and 1",
            value: p,
        });
    }
    check(sections, temperature)?;
    let ln_q1 = (-p).ln_1p() / f64::from(sections); // ln(1 − P₁)
    let p1 = -ln_q1.exp_m1();
    let barrier = temperature * (ln_q1 - p1.ln());
    Ok(KinkDensity::of(barrier, temperature, sections, p1, p))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn papers_example_against_mpmath() {
        // mpmath 1.3.0 at 30 digits: P = 0.368, N = 20, T = 3 →
        // P₁ = 0.0226820982453404709, ΔE = 11.2897079848003177.
        let d = from_probability(0.368, 20, 3.0).unwrap();
        assert!((d.p1 - 0.022_682_098_245_340_47).abs() < 1e-15, "{}", d.p1);
        assert!(
            (d.barrier - 11.289_707_984_800_318).abs() < 1e-12,
            "{}",
            d.barrier
        );
        // ΔE = 12.5 → P₁ = 0.0152671538803744464, P = 0.264862657161185978.
        let f = from_barrier(12.5, 20, 3.0).unwrap();
        assert!((f.p1 - 0.015_267_153_880_374_446).abs() < 1e-15);
        assert!((f.p - 0.264_862_657_161_185_98).abs() < 1e-14);
        // The paper's P₁ ≈ 0.018 is P/N (small-P₁ limit), not the exact inverse.
        assert!((0.368f64 / 20.0 - 0.0184).abs() < 1e-12 && (d.p1 - 0.018).abs() > 0.004);
    }

    #[test]
    fn limits_and_round_trip() {
        // N = 1: P = P₁; ΔE = 0: P₁ = 1/2.
        let d = from_barrier(0.0, 1, 2.0).unwrap();
        assert_eq!((d.p1, d.p), (0.5, 0.5));
        // Small P₁: P ≈ N P₁ (1 − (N−1)P₁/2).
        let d = from_barrier(60.0, 20, 2.0).unwrap();
        let p1 = 1.0 / (1.0 + 30f64.exp());
        assert!((d.p1 - p1).abs() < 1e-28);
        assert!((d.p - 20.0 * p1 * (1.0 - 9.5 * p1)).abs() < 1e-26);
        // Huge and negative barriers stay finite.
        let d = from_barrier(1e5, 10, 1.0).unwrap();
        assert!(d.p1 == 0.0 && d.p == 0.0);
        let d = from_barrier(-50.0, 10, 1.0).unwrap();
        assert!((1.0 - d.p1 - (-50f64).exp()).abs() < 1e-20 && d.p == 1.0);
        // Forward and inverse are inverses.
        for (de, n, t) in [
            (12.5, 20, 3.0),
            (0.3, 7, 10.0),
            (-2.0, 3, 1.0),
            (40.0, 100, 2.5),
        ] {
            let fwd = from_barrier(de, n, t).unwrap();
            let back = from_probability(fwd.p, n, t).unwrap();
            assert!(
                (back.barrier - de).abs() < 1e-9 * de.abs().max(1.0),
                "{de}: {}",
                back.barrier
            );
        }
    }

    #[test]
    fn invalid_inputs_are_errors() {
        assert!(from_probability(0.0, 20, 3.0).is_err());
        assert!(from_probability(1.0, 20, 3.0).is_err());
        assert!(from_probability(f64::NAN, 20, 3.0).is_err());
        assert!(from_probability(0.5, 0, 3.0).is_err());
        assert!(from_probability(0.5, 20, 0.0).is_err());
        assert!(from_barrier(f64::INFINITY, 20, 3.0).is_err());
        assert!(from_barrier(1.0, 20, -3.0).is_err());
    }
}
