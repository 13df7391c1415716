//! The trained forest: its trees and header, Eq. 2 (average of the trees' distributions) and
//! Eq. 3 (argmax).

use crate::feature::{DepthView, inv_metres};
use crate::params::ForestParams;
use crate::tree::{LEAF, Tree};
use crate::walk::{Group, LANES, walk};
use handpose_depth::{DepthFrame, LabelImage};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What the model file says about the forest besides its trees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Classes predicted: labels `0..num_classes`.
    pub num_classes: usize,
    /// The background label among them, if learnt.
    pub background: Option<u8>,
    /// Names of the classes, if the trainer gave them (e.g. bone names).
    pub class_names: Vec<String>,
    /// The parameters the forest was trained with.
    pub params: ForestParams,
    /// The training data.
    pub data: DataDescription,
    /// The depth (mm) a probe read off the image or on no reading.
    pub background_mm: i32,
    /// The training frames' focal lengths (fx, fy, pixels) when they all had the same; `None`
    /// when they did not, and in files written before this was recorded. The splits' offsets
    /// are pixel·metres at these focal lengths: a camera of other focal lengths (another
    /// resolution) needs them rescaled, [`Forest::for_focal`].
    #[serde(default)]
    pub focal_px: Option<[f32; 2]>,
}

/// The focal lengths (pixels) that the sums of a training set's frames say they all had:
/// `sums` = (Σ fx, Σ fy, Σ fx², Σ fy²) in milli-pixels over `frames` frames.
pub(crate) fn common_focal(sums: &[u64; 4], frames: u64) -> Option<[f32; 2]> {
    if frames == 0 {
        return None;
    }
    let n = frames as u128;
    // All equal exactly when n·Σx² = (Σx)² (the variance is 0); a sum that saturated fails it.
    let same = |s: u64, s2: u64| n * s2 as u128 == (s as u128) * (s as u128);
    (same(sums[0], sums[2]) && same(sums[1], sums[3])).then(|| {
        [
            sums[0] as f32 / frames as f32 / 1000.0,
            sums[1] as f32 / frames as f32 / 1000.0,
        ]
    })
}

/// The training data a forest was trained on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DataDescription {
    /// Free text given by the trainer (e.g. the dataset folders and the seed).
    pub description: String,
    /// Frames pushed.
    pub frames: usize,
    /// Images including rotated copies.
    pub images: usize,
    /// Samples drawn for each tree.
    pub samples_per_tree: Vec<usize>,
}

/// A trained randomised decision forest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Forest {
    /// Label set, parameters and data.
    pub header: Header,
    /// The trees.
    pub trees: Vec<Tree>,
}

impl Forest {
    /// Number of classes (length of each pixel's distribution).
    pub fn num_classes(&self) -> usize {
        self.header.num_classes
    }

    /// Total nodes over all trees.
    pub fn num_nodes(&self) -> usize {
        self.trees.iter().map(|t| t.nodes.len()).sum()
    }

    /// This forest for frames of focal lengths `fx`, `fy` (pixels), when they differ from the
    /// training frames' ([`Header::focal_px`]) by more than 0.1 %: a copy whose splits' offsets
    /// are scaled by the ratios, so that each probe lands as far from its pixel, in
    /// millimetres on the hand, as in training (a forest trained at 320 × 240 on a camera's
    /// 640 × 480 frames). `None` when no rescaling is needed or the training focal lengths are
    /// unknown.
    pub fn for_focal(&self, fx: f32, fy: f32) -> Option<Forest> {
        let [f0x, f0y] = self.header.focal_px?;
        let (rx, ry) = (fx / f0x, fy / f0y);
        let near = |r: f32| (r - 1.0).abs() <= 1e-3;
        if !(rx.is_finite() && ry.is_finite() && rx > 0.0 && ry > 0.0) || (near(rx) && near(ry)) {
            return None;
        }
        let mut out = self.clone();
        for node in out.trees.iter_mut().flat_map(|t| t.nodes.iter_mut()) {
            if node.leaf_index().is_none() {
                let o = &mut node.offsets;
                o.u = [o.u[0] * rx, o.u[1] * ry];
                o.v = [o.v[0] * rx, o.v[1] * ry];
            }
        }
        out.header.focal_px = Some([fx, fy]);
        Some(out)
    }

    /// The averaged distributions (Eq. 2) of `pixels` (column, row), `num_classes` values each,
    /// into `out`. A pixel off the frame or without depth gets all zeros. Allocates nothing.
    ///
    /// # Panics
    /// If `out.len() != pixels.len() * num_classes()`.
    pub fn predict_pixels(&self, frame: &DepthFrame, pixels: &[(u16, u16)], out: &mut [f32]) {
        let c = self.num_classes();
        assert_eq!(
            out.len(),
            pixels.len() * c,
            "predict_pixels: out must hold pixels.len() * num_classes() values"
        );
        let view = frame_view(frame);
        for (ps, os) in pixels.chunks(LANES).zip(out.chunks_mut(LANES * c)) {
            self.predict_group(&view, ps, os);
        }
    }

    /// [`Forest::predict_pixels`] in parallel over pixels (worth it from a few thousand).
    pub fn predict_pixels_par(&self, frame: &DepthFrame, pixels: &[(u16, u16)], out: &mut [f32]) {
        let c = self.num_classes();
        assert_eq!(
            out.len(),
            pixels.len() * c,
            "predict_pixels_par: out must hold pixels.len() * num_classes() values"
        );
        let view = frame_view(frame);
        const CHUNK: usize = 256;
        pixels
            .par_chunks(CHUNK)
            .zip(out.par_chunks_mut(CHUNK * c))
            .for_each(|(ps, os)| {
                for (ps, os) in ps.chunks(LANES).zip(os.chunks_mut(LANES * c)) {
                    self.predict_group(&view, ps, os);
                }
            });
    }

    /// Up to [`LANES`] pixels walked down each tree in lockstep: their node fetches are
    /// independent, so the processor overlaps the cache misses instead of waiting for each.
    #[inline]
    fn predict_group(&self, view: &DepthView, pixels: &[(u16, u16)], out: &mut [f32]) {
        let c = self.num_classes();
        let n = pixels.len();
        debug_assert!(n <= LANES && out.len() == n * c);
        out.fill(0.0);
        let mut g = Group {
            xs: [0.0; LANES],
            ys: [0.0; LANES],
            inv: [0.0; LANES],
        };
        let mut valid = [false; LANES];
        for (j, &(x, y)) in pixels.iter().enumerate() {
            let d = view.raw(x as i32, y as i32);
            g.xs[j] = x as f32;
            g.ys[j] = y as f32;
            valid[j] = d != 0;
            g.inv[j] = if d != 0 { inv_metres(d) } else { 0.0 };
        }
        let scale = 1.0 / self.trees.len() as f32;
        // Up to `DEFERRED` trees are walked before their leaves are read: each walk's leaf
        // rows are prefetched as it ends, so their cache misses overlap the next walks
        // instead of stalling the sums. The sums still run tree by tree (the same order).
        const DEFERRED: usize = 4;
        let mut leaves = [[0u32; LANES]; DEFERRED];
        for trees in self.trees.chunks(DEFERRED) {
            for (t, leaf) in trees.iter().zip(&mut leaves) {
                let nodes = &t.nodes[..];
                walk(nodes, view, &g, leaf);
                for (j, l) in leaf[..n].iter_mut().enumerate() {
                    // The distribution's index (0 for a pixel without depth, never read).
                    *l = if valid[j] {
                        (nodes[*l as usize].next & !LEAF) * c as u32
                    } else {
                        0
                    };
                    prefetch(&t.leaves[*l as usize..]);
                }
            }
            for (t, leaf) in trees.iter().zip(&leaves) {
                for j in (0..n).filter(|&j| valid[j]) {
                    let l = leaf[j] as usize;
                    for (o, &p) in out[j * c..(j + 1) * c].iter_mut().zip(&t.leaves[l..l + c]) {
                        *o += p * scale;
                    }
                }
            }
        }
    }

    #[inline]
    fn predict_one(&self, view: &DepthView, (x, y): (u16, u16), out: &mut [f32]) {
        out.fill(0.0);
        let d = view.raw(x as i32, y as i32);
        if d == 0 {
            return;
        }
        let inv = inv_metres(d);
        let scale = 1.0 / self.trees.len() as f32;
        let c = out.len();
        for t in &self.trees {
            let dist = t.leaf(view, x as f32, y as f32, inv, c);
            for (o, &p) in out.iter_mut().zip(dist) {
                *o += p * scale;
            }
        }
    }

    /// The label (Eq. 3, argmax of Eq. 2) of pixel (`x`, `y`), or `None` if it has no depth.
    pub fn label_pixel(&self, frame: &DepthFrame, x: u16, y: u16, dist: &mut [f32]) -> Option<u8> {
        self.predict_one(&frame_view(frame), (x, y), dist);
        let d = frame.get(x as i32, y as i32)?;
        (d > 0).then(|| argmax(dist))
    }

    /// Labels every pixel with depth (argmax); pixels without depth get [`LabelImage::NONE`].
    pub fn label_frame(&self, frame: &DepthFrame) -> LabelImage {
        let mut labels = LabelImage::filled(frame.width(), frame.height(), LabelImage::NONE);
        let w = frame.width() as usize;
        if w > 0 {
            let mut buf = RowBuffers::new(self.num_classes());
            for (y, row) in labels.labels_mut().chunks_mut(w).enumerate() {
                self.label_row(frame, y, row, &mut buf);
            }
        }
        labels
    }

    /// [`Forest::label_frame`] in parallel over rows.
    pub fn label_frame_par(&self, frame: &DepthFrame) -> LabelImage {
        let mut labels = LabelImage::filled(frame.width(), frame.height(), LabelImage::NONE);
        let w = frame.width() as usize;
        if w == 0 {
            return labels;
        }
        let c = self.num_classes();
        labels
            .labels_mut()
            .par_chunks_mut(w)
            .enumerate()
            .for_each_init(
                || RowBuffers::new(c),
                |buf, (y, row)| self.label_row(frame, y, row, buf),
            );
        labels
    }

    /// Labels row `y`'s pixels with depth, [`LANES`] at a time.
    fn label_row(&self, frame: &DepthFrame, y: usize, row: &mut [u8], buf: &mut RowBuffers) {
        let view = frame_view(frame);
        let c = self.num_classes();
        let w = row.len();
        let depth = &frame.depth()[y * w..(y + 1) * w];
        buf.xs.clear();
        buf.xs.extend(
            (0..w)
                .filter(|&x| depth[x] > 0)
                .map(|x| (x as u16, y as u16)),
        );
        for ps in buf.xs.chunks(LANES) {
            let out = &mut buf.dist[..ps.len() * c];
            self.predict_group(&view, ps, out);
            for (&(x, _), d) in ps.iter().zip(out.chunks_exact(c)) {
                row[x as usize] = argmax(d);
            }
        }
    }
}

/// Scratch space of one row's labelling.
struct RowBuffers {
    xs: Vec<(u16, u16)>,
    dist: Vec<f32>,
}

impl RowBuffers {
    fn new(classes: usize) -> Self {
        RowBuffers {
            xs: Vec::new(),
            dist: vec![0.0; LANES * classes],
        }
    }
}

/// The index of the largest value (the first on ties).
#[inline]
pub fn argmax(dist: &[f32]) -> u8 {
    let mut best = 0;
    for (i, &p) in dist.iter().enumerate() {
        if p > dist[best] {
            best = i;
        }
    }
    best as u8
}

/// Asks for the cache lines of a leaf distribution (its first two: 18 classes of `f32` span
/// at most two 64-byte lines, more classes fetch the rest on demand).
#[inline(always)]
fn prefetch(dist: &[f32]) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let p = dist.as_ptr() as *const i8;
        // SAFETY: a prefetch is a hint that never faults, whatever the address; the second
        // line's address is only computed (`wrapping_add`), never dereferenced.
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>(p);
            _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(64));
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = dist;
}

fn frame_view(frame: &DepthFrame) -> DepthView<'_> {
    DepthView {
        data: frame.depth(),
        x0: 0,
        y0: 0,
        w: frame.width(),
        h: frame.height(),
    }
}
