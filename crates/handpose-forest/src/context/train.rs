//! Training the auto-context stage: voxels sampled from frames the first forest labelled, each
//! with every (offset, channel) feature computed once, then trees grown depth-first over them.

use super::cells::{ContextCells, channels, quantise};
use super::{ContextForest, ContextNode, ContextTree, ValidContextParams, feature, frame_offsets};
use crate::error::{Error, Result};
use crate::tree::LEAF;
use handpose_depth::seed::mix;
use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

/// A split's threshold moves in steps of this many byte values (32 thresholds a feature).
const BIN_SHIFT: u32 = 3;
const BINS: usize = 256 >> BIN_SHIFT;

/// A share of the samples each tree draws, so that the trees differ beyond their candidates.
const TREE_SHARE: f64 = 0.7;

/// Nodes with at least this many samples search their candidates in parallel.
const PARALLEL_SAMPLES: usize = 20_000;

/// The training samples: per sampled voxel its bone and all its features as bytes.
#[derive(Clone, Debug)]
pub struct ContextSamples {
    classes: usize,
    offsets: Vec<[f32; 3]>,
    cell_mm: f32,
    per_frame: usize,
    seed: u64,
    features: Vec<u8>,
    labels: Vec<u8>,
    frames: usize,
    orient: bool,
    cells: ContextCells,
    chosen: Vec<u32>,
    turned: Vec<[f32; 3]>,
}

impl ContextSamples {
    /// An empty set for distributions of `classes` values; draws the stage's offsets.
    pub fn new(params: &ValidContextParams, classes: usize) -> ContextSamples {
        let p = params.get();
        let mut rng = Pcg64Mcg::seed_from_u64(mix(&[p.seed, 0xc0e7, 0]));
        let mut offsets = vec![[0.0f32; 3]];
        while offsets.len() < p.offsets + 1 {
            // A direction uniform on the sphere, a length uniform in [0, radius]: as many
            // probes near the voxel as far from it, where a volume-uniform draw would put
            // most at the rim.
            let z = rng.random::<f32>() * 2.0 - 1.0;
            let a = rng.random::<f32>() * std::f32::consts::TAU;
            let s = (1.0 - z * z).max(0.0).sqrt();
            let r = p.radius_mm * rng.random::<f32>();
            offsets.push([r * s * a.cos(), r * s * a.sin(), r * z]);
        }
        ContextSamples {
            classes,
            offsets,
            cell_mm: p.cell_mm,
            per_frame: p.samples_per_frame,
            seed: p.seed,
            features: Vec::new(),
            labels: Vec::new(),
            frames: 0,
            orient: p.orient,
            cells: ContextCells::new(),
            chosen: Vec::new(),
            turned: Vec::new(),
        }
    }

    /// Features a sample has: every offset (the voxel's own distribution first) × every
    /// channel.
    pub fn features_per_sample(&self) -> usize {
        self.offsets.len() * channels(self.classes)
    }

    /// Samples so far.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// No sample yet.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// Frames added.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Adds one frame: its voxels, the first forest's distributions of them (`classes` values
    /// each) and their true bones (a value `>= classes` is no bone: used as context, never
    /// drawn as a sample). Draws up to `samples_per_frame` voxels, the same for the same frame
    /// index and seed.
    pub fn add_frame(&mut self, points: &[Point3<f32>], dist: &[f32], truth: &[u8]) -> Result<()> {
        let c = self.classes;
        if dist.len() != points.len() * c || truth.len() != points.len() {
            return Err(Error::ContextFrame {
                frame: self.frames,
                points: points.len(),
                values: dist.len(),
                labels: truth.len(),
                classes: c,
            });
        }
        let reach = ContextForest::reach_mm(&self.offsets);
        self.cells.build(points, dist, c, self.cell_mm, reach);
        self.chosen.clear();
        self.chosen.extend(
            truth
                .iter()
                .enumerate()
                .filter(|&(_, &t)| (t as usize) < c)
                .map(|(i, _)| i as u32),
        );
        let mut rng = Pcg64Mcg::seed_from_u64(mix(&[self.seed, 0x5a3e, self.frames as u64]));
        // A partial Fisher–Yates shuffle: the first `take` are a uniform draw.
        let take = self.per_frame.min(self.chosen.len());
        for i in 0..take {
            let j = rng.random_range(i..self.chosen.len());
            self.chosen.swap(i, j);
        }
        let ch = channels(c);
        let offsets = frame_offsets(
            self.orient,
            &self.offsets,
            points,
            dist,
            c,
            &mut self.turned,
        );
        for &i in &self.chosen[..take] {
            let i = i as usize;
            let own = &dist[i * c..(i + 1) * c];
            for k in 0..offsets.len() {
                for channel in 0..ch {
                    self.features
                        .push(feature(&self.cells, offsets, &points[i], own, k, channel));
                }
            }
            self.labels.push(truth[i]);
        }
        self.frames += 1;
        Ok(())
    }
}

/// One node's samples' class weights, summed.
fn histogram(labels: &[u8], idx: &[u32], weight: &[f32], classes: usize) -> Vec<f64> {
    let mut h = vec![0.0; classes];
    for &i in idx {
        let l = labels[i as usize] as usize;
        h[l] += weight[l] as f64;
    }
    h
}

/// Shannon entropy of a weighted histogram whose weights sum to `total`, in nats · total
/// (the sum of `-w log(w / total)`), so children's values add without rescaling.
fn weighted_entropy(h: &[f64], total: f64) -> f64 {
    if total <= 0.0 {
        return 0.0;
    }
    h.iter()
        .filter(|&&w| w > 0.0)
        .map(|&w| -w * (w / total).ln())
        .sum()
}

struct Grower<'a> {
    s: &'a ContextSamples,
    weight: &'a [f32],
    params: &'a super::ContextParams,
    tree: usize,
    nodes: Vec<ContextNode>,
    leaves: Vec<u8>,
}

/// The best split of a node: (gain, candidate feature, threshold).
type Split = (f64, usize, u8);

impl Grower<'_> {
    fn leaf(&mut self, idx: &[u32]) -> ContextNode {
        let c = self.s.classes;
        let h = histogram(&self.s.labels, idx, self.weight, c);
        let total: f64 = h.iter().sum();
        let index = self.leaves.len() / c;
        self.leaves.extend(
            h.iter()
                .map(|&w| quantise(if total > 0.0 { (w / total) as f32 } else { 0.0 })),
        );
        ContextNode {
            offset: 0,
            channel: 0,
            threshold: 0,
            next: LEAF | index as u32,
        }
    }

    /// The best of `candidates` for the samples `idx`, or `None` when no split leaves both
    /// children `min_samples_leaf` samples and gains information.
    fn best_split(&self, idx: &[u32], candidates: &[usize], parent: &[f64]) -> Option<Split> {
        let c = self.s.classes;
        let f = self.s.features_per_sample();
        let min_leaf = self.params.min_samples_leaf;
        let total: f64 = parent.iter().sum();
        let parent_h = weighted_entropy(parent, total);
        let search = |cands: &[usize]| -> Option<Split> {
            let mut hist = vec![0.0f64; cands.len() * BINS * c];
            let mut count = vec![0u32; cands.len() * BINS];
            for &i in idx {
                let i = i as usize;
                let row = &self.s.features[i * f..(i + 1) * f];
                let l = self.s.labels[i] as usize;
                let w = self.weight[l] as f64;
                for (j, &k) in cands.iter().enumerate() {
                    let b = (row[k] >> BIN_SHIFT) as usize;
                    hist[(j * BINS + b) * c + l] += w;
                    count[j * BINS + b] += 1;
                }
            }
            let mut best: Option<Split> = None;
            let mut left = vec![0.0f64; c];
            for (j, &k) in cands.iter().enumerate() {
                left.fill(0.0);
                let mut n_left = 0usize;
                let mut w_left = 0.0;
                for b in 1..BINS {
                    let h = &hist[(j * BINS + b - 1) * c..(j * BINS + b) * c];
                    for (l, &v) in left.iter_mut().zip(h) {
                        *l += v;
                        w_left += v;
                    }
                    n_left += count[j * BINS + b - 1] as usize;
                    if n_left < min_leaf {
                        continue;
                    }
                    if idx.len() - n_left < min_leaf {
                        break;
                    }
                    let right: f64 = total - w_left;
                    let mut h_right = 0.0;
                    for (&p, &l) in parent.iter().zip(&left) {
                        let r = p - l;
                        if r > 0.0 && right > 0.0 {
                            h_right -= r * (r / right).ln();
                        }
                    }
                    let gain = (parent_h - weighted_entropy(&left, w_left) - h_right) / total;
                    if gain > 1e-12 && best.is_none_or(|(g, _, _)| gain > g) {
                        best = Some((gain, k, (b << BIN_SHIFT) as u8));
                    }
                }
            }
            best
        };
        if idx.len() >= PARALLEL_SAMPLES {
            let chunk = candidates
                .len()
                .div_ceil(rayon::current_num_threads().max(1));
            candidates
                .par_chunks(chunk.max(1))
                .map(search)
                .collect::<Vec<_>>()
                .into_iter()
                .flatten()
                // In candidate order, the first of equal gains: the same split for any
                // thread count.
                .fold(None, |b: Option<Split>, s| match b {
                    Some(b) if b.0 >= s.0 => Some(b),
                    _ => Some(s),
                })
        } else {
            search(candidates)
        }
    }

    /// Grows the subtree of `idx` into node `at`.
    fn grow(&mut self, at: usize, idx: &mut [u32], depth: usize, path: u64) {
        let c = self.s.classes;
        let parent = histogram(&self.s.labels, idx, self.weight, c);
        let pure = parent.iter().filter(|&&w| w > 0.0).count() <= 1;
        if depth >= self.params.max_depth || pure || idx.len() < 2 * self.params.min_samples_leaf {
            self.nodes[at] = self.leaf(idx);
            return;
        }
        let f = self.s.features_per_sample();
        let mut rng =
            Pcg64Mcg::seed_from_u64(mix(&[self.params.seed, 0xc7a1, self.tree as u64, path]));
        let candidates: Vec<usize> = (0..self.params.candidates)
            .map(|_| rng.random_range(0..f))
            .collect();
        let Some((_, k, threshold)) = self.best_split(idx, &candidates, &parent) else {
            self.nodes[at] = self.leaf(idx);
            return;
        };
        let features = &self.s.features;
        let mut split = 0;
        for i in 0..idx.len() {
            if features[idx[i] as usize * f + k] < threshold {
                idx.swap(i, split);
                split += 1;
            }
        }
        let ch = channels(c);
        let left = self.nodes.len();
        self.nodes.push(self.nodes[at]);
        self.nodes.push(self.nodes[at]);
        self.nodes[at] = ContextNode {
            offset: (k / ch) as u16,
            channel: (k % ch) as u8,
            threshold,
            next: left as u32,
        };
        let (l, r) = idx.split_at_mut(split);
        self.grow(left, l, depth + 1, path * 2 + 1);
        self.grow(left + 1, r, depth + 1, path * 2 + 2);
    }
}

impl ContextForest {
    /// Trains the stage on `samples` (deterministic for the parameters' seed, whatever the
    /// thread count).
    pub fn train(samples: &ContextSamples, params: &ValidContextParams) -> Result<ContextForest> {
        let p = params.get();
        let c = samples.classes;
        if samples.is_empty() {
            return Err(Error::NoContextSamples {
                frames: samples.frames,
            });
        }
        let mut freq = vec![0usize; c];
        for &l in &samples.labels {
            freq[l as usize] += 1;
        }
        let present = freq.iter().filter(|&&n| n > 0).count().max(1);
        let weight: Vec<f32> = freq
            .iter()
            .map(|&n| {
                if !p.balance {
                    1.0
                } else if n == 0 {
                    0.0
                } else {
                    samples.len() as f32 / (present * n) as f32
                }
            })
            .collect();
        let trees = (0..p.trees)
            .into_par_iter()
            .map(|tree| {
                let mut rng = Pcg64Mcg::seed_from_u64(mix(&[p.seed, 0xba99, tree as u64]));
                let mut idx: Vec<u32> = (0..samples.len() as u32)
                    .filter(|_| rng.random_bool(TREE_SHARE))
                    .collect();
                let mut g = Grower {
                    s: samples,
                    weight: &weight,
                    params: p,
                    tree,
                    nodes: vec![ContextNode {
                        offset: 0,
                        channel: 0,
                        threshold: 0,
                        next: LEAF,
                    }],
                    leaves: Vec::new(),
                };
                g.grow(0, &mut idx, 0, 0);
                ContextTree {
                    nodes: g.nodes,
                    leaves: g.leaves,
                }
            })
            .collect();
        Ok(ContextForest {
            classes: c,
            offsets: samples.offsets.clone(),
            trees,
            params: p.clone(),
            frames: samples.frames,
            samples: samples.len(),
        })
    }
}
