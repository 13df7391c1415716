//! A second, auto-context stage (Tu 2008): a forest over the voxels whose features read the
//! first forest's class distributions at 3-D offsets from each voxel, trained on the first
//! forest's output on frames it was not trained on.
//!
//! The first forest labels each pixel from depth alone, so it mixes neighbouring fingers over
//! their whole length; whether a voxel is the index finger's middle phalanx shows in where the
//! palm, the thumb and the other phalanges were labelled around it. The second stage reads
//! exactly that: a split compares one class's pooled probability (or how full the cell is) at
//! one offset (mm, in the camera's frame) with a threshold, and the leaves hold the bone
//! distributions that replace the first stage's. Offsets are in millimetres of the point
//! cloud, so no depth normalisation is needed.
//!
//! ```
//! use handpose_forest::{ContextForest, ContextParams, ContextSamples};
//! use nalgebra::Point3;
//! let params = ContextParams { trees: 1, max_depth: 4, ..ContextParams::default() }
//!     .check()
//!     .unwrap();
//! let mut samples = ContextSamples::new(&params, 2);
//! // Two touching blobs; the first stage says "class 0" everywhere, the truth differs.
//! let points: Vec<Point3<f32>> = (0..40)
//!     .map(|i| Point3::new((i % 20) as f32 * 2.0 + if i < 20 { 0.0 } else { 45.0 }, 0.0, 500.0))
//!     .collect();
//! let dist: Vec<f32> = (0..40).flat_map(|i| if i < 20 { [0.9, 0.1] } else { [0.6, 0.4] }).collect();
//! let truth: Vec<u8> = (0..40).map(|i| (i >= 20) as u8).collect();
//! samples.add_frame(&points, &dist, &truth);
//! let stage = ContextForest::train(&samples, &params).unwrap();
//! let mut refined = dist.clone();
//! stage.refine(&points, &mut refined, &mut Default::default());
//! assert!(refined[2 * 30 + 1] > refined[2 * 30]);
//! ```

mod cells;
mod chain;
mod file;
mod params;
mod train;

pub use cells::ContextCells;
pub use chain::ContextChain;
pub use file::CONTEXT_MAGIC;
pub use params::{ContextParams, ContextParamsError, ValidContextParams};
pub use train::ContextSamples;

use crate::tree::LEAF;
use cells::quantise;
use nalgebra::Point3;
use serde::{Deserialize, Serialize};

/// One node: a split on (offset, channel) < threshold, or a leaf.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ContextNode {
    /// Index into [`ContextForest::offsets`]; 0 reads the voxel's own distribution.
    pub offset: u16,
    /// The class whose probability is read, or the number of classes for how full the cell is.
    pub channel: u8,
    /// A sample goes left when the byte it reads is `< threshold`.
    pub threshold: u8,
    /// A split: the left child's index (the right child follows). A leaf: `1 << 31` plus the
    /// index of its distribution.
    pub next: u32,
}

/// One tree: nodes, and the leaves' distributions (`classes` bytes each).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContextTree {
    /// Nodes; the root is 0.
    pub nodes: Vec<ContextNode>,
    /// Leaf `i`'s distribution is `leaves[i * classes..(i + 1) * classes]`, each class's
    /// probability as a byte (p·255, rounded, as the cells quantise theirs): the trees read
    /// bytes of the same kind, so nothing finer is lost, and the leaves take a quarter of
    /// the floats' memory (docs/forest.md has the figures).
    pub leaves: Vec<u8>,
}

/// The trained auto-context stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContextForest {
    /// Classes of the first stage's distributions, and of this stage's.
    pub classes: usize,
    /// The probe offsets (mm); the first is zero and reads the voxel's own distribution.
    pub offsets: Vec<[f32; 3]>,
    /// The trees.
    pub trees: Vec<ContextTree>,
    /// The parameters it was trained with.
    pub params: ContextParams,
    /// Training frames.
    pub frames: usize,
    /// Training samples (voxels).
    pub samples: usize,
}

/// What [`ContextForest::refine`] keeps from frame to frame: the cells and a buffer for the
/// output, so that no frame allocates once they have grown.
#[derive(Clone, Debug, Default)]
pub struct ContextScratch {
    cells: ContextCells,
    out: Vec<f32>,
    offsets: Vec<[f32; 3]>,
}

/// The hand's in-plane axis from the first stage's distributions: from the forearm's
/// centroid (the palm's when the forearm has under a twentieth of the weight) to the digits'.
/// `None` when either is missing or they coincide in the image plane.
pub(crate) fn hand_axis(points: &[Point3<f32>], dist: &[f32], classes: usize) -> Option<[f32; 2]> {
    if classes < 3 {
        return None;
    }
    let mut sum = [[0.0f64; 3]; 3];
    let mut w = [0.0f64; 3];
    for (p, d) in points.iter().zip(dist.chunks_exact(classes)) {
        let digits: f32 = d[2..].iter().sum();
        for (k, wk) in [d[0], d[1], digits].into_iter().enumerate() {
            let wk = wk as f64;
            w[k] += wk;
            sum[k][0] += wk * p.x as f64;
            sum[k][1] += wk * p.y as f64;
        }
    }
    let total: f64 = w.iter().sum();
    let from = if w[0] > 0.05 * total { 0 } else { 1 };
    if w[from] <= 0.0 || w[2] <= 0.0 {
        return None;
    }
    let ax = sum[2][0] / w[2] - sum[from][0] / w[from];
    let ay = sum[2][1] / w[2] - sum[from][1] / w[from];
    let n = (ax * ax + ay * ay).sqrt();
    (n > 1e-3).then(|| [(ax / n) as f32, (ay / n) as f32])
}

/// `offsets` turned so that their first axis lies along `axis` (in the image plane), into
/// `out`.
pub(crate) fn turn_offsets(offsets: &[[f32; 3]], axis: [f32; 2], out: &mut Vec<[f32; 3]>) {
    let [c, s] = axis;
    out.clear();
    out.extend(
        offsets
            .iter()
            .map(|o| [c * o[0] - s * o[1], s * o[0] + c * o[1], o[2]]),
    );
}

/// The offsets a frame's probes use: the stage's, turned with the hand when it orients.
pub(crate) fn frame_offsets<'a>(
    orient: bool,
    offsets: &'a [[f32; 3]],
    points: &[Point3<f32>],
    dist: &[f32],
    classes: usize,
    out: &'a mut Vec<[f32; 3]>,
) -> &'a [[f32; 3]] {
    match orient.then(|| hand_axis(points, dist, classes)).flatten() {
        Some(axis) => {
            turn_offsets(offsets, axis, out);
            out
        }
        None => offsets,
    }
}

/// Feature `(offset, channel)` of a voxel at `p` with first-stage distribution `own`.
#[inline(always)]
pub(crate) fn feature(
    cells: &ContextCells,
    offsets: &[[f32; 3]],
    p: &Point3<f32>,
    own: &[f32],
    offset: usize,
    channel: usize,
) -> u8 {
    if offset == 0 && channel < own.len() {
        quantise(own[channel])
    } else {
        cells.read(p, &offsets[offset], channel)
    }
}

impl ContextForest {
    /// The probes' reach: the longest offset (mm).
    pub(crate) fn reach_mm(offsets: &[[f32; 3]]) -> f32 {
        offsets
            .iter()
            .map(|o| (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt())
            .fold(0.0, f32::max)
    }

    /// Total nodes over the trees.
    pub fn num_nodes(&self) -> usize {
        self.trees.iter().map(|t| t.nodes.len()).sum()
    }

    /// Replaces each point's first-stage distribution (`classes` values a point, in the order
    /// of `points`) by this stage's, averaged over the trees. Does nothing when the lengths
    /// disagree. Allocates nothing once `scratch` has grown.
    pub fn refine(&self, points: &[Point3<f32>], dist: &mut [f32], scratch: &mut ContextScratch) {
        let c = self.classes;
        if c == 0 || dist.len() != points.len() * c || self.trees.is_empty() {
            return;
        }
        let ContextScratch {
            cells,
            out,
            offsets,
        } = scratch;
        let offsets = frame_offsets(self.params.orient, &self.offsets, points, dist, c, offsets);
        cells.build(
            points,
            dist,
            c,
            self.params.cell_mm,
            Self::reach_mm(&self.offsets),
        );
        out.clear();
        out.resize(dist.len(), 0.0);
        // The trees' mean, and a leaf's bytes back to probabilities.
        let w = 1.0 / (self.trees.len() as f32 * 255.0);
        // Eight voxels walk each tree together: their node and cell reads do not depend on
        // one another, so the processor overlaps their cache misses instead of waiting for
        // each (the stage was bound by them).
        const LANES: usize = 8;
        for ((ps, owns), outs) in points
            .chunks(LANES)
            .zip(dist.chunks(LANES * c))
            .zip(out.chunks_mut(LANES * c))
        {
            let m = ps.len();
            for tree in &self.trees {
                let mut at = [0u32; LANES];
                let mut done = [false; LANES];
                let mut open = m;
                while open > 0 {
                    for l in 0..m {
                        if done[l] {
                            continue;
                        }
                        let node = tree.nodes[at[l] as usize];
                        if node.next & LEAF != 0 {
                            let leaf = (node.next & !LEAF) as usize;
                            let o = &mut outs[l * c..(l + 1) * c];
                            for (o, &v) in o.iter_mut().zip(&tree.leaves[leaf * c..(leaf + 1) * c])
                            {
                                *o += w * v as f32;
                            }
                            done[l] = true;
                            open -= 1;
                            continue;
                        }
                        let v = feature(
                            cells,
                            offsets,
                            &ps[l],
                            &owns[l * c..(l + 1) * c],
                            node.offset as usize,
                            node.channel as usize,
                        );
                        at[l] = node.next + (v >= node.threshold) as u32;
                    }
                }
            }
        }
        dist.copy_from_slice(out);
    }
}
