//! The noise: one xoshiro256++ stream per replica and rand_distr's ziggurat normal, for
//! one replica ([`NoiseRng`]) and for SIMD lanes of replicas (`LaneStreams`, used by
//! [`crate::Ensemble`]).
//!
//! [`NoiseRng`] is xoshiro256++ (Blackman and Vigna) with its state open: it produces the
//! numbers of `rand_xoshiro::Xoshiro256PlusPlus` bit for bit, seeds the same way, and
//! serialises to the same bytes (one field `s: [u64; 4]`), so checkpoints written with
//! either read with the other. Normal numbers are rand_distr's [`StandardNormal`]
//! (ZIGNOR ziggurat, 256 layers).
//!
//! `LaneStreams` holds `L` such streams structure-of-arrays and draws one normal number
//! for every lane at once: the xoshiro step and the ziggurat's fast path (one 64-bit word,
//! its low eight bits choosing the layer i, the top 52 a uniform u ∈ [−1, 1); accept
//! x = u·X(i) if |x| < X(i+1)) run on all lanes together, which the compiler turns into
//! packed integer and floating-point instructions. A lane whose word falls outside the
//! layer's core (1.5 % of draws) is redrawn by rand_distr itself from the state
//! before that word, which repeats the same rejected word and continues exactly as
//! rand_distr does. So lane `l` yields the same numbers, in the same order, leaving its
//! stream in the same state, as [`StandardNormal`] sampled from the stream alone.
//!
//! The layer table X is rand_distr's own, read out of it once by sampling it with chosen
//! words ([`ziggurat_x`]); the equivalence tests compare millions of draws, slow paths
//! and the tail included.

use rand::Rng;
use rand_core::{impls, le, Error, RngCore, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::SplitMix64;
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

/// xoshiro256++, the numbers of `rand_xoshiro::Xoshiro256PlusPlus` with an open state.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct NoiseRng {
    s: [u64; 4],
}

#[inline(always)]
fn xoshiro_step(s: &mut [u64; 4]) -> u64 {
    let out = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
    let t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = s[3].rotate_left(45);
    out
}

impl RngCore for NoiseRng {
    #[inline]
    fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }
    #[inline]
    fn next_u64(&mut self) -> u64 {
        xoshiro_step(&mut self.s)
    }
    fn fill_bytes(&mut self, dest: &mut [u8]) {
        impls::fill_bytes_via_next(self, dest)
    }
    fn try_fill_bytes(&mut self, dest: &mut [u8]) -> Result<(), Error> {
        self.fill_bytes(dest);
        Ok(())
    }
}

impl SeedableRng for NoiseRng {
    type Seed = [u8; 32];

    /// The state from the seed's little-endian words; an all-zero seed (a state xoshiro
    /// cannot leave) becomes `seed_from_u64(0)`, as in rand_xoshiro.
    fn from_seed(seed: [u8; 32]) -> NoiseRng {
        if seed.iter().all(|&b| b == 0) {
            return NoiseRng::seed_from_u64(0);
        }
        let mut s = [0; 4];
        le::read_u64_into(&seed, &mut s);
        NoiseRng { s }
    }

    /// The state from four SplitMix64 outputs of `seed`, as in rand_xoshiro.
    fn seed_from_u64(seed: u64) -> NoiseRng {
        let mut sm = SplitMix64::seed_from_u64(seed);
        let mut bytes = [0; 32];
        sm.fill_bytes(&mut bytes);
        NoiseRng::from_seed(bytes)
    }
}

/// One standard normal number (rand_distr's ziggurat).
#[inline]
pub(crate) fn normal<G: Rng>(rng: &mut G) -> f64 {
    rng.sample(StandardNormal)
}

/// Writes `sigma`·ξ into every component of `out` in order, ξ standard normal from
/// `rng`; zeros (and no draws) if `sigma` is 0.
#[inline]
pub(crate) fn fill_normal<G: Rng>(rng: &mut G, sigma: f64, out: &mut [[f64; 3]]) {
    if sigma == 0.0 {
        out.fill([0.0; 3]);
        return;
    }
    for q in out.iter_mut() {
        for c in q.iter_mut() {
            *c = sigma * normal(rng);
        }
    }
}

/// The exponent bits that turn 52 random mantissa bits into a float in [2, 4).
const EXP_2_4: u64 = 0x4000_0000_0000_0000;

/// The ziggurat's layer edges X(0) … X(256) as rand_distr uses them: X(0) the base
/// strip's equivalent width, X(1) = R ≈ 3.654, decreasing to X(256) = 0.
///
/// Read out of rand_distr once: a word with layer bits i < 256 and mantissa bits that make
/// u = 2⁻³ exactly yields x = u·X(i) (by the fast path where the layer's core holds it,
/// by the slow path, fed a uniform just below 1, elsewhere), and X(i) = x/u exactly; X(256)
/// is the apex, 0, which no draw returns.
pub fn ziggurat_x() -> &'static [f64; 257] {
    static X: OnceLock<[f64; 257]> = OnceLock::new();
    X.get_or_init(|| {
        struct Words([u64; 2], usize);
        impl RngCore for Words {
            fn next_u32(&mut self) -> u32 {
                (self.next_u64() >> 32) as u32
            }
            fn next_u64(&mut self) -> u64 {
                let w = self.0[self.1.min(1)];
                self.1 += 1;
                w
            }
            fn fill_bytes(&mut self, dest: &mut [u8]) {
                impls::fill_bytes_via_next(self, dest)
            }
            fn try_fill_bytes(&mut self, dest: &mut [u8]) -> Result<(), Error> {
                self.fill_bytes(dest);
                Ok(())
            }
        }
        let u = 0.125;
        let mantissa = (3.0f64 + u).to_bits() & ((1 << 52) - 1);
        let mut x = [0.0; 257];
        for (i, xi) in x.iter_mut().enumerate().take(256) {
            let mut w = Words([(mantissa << 12) | i as u64, u64::MAX], 0);
            let v: f64 = w.sample(StandardNormal);
            *xi = v / u;
        }
        x
    })
}

/// The fast path's view of [`ziggurat_x`]: each layer's edge and the next one's, side by
/// side, so that both are read with the same index (one gather each on wide targets).
#[derive(Debug)]
pub(crate) struct Layers {
    x: [f64; 256],
    next: [f64; 256],
}

/// The layers, built once.
pub(crate) fn layers() -> &'static Layers {
    static L: OnceLock<Layers> = OnceLock::new();
    L.get_or_init(|| {
        let x = ziggurat_x();
        Layers {
            x: std::array::from_fn(|i| x[i]),
            next: std::array::from_fn(|i| x[i + 1]),
        }
    })
}

#[inline(always)]
fn lanes_u64<const L: usize>(f: impl Fn(usize) -> u64) -> [u64; L] {
    let mut out = [0; L];
    for (l, o) in out.iter_mut().enumerate() {
        *o = f(l);
    }
    out
}

/// `L` xoshiro256++ streams, structure-of-arrays, drawn together.
#[derive(Debug, Clone)]
pub(crate) struct LaneStreams<const L: usize> {
    s: [[u64; L]; 4],
}

impl<const L: usize> LaneStreams<L> {
    /// Lane `l` continues `streams[l]`; lanes past the end repeat `streams[0]`.
    pub(crate) fn new(streams: &[&NoiseRng]) -> LaneStreams<L> {
        let pick = |l: usize| streams.get(l).unwrap_or(&streams[0]);
        LaneStreams {
            s: std::array::from_fn(|k| std::array::from_fn(|l| pick(l).s[k])),
        }
    }

    /// The stream of lane `l`, where it stands.
    pub(crate) fn stream(&self, l: usize) -> NoiseRng {
        NoiseRng {
            s: std::array::from_fn(|k| self.s[k][l]),
        }
    }

    /// Puts lane `l` at `rng`'s state.
    pub(crate) fn set_stream(&mut self, l: usize, rng: &NoiseRng) {
        for k in 0..4 {
            self.s[k][l] = rng.s[k];
        }
    }

    /// One xoshiro256++ word from every lane: [`xoshiro_step`] on whole columns, each
    /// line one packed operation.
    #[inline(always)]
    fn next(&mut self) -> [u64; L] {
        let [mut s0, mut s1, mut s2, mut s3] = self.s;
        let out: [u64; L] = lanes_u64(|l| {
            s0[l]
                .wrapping_add(s3[l])
                .rotate_left(23)
                .wrapping_add(s0[l])
        });
        let t: [u64; L] = lanes_u64(|l| s1[l] << 17);
        s2 = lanes_u64(|l| s2[l] ^ s0[l]);
        s3 = lanes_u64(|l| s3[l] ^ s1[l]);
        s1 = lanes_u64(|l| s1[l] ^ s2[l]);
        s0 = lanes_u64(|l| s0[l] ^ s3[l]);
        s2 = lanes_u64(|l| s2[l] ^ t[l]);
        s3 = lanes_u64(|l| s3[l].rotate_left(45));
        self.s = [s0, s1, s2, s3];
        out
    }

    /// One standard normal number from every lane's stream.
    #[inline(always)]
    pub(crate) fn normal(&mut self, layers: &Layers) -> [f64; L] {
        let before = self.s;
        let words = self.next();
        let (mut x, mut edge) = ([0.0; L], [0.0; L]);
        for l in 0..L {
            let i = (words[l] & 0xff) as usize;
            let u = f64::from_bits((words[l] >> 12) | EXP_2_4) - 3.0;
            x[l] = u * layers.x[i];
            edge[l] = layers.next[i];
        }
        // Whether any lane's word falls outside its layer's core (rand_distr accepts
        // |x| < X[i+1]; x is never NaN): one vector compare and one test, no branch per
        // lane.
        let mut outside = false;
        for l in 0..L {
            outside |= x[l].abs() >= edge[l];
        }
        if !outside {
            return x;
        }
        for l in 0..L {
            if x[l].abs() >= edge[l] {
                let mut rng = NoiseRng {
                    s: std::array::from_fn(|k| before[k][l]),
                };
                x[l] = normal(&mut rng);
                self.set_stream(l, &rng);
            }
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn the_stream_is_rand_xoshiros() {
        for seed in [0u64, 1, 17, u64::MAX, 0x9E37_79B9_7F4A_7C15] {
            let mut ours = NoiseRng::seed_from_u64(seed);
            let mut theirs = Xoshiro256PlusPlus::seed_from_u64(seed);
            for _ in 0..100_000 {
                assert_eq!(ours.next_u64(), theirs.next_u64(), "seed {seed}");
            }
            assert_eq!(ours.next_u32(), theirs.next_u32());
            let (mut a, mut b) = ([0u8; 13], [0u8; 13]);
            ours.fill_bytes(&mut a);
            theirs.fill_bytes(&mut b);
            assert_eq!(a, b);
        }
        let mut seed = [0u8; 32];
        assert_eq!(
            NoiseRng::from_seed(seed).next_u64(),
            Xoshiro256PlusPlus::from_seed(seed).next_u64()
        );
        seed[5] = 7;
        assert_eq!(
            NoiseRng::from_seed(seed).next_u64(),
            Xoshiro256PlusPlus::from_seed(seed).next_u64()
        );
    }

    /// Checkpoints written before this type (with rand_xoshiro's) read with it, and back.
    #[test]
    fn it_serialises_as_rand_xoshiro_does() {
        let mut theirs = Xoshiro256PlusPlus::seed_from_u64(99);
        theirs.next_u64();
        let bytes = bincode::serialize(&theirs).unwrap();
        let mut ours: NoiseRng = bincode::deserialize(&bytes).unwrap();
        assert_eq!(bincode::serialize(&ours).unwrap(), bytes);
        assert_eq!(ours.next_u64(), theirs.next_u64());
    }

    #[test]
    fn the_layer_table_decreases_from_r() {
        let x = ziggurat_x();
        // R of Marsaglia and Tsang's 256-layer normal ziggurat, and the base strip's
        // width (R f(R) + ∫_R^∞ f)/f(R), f(x) = exp(−x²/2), as rand_distr's table has them.
        assert_eq!(x[1], 3.654_152_885_361_009);
        assert_eq!(x[0], 3.910_757_959_537_09);
        assert!(x.windows(2).all(|w| w[1] < w[0]));
    }

    /// Every lane against rand_distr sampling its stream alone: the same numbers and the
    /// same state after, over enough draws to pass the slow path thousands of times and
    /// the tail (|x| ≥ R, reached only there) hundreds of times.
    #[test]
    fn lanes_draw_what_rand_distr_draws() {
        const L: usize = 8;
        let streams: Vec<NoiseRng> = (0..L as u64)
            .map(|r| NoiseRng::seed_from_u64(r * 31 + 5))
            .collect();
        let mut alone: Vec<Xoshiro256PlusPlus> = (0..L as u64)
            .map(|r| Xoshiro256PlusPlus::seed_from_u64(r * 31 + 5))
            .collect();
        let mut lanes = LaneStreams::<L>::new(&streams.iter().collect::<Vec<_>>());
        let x_tab = ziggurat_x();
        let (mut tail, mut slow, draws) = (0usize, 0usize, 1_000_000);
        for _ in 0..draws {
            let got = lanes.normal(layers());
            for l in 0..L {
                let before = alone[l].clone();
                let want: f64 = alone[l].sample(StandardNormal);
                assert_eq!(got[l].to_bits(), want.to_bits(), "lane {l}");
                tail += usize::from(want.abs() >= x_tab[1]);
                let mut probe = before;
                let w = probe.next_u64();
                let u = f64::from_bits((w >> 12) | EXP_2_4) - 3.0;
                let i = (w & 0xff) as usize;
                slow += usize::from((u * x_tab[i]).abs() >= x_tab[i + 1]);
            }
        }
        for l in 0..L {
            let mut a = lanes.stream(l);
            assert_eq!(a.next_u64(), alone[l].next_u64(), "state of lane {l}");
        }
        // Expected: P(|x| ≥ R) = 2.6e-4 of 8e6 draws ≈ 2 000; the slow path ≈ 1 %.
        assert!(tail > 1_000, "{tail} tail draws");
        assert!(slow > 50_000, "{slow} slow-path draws");
    }

    #[test]
    fn lanes_keep_their_own_streams() {
        let a = NoiseRng::seed_from_u64(1);
        let b = NoiseRng::seed_from_u64(2);
        let mut lanes = LaneStreams::<4>::new(&[&a, &b]);
        assert_eq!(lanes.stream(0), a);
        assert_eq!(lanes.stream(1), b);
        assert_eq!(lanes.stream(3), a);
        let _ = lanes.normal(layers());
        assert_ne!(lanes.stream(0), a);
        assert_eq!(lanes.stream(0), lanes.stream(2));
    }
}
