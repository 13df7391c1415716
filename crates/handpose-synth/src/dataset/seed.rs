//! The random streams of sequences and frames.

/// A seed per (seed, sequence, frame) triple. The triple's combination is older than
/// [`handpose_depth::seed::mix`] and stays as it is: every synthetic frame depends on it.
pub(super) fn mix(seed: u64, a: u64, b: u64) -> u64 {
    handpose_depth::seed::finalise(
        seed ^ a.wrapping_mul(handpose_depth::seed::GOLDEN)
            ^ b.wrapping_mul(0xC2B2_AE3D_27D4_EB4F).rotate_left(29),
    )
}
