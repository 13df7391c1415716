//! The best and runner-up bones of a voxel's class distribution.

/// The first index of the largest value and the first index of the largest among the others,
/// with their values, in one pass (`(0, f32::MIN)` for a runner-up of one value): what a
/// first-maximum scan and then a second scan skipping it would find. A strictly larger value
/// demotes the best to runner-up; an equal or smaller one can only take the runner-up's place
/// if strictly larger than it, so the earlier index wins ties in both places.
#[inline]
pub(super) fn top_two(d: &[f32]) -> ((usize, f32), (usize, f32)) {
    let mut best = (0usize, f32::MIN);
    let mut second = (0usize, f32::MIN);
    for (i, &x) in d.iter().enumerate() {
        if x > best.1 {
            second = best;
            best = (i, x);
        } else if x > second.1 {
            second = (i, x);
        }
    }
    (best, second)
}

#[cfg(test)]
mod tests {
    use super::top_two;

    /// The two scans the one pass replaces.
    fn two_scans(d: &[f32]) -> ((usize, f32), (usize, f32)) {
        let best = d.iter().enumerate().fold(
            (0usize, f32::MIN),
            |b, (i, &x)| {
                if x > b.1 { (i, x) } else { b }
            },
        );
        let second = d.iter().enumerate().fold((0usize, f32::MIN), |b, (i, &x)| {
            if i != best.0 && x > b.1 { (i, x) } else { b }
        });
        (best, second)
    }

    #[test]
    fn one_pass_finds_what_two_scans_find_ties_included() {
        // Values from a few levels, so that ties with the best and the runner-up are common.
        let mut state = 12345u32;
        let mut next = || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 29) as f32 * 0.125
        };
        for len in 1..20 {
            for _ in 0..500 {
                let d: Vec<f32> = (0..len).map(|_| next()).collect();
                let (a, b) = (top_two(&d), two_scans(&d));
                assert_eq!(
                    (a.0.0, a.0.1.to_bits(), a.1.0, a.1.1.to_bits()),
                    (b.0.0, b.0.1.to_bits(), b.1.0, b.1.1.to_bits()),
                    "{d:?}"
                );
            }
        }
    }
}
