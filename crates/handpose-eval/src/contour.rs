//! The paper's Fig. 6: how many ground-truth joints fall outside the hand's contour.
//!
//! Krejov et al. measure label noise "with a naive measure": a joint whose image position is not
//! on the hand is an invalid label. The hand's pixels come from a segmentation; this module only
//! takes the mask, so it does not depend on the crate that makes it.

use crate::{Error, Result};
use handpose_depth::{DepthFrame, LabelImage};
use nalgebra::Point3;

/// Which pixels of an image show the hand.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HandMask {
    width: u32,
    height: u32,
    mask: Vec<bool>,
}

impl HandMask {
    /// A mask from row-major flags; an error if the length is not `width * height`.
    pub fn new(width: u32, height: u32, mask: Vec<bool>) -> Result<Self> {
        if mask.len() != width as usize * height as usize {
            return Err(Error::MaskSize {
                width,
                height,
                found: mask.len(),
            });
        }
        Ok(HandMask {
            width,
            height,
            mask,
        })
    }

    /// The hand pixels of a bone label image: labels 0..=16 (forearm, palm, fingers).
    pub fn from_labels(labels: &LabelImage) -> Self {
        HandMask {
            width: labels.width(),
            height: labels.height(),
            mask: labels.labels().iter().map(|&l| l <= 16).collect(),
        }
    }

    /// The pixels of a frame whose depth lies in `near..=far` mm (0 = no reading is never hand).
    ///
    /// On ICVL, whose background reads far away, a band around the ground truth's depths is the
    /// usual crude segmentation.
    pub fn from_depth_band(frame: &DepthFrame, near: u16, far: u16) -> Self {
        HandMask {
            width: frame.width(),
            height: frame.height(),
            mask: frame
                .depth()
                .iter()
                .map(|&d| d != 0 && d >= near && d <= far)
                .collect(),
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Row-major flags.
    pub fn as_slice(&self) -> &[bool] {
        &self.mask
    }

    /// True if pixel (x, y) is hand; false off the image.
    pub fn get(&self, x: i64, y: i64) -> bool {
        x >= 0
            && y >= 0
            && x < self.width as i64
            && y < self.height as i64
            && self.mask[y as usize * self.width as usize + x as usize]
    }

    /// True if some hand pixel lies within `tolerance_px` (Chebyshev) of pixel (x, y).
    fn near(&self, x: i64, y: i64, tolerance_px: u32) -> bool {
        let t = tolerance_px as i64;
        (y - t..=y + t).any(|yy| (x - t..=x + t).any(|xx| self.get(xx, yy)))
    }

    /// How many of the `(u, v, d)` joints project outside the hand: the pixel nearest to (u, v)
    /// is not hand and no hand pixel is within `tolerance_px` of it. A joint off the image counts
    /// as outside.
    pub fn joints_outside(&self, joints_uvd: &[Point3<f32>], tolerance_px: u32) -> usize {
        joints_uvd
            .iter()
            .filter(|j| {
                let (x, y) = (j.x.round() as i64, j.y.round() as i64);
                !self.near(x, y, tolerance_px)
            })
            .count()
    }
}

/// [`HandMask::joints_outside`] for each frame of a sequence: the series of the paper's Fig. 6.
pub fn joints_outside_per_frame(
    masks: &[HandMask],
    joints_uvd: &[Vec<Point3<f32>>],
    tolerance_px: u32,
) -> Result<Vec<usize>> {
    if masks.len() != joints_uvd.len() {
        return Err(Error::MaskCount {
            masks: masks.len(),
            frames: joints_uvd.len(),
        });
    }
    Ok(masks
        .iter()
        .zip(joints_uvd)
        .map(|(m, j)| m.joints_outside(j, tolerance_px))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use handpose_depth::Intrinsics;

    /// A 6x4 image whose hand is the 2x2 block at columns 2..4, rows 1..3.
    fn block() -> HandMask {
        let mut m = vec![false; 24];
        for (x, y) in [(2, 1), (3, 1), (2, 2), (3, 2)] {
            m[y * 6 + x] = true;
        }
        HandMask::new(6, 4, m).unwrap()
    }

    #[test]
    fn joints_on_the_hand_are_inside_and_the_rest_outside() {
        let m = block();
        let joints = [
            Point3::new(2.2, 1.4, 300.0),  // on the block
            Point3::new(3.6, 2.0, 300.0),  // rounds to column 4: off the block
            Point3::new(0.0, 0.0, 300.0),  // background
            Point3::new(-3.0, 1.0, 300.0), // off the image
        ];
        assert_eq!(m.joints_outside(&joints, 0), 3);
        // One pixel of tolerance brings the joint beside the block in; the far ones stay out.
        assert_eq!(m.joints_outside(&joints, 1), 2);
    }

    #[test]
    fn masks_from_labels_and_depth_agree_with_their_definitions() {
        let labels = LabelImage::new(3, 1, vec![0, 17, LabelImage::NONE]).unwrap();
        assert_eq!(
            HandMask::from_labels(&labels).as_slice(),
            &[true, false, false]
        );
        let depth = DepthFrame::new(3, 1, vec![0, 400, 900], Intrinsics::ICVL).unwrap();
        let m = HandMask::from_depth_band(&depth, 300, 500);
        assert_eq!(m.as_slice(), &[false, true, false]);
    }

    #[test]
    fn sizes_and_counts_are_checked() {
        assert!(matches!(
            HandMask::new(2, 2, vec![true; 3]),
            Err(Error::MaskSize { .. })
        ));
        let e = joints_outside_per_frame(&[block()], &[vec![], vec![]], 0).unwrap_err();
        assert!(matches!(
            e,
            Error::MaskCount {
                masks: 1,
                frames: 2
            }
        ));
        let per = joints_outside_per_frame(&[block()], &[vec![Point3::new(9.0, 9.0, 1.0)]], 0);
        assert_eq!(per.unwrap(), vec![1]);
    }
}
