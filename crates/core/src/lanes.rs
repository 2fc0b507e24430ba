//! Lane-generic arithmetic: one force kernel and one integrator for a single replica
//! (`f64`) and for several replicas advanced together in SIMD lanes ([`Pack`]).
//!
//! [`Real`] is the little arithmetic the kernel needs (+ − × ÷, negation, √, splat, and
//! the widening of a value to the double type its energies are summed in).
//! `f64` implements it as itself; `Pack<L>` as `L` independent `f64`s, one per replica,
//! each operation a loop over the lanes that LLVM turns into packed instructions (two
//! lanes per SSE2 instruction with the default target, eight per AVX-512 instruction
//! with `-C target-cpu=native`). Every lane performs exactly the IEEE operations that the
//! `f64` code performs, in the same order (Rust never fuses a multiply and an add into an
//! FMA on its own, and √ and ÷ are correctly rounded in both forms), so lane `r` of a
//! packed computation equals the scalar computation on replica `r` bit for bit. `f32` and
//! [`Pack32`] are the same in single precision, for the mixed-precision kernel
//! ([`crate::mixed`]; [`Narrowing`] pairs each double type with its single one). To add an
//! operation, add it to [`Real`] and implement it lane by lane for [`Pack`] and [`Pack32`].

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
    /// The type the kernel sums energies in: `Self` for the double-precision types, the
    /// double-precision lanes for the single-precision ones (mixed precision).
    type Wide: Real<Wide = Self::Wide>;
    /// Every lane set to `x` (rounded to the lane's precision).
    fn splat(x: f64) -> Self;
    /// The square root, lane by lane (correctly rounded).
    fn sqrt(self) -> Self;
    /// The value in [`Real::Wide`], exactly (the identity for the double types).
    fn widen(self) -> Self::Wide;
}

impl Real for f64 {
    type Wide = f64;
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn widen(self) -> f64 {
        self
    }
}

impl Real for f32 {
    type Wide = f64;
    #[inline(always)]
    fn splat(x: f64) -> f32 {
        x as f32
    }
    #[inline(always)]
    fn sqrt(self) -> f32 {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn widen(self) -> f64 {
        f64::from(self)
    }
}

/// A double-precision lane type with a single-precision partner, the lanes the mixed
/// precision kernel computes in ([`crate::mixed`]): `f64` ↔ `f32`, [`Pack`] ↔ [`Pack32`].
pub trait Narrowing: Real<Wide = Self> {
    /// The single-precision lanes.
    type Narrow: Real<Wide = Self> + Default + std::fmt::Debug;
    /// `self − origin` (in double precision), rounded to single precision, lane by lane.
    fn narrow_from(self, origin: f64) -> Self::Narrow;
}

impl Narrowing for f64 {
    type Narrow = f32;
    #[inline(always)]
    fn narrow_from(self, origin: f64) -> f32 {
        (self - origin) as f32
    }
}

/// `L` replicas' values of one quantity, lane `r` for replica `r` of a group. Aligned to
/// a cache line, so that a packed load never straddles two (the heap gives 16 bytes, and
/// an AVX-512 load split across lines costs the step several per cent).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub struct Pack<const L: usize>(pub [f64; L]);

impl<const L: usize> Default for Pack<L> {
    fn default() -> Self {
        Pack([0.0; L])
    }
}

/// `L` replicas' values of one quantity in single precision (the mixed-precision kernel's
/// lanes): sixteen fill an AVX-512 register.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub struct Pack32<const L: usize>(pub [f32; L]);

impl<const L: usize> Default for Pack32<L> {
    fn default() -> Self {
        Pack32([0.0; L])
    }
}

macro_rules! lanewise {
    ($pack:ident, $tr:ident, $f:ident, $tra:ident, $fa:ident, $op:tt) => {
        impl<const L: usize> $tr for $pack<L> {
            type Output = $pack<L>;
            #[inline(always)]
            fn $f(self, o: $pack<L>) -> $pack<L> {
                let mut r = self.0;
                for i in 0..L {
                    r[i] $op o.0[i];
                }
                $pack(r)
            }
        }
        impl<const L: usize> $tra for $pack<L> {
            #[inline(always)]
            fn $fa(&mut self, o: $pack<L>) {
                for i in 0..L {
                    self.0[i] $op o.0[i];
                }
            }
        }
    };
}

macro_rules! pack_arithmetic {
    ($pack:ident) => {
        lanewise!($pack, Add, add, AddAssign, add_assign, +=);
        lanewise!($pack, Sub, sub, SubAssign, sub_assign, -=);
        lanewise!($pack, Mul, mul, MulAssign, mul_assign, *=);
        lanewise!($pack, Div, div, DivAssign, div_assign, /=);

        impl<const L: usize> Neg for $pack<L> {
            type Output = $pack<L>;
            #[inline(always)]
            fn neg(self) -> $pack<L> {
                let mut r = self.0;
                for v in r.iter_mut() {
                    *v = -*v;
                }
                $pack(r)
            }
        }
    };
}

pack_arithmetic!(Pack);
pack_arithmetic!(Pack32);

impl<const L: usize> Real for Pack<L> {
    type Wide = Pack<L>;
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
    #[inline(always)]
    fn widen(self) -> Pack<L> {
        self
    }
}

impl<const L: usize> Real for Pack32<L> {
    type Wide = Pack<L>;
    #[inline(always)]
    fn splat(x: f64) -> Pack32<L> {
        Pack32([x as f32; L])
    }
    #[inline(always)]
    fn sqrt(self) -> Pack32<L> {
        let mut r = self.0;
        for v in r.iter_mut() {
            *v = v.sqrt();
        }
        Pack32(r)
    }
    #[inline(always)]
    fn widen(self) -> Pack<L> {
        // A loop rather than `array::map`, which is not always inlined.
        let mut r = [0.0; L];
        for i in 0..L {
            r[i] = f64::from(self.0[i]);
        }
        Pack(r)
    }
}

impl<const L: usize> Narrowing for Pack<L> {
    type Narrow = Pack32<L>;
    #[inline(always)]
    fn narrow_from(self, origin: f64) -> Pack32<L> {
        let mut r = [0.0; L];
        for i in 0..L {
            r[i] = (self.0[i] - origin) as f32;
        }
        Pack32(r)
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

/// The buffers of one lane group, `K` of them, in one allocation, each starting at a set
/// offset from the others: buffer `j` starts [`Slab::STAGGER`]` · j` bytes past a
/// multiple of 4096 from the first. A step streams through several buffers at the same
/// index (positions, velocities, forces, noise), and a load from one whose address
/// matches that of a store to another in its low twelve bits waits for the store (4K
/// aliasing); where separate heap blocks land depends on everything allocated before them
/// (the length of an output folder's name moved a run's speed by up to 17 %), whereas
/// these offsets are the same in every process.
#[derive(Debug, Clone)]
pub(crate) struct Slab<T, const K: usize> {
    buf: Box<[T]>,
    /// Each buffer's (start, length), in elements of `buf`, in increasing order.
    parts: [(usize, usize); K],
}

impl<T: Copy + Default, const K: usize> Default for Slab<T, K> {
    fn default() -> Self {
        Slab::new([0; K])
    }
}

impl<T: Copy + Default, const K: usize> Slab<T, K> {
    /// The bytes between the starts of consecutive buffers, modulo 4096: thirteen cache
    /// lines, so that five buffers spread over a page.
    pub(crate) const STAGGER: usize = 13 * 64;

    /// Buffers of `lens` elements each, zeroed (`T::default()`).
    pub(crate) fn new(lens: [usize; K]) -> Self {
        let size = std::mem::size_of::<T>().max(1);
        let mut parts = [(0, 0); K];
        let mut end = 0;
        for (j, &len) in lens.iter().enumerate() {
            let want = (j * Self::STAGGER) % 4096;
            // The first start at or past `end` whose byte offset is `want` modulo 4096
            // (sizes are multiples of 64, so one is found within 4096 / 64 elements),
            // else (for element sizes that cannot reach it) `end`.
            let start = (end..end + 4096)
                .find(|&s| (s * size) % 4096 == want)
                .unwrap_or(end);
            parts[j] = (start, len);
            end = start + len;
        }
        Slab {
            buf: vec![T::default(); end].into_boxed_slice(),
            parts,
        }
    }

    /// The length of every buffer.
    pub(crate) fn lens(&self) -> [usize; K] {
        self.parts.map(|p| p.1)
    }

    /// Buffer `j`.
    #[inline(always)]
    pub(crate) fn get(&self, j: usize) -> &[T] {
        let (s, l) = self.parts[j];
        &self.buf[s..s + l]
    }

    /// Every buffer, mutably, at once.
    #[inline(always)]
    pub(crate) fn split(&mut self) -> [&mut [T]; K] {
        let mut out: [&mut [T]; K] = std::array::from_fn(|_| <&mut [T]>::default());
        let mut rest: &mut [T] = &mut self.buf;
        let mut at = 0;
        for (o, &(s, l)) in out.iter_mut().zip(&self.parts) {
            let (_, tail) = std::mem::take(&mut rest).split_at_mut(s - at);
            let (mine, tail) = tail.split_at_mut(l);
            *o = mine;
            rest = tail;
            at = s + l;
        }
        out
    }
}

#[cfg(test)]
mod slab_tests {
    use super::*;

    #[test]
    fn buffers_are_disjoint_and_staggered() {
        type S = Slab<[Pack<8>; 3], 5>;
        let mut s = S::new([100, 100, 100, 0, 97]);
        assert_eq!(s.lens(), [100, 100, 100, 0, 97]);
        let base = s.get(0).as_ptr() as usize;
        for j in 0..5 {
            let off = s.get(j).as_ptr() as usize - base;
            assert_eq!(off % 4096, (j * S::STAGGER) % 4096, "buffer {j}");
        }
        let parts = s.split();
        for (j, p) in parts.into_iter().enumerate() {
            for q in p.iter_mut() {
                q[0].0[0] = j as f64;
            }
        }
        for j in 0..5 {
            assert!(s.get(j).iter().all(|q| q[0].0[0] == j as f64), "buffer {j}");
        }
    }
}
