//! Seeds: SplitMix64 (Steele, Lea and Flood 2014), the one generator and mixer every
//! seed of the workspace is derived with, as rand_xoshiro implements it.
//!
//! [`splitmix64`] is one output of a SplitMix64 generator whose state is `z` (add the
//! golden gamma, then the 64-bit finaliser); [`mix`] derives a seed from a seed and a
//! key (a replica index, a hash of a sweep point's values). The noise stream of replica
//! `r` of a run of seed `s` is seeded with `mix(s, r + γ)` ([`crate::dynamics::noise_stream`]);
//! the resampling of the analysis draws from a [`SplitMix64`] generator.
//!
//! ```
//! use polytube_core::seeding::{mix, splitmix64, RngCore, SeedableRng, SplitMix64};
//!
//! let mut g = SplitMix64::seed_from_u64(7);
//! assert_eq!(g.next_u64(), splitmix64(7));
//! assert_eq!(mix(1, 2), splitmix64(1 ^ splitmix64(2)));
//! ```

pub use rand_core::{RngCore, SeedableRng};
pub use rand_xoshiro::SplitMix64;

/// SplitMix64's increment, the golden gamma ⌊2⁶⁴/φ⌋ (odd).
pub const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The first output of a SplitMix64 generator of state `z`: the finaliser of `z + γ`.
#[inline]
pub fn splitmix64(z: u64) -> u64 {
    SplitMix64::seed_from_u64(z).next_u64()
}

/// A seed derived from `seed` and `key`: `splitmix64(seed ⊕ splitmix64(key))`, so that
/// neighbouring keys give unrelated seeds.
#[inline]
pub fn mix(seed: u64, key: u64) -> u64 {
    splitmix64(seed ^ splitmix64(key))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The algorithm as published (and as the workspace's copies wrote it).
    fn published(mut z: u64) -> u64 {
        z = z.wrapping_add(GAMMA);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    #[test]
    fn rand_xoshiro_is_the_published_splitmix64() {
        // Vigna's reference outputs for state 1234567.
        let mut g = SplitMix64::seed_from_u64(1_234_567);
        let want = [
            6_457_827_717_110_365_317,
            3_203_168_211_198_807_973,
            9_817_491_932_198_370_423,
            4_593_380_528_125_082_431,
            16_408_922_859_458_223_821,
        ];
        assert_eq!(want.map(|_| g.next_u64()), want);
        // The generator's n-th output is the finaliser of its state + n γ, for any state.
        let mut z = 0x0123_4567_89AB_CDEFu64;
        for _ in 0..1000 {
            assert_eq!(splitmix64(z), published(z));
            let mut g = SplitMix64::seed_from_u64(z);
            for n in 0..4u64 {
                assert_eq!(
                    g.next_u64(),
                    published(z.wrapping_add(n.wrapping_mul(GAMMA)))
                );
            }
            z = published(z);
        }
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
    }
}
