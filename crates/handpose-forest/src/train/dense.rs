//! Scoring the big nodes of a level with dense histograms `[node][candidate][bin][label]` of
//! `u32` counts, accumulated in parallel over (node, sample block) work items: a block's bins
//! for all the node's candidates first, then counted tile by tile into the shared histograms.
//! The counts are integers, so the sum is exact and the result is the same for any thread count
//! or order. Nodes' tiles are processed in chunks that fit `histogram_budget_bytes`.

use super::bins::compute_bins;
use super::candidate::{Split, consider};
use super::level::Level;
use super::progress::TrainProgress;
use super::sample::Sample;
use super::sweep::{Ctx, Sweep};
use rayon::prelude::*;
use std::sync::Mutex;

/// Samples in one dense work item: their bins for a node's candidates (up to 2000 bytes a
/// sample) stay in L2.
const BLOCK: usize = 512;
/// Bytes of one work item's histogram tile (kept in L2).
const TILE_BYTES: usize = 256 * 1024;

/// Scores splittable nodes `dense` of `level` into `best` (indexed like `level.frontier`), in
/// chunks of (node, tile) slots that fit the memory budget; reports the evaluations done to
/// `progress`.
pub(super) fn score_dense(
    level: &Level,
    dense: &[usize],
    progress: &(dyn Fn(TrainProgress) + Sync),
    best: &mut [Option<Split>],
) {
    if dense.is_empty() {
        return;
    }
    let Level {
        set,
        ctx,
        samples,
        candidates,
        ..
    } = *level;
    let p = set.params();
    let cand_len = ctx.bins() * ctx.classes;
    let tile = (TILE_BYTES / (cand_len * 4)).clamp(1, p.candidate_offsets);
    // Slots: (index into `dense`, first candidate, candidates).
    let mut slots: Vec<(usize, usize, usize)> = Vec::new();
    for (d, _) in dense.iter().enumerate() {
        let mut c0 = 0;
        while c0 < p.candidate_offsets {
            let n = tile.min(p.candidate_offsets - c0);
            slots.push((d, c0, n));
            c0 += n;
        }
    }
    let budget_slots = (p.histogram_budget_bytes / (tile * cand_len * 4)).max(1);
    // Per dense node: best over its slots, merged in slot order.
    let mut node_best: Vec<Option<Split>> = vec![None; dense.len()];
    // Allocated once and cleared per chunk: fresh allocations of this size are fresh pages, and
    // deep in a tree, with thousands of nodes a level, their page faults cost more than the
    // counting.
    let mut hists: Vec<Mutex<Vec<u32>>> = (0..budget_slots.min(slots.len()))
        .map(|_| Mutex::new(Vec::new()))
        .collect();
    for chunk in slots.chunks(budget_slots) {
        hists[..chunk.len()]
            .par_iter_mut()
            .zip(chunk)
            .for_each(|(h, &(_, _, n))| {
                let h = h.get_mut().unwrap_or_else(|e| e.into_inner());
                h.clear();
                h.resize(n * cand_len, 0);
            });
        // Runs of consecutive slots of one node: (index into `dense`, first slot, end slot).
        let mut runs: Vec<(usize, usize, usize)> = Vec::new();
        for (si, &(d, _, _)) in chunk.iter().enumerate() {
            match runs.last_mut() {
                Some(r) if r.0 == d => r.2 = si + 1,
                _ => runs.push((d, si, si + 1)),
            }
        }
        // Work items: (run, block start, block end). A block's features for all the run's
        // candidates are computed first, sample by sample, so that the probes of one sample
        // stay in the cache (deep in a tree a node's samples come from many images, one or
        // two each); then they are counted into each tile's histogram in turn.
        let mut items: Vec<(usize, usize, usize)> = Vec::new();
        for (ri, &(d, _, _)) in runs.iter().enumerate() {
            let o = level.open(dense[d]);
            let mut b = o.start;
            while b < o.end {
                let e = (b + BLOCK).min(o.end);
                items.push((ri, b, e));
                b = e;
            }
        }
        items.par_iter().enumerate().for_each_init(
            Vec::new,
            |bins: &mut Vec<u8>, (k, &(ri, b, e))| {
                let (d, s0, s1) = runs[ri];
                let c0 = chunk[s0].1;
                let nc = chunk[s0..s1].iter().map(|&(_, _, n)| n).sum::<usize>();
                let cands = &candidates[dense[d]][c0..c0 + nc];
                let block = &samples[b..e];
                bins.clear();
                bins.resize(block.len() * nc, 0);
                compute_bins(set, block, cands, ctx, bins);
                // Threads working on the same node start at different tiles, so they rarely
                // wait for each other's lock.
                let tiles = s1 - s0;
                for t in 0..tiles {
                    let si = s0 + (t + k) % tiles;
                    let (_, ct, n) = chunk[si];
                    let mut h = hists[si].lock().unwrap_or_else(|e| e.into_inner());
                    count_bins(block, bins, nc, ct - c0, n, ctx, &mut h);
                    progress(TrainProgress::Evaluated((block.len() * n) as u64));
                }
            },
        );
        let results: Vec<Option<Split>> = chunk
            .par_iter()
            .zip(hists.par_iter_mut())
            .map(|(&(d, c0, n), h)| {
                let h = h.get_mut().unwrap_or_else(|e| e.into_inner());
                let mut sweep = Sweep::new(ctx, level.total(dense[d]));
                let mut best: Option<Split> = None;
                for c in 0..n {
                    sweep.reset();
                    let hc = &h[c * cand_len..(c + 1) * cand_len];
                    for (b, row) in hc.chunks_exact(ctx.classes).enumerate() {
                        for (l, &x) in row.iter().enumerate() {
                            if x > 0 {
                                sweep.add(b, l, x);
                            }
                        }
                    }
                    let cand = &candidates[dense[d]][c0 + c];
                    consider(&mut best, sweep.result(), c0 + c, cand, ctx);
                }
                best
            })
            .collect();
        for (&(d, _, _), r) in chunk.iter().zip(results) {
            if let Some(r) = r
                && node_best[d].is_none_or(|b| r.gain > b.gain)
            {
                node_best[d] = Some(r);
            }
        }
    }
    for (d, r) in node_best.into_iter().enumerate() {
        best[level.splittable[dense[d]]] = r;
    }
}

/// Counts candidates `first..first + n` of each sample's row of `bins` (`nc` per sample) into
/// `hist` (`[candidate][bin][label]`).
fn count_bins(
    samples: &[Sample],
    bins: &[u8],
    nc: usize,
    first: usize,
    n: usize,
    ctx: &Ctx,
    hist: &mut [u32],
) {
    let cand_len = ctx.bins() * ctx.classes;
    let hist = &mut hist[..n * cand_len];
    for (s, row) in samples.iter().zip(bins.chunks_exact(nc)) {
        let l = s.label as usize;
        let row = &row[first..first + n];
        for (c, &b) in row.iter().enumerate() {
            hist[c * cand_len + b as usize * ctx.classes + l] += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counting_a_tile_counts_its_samples_once_per_candidate() {
        let ctx = Ctx {
            classes: 17,
            thresholds: 20,
            shift: 0,
            w: vec![1.0; 17],
            lnw: vec![0.0; 17],
            nlnn: vec![0.0; 4],
        };
        let nc = 29;
        let samples: Vec<Sample> = (0..100u16)
            .map(|i| Sample {
                img: 0,
                x: i,
                y: 0,
                depth: 500,
                label: (i % 17) as u8,
            })
            .collect();
        let bins: Vec<u8> = (0..samples.len() * nc)
            .map(|i| (i * 7 % ctx.bins()) as u8)
            .collect();
        let mut h = vec![0u32; 10 * ctx.bins() * 17];
        count_bins(&samples, &bins, nc, 7, 10, &ctx, &mut h);
        assert_eq!(
            h.iter().map(|&x| x as usize).sum::<usize>(),
            samples.len() * 10
        );
        // Sample 3's candidate 7 is tile column 0.
        let b = bins[3 * nc + 7] as usize;
        assert!(h[b * 17 + 3] >= 1);
    }
}
