//! The plant's one random stream: xoshiro256++ (Blackman & Vigna, "Scrambled linear
//! pseudorandom number generators", ACM TOMS 2021) from `rand_xoshiro`, seeded from the
//! `u64` seed by SplitMix64 (`seed_from_u64`). Drop, motion noise and shot noise all draw
//! from it, in a fixed order, so a seed fixes a run bit for bit. Its 256-bit state is part
//! of the plant's serialisable state ([`crate::plant::PlantState`]).
//!
//! Why not ChaCha8: the integrator draws four normal deviates per substep, and ChaCha8's
//! block function plus the Ziggurat cost ≈ 4 ns per deviate — as much as the rest of the
//! substep. xoshiro256++ passes BigCrush and PractRand (to the tested 32 TB) and costs
//! ~1 ns per 64-bit word; the simulation needs statistical quality, not unpredictability.
//! (ChaCha with fewer rounds would be faster but is not a quality-vetted stream.) Its
//! stream is fixed by the published algorithm, so it cannot change between releases as
//! `StdRng` may; the tests pin reference outputs.

use rand::{RngCore, SeedableRng};

/// The plant's generator type.
pub type PlantRng = rand_xoshiro::Xoshiro256PlusPlus;

/// The generator for a run with `seed`.
pub fn seeded(seed: u64) -> PlantRng {
    PlantRng::seed_from_u64(seed)
}

/// Whether `rng` is in the all-zero state, which xoshiro never reaches from a seed and
/// cannot leave (it would output zeros forever). That state is the generator's only
/// fixed point: every other state moves on a single cycle of length 2²⁵⁶ − 1.
pub fn is_degenerate(rng: &PlantRng) -> bool {
    let mut next = rng.clone();
    next.next_u64();
    next == *rng
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stream_is_xoshiro256_plus_plus_seeded_by_splitmix64() {
        // Reference outputs of xoshiro256++ seeded by SplitMix64, as pinned before the
        // generator came from `rand_xoshiro` (the plant's former own implementation).
        let reference: [(u64, [u64; 5], u32); 4] = [
            (
                0,
                [
                    5987356902031041503,
                    7051070477665621255,
                    6633766593972829180,
                    211316841551650330,
                    9136120204379184874,
                ],
                88327031,
            ),
            (
                1,
                [
                    14971601782005023387,
                    13781649495232077965,
                    1847458086238483744,
                    13765271635752736470,
                    3406718355780431780,
                ],
                2536087498,
            ),
            (
                7,
                [
                    1021219803524665661,
                    3174977118032272916,
                    13236943193235544178,
                    7880630202246103356,
                    17776380574336353142,
                ],
                2000182114,
            ),
            (
                u64::MAX,
                [
                    6254647548650071986,
                    16610832622747802512,
                    16422857234328439435,
                    5048281510058307187,
                    12093889312535503841,
                ],
                1727134506,
            ),
        ];
        for (seed, words, word32) in reference {
            let mut rng = seeded(seed);
            assert_eq!(words.map(|_| rng.next_u64()), words, "seed {seed}");
            assert_eq!(rng.next_u32(), word32, "seed {seed}");
            assert!(!is_degenerate(&rng));
        }
        let mut bytes = [0u8; 13];
        seeded(1).fill_bytes(&mut bytes);
        assert_eq!(bytes[..8], 14971601782005023387u64.to_le_bytes());
        assert_eq!(bytes[8..], 13781649495232077965u64.to_le_bytes()[..5]);
    }
}
