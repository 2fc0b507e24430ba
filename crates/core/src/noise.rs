//! The noise: one xoshiro256++ stream per replica and the ziggurat normal, for one
//! replica ([`NoiseRng`]) and for SIMD lanes of replicas (`LaneStreams`, used by
//! [`crate::Ensemble`]).
//!
//! [`NoiseRng`] is xoshiro256++ (Blackman and Vigna) with its state open: it produces the
//! numbers of `rand_xoshiro::Xoshiro256PlusPlus` bit for bit, seeds the same way, and
//! serialises to the same bytes (one field `s: [u64; 4]`), so checkpoints written with
//! either read with the other. Normal numbers are rand_distr 0.4's `StandardNormal`
//! (ZIGNOR ziggurat, 256 layers), owned here (the module `ziggurat`): its tables, fast
//! path, wedges and tail are written out, and no dependency is called to draw.
//!
//! `LaneStreams` holds `L` such streams structure-of-arrays and draws one normal number
//! for every lane at once: the xoshiro step and the ziggurat's fast path (one 64-bit word,
//! its low eight bits choosing the layer i, the top 52 a uniform u ∈ [−1, 1); accept
//! x = u·X(i) if |x| < X(i+1)) run on all lanes together, which the compiler turns into
//! packed integer and floating-point instructions. A lane whose word falls outside the
//! layer's core (1.5 % of draws) finishes its draw alone from that word, by the scalar
//! draw's slow path, and goes on from where its stream is left. So lane `l` yields the
//! same numbers, in the same order, leaving its stream in the same state, as the scalar
//! draw from the stream alone.
//!
//! # The ziggurat
//!
//! The tables X and F are rand_distr's own, written out in the source ([`ZIGGURAT_X`],
//! [`ZIGGURAT_F`]; a test reads X out of rand_distr and compares, F is its literals
//! copied); rand_distr is only a dev-dependency, against which the tests compare
//! millions of draws, slow paths and the tail included. Golden values (here and in
//! tests/golden.rs) pin the streams, 10⁷ normal numbers (with the number of times they
//! took each path) and a short trajectory to their bits, so that a change of the
//! ziggurat, the seeding or rand_xoshiro that changed a number fails a test.

use crate::seeding::SplitMix64;
use rand_core::{impls, le, Error, RngCore, SeedableRng};
use serde::{Deserialize, Serialize};

mod ziggurat;

use ziggurat::{beyond_core, EXP_2_4};
pub(crate) use ziggurat::{layers, normal, Layers};
pub use ziggurat::{ziggurat_x, ZIGGURAT_F, ZIGGURAT_R, ZIGGURAT_X};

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

/// Writes `sigma`·ξ into every component of `out` in order, ξ standard normal from
/// `rng`; zeros (and no draws) if `sigma` is 0.
#[inline]
pub(crate) fn fill_normal<G: RngCore + ?Sized>(rng: &mut G, sigma: f64, out: &mut [[f64; 3]]) {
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
        let words = self.next();
        let (mut x, mut edge) = ([0.0; L], [0.0; L]);
        for l in 0..L {
            let i = (words[l] & 0xff) as usize;
            let u = f64::from_bits((words[l] >> 12) | EXP_2_4) - 3.0;
            x[l] = u * layers.x[i];
            edge[l] = layers.next[i];
        }
        // Whether any lane's word falls outside its layer's core (the core is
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
                let mut rng = self.stream(l);
                x[l] = beyond_core(&mut rng, words[l]);
                self.set_stream(l, &rng);
            }
        }
        x
    }
}

/// A generator of the words a closure returns, for tests that feed or watch a draw.
#[cfg(test)]
struct WordsFrom<F: FnMut() -> u64>(F);

#[cfg(test)]
impl<F: FnMut() -> u64> RngCore for WordsFrom<F> {
    fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }
    fn next_u64(&mut self) -> u64 {
        (self.0)()
    }
    fn fill_bytes(&mut self, dest: &mut [u8]) {
        impls::fill_bytes_via_next(self, dest)
    }
    fn try_fill_bytes(&mut self, dest: &mut [u8]) -> Result<(), Error> {
        self.fill_bytes(dest);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;
    use rand_distr::StandardNormal;
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Our scalar draw against rand_distr's, stream by stream: the same numbers and the
    /// same state after, 4·10⁶ draws with thousands of wedges and hundreds of tails.
    #[test]
    fn the_normal_is_rand_distrs() {
        let x_tab = ziggurat_x();
        let (mut wedge, mut tail) = (0usize, 0usize);
        for seed in [3u64, 41, 1 << 40, u64::MAX - 2] {
            let mut ours = NoiseRng::seed_from_u64(seed);
            let mut theirs = Xoshiro256PlusPlus::seed_from_u64(seed);
            for _ in 0..1_000_000 {
                let w = ours.clone().next_u64();
                let a = normal(&mut ours);
                let b: f64 = theirs.sample(StandardNormal);
                assert_eq!(a.to_bits(), b.to_bits(), "seed {seed}: {a} vs {b}");
                let i = (w & 0xff) as usize;
                let u = f64::from_bits((w >> 12) | EXP_2_4) - 3.0;
                if (u * x_tab[i]).abs() >= x_tab[i + 1] {
                    wedge += usize::from(i != 0);
                    tail += usize::from(i == 0);
                }
            }
            assert_eq!(ours.next_u64(), theirs.next_u64(), "state, seed {seed}");
        }
        assert!(wedge > 40_000 && tail > 700, "{wedge} wedges, {tail} tails");
    }

    #[test]
    fn the_density_table_is_the_density_at_the_edges() {
        let (x, f) = (ziggurat_x(), &ZIGGURAT_F);
        assert_eq!(f[256], 1.0);
        for i in 0..257 {
            let want = (-x[i] * x[i] / 2.0).exp();
            assert!((f[i] - want).abs() <= 4.0 * f64::EPSILON * want, "F({i})");
        }
        assert!(f.windows(2).all(|w| w[0] < w[1]));
    }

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

    /// The layer table read out of rand_distr: a word with layer bits i < 256 and
    /// mantissa bits that make u = 2⁻³ exactly yields x = u·X(i) (by the fast path where
    /// the layer's core holds it, by the slow path, fed a uniform just below 1,
    /// elsewhere), and X(i) = x/u exactly; X(256) is the apex, 0, which no draw returns.
    fn read_from_rand_distr() -> [f64; 257] {
        let u = 0.125;
        let mantissa = (3.0f64 + u).to_bits() & ((1 << 52) - 1);
        let mut x = [0.0; 257];
        for (i, xi) in x.iter_mut().enumerate().take(256) {
            let mut words = [(mantissa << 12) | i as u64, u64::MAX].into_iter();
            let mut w = WordsFrom(|| words.next().unwrap_or(u64::MAX));
            let v: f64 = w.sample(StandardNormal);
            *xi = v / u;
        }
        x
    }

    #[test]
    fn the_table_is_rand_distrs() {
        let theirs = read_from_rand_distr();
        for (i, (a, b)) in ZIGGURAT_X.iter().zip(&theirs).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "X({i}): {a} vs rand_distr's {b}");
        }
        let l = layers();
        assert!((0..256).all(|i| l.x[i] == ZIGGURAT_X[i] && l.next[i] == ZIGGURAT_X[i + 1]));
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

/// Golden values: the streams and normal numbers of fixed seeds, as literals, so that a
/// change of any bit (a dependency's upgrade, a change of the seeding or of the
/// ziggurat) fails here rather than silently breaking the continuation of a checkpoint.
#[cfg(test)]
mod golden {
    use super::*;
    use crate::dynamics::noise_stream;

    /// FNV-1a over the bits of many draws: pins the slow path and the tail too.
    fn digest(values: impl Iterator<Item = f64>) -> u64 {
        values.fold(0xcbf2_9ce4_8422_2325, |h, v| {
            (h ^ v.to_bits()).wrapping_mul(0x0000_0100_0000_01b3)
        })
    }

    /// `digest` of 200 000 normals of `noise_stream(12345, 3)`.
    const SINGLE_DIGEST: u64 = 11_630_466_740_415_453_424;
    /// `digest` of 25 000 × 8 lane normals after [`LANE_NORMAL`].
    const LANES_DIGEST: u64 = 12_889_839_505_569_543_600;

    #[rustfmt::skip]
    const RAW: [u64; 8] = [
        0x12a7_ed14_a2f4_9b03, 0x633a_6b99_77c4_8edf, 0xbd95_cb51_2997_1fbd,
        0x4635_d298_cce7_75c5, 0x09f5_0656_599d_1da2, 0x3035_d151_200f_0514,
        0x4628_886d_df65_f393, 0x9597_14fb_d272_aaf2,
    ];

    #[rustfmt::skip]
    const NORMAL: [f64; 24] = [
        -2.836320067399057, -0.18759106340897866, 0.5380506320062618,
        -0.47780230314648436, -1.2054473437900506, -1.6275309559785363,
        -0.6361581567722656, 0.10139021280863478, 0.5385836146023074,
        -0.2649293567520726, -0.2856270914597671, -1.1068333182486632,
        0.6496734633693608, -0.15482899107738407, -0.39368403840179617,
        -0.5349148456744577, 0.7316619074046498, 0.07386227332761462,
        2.229188483226357, 1.397184247817967, 0.8475680841999963,
        -1.126194499864886, -0.184271972574366, 2.0594017413529166,
    ];

    #[rustfmt::skip]
    const LANE_NORMAL: [[f64; 8]; 4] = [
        [
            -0.22036286826608287, -0.4533823820294489, -0.2813030785927889, -2.037922596086591,
            -0.7668452041169609, -0.15623366193277635, -0.0023627041679989635, 0.5312777567057032,
        ],
        [
            0.4050420112115989, 1.0292758147983943, 0.15168901651623967, 0.27555401905755256,
            1.4003644934852721, 0.6251858024744469, 1.0373092222106899, -0.4829632919558773,
        ],
        [
            0.012596564807466234, -0.7822822397707112, 0.277943746501782, 1.8171259490045182,
            -1.0563452146260286, 0.20373835252243877, 0.3333157201671588, -1.1246133645070646,
        ],
        [
            0.3630237175635573, -0.463286781990381, -1.3524807574172337, -1.8190526539126641,
            0.15005816102728384, -0.24384400196314482, -0.5388829332730629, 0.4810394852045282,
        ],
    ];

    #[rustfmt::skip]
    const LANE_STATE: [[u64; 4]; 8] = [
        [0xb5e0b1b29378df36, 0x77c8d1bca1161332, 0x693e03dadf274a25, 0xaa9f83bc01e53517],
        [0x18276534721133c5, 0xa2574c9e101e1050, 0x1e17830125e408e8, 0x6356a56ec73954d5],
        [0xe4b5bcd84159fb97, 0xd2017b8a11ffe791, 0x6d60c05caea5c9ac, 0x3e46f4effebe092b],
        [0x49125d0bf041e2ab, 0x39faa4098e9a3017, 0xd1b1ee3592639dc5, 0x79f4a27c83d17e6a],
        [0x5ce419ab00373333, 0xa0bfbf65abc60f5b, 0x305bd32856fca024, 0x686f91749f2c473a],
        [0x258a8eea89b8b840, 0xacb33d54f56ff7d7, 0xfb1c266c8cc26f90, 0xc21de8ae17453f51],
        [0xc2409adc8d33a057, 0xf84c5d35a45a5fb3, 0xa79796cf1baa4aa9, 0x8675f8bf9ada9830],
        [0xd05505ffb7224998, 0x3c0227055a32537f, 0xf7081cd9f7578360, 0xfc4cf2d4564cc686],
    ];

    /// How one draw left the ziggurat, from its first word: accepted in a layer's core,
    /// sent to a wedge (layers 1 … 255) or to the tail (layer 0).
    #[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
    struct Paths {
        fast: u64,
        wedge: u64,
        tail: u64,
        /// Wedge draws rejected at least once (more than two words).
        wedge_retried: u64,
        /// Tail draws whose loop ran more than once (more than three words).
        tail_retried: u64,
    }

    impl Paths {
        /// Classifies a draw by its first word and the number of words it took.
        fn count(&mut self, first: u64, words: u64) {
            let x_tab = ziggurat_x();
            let i = (first & 0xff) as usize;
            let u = f64::from_bits((first >> 12) | EXP_2_4) - 3.0;
            if (u * x_tab[i]).abs() < x_tab[i + 1] {
                self.fast += 1;
            } else if i == 0 {
                self.tail += 1;
                self.tail_retried += u64::from(words > 3);
            } else {
                self.wedge += 1;
                self.wedge_retried += u64::from(words > 2);
            }
        }
    }

    /// The scalar streams of the long test: (seed, replica).
    const LONG_SCALAR: [(u64, u64); 4] = [(12345, 0), (12345, 1), (7, 0), (u64::MAX, 5)];
    /// Normals drawn from each of [`LONG_SCALAR`].
    const LONG_SCALAR_DRAWS: usize = 500_000;
    /// `digest` of every stream's normals, one after the other.
    const LONG_SCALAR_DIGEST: u64 = 5_466_782_588_055_438_892;
    /// The paths those draws took, and the words they used.
    const LONG_SCALAR_PATHS: Paths = Paths {
        fast: 1_970_482,
        wedge: 28_980,
        tail: 538,
        wedge_retried: 13_336,
        tail_retried: 26,
    };
    const LONG_SCALAR_WORDS: u64 = 2_043_728;
    /// The first word of every stream after its draws.
    #[rustfmt::skip]
    const LONG_SCALAR_NEXT: [u64; 4] = [
        0x5e43_ead5_5935_da11, 0x9d9b_633e_aefa_a1cd, 0x6e28_d68a_79eb_b7cb, 0xe5f0_809b_e92f_2df1,
    ];

    /// 2·10⁶ normals of four replica streams, every bit pinned, with the slow path (a
    /// wedge's test against the density, and its rejections) and the tail (and its
    /// loop) taken hundreds to tens of thousands of times: an upgrade or a rewrite of the
    /// ziggurat that changed one of them fails here.
    #[test]
    fn two_million_scalar_normals_are_pinned() {
        let (mut paths, mut words, mut next) = (Paths::default(), 0, [0; 4]);
        let mut bits = Vec::with_capacity(LONG_SCALAR.len() * LONG_SCALAR_DRAWS);
        for (k, &(seed, replica)) in LONG_SCALAR.iter().enumerate() {
            let mut rng = noise_stream(seed, replica);
            for _ in 0..LONG_SCALAR_DRAWS {
                let (mut first, mut used) = (None, 0);
                bits.push(normal(&mut WordsFrom(|| {
                    let w = rng.next_u64();
                    first.get_or_insert(w);
                    used += 1;
                    w
                })));
                paths.count(first.unwrap(), used);
                words += used;
            }
            next[k] = rng.next_u64();
        }
        let d = digest(bits.into_iter());
        assert!(paths.tail > 300 && paths.tail_retried > 10, "{paths:?}");
        assert!(
            paths.wedge > 10_000 && paths.wedge_retried > 1_000,
            "{paths:?}"
        );
        assert_eq!(d, LONG_SCALAR_DIGEST);
        assert_eq!(paths, LONG_SCALAR_PATHS);
        assert_eq!(words, LONG_SCALAR_WORDS);
        assert_eq!(next, LONG_SCALAR_NEXT);
    }

    /// Draws of every lane in the long lane test.
    const LONG_LANE_DRAWS: usize = 1_000_000;
    /// `digest` of the lanes' normals, draw by draw, lane by lane.
    const LONG_LANE_DIGEST: u64 = 17_733_697_541_810_324_848;
    /// The paths the lanes' draws took (by their first words; retries are not seen).
    const LONG_LANE_PATHS: Paths = Paths {
        fast: 7_880_402,
        wedge: 117_534,
        tail: 2_064,
        wedge_retried: 0,
        tail_retried: 0,
    };
    /// The state of every lane after its draws.
    #[rustfmt::skip]
    const LONG_LANE_STATE: [[u64; 4]; 8] = [
        [0x85588df17207ba53, 0x30e17e7a22845f58, 0x36f7dc3ded2b3c1a, 0x66a3d1ffbe6b2e52],
        [0xbfc4fc7669ea24c4, 0xa2a276cb2155206b, 0xbdf7a84c95d1722b, 0x56421f723bf727a7],
        [0x84e540ce7fa6caad, 0xd08bb02193300b60, 0xee8803b85da7fa5c, 0x5cd2c1b32d31603f],
        [0xb664bd7713f9fe45, 0x8333337d3de18114, 0x0d68a3425cad6f1b, 0x09bdd09bd8822049],
        [0xb612729b1076c440, 0xc96291dfc947e04b, 0x660c858e79aee901, 0xd360107b9182e3c5],
        [0xeb5191a7aa5016bb, 0x16fe5f3d61695256, 0x9ccc9e9897bc52ba, 0x170823f58c144a11],
        [0xb42136d0ff0014c1, 0x7ec0b34c1db8d397, 0x6372aed8e96c6c64, 0x1c5e10c0fa35dadf],
        [0x9f0f625e51dc7fdc, 0x4186dedb3a615e52, 0xc3f0bae6f114a02a, 0xed84bb42c63e7b7b],
    ];

    /// 8·10⁶ normals of eight lanes (replicas 0 … 7 of seed 99), every bit and the final
    /// states pinned, the slow path and the tail taken thousands of times.
    #[test]
    fn eight_million_lane_normals_are_pinned() {
        let streams: Vec<NoiseRng> = (0..8).map(|r| noise_stream(99, r)).collect();
        let mut lanes = LaneStreams::<8>::new(&streams.iter().collect::<Vec<_>>());
        let mut paths = Paths::default();
        let mut bits = Vec::with_capacity(8 * LONG_LANE_DRAWS);
        for _ in 0..LONG_LANE_DRAWS {
            let first: [u64; 8] = std::array::from_fn(|l| lanes.stream(l).next_u64());
            bits.extend(lanes.normal(layers()));
            for w in first {
                paths.count(w, 1);
            }
        }
        let d = digest(bits.into_iter());
        let state: [[u64; 4]; 8] = std::array::from_fn(|l| lanes.stream(l).s);
        assert!(paths.tail > 1_000 && paths.wedge > 50_000, "{paths:?}");
        assert_eq!(d, LONG_LANE_DIGEST);
        assert_eq!(paths, LONG_LANE_PATHS);
        assert_eq!(state, LONG_LANE_STATE);
    }

    #[test]
    fn a_replicas_stream_and_normals_are_pinned() {
        let mut rng = noise_stream(12345, 3);
        assert_eq!(RAW.map(|_| rng.next_u64()), RAW);
        let mut rng = noise_stream(12345, 3);
        for (k, want) in NORMAL.iter().enumerate() {
            assert_eq!(normal(&mut rng).to_bits(), want.to_bits(), "normal {k}");
        }
        let mut rng = noise_stream(12345, 3);
        assert_eq!(
            digest((0..200_000).map(|_| normal(&mut rng))),
            SINGLE_DIGEST
        );
    }

    #[test]
    fn eight_lanes_are_pinned() {
        let streams: Vec<NoiseRng> = (0..8).map(|r| noise_stream(2024, r)).collect();
        let mut lanes = LaneStreams::<8>::new(&streams.iter().collect::<Vec<_>>());
        for (k, want) in LANE_NORMAL.iter().enumerate() {
            let got = lanes.normal(layers());
            assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "draw {k}");
        }
        for (l, want) in LANE_STATE.iter().enumerate() {
            assert_eq!(lanes.stream(l).s, *want, "state of lane {l}");
        }
        let d = digest((0..25_000).flat_map(|_| lanes.normal(layers())));
        assert_eq!(d, LANES_DIGEST);
    }
}
