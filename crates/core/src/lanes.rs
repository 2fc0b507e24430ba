//! Lane-generic arithmetic: one force kernel and one integrator for a single replica
//! (`f64`) and for several replicas advanced together in SIMD lanes ([`Pack`]).
//!
//! [`Real`] is the little arithmetic the kernel needs (+ − × ÷, negation, √, splat).
//! `f64` implements it as itself; `Pack<L>` as `L` independent `f64`s, one per replica,
//! each operation a loop over the lanes that LLVM turns into packed instructions (two
//! lanes per SSE2 instruction with the default target, eight per AVX-512 instruction
//! with `-C target-cpu=native`). Every lane performs exactly the IEEE operations that the
//! `f64` code performs, in the same order (Rust never fuses a multiply and an add into an
//! FMA on its own, and √ and ÷ are correctly rounded in both forms), so lane `r` of a
//! packed computation equals the scalar computation on replica `r` bit for bit. To add an
//! operation, add it to [`Real`] and implement it lane by lane for [`Pack`].

use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// The arithmetic of the force kernel and the integrators, on one value or on lanes.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
{
    /// Every lane set to `x`.
    fn splat(x: f64) -> Self;
    /// The square root, lane by lane (correctly rounded).
    fn sqrt(self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
}

/// `L` replicas' values of one quantity, lane `r` for replica `r` of a group.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(transparent)]
pub struct Pack<const L: usize>(pub [f64; L]);

impl<const L: usize> Default for Pack<L> {
    fn default() -> Self {
        Pack([0.0; L])
    }
}

macro_rules! lanewise {
    ($tr:ident, $f:ident, $tra:ident, $fa:ident, $op:tt) => {
        impl<const L: usize> $tr for Pack<L> {
            type Output = Pack<L>;
            #[inline(always)]
            fn $f(self, o: Pack<L>) -> Pack<L> {
                let mut r = self.0;
                for i in 0..L {
                    r[i] $op o.0[i];
                }
                Pack(r)
            }
        }
        impl<const L: usize> $tra for Pack<L> {
            #[inline(always)]
            fn $fa(&mut self, o: Pack<L>) {
                for i in 0..L {
                    self.0[i] $op o.0[i];
                }
            }
        }
    };
}

lanewise!(Add, add, AddAssign, add_assign, +=);
lanewise!(Sub, sub, SubAssign, sub_assign, -=);
lanewise!(Mul, mul, MulAssign, mul_assign, *=);
lanewise!(Div, div, DivAssign, div_assign, /=);

impl<const L: usize> Neg for Pack<L> {
    type Output = Pack<L>;
    #[inline(always)]
    fn neg(self) -> Pack<L> {
        let mut r = self.0;
        for v in r.iter_mut() {
            *v = -*v;
        }
        Pack(r)
    }
}

impl<const L: usize> Real for Pack<L> {
    #[inline(always)]
    fn splat(x: f64) -> Pack<L> {
        Pack([x; L])
    }
    #[inline(always)]
    fn sqrt(self) -> Pack<L> {
        let mut r = self.0;
        for v in r.iter_mut() {
            *v = v.sqrt();
        }
        Pack(r)
    }
}

/// 3-vector helpers on any [`Real`], the same operations in the same order as
/// [`crate::vec3`].
pub(crate) mod v {
    use super::Real;

    #[inline(always)]
    pub fn sub<R: Real>(a: [R; 3], b: [R; 3]) -> [R; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }
    #[inline(always)]
    pub fn add<R: Real>(a: [R; 3], b: [R; 3]) -> [R; 3] {
        [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
    }
    #[inline(always)]
    pub fn scale<R: Real>(k: R, a: [R; 3]) -> [R; 3] {
        [k * a[0], k * a[1], k * a[2]]
    }
    #[inline(always)]
    pub fn dot<R: Real>(a: [R; 3], b: [R; 3]) -> R {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }
    #[inline(always)]
    pub fn cross<R: Real>(a: [R; 3], b: [R; 3]) -> [R; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }
    #[inline(always)]
    pub fn add_to<R: Real>(acc: &mut [R; 3], a: [R; 3]) {
        acc[0] += a[0];
        acc[1] += a[1];
        acc[2] += a[2];
    }
    #[inline(always)]
    pub fn sub_from<R: Real>(acc: &mut [R; 3], a: [R; 3]) {
        acc[0] -= a[0];
        acc[1] -= a[1];
        acc[2] -= a[2];
    }
}
