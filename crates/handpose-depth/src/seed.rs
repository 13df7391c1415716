//! Seeds and stable hashes for the whole workspace: every seed derived from another (per tree,
//! node, image, sequence, frame), every seeded shuffle and every hash that names a cached file.
//! Each is pinned by a test, because the synthetic data, the forests and the hold-out splits
//! that the recorded figures come from depend on these exact bits.

/// The 64-bit golden ratio, SplitMix64's increment.
pub const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's finaliser: a bijection of `u64` that scatters nearby inputs.
pub const fn finalise(z: u64) -> u64 {
    let z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    let z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A seed from a few words, e.g. `[seed, stream tag, tree, node]` (one SplitMix64 step per
/// word), so that nearby tuples give unrelated streams.
pub fn mix(words: &[u64]) -> u64 {
    words
        .iter()
        .fold(GOLDEN, |h, &w| finalise((h ^ w).wrapping_add(GOLDEN)))
}

/// A 64-bit hash of bytes (FNV-1a) that is the same across runs, platforms and Rust versions,
/// unlike std's hasher: for names of cached files.
pub fn hash_bytes(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Shuffles `items` in place (Fisher–Yates driven by the PCG multiplier's LCG); the same seed
/// gives the same order everywhere.
pub fn shuffle<T>(items: &mut [T], seed: u64) {
    let mut state = seed;
    for i in (1..items.len()).rev() {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        items.swap(i, (state >> 33) as usize % (i + 1));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bits_the_recorded_figures_depend_on_do_not_change() {
        assert_eq!(mix(&[]), GOLDEN);
        assert_eq!(mix(&[1, 2, 3]), 0x48cf_5028_b6df_10db);
        assert_eq!(hash_bytes(b"handpose"), 0xea8b_93d3_3425_c1ad);
        let mut order: Vec<usize> = (0..8).collect();
        shuffle(&mut order, 0x5eed);
        assert_eq!(order, [7, 3, 2, 0, 5, 4, 1, 6]);
        let mut one = [9];
        shuffle(&mut one, 1);
        assert_eq!(one, [9]);
    }
}
