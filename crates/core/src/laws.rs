//! The scalar laws of the energy terms (docs/model.md, *Energy*): energy and its
//! derivative, returned together; the hinge double well as an evaluator generic over the
//! lane type. The kernel, the reference implementation, the ground states and the theory
//! all use them.

use crate::lanes::Real;

/// Harmonic spring ½ μ (x − x0)²: returns (energy, dE/dx).
#[inline(always)]
pub fn harmonic(mu: f64, x: f64, x0: f64) -> (f64, f64) {
    let dx = x - x0;
    (0.5 * mu * dx * dx, mu * dx)
}

/// The hinge double well of a B2 edge, E₂(s) = A s⁴ + B s³ + C s² (paper eq. 3; A, B, C
/// in kB·T0, no factor ½), of its bending sine s: the one law of the hinge, which the
/// kernel evaluates on lanes ([`Real`]: `f64`, or `Pack<8>` for eight replicas), and the
/// reference, the ground states and the theory on `f64`. An evaluator in HOOMD-blue's
/// manner: the coefficients once, then [`Hinge::eval`] per hinge.
///
/// Its stationary points are s = 0 and the roots of E₂′/s = 4A s² + 3B s + 2C,
/// s± = (−3B ± √(9B² − 32AC))/(8A): the curved minimum (the root of larger magnitude)
/// and the barrier between it and the straight state ([`Hinge::stationary`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hinge<R> {
    a: R,
    b: R,
    c: R,
    /// 4A, 3B, 2C: the coefficients of E₂′/s.
    a4: R,
    b3: R,
    c2: R,
}

/// The stationary points of the hinge double well besides s = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stationary {
    /// The curved minimum s* (a sine; E₂″ > 0 there).
    pub curved: f64,
    /// The barrier s_b between the straight state and s* (E₂″ < 0 there).
    pub barrier: f64,
}

impl<R: Real> Hinge<R> {
    /// The law of coefficients A, B, C (kB·T0).
    pub fn new(a: f64, b: f64, c: f64) -> Hinge<R> {
        Hinge {
            a: R::splat(a),
            b: R::splat(b),
            c: R::splat(c),
            a4: R::splat(4.0 * a),
            b3: R::splat(3.0 * b),
            c2: R::splat(2.0 * c),
        }
    }

    /// (E₂(s), dE₂/ds) = (s² (A s² + B s + C), s (4A s² + 3B s + 2C)), in this order of
    /// operations (the kernel's bits depend on it).
    #[inline(always)]
    pub fn eval(&self, s: R) -> (R, R) {
        let s2 = s * s;
        (
            s2 * (self.a * s2 + self.b * s + self.c),
            s * (self.a4 * s2 + self.b3 * s + self.c2),
        )
    }
}

impl Hinge<f64> {
    /// E₂(s), kB·T0.
    pub fn energy(&self, s: f64) -> f64 {
        self.eval(s).0
    }

    /// E₂″(s) = 12A s² + 6B s + 2C, kB·T0.
    pub fn curvature(&self, s: f64) -> f64 {
        2.0 * self.c + s * (6.0 * self.b + s * 12.0 * self.a)
    }

    /// 9B² − 32AC: positive when E₂′/s has two real roots.
    pub fn discriminant(&self) -> f64 {
        9.0 * self.b * self.b - 32.0 * self.a * self.c
    }

    /// The curved minimum and the barrier, or `None` when the well has no second
    /// minimum (A ≤ 0, or 9B² − 32AC ≤ 0). The roots are taken in the stable form
    /// q = −(3B + sgn(B) √(9B² − 32AC))/2, s* = q/(4A), s_b = 2C/q.
    pub fn stationary(&self) -> Option<Stationary> {
        let disc = self.discriminant();
        if self.a <= 0.0 || disc <= 0.0 {
            return None;
        }
        let q = -0.5 * (3.0 * self.b + self.b.signum() * disc.sqrt());
        Some(Stationary {
            curved: q / (4.0 * self.a),
            barrier: 2.0 * self.c / q,
        })
    }
}

/// Cooperativity μc (s1 − s2)²: returns (energy, dE/ds1); dE/ds2 is its negative.
#[inline(always)]
pub fn coop(mu_c: f64, s1: f64, s2: f64) -> (f64, f64) {
    let ds = s1 - s2;
    (mu_c * ds * ds, 2.0 * mu_c * ds)
}

/// Lateral coupling μl (s1 − s2)² of two hinges of one ring: returns (energy, dE/ds1);
/// dE/ds2 is its negative.
#[inline(always)]
pub fn lateral(mu_l: f64, s1: f64, s2: f64) -> (f64, f64) {
    let ds = s1 - s2;
    (mu_l * ds * ds, 2.0 * mu_l * ds)
}
