//! What the forest sees once the segmentation has removed everything but the hand: depth with
//! every pixel whose label is not a bone (label > 16) set to "no depth".

use handpose_depth::{DepthFrame, LabelImage};
use handpose_model::Bone;

/// The largest bone label (pinky distal); 17 is the background, 255 no depth.
const LAST_BONE: u8 = Bone::COUNT as u8 - 1;

/// `depth` with every pixel that is not hand set to 0; with `keep_background`, the background
/// label (17) keeps its depth too (for forests that learn it).
pub fn hand_only(depth: &DepthFrame, labels: &LabelImage, keep_background: bool) -> DepthFrame {
    let mut out = depth.clone();
    mask_to_hand(&mut out, labels, keep_background);
    out
}

/// [`hand_only`] in place.
pub fn mask_to_hand(depth: &mut DepthFrame, labels: &LabelImage, keep_background: bool) {
    let last = LAST_BONE + u8::from(keep_background);
    for (d, &l) in depth.depth_mut().iter_mut().zip(labels.labels()) {
        if l > last {
            *d = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handpose_depth::Intrinsics;

    #[test]
    fn only_bones_keep_their_depth_and_the_background_on_request() {
        let depth = DepthFrame::new(4, 1, vec![500; 4], Intrinsics::ICVL).unwrap();
        let labels = LabelImage::new(4, 1, vec![0, 16, 17, LabelImage::NONE]).unwrap();
        assert_eq!(hand_only(&depth, &labels, false).depth(), &[500, 500, 0, 0]);
        assert_eq!(
            hand_only(&depth, &labels, true).depth(),
            &[500, 500, 500, 0]
        );
    }
}
