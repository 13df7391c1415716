//! How much of the labelled hand the segmentation kept, frame by frame.
//!
//! A finger the segmentation drops is lost to every later stage: the forest never labels it
//! and the fit has no data for it, so with perfect labels the fit guesses it, and a fresh start
//! may then win with a wrong pose. Twice such frames were found only by tracing a sequence's
//! re-initialisations (two touching fingers rejected as one part; a fist across a depth step
//! from its arm, docs/segmentation.md); this measure finds them directly. A frame's recall is
//! the share of its hand pixels (any bone but the forearm, with a depth reading) that lie in
//! the tracker's hand mask; a frame without a hand keeps none.

use handpose_depth::{DepthFrame, LabelImage};
use handpose_model::Bone;

/// Frames showing fewer hand pixels than this are not scored: a hand at the border or
/// behind an object, whose share is too coarse to say anything.
pub const MIN_HAND_PIXELS: usize = 100;

/// The per-frame recalls of a run, with the frames' indices in the run.
#[derive(Clone, Debug, Default)]
pub struct MaskRecall {
    frames: Vec<(usize, f64)>,
}

impl MaskRecall {
    /// Scores frame `index` of the run: `labels` and `depth` are the frame's, `mask` the
    /// tracker's masked depth (non-zero inside the hand mask), `None` when it found no hand.
    /// A frame of another size than its labels, or with fewer than [`MIN_HAND_PIXELS`] hand
    /// pixels, is skipped.
    pub fn add(
        &mut self,
        index: usize,
        labels: &LabelImage,
        depth: &DepthFrame,
        mask: Option<&DepthFrame>,
    ) {
        let same_size =
            |f: &DepthFrame| f.width() == labels.width() && f.height() == labels.height();
        if !same_size(depth) || mask.is_some_and(|m| !same_size(m)) {
            return;
        }
        let hand = |l: u8| (l as usize) < Bone::COUNT && l as usize != Bone::Forearm.index();
        let (mut shown, mut kept) = (0usize, 0usize);
        for (i, (&l, &d)) in labels.labels().iter().zip(depth.depth()).enumerate() {
            if d > 0 && hand(l) {
                shown += 1;
                if mask.is_some_and(|m| m.depth()[i] > 0) {
                    kept += 1;
                }
            }
        }
        if shown >= MIN_HAND_PIXELS {
            self.frames.push((index, kept as f64 / shown as f64));
        }
    }

    /// Frames scored.
    pub fn frames(&self) -> usize {
        self.frames.len()
    }

    /// The mean recall over the scored frames; `None` without one.
    pub fn mean(&self) -> Option<f64> {
        let n = self.frames.len();
        (n > 0).then(|| self.frames.iter().map(|f| f.1).sum::<f64>() / n as f64)
    }

    /// Scored frames whose recall is below `share`.
    pub fn frames_below(&self, share: f64) -> usize {
        self.frames.iter().filter(|f| f.1 < share).count()
    }

    /// The frame with the lowest recall (its index in the run, its recall); `None` without one.
    pub fn worst(&self) -> Option<(usize, f64)> {
        self.frames
            .iter()
            .copied()
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handpose_depth::Intrinsics;

    /// A 20 × 20 frame: columns 0–9 the palm, 10–19 the forearm, one palm pixel without depth.
    fn frame() -> (LabelImage, DepthFrame) {
        let (w, h) = (20u32, 20u32);
        let labels: Vec<u8> = (0..w * h)
            .map(|i| {
                if i % w < 10 {
                    Bone::Palm.index() as u8
                } else {
                    Bone::Forearm.index() as u8
                }
            })
            .collect();
        let mut depth = vec![400u16; (w * h) as usize];
        depth[0] = 0;
        let k = Intrinsics::ICVL;
        (
            LabelImage::new(w, h, labels).unwrap(),
            DepthFrame::new(w, h, depth, k).unwrap(),
        )
    }

    /// The share counts hand pixels with depth only, the forearm not at all; a frame without
    /// a hand keeps nothing; too small or mismatched frames are skipped.
    #[test]
    fn the_share_of_the_hand_kept_is_counted() {
        let (labels, depth) = frame();
        // The mask keeps the left half of the palm's columns and all the forearm.
        let mut masked = depth.clone();
        for (i, d) in masked.depth_mut().iter_mut().enumerate() {
            if (5..10).contains(&(i % 20)) {
                *d = 0;
            }
        }
        let mut r = MaskRecall::default();
        r.add(0, &labels, &depth, Some(&masked));
        r.add(1, &labels, &depth, None);
        r.add(2, &labels, &depth, Some(&depth));
        // 199 palm pixels have depth; 99 of them lie in columns 0–4.
        assert_eq!(r.frames(), 3);
        assert!((r.mean().unwrap() - (99.0 / 199.0 + 0.0 + 1.0) / 3.0).abs() < 1e-12);
        assert_eq!(r.frames_below(0.9), 2);
        assert_eq!(r.worst(), Some((1, 0.0)));
        let small = LabelImage::new(20, 20, vec![Bone::Forearm.index() as u8; 400]).unwrap();
        r.add(3, &small, &depth, None);
        let other = LabelImage::new(10, 10, vec![Bone::Palm.index() as u8; 100]).unwrap();
        r.add(4, &other, &depth, None);
        assert_eq!(r.frames(), 3);
    }
}
