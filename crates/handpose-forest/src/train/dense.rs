//! Scoring the big nodes of a level with dense histograms `[node][candidate][bin][label]` of
//! `u32` counts, accumulated in parallel over (node, sample block) work items: a block's bins
//! for all the node's candidates first, then counted tile by tile into the shared histograms.
//! The counts are integers, so the sum is exact and the result is the same for any thread count
//! or order. Nodes' tiles are processed in chunks that fit `histogram_budget_bytes`.

use super::bins::compute_bins;
use super::candidate::{Candidate, Split, consider};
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
        set, ctx, samples, ..
    } = *level;
    let p = set.params();
    // Deep in a tree a node holds 3–5 of the 17 labels: its histograms count only those, so
    // that clearing and sweeping them, not the features, stops being most of a deep level's
    // work. Ascending, so that the sweep meets the labels in the order it would in all 17.
    let shapes: Vec<NodeLabels> = dense
        .iter()
        .map(|&j| NodeLabels::new(level.total(j)))
        .collect();
    // Slots: (index into `dense`, first candidate, candidates), each about a tile's bytes.
    let mut slots: Vec<(usize, usize, usize)> = Vec::new();
    for (d, shape) in shapes.iter().enumerate() {
        let cand_len = ctx.bins() * shape.present.len();
        let tile = (TILE_BYTES / (cand_len * 4)).clamp(1, p.candidate_offsets);
        let mut c0 = 0;
        while c0 < p.candidate_offsets {
            let n = tile.min(p.candidate_offsets - c0);
            slots.push((d, c0, n));
            c0 += n;
        }
    }
    let slot_bytes =
        |&(d, _, n): &(usize, usize, usize)| n * ctx.bins() * shapes[d].present.len() * 4;
    // Chunks of consecutive slots whose histograms fit the budget together (at least one).
    let mut chunks: Vec<&[(usize, usize, usize)]> = Vec::new();
    let mut first = 0;
    let mut bytes = 0;
    for (i, slot) in slots.iter().enumerate() {
        let b = slot_bytes(slot);
        if i > first && bytes + b > p.histogram_budget_bytes {
            chunks.push(&slots[first..i]);
            first = i;
            bytes = 0;
        }
        bytes += b;
    }
    chunks.push(&slots[first..]);
    // Per dense node: best over its slots, merged in slot order.
    let mut node_best: Vec<Option<Split>> = vec![None; dense.len()];
    // One arena for every chunk's histograms, the tree's (`Level::arena`), cleared per chunk:
    // fresh allocations of this size are fresh pages, and deep in a tree, with thousands of
    // nodes a level, their page faults cost more than the counting. It holds the largest
    // chunk, so the histograms never take more than the budget, however their sizes vary.
    let largest = chunks
        .iter()
        .map(|c| c.iter().map(slot_bytes).sum::<usize>())
        .max()
        .unwrap_or(0);
    let mut arena = level.arena.lock().unwrap_or_else(|e| e.into_inner());
    if arena.len() < largest / 4 {
        arena.resize(largest / 4, 0);
    }
    for chunk in chunks {
        let mut rest: &mut [u32] = &mut arena[..];
        let mut hists: Vec<Mutex<&mut [u32]>> = Vec::with_capacity(chunk.len());
        for slot in chunk {
            let (h, tail) = std::mem::take(&mut rest).split_at_mut(slot_bytes(slot) / 4);
            hists.push(Mutex::new(h));
            rest = tail;
        }
        hists.par_iter_mut().for_each(|h| {
            h.get_mut().unwrap_or_else(|e| e.into_inner()).fill(0);
        });
        // Runs of consecutive slots of one node: (index into `dense`, first slot, end slot).
        let mut runs: Vec<(usize, usize, usize)> = Vec::new();
        // Each slot's run.
        let mut slot_run: Vec<usize> = Vec::with_capacity(chunk.len());
        for (si, &(d, _, _)) in chunk.iter().enumerate() {
            match runs.last_mut() {
                Some(r) if r.0 == d => r.2 = si + 1,
                _ => runs.push((d, si, si + 1)),
            }
            slot_run.push(runs.len() - 1);
        }
        // Each run's node's candidates, drawn for this chunk only.
        let cands: Vec<Vec<Candidate>> = runs
            .par_iter()
            .map(|&(d, _, _)| level.candidates(dense[d]))
            .collect();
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
                let cands = &cands[ri][c0..c0 + nc];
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
                    count_bins(block, bins, nc, ct - c0, n, ctx, &shapes[d], &mut h[..]);
                    progress(TrainProgress::Evaluated((block.len() * n) as u64));
                }
            },
        );
        let results: Vec<Option<Split>> = chunk
            .par_iter()
            .zip(hists.par_iter_mut())
            .zip(&slot_run)
            .map(|((&(d, c0, n), h), &ri)| {
                let h: &[u32] = h.get_mut().unwrap_or_else(|e| e.into_inner());
                let present = &shapes[d].present;
                let cand_len = ctx.bins() * present.len();
                let mut sweep = Sweep::new(ctx, level.total(dense[d]));
                let mut best: Option<Split> = None;
                for c in 0..n {
                    sweep.reset();
                    let hc = &h[c * cand_len..(c + 1) * cand_len];
                    for (b, row) in hc.chunks_exact(present.len()).enumerate() {
                        for (&l, &x) in present.iter().zip(row) {
                            if x > 0 {
                                sweep.add(b, l as usize, x);
                            }
                        }
                    }
                    let cand = &cands[ri][c0 + c];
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

/// The labels a node's samples have: its histograms' label axis.
struct NodeLabels {
    /// The labels present, ascending.
    present: Vec<u8>,
    /// Each label's place in `present` (labels absent: never read).
    place: Vec<u8>,
}

impl NodeLabels {
    /// The labels of a node whose label counts are `total`.
    fn new(total: &[u32]) -> NodeLabels {
        let present: Vec<u8> = (0..total.len())
            .filter(|&l| total[l] > 0)
            .map(|l| l as u8)
            .collect();
        let mut place = vec![0u8; total.len()];
        for (i, &l) in present.iter().enumerate() {
            place[l as usize] = i as u8;
        }
        NodeLabels { present, place }
    }
}

/// Counts candidates `first..first + n` of each sample's row of `bins` (`nc` per sample) into
/// `hist` (`[candidate][bin][label]`, the labels those of `labels`).
#[allow(clippy::too_many_arguments)]
fn count_bins(
    samples: &[Sample],
    bins: &[u8],
    nc: usize,
    first: usize,
    n: usize,
    ctx: &Ctx,
    labels: &NodeLabels,
    hist: &mut [u32],
) {
    let k = labels.present.len();
    let cand_len = ctx.bins() * k;
    let hist = &mut hist[..n * cand_len];
    for (s, row) in samples.iter().zip(bins.chunks_exact(nc)) {
        let l = labels.place[s.label as usize] as usize;
        let row = &row[first..first + n];
        for (c, &b) in row.iter().enumerate() {
            hist[c * cand_len + b as usize * k + l] += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counting_a_tile_counts_its_samples_once_per_candidate_under_their_labels() {
        let ctx = Ctx {
            classes: 17,
            thresholds: 20,
            shift: 0,
            w: vec![1.0; 17],
            lnw: vec![0.0; 17],
            nlnn: vec![0.0; 4],
        };
        let nc = 29;
        // A deep node's few labels: 2, 5 and 11.
        let label_of = |i: u16| [2u8, 5, 11][i as usize % 3];
        let samples: Vec<Sample> = (0..100u16)
            .map(|i| Sample {
                img: 0,
                x: i,
                y: 0,
                depth: 500,
                label: label_of(i),
            })
            .collect();
        let mut total = vec![0u32; 17];
        for s in &samples {
            total[s.label as usize] += 1;
        }
        let labels = NodeLabels::new(&total);
        assert_eq!(labels.present, [2, 5, 11]);
        let bins: Vec<u8> = (0..samples.len() * nc)
            .map(|i| (i * 7 % ctx.bins()) as u8)
            .collect();
        let cand_len = ctx.bins() * 3;
        let mut h = vec![0u32; 10 * cand_len];
        count_bins(&samples, &bins, nc, 7, 10, &ctx, &labels, &mut h);
        assert_eq!(
            h.iter().map(|&x| x as usize).sum::<usize>(),
            samples.len() * 10
        );
        // Every sample counted in its label's column of its bin, for each of the 10 candidates
        // (tile column c is the row's candidate 7 + c).
        let mut expected = vec![0u32; 10 * cand_len];
        for (i, s) in samples.iter().enumerate() {
            let place = labels.present.iter().position(|&l| l == s.label).unwrap();
            for c in 0..10 {
                let b = bins[i * nc + 7 + c] as usize;
                expected[c * cand_len + b * 3 + place] += 1;
            }
        }
        assert_eq!(h, expected);
    }
}
