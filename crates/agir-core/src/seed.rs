//! Deterministic seed derivation.
//!
//! Runs are seeded once; every environment copy and every episode gets its own seed derived from
//! that one with SplitMix64, so the same run seed always gives the same trajectories, whatever the
//! number of threads.

/// One step of SplitMix64 (Steele, Lea and Flood 2014): a bijective mixer of 64-bit values.
pub const fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of episode `episode` of environment copy `index` in a run seeded with `run_seed`.
///
/// Episode 0 of copy 0 is seeded with `run_seed` itself, so a single environment reset with seed
/// S and a one-copy vector seeded with S start from the same level.
pub const fn episode_seed(run_seed: u64, index: u64, episode: u64) -> u64 {
    if index == 0 && episode == 0 {
        return run_seed;
    }
    splitmix64(splitmix64(run_seed ^ splitmix64(index)).wrapping_add(episode))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn episode_seeds_are_distinct_and_stable() {
        let mut seen = std::collections::HashSet::new();
        for i in 0..16 {
            for e in 0..64 {
                assert!(seen.insert(episode_seed(7, i, e)), "collision at {i},{e}");
            }
        }
        assert_eq!(episode_seed(7, 0, 0), 7);
        assert_eq!(episode_seed(7, 3, 5), episode_seed(7, 3, 5));
        assert_ne!(episode_seed(7, 3, 5), episode_seed(8, 3, 5));
    }
}
