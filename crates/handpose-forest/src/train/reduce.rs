//! The seam between growing a tree and where its samples live: each level, the trainer hands
//! the level to a [`LevelReduce`], which returns the decision of every node that may split.
//!
//! [`LocalReduce`] scores the level from the samples in this process (the default, today's
//! single-machine path). A distributed reducer (`handpose-forest-timely`) holds only some
//! images' samples per worker: it sums the workers' label counts ([`LevelReduce::sum_counts`])
//! and their per-node histograms ([`LevelView::local_histograms`]) at each node's owner, which
//! decides with the same sweep ([`LevelView::decide`]). The histograms are integer counts, so
//! the sums, and hence the trees, are the same whatever the split of the images.

use super::bins::compute_bins;
use super::candidate::{Split, consider};
use super::level::Level;
use super::progress::TrainProgress;
use super::sorted::sorted_keys;
use super::sweep::Sweep;
use crate::error::Result;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Mutex;

/// The chosen split of one node: its candidate (an index into the node's candidates, which
/// every worker draws alike from the seed), the threshold and the information gain.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NodeDecision {
    /// Index of the winning candidate among the node's candidates.
    pub candidate: u32,
    /// Samples whose feature is below it go left.
    pub threshold: i32,
    /// Information gain (nats) of the split.
    pub gain: f64,
}

impl From<Split> for NodeDecision {
    fn from(s: Split) -> Self {
        NodeDecision {
            candidate: s.candidate as u32,
            threshold: s.threshold,
            gain: s.gain,
        }
    }
}

impl From<NodeDecision> for Split {
    fn from(d: NodeDecision) -> Self {
        Split {
            candidate: d.candidate as usize,
            threshold: d.threshold,
            gain: d.gain,
        }
    }
}

/// Sparse counts `[candidate][bin][label]` of one node's samples: the non-zero cells as
/// (flat index, count), indices ascending. Summing two is merging them, exactly.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct NodeHistogram {
    /// The node's id in its tree.
    pub node: u32,
    /// Non-zero cells, `(candidate * bins + bin) * classes + label`, ascending.
    pub cells: Vec<(u32, u32)>,
}

impl NodeHistogram {
    /// Adds `other`'s counts (of the same node) to these.
    pub fn merge(&mut self, other: &NodeHistogram) {
        let (a, b) = (&self.cells, &other.cells);
        let mut out = Vec::with_capacity(a.len().max(b.len()));
        let (mut i, mut j) = (0, 0);
        while i < a.len() && j < b.len() {
            match a[i].0.cmp(&b[j].0) {
                std::cmp::Ordering::Less => {
                    out.push(a[i]);
                    i += 1;
                }
                std::cmp::Ordering::Greater => {
                    out.push(b[j]);
                    j += 1;
                }
                std::cmp::Ordering::Equal => {
                    out.push((a[i].0, a[i].1 + b[j].1));
                    i += 1;
                    j += 1;
                }
            }
        }
        out.extend_from_slice(&a[i..]);
        out.extend_from_slice(&b[j..]);
        self.cells = out;
    }

    /// Bytes of the cells on the wire (8 per cell, plus the node id).
    pub fn payload_bytes(&self) -> usize {
        4 + self.cells.len() * 8
    }
}

/// One level of a tree as a reducer sees it: the nodes that may split, their candidates and
/// their (global) label counts, and the samples of this worker.
pub struct LevelView<'a> {
    pub(super) level: Level<'a>,
    pub(super) depth: usize,
    pub(super) progress: &'a (dyn Fn(TrainProgress) + Sync),
}

impl LevelView<'_> {
    /// The tree being grown (0-based).
    pub fn tree(&self) -> usize {
        self.level.tree
    }

    /// The level (the root's is 0).
    pub fn level(&self) -> usize {
        self.depth
    }

    /// Nodes that may split at this level (the rest become leaves).
    pub fn splittable(&self) -> usize {
        self.level.splittable.len()
    }

    /// Splittable node `j`'s id in the tree.
    pub fn node(&self, j: usize) -> u32 {
        self.level.open(j).node
    }

    /// Splittable node `j`'s samples over all workers (its global label counts).
    pub fn samples(&self, j: usize) -> u64 {
        self.level.total(j).iter().map(|&c| c as u64).sum()
    }

    /// Candidates per node.
    pub fn candidates(&self) -> usize {
        self.level.set.params().candidate_offsets
    }

    /// The parameters' memory budget for histograms.
    pub fn histogram_budget_bytes(&self) -> usize {
        self.level.set.params().histogram_budget_bytes
    }

    /// Cells of one node's dense histogram (`candidates × bins × classes`).
    pub fn cells_per_node(&self) -> usize {
        self.candidates() * self.level.ctx.bins() * self.level.ctx.classes
    }

    /// A bound on the bytes of node `j`'s sparse histogram (what is held and sent), from its
    /// samples over all workers so that every worker batches nodes alike: a sample adds at
    /// most one cell per candidate.
    pub fn histogram_bytes(&self, j: usize) -> usize {
        let n = self.samples(j) as usize;
        self.cells_per_node()
            .min(n.saturating_mul(self.candidates()))
            .saturating_mul(8)
    }

    /// The histograms of this worker's samples of splittable nodes `js`, in that order.
    /// Nodes with many local samples are counted densely, one node at a time with its
    /// blocks of samples over the threads, then made sparse; the others, in parallel, by
    /// sorting each candidate's (bin, label) keys, as the single-machine trainer scores its
    /// small nodes.
    pub fn local_histograms(&self, js: &[usize]) -> Vec<NodeHistogram> {
        const BLOCK: usize = 512;
        let lv = &self.level;
        let cells = self.cells_per_node();
        let (classes, bins) = (lv.ctx.classes, lv.ctx.bins());
        let dense_min = bins * classes / 8;
        let local = |j: usize| lv.samples_of(j).len();
        let mut out: Vec<NodeHistogram> = js
            .iter()
            .map(|&j| NodeHistogram {
                node: self.node(j),
                cells: Vec::new(),
            })
            .collect();
        let (big, small): (Vec<usize>, Vec<usize>) =
            (0..js.len()).partition(|&k| local(js[k]) >= dense_min);

        let small_cells: Vec<Vec<(u32, u32)>> = small
            .par_iter()
            .map(|&k| {
                let j = js[k];
                let (samples, cands) = (lv.samples_of(j), lv.candidates(j));
                let nc = cands.len();
                let mut row_bins = vec![0u8; samples.len() * nc];
                compute_bins(lv.set, samples, &cands, lv.ctx, &mut row_bins);
                let mut keys: Vec<u32> = Vec::with_capacity(samples.len());
                let mut cells_out = Vec::new();
                for c in 0..nc {
                    sorted_keys(&mut keys, samples, &row_bins, nc, c);
                    let base = (c * bins * classes) as u32;
                    for run in keys.chunk_by(|a, b| a == b) {
                        let k = run[0];
                        let at = base + (k >> 8) * classes as u32 + (k & 0xff);
                        cells_out.push((at, run.len() as u32));
                    }
                }
                (self.progress)(TrainProgress::Evaluated((samples.len() * nc) as u64));
                cells_out
            })
            .collect();
        for (&k, c) in small.iter().zip(small_cells) {
            out[k].cells = c;
        }

        // One big node at a time, its blocks over the threads: a single dense histogram is
        // alive whatever the number of nodes (13.7 MB for the paper's preset).
        let threads = rayon::current_num_threads().max(1);
        let hist = Mutex::new(Vec::<u32>::new());
        for &k in &big {
            let j = js[k];
            let o = lv.open(j);
            let cands = lv.candidates(j);
            let nc = cands.len();
            // Blocks small enough that every thread gets some, large enough to amortise
            // the lock.
            let block = (o.end - o.start).div_ceil(4 * threads).clamp(32, BLOCK);
            {
                let mut h = hist.lock().unwrap_or_else(|e| e.into_inner());
                h.clear();
                h.resize(cells, 0);
            }
            let starts: Vec<usize> = (o.start..o.end).step_by(block).collect();
            starts
                .par_iter()
                .for_each_init(Vec::new, |scratch: &mut Vec<u8>, &b| {
                    let samples = &lv.samples[b..(b + block).min(o.end)];
                    scratch.clear();
                    scratch.resize(samples.len() * nc, 0);
                    compute_bins(lv.set, samples, &cands, lv.ctx, scratch);
                    let mut h = hist.lock().unwrap_or_else(|e| e.into_inner());
                    for (s, row) in samples.iter().zip(scratch.chunks_exact(nc)) {
                        let l = s.label as usize;
                        for (c, &bin) in row.iter().enumerate() {
                            h[(c * bins + bin as usize) * classes + l] += 1;
                        }
                    }
                    drop(h);
                    (self.progress)(TrainProgress::Evaluated((samples.len() * nc) as u64));
                });
            let h = hist.lock().unwrap_or_else(|e| e.into_inner());
            out[k].cells = h
                .iter()
                .enumerate()
                .filter(|&(_, &n)| n > 0)
                .map(|(i, &n)| (i as u32, n))
                .collect();
        }
        out
    }

    /// The best split of splittable node `j` given the sum of all workers' histograms of it:
    /// the same sweep, in the same order (candidates, then bins, then labels ascending), as
    /// the single-machine scoring, so the same decision.
    pub fn decide(&self, j: usize, hist: &NodeHistogram) -> Option<NodeDecision> {
        let lv = &self.level;
        let ctx = lv.ctx;
        let per_cand = ctx.bins() * ctx.classes;
        let mut sweep = Sweep::new(ctx, lv.total(j));
        let mut best: Option<Split> = None;
        let cands = lv.candidates(j);
        let mut cells = hist.cells.iter().peekable();
        for (ci, cand) in cands.iter().enumerate() {
            sweep.reset();
            let end = ((ci + 1) * per_cand) as u32;
            while let Some(&&(i, n)) = cells.peek() {
                if i >= end {
                    break;
                }
                let within = i as usize - ci * per_cand;
                sweep.add(within / ctx.classes, within % ctx.classes, n);
                cells.next();
            }
            consider(&mut best, sweep.result(), ci, cand, ctx);
        }
        best.map(NodeDecision::from)
    }
}

/// Decides the splits of each level of a tree being grown: where the samples are and how
/// their statistics are summed. Called by [`Forest::train_with`](crate::Forest::train_with)
/// on every worker of a run, in the same order.
pub trait LevelReduce {
    /// Sums `counts` element-wise over all workers, in place (label counts, frames, images).
    fn sum_counts(&mut self, counts: &mut [u64]) -> Result<()>;

    /// The decision of every splittable node of `level` (`None`: no split separates its
    /// samples), in the order of [`LevelView::node`].
    fn reduce_level(&mut self, level: &LevelView<'_>) -> Result<Vec<Option<NodeDecision>>>;
}

/// All samples are in this process: scores each level directly (dense histograms for big
/// nodes, sorting for small ones), with no copies or sums.
#[derive(Clone, Copy, Debug, Default)]
pub struct LocalReduce;

impl LevelReduce for LocalReduce {
    fn sum_counts(&mut self, _counts: &mut [u64]) -> Result<()> {
        Ok(())
    }

    fn reduce_level(&mut self, level: &LevelView<'_>) -> Result<Vec<Option<NodeDecision>>> {
        let best = super::grow::score(&level.level, level.progress);
        Ok(level
            .level
            .splittable
            .iter()
            .map(|&i| best[i].map(NodeDecision::from))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merging_histograms_sums_every_cell() {
        let mut a = NodeHistogram {
            node: 3,
            cells: vec![(0, 1), (5, 2), (9, 4)],
        };
        let b = NodeHistogram {
            node: 3,
            cells: vec![(1, 7), (5, 3), (10, 1)],
        };
        a.merge(&b);
        assert_eq!(a.cells, vec![(0, 1), (1, 7), (5, 5), (9, 4), (10, 1)]);
        assert_eq!(a.payload_bytes(), 4 + 5 * 8);
    }
}
