//! Per-pixel accuracy of a forest's labels against the truth: the confusion matrix, per-bone
//! recall and the confusion between parts of the hand (forearm, palm, each finger).

use handpose_depth::{Intrinsics, LabelImage};
use handpose_model::{Bone, Finger};
use nalgebra::Point3;

/// Per-pixel confusion counts, `[truth][prediction]`, over the classes `0..n`; pixels whose
/// truth or prediction is outside them are not counted.
#[derive(Clone, Debug, PartialEq)]
pub struct Confusion {
    n: usize,
    counts: Vec<u64>,
}

/// The parts of [`Confusion::parts`] in order: forearm, palm, then the fingers thumb first.
pub const PARTS: [&str; 7] = [
    "forearm", "palm", "thumb", "index", "middle", "ring", "pinky",
];

/// The part of class `c`: its index in [`PARTS`], or 7 for a class that is not a bone.
fn part(c: usize) -> usize {
    match Bone::ALL.get(c) {
        Some(Bone::Forearm) => 0,
        Some(Bone::Palm) => 1,
        Some(b) => 2 + b.finger().map_or(0, Finger::index),
        None => PARTS.len(),
    }
}

impl Confusion {
    /// No pixels yet, `n` classes.
    pub fn new(n: usize) -> Self {
        Confusion {
            n,
            counts: vec![0; n * n],
        }
    }

    /// Counts every pixel of `truth` against `pred` (same size).
    pub fn add(&mut self, truth: &LabelImage, pred: &LabelImage) {
        for (&t, &p) in truth.labels().iter().zip(pred.labels()) {
            if (t as usize) < self.n && (p as usize) < self.n {
                self.counts[t as usize * self.n + p as usize] += 1;
            }
        }
    }

    /// Counts voxels: each centroid of `points` projected by `k` to its pixel of `truth`,
    /// against its label in `labels`; a label beyond the classes counts as the last class
    /// (so with the bones and a background class, a hand voxel called "not hand" is wrong).
    /// Voxels whose pixel is not a class in `truth` (background, off the image) are skipped.
    pub fn add_voxels(
        &mut self,
        points: &[Point3<f32>],
        labels: &[u8],
        truth: &LabelImage,
        k: &Intrinsics,
    ) {
        let last = self.n - 1;
        for (p, &l) in points.iter().zip(labels) {
            let Some(t) = label_at_point(truth, k, p) else {
                continue;
            };
            if (t as usize) < self.n {
                self.counts[t as usize * self.n + (l as usize).min(last)] += 1;
            }
        }
    }

    /// The mean recall over the classes `classes` that are present.
    pub fn mean_recall(&self, classes: std::ops::Range<usize>) -> Option<f64> {
        let present: Vec<usize> = classes.filter(|&t| t < self.n && self.row(t) > 0).collect();
        (!present.is_empty())
            .then(|| present.iter().map(|&t| self.recall(t)).sum::<f64>() / present.len() as f64)
    }

    /// The number of classes.
    pub fn classes(&self) -> usize {
        self.n
    }

    /// Row-major counts, `n × n`.
    pub fn counts(&self) -> &[u64] {
        &self.counts
    }

    /// Pixels whose truth is `t`.
    pub fn row(&self, t: usize) -> u64 {
        self.counts[t * self.n..(t + 1) * self.n].iter().sum()
    }

    /// Pixels counted.
    pub fn pixels(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// The fraction of pixels labelled as the truth.
    pub fn overall(&self) -> f64 {
        let diag: u64 = (0..self.n).map(|i| self.counts[i * self.n + i]).sum();
        diag as f64 / self.pixels().max(1) as f64
    }

    /// The fraction of class `t`'s pixels labelled `t`.
    pub fn recall(&self, t: usize) -> f64 {
        self.counts[t * self.n + t] as f64 / self.row(t).max(1) as f64
    }

    /// The mean of the per-class recalls over classes present.
    pub fn balanced(&self) -> f64 {
        self.mean_recall(0..self.n).unwrap_or(0.0)
    }

    /// Counts between parts, `[truth][prediction]`, in [`PARTS`] order; the eighth row and
    /// column hold classes that are not bones (the background).
    pub fn parts(&self) -> [[u64; 8]; 8] {
        let mut parts = [[0u64; 8]; 8];
        for t in 0..self.n {
            for p in 0..self.n {
                parts[part(t)][part(p)] += self.counts[t * self.n + p];
            }
        }
        parts
    }
}

/// The label at the pixel a point (mm, camera frame) projects to, `None` off the image: how a
/// voxel is scored against a label image.
pub fn label_at_point(truth: &LabelImage, k: &Intrinsics, p: &Point3<f32>) -> Option<u8> {
    let uvd = k.xyz_to_uvd(p);
    truth.get(uvd.x.round() as i32, uvd.y.round() as i32)
}

/// The class names of a forest with `n` classes: the bones' names, then `background`.
pub fn class_names(n: usize) -> Vec<String> {
    Bone::ALL
        .iter()
        .map(|b| b.name().to_string())
        .chain(std::iter::once("background".to_string()))
        .take(n)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_recall_and_parts() {
        let truth = LabelImage::new(4, 1, vec![0, 1, 5, LabelImage::NONE]).unwrap();
        let pred = LabelImage::new(4, 1, vec![0, 1, 8, 3]).unwrap();
        let mut c = Confusion::new(17);
        c.add(&truth, &pred);
        assert_eq!(c.pixels(), 3);
        assert!((c.overall() - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(c.recall(5), 0.0);
        // Index proximal taken for middle proximal: index row, middle column.
        assert_eq!(c.parts()[3][4], 1);
        assert_eq!(part(17), 7);
        assert_eq!(class_names(18)[4], "thumb_distal");
        assert_eq!(class_names(18)[17], "background");
    }

    /// Voxels are scored at their projected pixels; "not hand" labels count as wrong;
    /// background pixels are skipped.
    #[test]
    fn voxels_are_scored_at_their_pixels() {
        let k = Intrinsics::ICVL;
        let (w, h) = (320u32, 240u32);
        let palm = Bone::Palm.index() as u8;
        let tip = Bone::IndexDistal.index() as u8;
        let img: Vec<u8> = (0..w * h)
            .map(|i| match i % w {
                0..160 => palm,
                160..200 => tip,
                _ => LabelImage::NONE,
            })
            .collect();
        let truth = LabelImage::new(w, h, img).unwrap();
        let at = |u: f32, v: f32| k.back_project(u, v, 400.0);
        let points = [
            at(10.0, 10.0),
            at(20.0, 10.0),
            at(170.0, 50.0),
            at(250.0, 50.0),
            at(30.0, 9.0),
        ];
        let labels = [palm, 0, palm, palm, LabelImage::NONE];
        let mut c = Confusion::new(18);
        c.add_voxels(&points, &labels, &truth, &k);
        assert_eq!(c.row(palm as usize), 3);
        assert_eq!(c.row(tip as usize), 1);
        assert_eq!(c.pixels(), 4);
        assert!((c.recall(palm as usize) - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(c.mean_recall(2..17), Some(0.0));
        assert_eq!(c.mean_recall(0..17), Some(1.0 / 6.0));
    }
}
