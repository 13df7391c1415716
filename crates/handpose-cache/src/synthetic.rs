//! Synthetic training sets: rendered sequences, depth masked to the hand as the segmentation
//! leaves it, and the forest training set made of them. The default forest, the demo, the CI
//! regression and the experiments all train on sets made here, so they see the same pixels.

use crate::Result;
use handpose_depth::{DepthFrame, LabelImage};
use handpose_forest::{TrainingSet, ValidForestParams};
use handpose_model::Bone;
use handpose_synth::dataset::{FrameMaker, SynthFrame, ValidSynthParams, plan_sequence};
use handpose_synth::sampler::PoseParams;
use rayon::prelude::*;

/// ICVL-like poses: the palm towards the camera (ICVL's test sequences rarely show the back of
/// the hand), within 30 degrees of pitch and yaw, any roll. The generator's default range (back
/// views, ±60° pitch, ±70° yaw) is harder than the benchmark and, with the few thousand frames
/// these experiments can afford, starves the forest (see docs/forest.md).
pub fn icvl_like_poses() -> PoseParams {
    PoseParams {
        back_facing: 0.0,
        max_pitch_deg: 30.0,
        max_yaw_deg: 30.0,
        ..Default::default()
    }
}

/// The largest bone label (pinky distal); 17 is the background, 255 no depth.
const LAST_BONE: u8 = Bone::COUNT as u8 - 1;

/// `depth` with every pixel that is not hand set to 0; with `keep_background`, the background
/// label (17) keeps its depth too (for forests that learn it). This is what the forest sees
/// once the segmentation has removed everything but the hand.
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

/// Renders sequence `index` of `synth` (deterministic for the seed; frames in parallel).
pub fn synthetic_sequence(synth: &ValidSynthParams, index: usize) -> Result<Vec<SynthFrame>> {
    let plan = plan_sequence(synth, index)?;
    let frames = plan.poses.len();
    let maker = FrameMaker::new(synth, &plan.model)?;
    Ok((0..frames)
        .into_par_iter()
        .map_init(|| maker.clone(), |maker, f| maker.make(&plan, index, f))
        .collect())
}

/// Renders every sequence of `synth` into a forest training set (hand pixels only, as the
/// forest sees them at run time). `progress` is called once per finished sequence.
pub fn synthetic_training_set(
    params: &ValidForestParams,
    synth: &ValidSynthParams,
    progress: &dyn Fn(usize),
) -> Result<TrainingSet> {
    let mut set = TrainingSet::new(params);
    let p = synth.params();
    set.describe(format!(
        "synthetic: seed {}, {} sequences x {} frames, {}x{}",
        p.seed, p.sequences, p.frames, p.width, p.height
    ));
    for s in 0..p.sequences {
        for f in synthetic_sequence(synth, s)? {
            set.push(&hand_only(&f.depth, &f.labels, false), &f.labels)?;
        }
        progress(s + 1);
    }
    Ok(set)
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
