//! Scoring a small node by sorting: its dense histogram would be mostly empty, so each
//! candidate's (bin, label) keys are sorted and swept instead.

use super::bins::compute_bins;
use super::candidate::{Split, consider};
use super::level::Level;
use super::sample::Sample;
use super::sweep::Sweep;

/// Candidate `c`'s `(bin << 8) | label` key of every sample, sorted, into `keys`; `bins` holds
/// each sample's bins of the node's `nc` candidates, a row per sample. The one encoding both the
/// local scorer and the distributed histograms read, so that both count the same cells.
pub(super) fn sorted_keys(
    keys: &mut Vec<u32>,
    samples: &[Sample],
    bins: &[u8],
    nc: usize,
    c: usize,
) {
    keys.clear();
    keys.extend(
        samples
            .iter()
            .zip(bins.chunks_exact(nc))
            .map(|(s, row)| ((row[c] as u32) << 8) | s.label as u32),
    );
    keys.sort_unstable();
}

/// The best split of splittable node `j` of `level`.
pub(super) fn score_sorted(level: &Level, j: usize) -> Option<Split> {
    let (ctx, samples, candidates) = (level.ctx, level.samples_of(j), level.candidates(j));
    let mut sweep = Sweep::new(ctx, level.total(j));
    let nc = candidates.len();
    let mut bins = vec![0u8; samples.len() * nc];
    compute_bins(level.set, samples, &candidates, ctx, &mut bins);
    let mut keys: Vec<u32> = Vec::with_capacity(samples.len());
    let mut best: Option<Split> = None;
    for (ci, c) in candidates.iter().enumerate() {
        sorted_keys(&mut keys, samples, &bins, nc, ci);
        sweep.reset();
        let mut i = 0;
        while i < keys.len() {
            let k = keys[i];
            let mut j = i + 1;
            while j < keys.len() && keys[j] == k {
                j += 1;
            }
            sweep.add((k >> 8) as usize, (k & 0xff) as usize, (j - i) as u32);
            i = j;
        }
        consider(&mut best, sweep.result(), ci, c, ctx);
    }
    best
}
