//! Breadth-first tree training: one level at a time over all samples.
//!
//! Every sample knows its node through its position: samples are kept sorted by node, and a
//! split partitions its node's range stably into the left then the right child's. For each
//! level the open nodes are scored either
//! - densely, for nodes with many samples: histograms `[node][candidate][bin][label]` of `u32`
//!   counts, accumulated in parallel over (node, sample block) work items: a block's bins for
//!   all the node's candidates first, then counted tile by tile into the shared histograms.
//!   The counts are integers, so the sum is exact and the result is the same for any thread
//!   count or order. Nodes' tiles are processed in chunks that fit `histogram_budget_bytes`;
//! - or by sorting, for nodes with few samples, whose dense histogram would be mostly empty:
//!   per candidate, the samples' (bin, label) keys are sorted and swept.
//!
//! Both feed the same sweep, which finds the threshold of least weighted child entropy.

use crate::data::{TrainingSet, mix};
#[cfg(target_arch = "x86_64")]
use crate::feature::avx2::Probes;
use crate::feature::{DepthView, Offsets, evaluate, inv_metres};
use crate::params::{ClassBalance, ValidForestParams};
use crate::tree::{Node, Tree};
use handpose_depth::LabelImage;
use indicatif::{ProgressBar, ProgressStyle};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use std::io::IsTerminal;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// One training pixel: its image, position, depth and label (12 bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Sample {
    pub img: u32,
    pub x: u16,
    pub y: u16,
    pub depth: u16,
    pub label: u8,
}

/// A candidate split: offsets and the lowest threshold of its grid.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    offsets: Offsets,
    lo: i32,
}

/// An open node of the current level and its samples' range.
#[derive(Clone, Copy, Debug)]
struct Open {
    node: u32,
    start: usize,
    end: usize,
    depth: usize,
}

/// The best split found for a node.
#[derive(Clone, Copy, Debug)]
struct Split {
    gain: f64,
    candidate: usize,
    threshold: i32,
}

/// What training did, for reports and throughput figures.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TrainStats {
    /// Samples per tree.
    pub samples: Vec<usize>,
    /// Feature evaluations (one sample × one candidate offset pair) over all trees and levels.
    pub feature_evaluations: u64,
    /// Nodes per tree.
    pub nodes: Vec<usize>,
    /// Leaves per tree.
    pub leaves: Vec<usize>,
}

/// Samples in one dense work item: their bins for a node's candidates (up to 2000 bytes a
/// sample) stay in L2.
const BLOCK: usize = 512;
/// Bytes of one work item's histogram tile (kept in L2).
const TILE_BYTES: usize = 256 * 1024;
/// Entries of the `n ln n` table.
const NLNN_TABLE: usize = 1 << 14;

/// Per-sample data used in the inner loops.
#[inline(always)]
fn view<'a>(set: &'a TrainingSet, img: u32) -> DepthView<'a> {
    let s = set.images[img as usize];
    DepthView {
        data: &set.depth[s.start..s.start + s.w as usize * s.h as usize],
        x0: s.x0 as i32,
        y0: s.y0 as i32,
        w: s.w as u32,
        h: s.h as u32,
    }
}

/// The bin of a feature value: the number of the candidate's thresholds `<= f`.
#[inline(always)]
fn bin(f: i32, lo: i32, shift: u32, k: usize) -> usize {
    // f < lo + j * step  <=>  bin <= j, for the grid t_j = lo + j * step, j in 0..k.
    let b = (f.wrapping_sub(lo) >> shift) + 1;
    b.clamp(0, k as i32) as usize
}

/// Draws the samples of one tree: `pixels_per_image` per image, balanced as the params say.
pub(crate) fn sample_pixels(set: &TrainingSet, tree: usize) -> Vec<Sample> {
    let p = set.params();
    let per_image: Vec<Vec<Sample>> = (0..set.images.len())
        .into_par_iter()
        .map(|i| {
            let mut rng = Pcg64Mcg::seed_from_u64(mix(&[p.seed, 0x5a3b1e, tree as u64, i as u64]));
            let s = set.images[i];
            let n = s.w as usize * s.h as usize;
            let labels = &set.labels[s.start..s.start + n];
            let depth = &set.depth[s.start..s.start + n];
            let make = |j: usize| Sample {
                img: i as u32,
                x: s.x0 + (j % s.w as usize) as u16,
                y: s.y0 + (j / s.w as usize) as u16,
                depth: depth[j],
                label: labels[j],
            };
            let want = p.pixels_per_image;
            match p.balance {
                ClassBalance::Uniform | ClassBalance::Weighting => {
                    let mut all: Vec<u32> = (0..n as u32)
                        .filter(|&j| labels[j as usize] != LabelImage::NONE)
                        .collect();
                    let take = want.min(all.len());
                    partial_shuffle(&mut all, take, &mut rng);
                    all[..take].iter().map(|&j| make(j as usize)).collect()
                }
                ClassBalance::Sampling => {
                    let mut by_class: Vec<Vec<u32>> = vec![Vec::new(); p.num_classes()];
                    for (j, &l) in labels.iter().enumerate() {
                        if l != LabelImage::NONE {
                            by_class[l as usize].push(j as u32);
                        }
                    }
                    // Water-filling: the smallest classes first, each gets an equal share of
                    // what is left.
                    let mut order: Vec<usize> = (0..by_class.len())
                        .filter(|&c| !by_class[c].is_empty())
                        .collect();
                    order.sort_by_key(|&c| (by_class[c].len(), c));
                    let mut left = want;
                    let mut out = Vec::with_capacity(want);
                    for (k, &c) in order.iter().enumerate() {
                        let share = left.div_ceil(order.len() - k);
                        let take = share.min(by_class[c].len());
                        partial_shuffle(&mut by_class[c], take, &mut rng);
                        out.extend(by_class[c][..take].iter().map(|&j| make(j as usize)));
                        left -= take;
                    }
                    out
                }
            }
        })
        .collect();
    per_image.concat()
}

/// Moves a uniform random `take`-subset of `v` to its front (partial Fisher–Yates).
fn partial_shuffle(v: &mut [u32], take: usize, rng: &mut impl Rng) {
    for i in 0..take {
        let j = rng.random_range(i..v.len());
        v.swap(i, j);
    }
}

/// Scores the splits of one node: weighted Shannon entropy, updated bin by bin.
struct Sweep<'a> {
    ctx: &'a Ctx,
    total: &'a [u32],
    wtot: f64,
    s_total: f64,
    left: Vec<u32>,
    sl: f64,
    sr: f64,
    wl: f64,
    wr: f64,
    cur: Option<usize>,
    best_cost: f64,
    best_k: usize,
}

impl<'a> Sweep<'a> {
    fn new(ctx: &'a Ctx, total: &'a [u32]) -> Self {
        let wtot: f64 = total
            .iter()
            .enumerate()
            .map(|(l, &n)| ctx.w[l] * n as f64)
            .sum();
        let s_total: f64 = total.iter().enumerate().map(|(l, &n)| ctx.term(l, n)).sum();
        Sweep {
            ctx,
            total,
            wtot,
            s_total,
            left: vec![0; total.len()],
            sl: 0.0,
            sr: s_total,
            wl: 0.0,
            wr: wtot,
            cur: None,
            best_cost: f64::INFINITY,
            best_k: 0,
        }
    }

    /// Entropy of the node itself (nats).
    fn parent_entropy(&self) -> f64 {
        (xlnx(self.wtot) - self.s_total) / self.wtot
    }

    fn reset(&mut self) {
        self.left.fill(0);
        self.sl = 0.0;
        self.sr = self.s_total;
        self.wl = 0.0;
        self.wr = self.wtot;
        self.cur = None;
        self.best_cost = f64::INFINITY;
        self.best_k = 0;
    }

    /// Adds `count` samples of `label` in bin `b`; bins must come in ascending order.
    #[inline]
    fn add(&mut self, b: usize, label: usize, count: u32) {
        if self.cur != Some(b) {
            if let Some(prev) = self.cur {
                self.close(prev, b);
            }
            self.cur = Some(b);
        }
        let ctx = self.ctx;
        let before = self.left[label];
        let after = before + count;
        let rb = self.total[label] - before;
        let ra = rb - count;
        self.sl += ctx.term(label, after) - ctx.term(label, before);
        self.sr += ctx.term(label, ra) - ctx.term(label, rb);
        let w = ctx.w[label] * count as f64;
        self.wl += w;
        self.wr -= w;
        self.left[label] = after;
    }

    /// Evaluates the split "bins <= prev go left"; `next` is the next non-empty bin, so every
    /// threshold index in `prev..next` gives this split and the middle one is kept.
    #[inline]
    fn close(&mut self, prev: usize, next: usize) {
        if self.wl > 0.0 && self.wr > 1e-9 * self.wtot {
            let cost = xlnx(self.wl) - self.sl + xlnx(self.wr) - self.sr;
            if cost < self.best_cost {
                self.best_cost = cost;
                self.best_k = (prev + next - 1) / 2;
            }
        }
    }

    /// The best threshold index and its information gain, if any split separates samples.
    fn result(&self) -> Option<(usize, f64)> {
        self.best_cost.is_finite().then(|| {
            (
                self.best_k,
                self.parent_entropy() - self.best_cost / self.wtot,
            )
        })
    }
}

#[inline]
fn xlnx(x: f64) -> f64 {
    if x > 0.0 { x * x.ln() } else { 0.0 }
}

/// Per-tree constants shared by all nodes.
struct Ctx {
    classes: usize,
    thresholds: usize,
    shift: u32,
    /// Class weights and their logarithms.
    w: Vec<f64>,
    lnw: Vec<f64>,
    nlnn: Vec<f64>,
}

impl Ctx {
    /// `c ln c` of the weighted count `c = w_l n`.
    #[inline(always)]
    fn term(&self, l: usize, n: u32) -> f64 {
        if n == 0 {
            return 0.0;
        }
        let nf = n as f64;
        let nl = match self.nlnn.get(n as usize) {
            Some(&v) => v,
            None => nf * nf.ln(),
        };
        self.w[l] * (nl + nf * self.lnw[l])
    }

    fn bins(&self) -> usize {
        self.thresholds + 1
    }
}

/// Trains one tree on `samples` (which it reorders).
pub(crate) fn train_tree(
    set: &TrainingSet,
    tree: usize,
    mut samples: Vec<Sample>,
    progress: bool,
    evaluations: &AtomicU64,
) -> Tree {
    let p = set.params();
    let classes = p.num_classes();
    let mut counts = vec![0u64; classes];
    for s in &samples {
        counts[s.label as usize] += 1;
    }
    let present = counts.iter().filter(|&&c| c > 0).count().max(1);
    let w: Vec<f64> = counts
        .iter()
        .map(|&c| match p.balance {
            ClassBalance::Weighting if c > 0 => samples.len() as f64 / (present as f64 * c as f64),
            _ => 1.0,
        })
        .collect();
    let ctx = Ctx {
        classes,
        thresholds: p.thresholds,
        shift: p.threshold_shift(),
        lnw: w.iter().map(|w| w.ln()).collect(),
        w,
        nlnn: (0..NLNN_TABLE).map(|n| xlnx(n as f64)).collect(),
    };

    let mut nodes = vec![Node::placeholder()];
    let mut leaves: Vec<f32> = Vec::new();
    let mut frontier = vec![Open {
        node: 0,
        start: 0,
        end: samples.len(),
        depth: 0,
    }];
    let mut level = 0;
    while !frontier.is_empty() {
        let level_start = std::time::Instant::now();
        // Label counts of every open node.
        let totals: Vec<Vec<u32>> = frontier
            .par_iter()
            .map(|o| {
                let mut t = vec![0u32; classes];
                for s in &samples[o.start..o.end] {
                    t[s.label as usize] += 1;
                }
                t
            })
            .collect();
        let splittable: Vec<usize> = (0..frontier.len())
            .filter(|&i| {
                let o = &frontier[i];
                o.depth < p.max_depth
                    && o.end - o.start >= p.min_samples_split
                    && totals[i].iter().filter(|&&c| c > 0).count() > 1
            })
            .collect();
        let work: u64 = splittable
            .iter()
            .map(|&i| (frontier[i].end - frontier[i].start) as u64 * p.candidate_offsets as u64)
            .sum();
        let bar = progress_bar(progress, work, tree, level, splittable.len());
        let mut best: Vec<Option<Split>> = vec![None; frontier.len()];
        let candidates: Vec<Vec<Candidate>> = splittable
            .iter()
            .map(|&i| node_candidates(p, tree, frontier[i].node, &ctx))
            .collect();
        // Dense when the histogram is cheaper than sorting the keys.
        let dense_min = ctx.bins() * classes / 8;
        let (dense, sparse): (Vec<usize>, Vec<usize>) = (0..splittable.len()).partition(|&j| {
            let o = &frontier[splittable[j]];
            o.end - o.start >= dense_min
        });
        let sparse_best: Vec<(usize, Option<Split>)> = sparse
            .par_iter()
            .map(|&j| {
                let i = splittable[j];
                let o = frontier[i];
                let r = score_sorted(
                    set,
                    &samples[o.start..o.end],
                    &candidates[j],
                    &totals[i],
                    &ctx,
                );
                bar.inc((o.end - o.start) as u64 * candidates[j].len() as u64);
                (i, r)
            })
            .collect();
        for (i, r) in sparse_best {
            best[i] = r;
        }
        score_dense(
            set,
            &samples,
            &frontier,
            &splittable,
            &dense,
            &candidates,
            &totals,
            &ctx,
            p,
            &bar,
            &mut best,
        );
        bar.finish_and_clear();
        evaluations.fetch_add(work, Ordering::Relaxed);
        if progress && !std::io::stderr().is_terminal() && work > 0 {
            // No bar drawn in a log: one line a level instead.
            eprintln!(
                "tree {tree} level {level:>2}: {} open nodes, {} scored, {:.2} G evals, {:.1} s",
                frontier.len(),
                splittable.len(),
                work as f64 / 1e9,
                level_start.elapsed().as_secs_f64()
            );
        }

        // Apply: split nodes get two children, the rest become leaves.
        let mut next_frontier = Vec::new();
        let mut routes: Vec<(usize, Offsets, i32)> = Vec::new();
        for (i, o) in frontier.iter().enumerate() {
            let cand_of = |i: usize| splittable.binary_search(&i).ok();
            match (best[i], cand_of(i)) {
                (Some(s), Some(j)) if s.gain > 1e-9 => {
                    let c = candidates[j][s.candidate];
                    let left = nodes.len() as u32;
                    nodes[o.node as usize] = Node {
                        offsets: c.offsets,
                        threshold: s.threshold,
                        next: left,
                    };
                    nodes.push(Node::placeholder());
                    nodes.push(Node::placeholder());
                    routes.push((i, c.offsets, s.threshold));
                }
                _ => {
                    let leaf = (leaves.len() / classes) as u32;
                    let t = &totals[i];
                    let wsum: f64 = t
                        .iter()
                        .enumerate()
                        .map(|(l, &n)| ctx.w[l] * n as f64)
                        .sum();
                    leaves.extend(
                        t.iter().enumerate().map(|(l, &n)| {
                            (ctx.w[l] * n as f64 / wsum.max(f64::MIN_POSITIVE)) as f32
                        }),
                    );
                    nodes[o.node as usize] = Node::leaf(leaf);
                }
            }
        }
        let lefts = route(set, &mut samples, &frontier, &routes);
        for (&(i, _, _), &nl) in routes.iter().zip(&lefts) {
            let o = frontier[i];
            let left = nodes[o.node as usize].next;
            next_frontier.push(Open {
                node: left,
                start: o.start,
                end: o.start + nl,
                depth: o.depth + 1,
            });
            next_frontier.push(Open {
                node: left + 1,
                start: o.start + nl,
                end: o.end,
                depth: o.depth + 1,
            });
        }
        frontier = next_frontier;
        level += 1;
    }
    Tree { nodes, leaves }
}

fn progress_bar(show: bool, work: u64, tree: usize, level: usize, nodes: usize) -> ProgressBar {
    if !show || work == 0 {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(work);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:40}] {percent:>3}% {human_pos}/{human_len} evals, {per_sec}, eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_prefix(format!("tree {tree} level {level:>2} ({nodes} nodes)"));
    bar
}

/// The candidates of a node, drawn from a generator seeded by (seed, tree, node): the same
/// whatever order nodes are processed in.
fn node_candidates(p: &ValidForestParams, tree: usize, node: u32, ctx: &Ctx) -> Vec<Candidate> {
    let mut rng = Pcg64Mcg::seed_from_u64(mix(&[p.seed, 0xc4d1, tree as u64, node as u64]));
    let step = 1i32 << ctx.shift;
    let half = (p.thresholds as i32 * step) / 2;
    (0..p.candidate_offsets)
        .map(|_| Candidate {
            offsets: Offsets::random(&mut rng, p.radius, p.zero_offset_probability),
            lo: -half + rng.random_range(0..step),
        })
        .collect()
}

/// Scores a small node by sorting each candidate's (bin, label) keys.
fn score_sorted(
    set: &TrainingSet,
    samples: &[Sample],
    candidates: &[Candidate],
    total: &[u32],
    ctx: &Ctx,
) -> Option<Split> {
    let mut sweep = Sweep::new(ctx, total);
    let nc = candidates.len();
    let mut bins = vec![0u8; samples.len() * nc];
    compute_bins(set, samples, candidates, ctx, &mut bins);
    let mut keys: Vec<u32> = Vec::with_capacity(samples.len());
    let mut best: Option<Split> = None;
    for (ci, c) in candidates.iter().enumerate() {
        keys.clear();
        keys.extend(
            samples
                .iter()
                .zip(bins.chunks_exact(nc))
                .map(|(s, row)| ((row[ci] as u32) << 8) | s.label as u32),
        );
        keys.sort_unstable();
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

/// Keeps the better of the best so far and candidate `ci`'s result (ties: the lower index,
/// which is the one seen first).
#[inline]
fn consider(
    best: &mut Option<Split>,
    r: Option<(usize, f64)>,
    ci: usize,
    c: &Candidate,
    ctx: &Ctx,
) {
    if let Some((k, gain)) = r
        && best.is_none_or(|b| gain > b.gain)
    {
        *best = Some(Split {
            gain,
            candidate: ci,
            threshold: c.lo + ((k as i32) << ctx.shift),
        });
    }
}

/// Scores the big nodes with dense histograms, in chunks of (node, tile) slots that fit the
/// memory budget.
#[allow(clippy::too_many_arguments)]
fn score_dense(
    set: &TrainingSet,
    samples: &[Sample],
    frontier: &[Open],
    splittable: &[usize],
    dense: &[usize],
    candidates: &[Vec<Candidate>],
    totals: &[Vec<u32>],
    ctx: &Ctx,
    p: &ValidForestParams,
    bar: &ProgressBar,
    best: &mut [Option<Split>],
) {
    if dense.is_empty() {
        return;
    }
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
            let o = frontier[splittable[dense[d]]];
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
                    bar.inc((block.len() * n) as u64);
                }
            },
        );
        let results: Vec<Option<Split>> = chunk
            .par_iter()
            .zip(hists.par_iter_mut())
            .map(|(&(d, c0, n), h)| {
                let h = h.get_mut().unwrap_or_else(|e| e.into_inner());
                let i = splittable[dense[d]];
                let mut sweep = Sweep::new(ctx, &totals[i]);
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
        best[splittable[dense[d]]] = r;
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

/// The bin of every (sample, candidate) into `bins` (`[sample][candidate]`), with AVX2 when the
/// processor has it (bit-identical bins: the same float operations in the same order, see
/// `compute_bins_avx2`).
fn compute_bins(
    set: &TrainingSet,
    samples: &[Sample],
    cands: &[Candidate],
    ctx: &Ctx,
    bins: &mut [u8],
) {
    debug_assert!(
        ctx.thresholds <= crate::MAX_THRESHOLDS && bins.len() == samples.len() * cands.len()
    );
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor supports AVX2 (checked above).
        unsafe { compute_bins_avx2(set, samples, cands, ctx, bins) };
        return;
    }
    compute_bins_scalar(set, samples, cands, ctx, bins);
}

#[inline(never)]
fn compute_bins_scalar(
    set: &TrainingSet,
    samples: &[Sample],
    cands: &[Candidate],
    ctx: &Ctx,
    bins: &mut [u8],
) {
    let (shift, k) = (ctx.shift, ctx.thresholds);
    for (s, row) in samples.iter().zip(bins.chunks_exact_mut(cands.len())) {
        let v = view(set, s.img);
        let (x, y, inv) = (s.x as f32, s.y as f32, inv_metres(s.depth));
        for (b, cand) in row.iter_mut().zip(cands) {
            let f = evaluate(&v, x, y, inv, &cand.offsets);
            *b = bin(f, cand.lo, shift, k) as u8;
        }
    }
}

/// Eight candidates at a time: probe coordinates, bounds, gathers of the depth, bins.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn compute_bins_avx2(
    set: &TrainingSet,
    samples: &[Sample],
    cands: &[Candidate],
    ctx: &Ctx,
    bins: &mut [u8],
) {
    use std::arch::x86_64::*;
    let (shift, k) = (ctx.shift, ctx.thresholds);
    let nc = cands.len();
    let lanes = nc / 8 * 8;
    // Structure of arrays for the vector part.
    let soa =
        |f: &dyn Fn(&Candidate) -> f32| -> Vec<f32> { cands[..lanes].iter().map(f).collect() };
    let (ux, uy) = (soa(&|c| c.offsets.u[0]), soa(&|c| c.offsets.u[1]));
    let (vx, vy) = (soa(&|c| c.offsets.v[0]), soa(&|c| c.offsets.v[1]));
    let lo: Vec<i32> = cands[..lanes].iter().map(|c| c.lo).collect();
    // SAFETY (whole block): loads use in-bounds indices of the vectors above, each store writes
    // 8 bytes at `row + c` with `c + 8 <= lanes <= nc`; the depth reads gather 4 bytes at a
    // u16 index that is either 0 or inside the image's crop, and the store keeps a padding 0
    // after the last image (so `read::<false>` needs no clamp).
    unsafe {
        let shift_v = _mm_cvtsi32_si128(shift as i32);
        let zero = _mm256_setzero_si256();
        let one = _mm256_set1_epi32(1);
        let kmax = _mm256_set1_epi32(k as i32);
        for (s, row) in samples.iter().zip(bins.chunks_exact_mut(nc)) {
            let im = set.images[s.img as usize];
            let (x, y, inv) = (s.x as f32, s.y as f32, inv_metres(s.depth));
            let probes = Probes {
                x: _mm256_set1_ps(x),
                y: _mm256_set1_ps(y),
                inv: _mm256_set1_ps(inv),
                x0: _mm256_set1_epi32(im.x0 as i32),
                y0: _mm256_set1_epi32(im.y0 as i32),
                w: _mm256_set1_epi32(im.w as i32),
                h: _mm256_set1_epi32(im.h as i32),
                data: set.depth.as_ptr().add(im.start) as *const i32,
                last_pair: zero,
            };
            let read = |ox: __m256, oy: __m256| probes.read::<false>(ox, oy);
            let out = row.as_mut_ptr();
            let mut c = 0;
            while c < lanes {
                let a = read(
                    _mm256_loadu_ps(ux.as_ptr().add(c)),
                    _mm256_loadu_ps(uy.as_ptr().add(c)),
                );
                let b = read(
                    _mm256_loadu_ps(vx.as_ptr().add(c)),
                    _mm256_loadu_ps(vy.as_ptr().add(c)),
                );
                let f = _mm256_sub_epi32(a, b);
                let lov = _mm256_loadu_si256(lo.as_ptr().add(c) as *const __m256i);
                let bv = _mm256_add_epi32(_mm256_sra_epi32(_mm256_sub_epi32(f, lov), shift_v), one);
                let bv = _mm256_min_epi32(_mm256_max_epi32(bv, zero), kmax);
                // 8 × i32 (each 0..=k <= 255) to 8 bytes in order.
                let p16 = _mm256_packus_epi32(bv, bv);
                let p8 = _mm256_packus_epi16(p16, p16);
                let packed = _mm_unpacklo_epi32(
                    _mm256_castsi256_si128(p8),
                    _mm256_extracti128_si256::<1>(p8),
                );
                _mm_storel_epi64(out.add(c) as *mut __m128i, packed);
                c += 8;
            }
            if lanes < nc {
                let v = view(set, s.img);
                for (cc, cand) in cands.iter().enumerate().skip(lanes) {
                    let f = evaluate(&v, x, y, inv, &cand.offsets);
                    row[cc] = bin(f, cand.lo, shift, k) as u8;
                }
            }
        }
    }
}

/// Partitions each split node's samples stably into left then right; returns the left counts.
fn route(
    set: &TrainingSet,
    samples: &mut [Sample],
    frontier: &[Open],
    routes: &[(usize, Offsets, i32)],
) -> Vec<usize> {
    // Cut the sample buffer into the split nodes' disjoint ranges (frontier ranges ascend).
    let mut parts: Vec<(&mut [Sample], Offsets, i32)> = Vec::with_capacity(routes.len());
    let mut rest = samples;
    let mut offset = 0;
    for &(i, o, t) in routes {
        let f = frontier[i];
        let (_, tail) = rest.split_at_mut(f.start - offset);
        let (mine, tail) = tail.split_at_mut(f.end - f.start);
        parts.push((mine, o, t));
        rest = tail;
        offset = f.end;
    }
    parts
        .into_par_iter()
        .map_init(Vec::new, |right: &mut Vec<Sample>, (part, o, t)| {
            right.clear();
            let mut nl = 0;
            for i in 0..part.len() {
                let s = part[i];
                let v = view(set, s.img);
                let f = evaluate(&v, s.x as f32, s.y as f32, inv_metres(s.depth), &o);
                if f < t {
                    part[nl] = s;
                    nl += 1;
                } else {
                    right.push(s);
                }
            }
            part[nl..].copy_from_slice(right);
            nl
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_agree_with_threshold_comparisons() {
        let (lo, shift, k) = (-37, 3u32, 10usize);
        for f in -200..200 {
            let b = bin(f, lo, shift, k);
            for j in 0..k {
                let t = lo + ((j as i32) << shift);
                assert_eq!(f < t, b <= j, "f {f} j {j} bin {b}");
            }
        }
        assert_eq!(bin(crate::BACKGROUND_MM, lo, shift, k), k);
        assert_eq!(bin(-crate::BACKGROUND_MM, lo, shift, k), 0);
    }

    #[test]
    fn vector_and_scalar_bins_agree() {
        use crate::{ForestParams, TrainingSet};
        use handpose_depth::{DepthFrame, Intrinsics, LabelImage};
        // A frame with steps, holes and edges so that probes land on and off the readings.
        let (w, h) = (40u32, 30u32);
        let depth: Vec<u16> = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                if (5..35).contains(&x) && (4..26).contains(&y) && (x * 7 + y * 3) % 11 != 0 {
                    (400 + x * 3 + y * 5) as u16
                } else {
                    0
                }
            })
            .collect();
        let labels: Vec<u8> = (0..w * h).map(|i| ((i % w) / 3 % 17) as u8).collect();
        let p = ForestParams {
            candidate_offsets: 29,
            radius: 15.0,
            ..ForestParams::ci()
        }
        .check()
        .unwrap();
        let mut set = TrainingSet::new(&p);
        let d = DepthFrame::new(w, h, depth, Intrinsics::ICVL).unwrap();
        set.push(&d, &LabelImage::new(w, h, labels).unwrap())
            .unwrap();
        let samples = sample_pixels(&set, 0);
        let ctx = Ctx {
            classes: 17,
            thresholds: p.thresholds,
            shift: p.threshold_shift(),
            w: vec![1.0; 17],
            lnw: vec![0.0; 17],
            nlnn: vec![0.0; 4],
        };
        let cands = node_candidates(&p, 0, 0, &ctx);
        let n = cands.len() * samples.len();
        let (mut a, mut b) = (vec![0u8; n], vec![0u8; n]);
        compute_bins_scalar(&set, &samples, &cands, &ctx, &mut a);
        compute_bins(&set, &samples, &cands, &ctx, &mut b);
        assert_eq!(a, b);
        // Every bin occurs: probes land on the hand, off it and off the crop.
        let mut seen = [false; 256];
        for &x in &a {
            seen[x as usize] = true;
        }
        assert!(seen[0] && seen[p.thresholds] && seen.iter().filter(|&&x| x).count() > 3);
        // Counting a tile of the rows gives the tile's samples once per candidate.
        let mut h = vec![0u32; 10 * ctx.bins() * 17];
        count_bins(&samples, &a, cands.len(), 7, 10, &ctx, &mut h);
        assert_eq!(
            h.iter().map(|&x| x as usize).sum::<usize>(),
            samples.len() * 10
        );
    }

    #[test]
    fn sweep_finds_the_separating_threshold() {
        let ctx = Ctx {
            classes: 2,
            thresholds: 8,
            shift: 0,
            w: vec![1.0; 2],
            lnw: vec![0.0; 2],
            nlnn: (0..16).map(|n| xlnx(n as f64)).collect(),
        };
        let total = [5u32, 5];
        let mut s = Sweep::new(&ctx, &total);
        // Label 0 in bins 1, 2; label 1 in bins 6, 7: any threshold index 2..=5 separates.
        s.add(1, 0, 2);
        s.add(2, 0, 3);
        s.add(6, 1, 4);
        s.add(7, 1, 1);
        let (k, gain) = s.result().unwrap();
        assert_eq!(k, 3, "the middle of 2..=5");
        assert!((gain - std::f64::consts::LN_2).abs() < 1e-12, "{gain}");
    }
}
