//! The held-out synthetic frames of docs/results.md, rendered again for a regression test.

use handpose_experiment::icvl_like_poses;
use handpose_synth::dataset::{FrameMaker, SynthFrame, SynthParams, plan_sequence};
use handpose_voxel::{ExtractorParams, HandExtractor, Hint};

/// Frame `frame` of sequence `seq` of `cargo xtask synth --seqs 10 --frames 150 --seed SEED
/// --icvl-poses`.
pub fn held_out_frame(seed: u64, seq: usize, frame: usize) -> SynthFrame {
    let mut params = SynthParams::icvl(seed, 10, 150);
    params.pose = icvl_like_poses();
    params.pose.depth_range_mm = (250.0, 450.0);
    let config = params.check().unwrap();
    let plan = plan_sequence(&config, seq).unwrap();
    let mut maker = FrameMaker::new(&config, &plan.model).unwrap();
    maker.make(&plan, seq, frame)
}

/// How many of `frame`'s pixels whose label passes `counted` the segmentation with `params`
/// keeps, given `hint`.
// Each test binary compiles this module; the tracking tests do not segment.
#[allow(dead_code)]
pub fn pixels_kept(
    frame: &SynthFrame,
    params: ExtractorParams,
    hint: Option<Hint>,
    counted: impl Fn(u8) -> bool,
) -> usize {
    let mut ex = HandExtractor::new(params.check().unwrap());
    let hand = ex
        .extract(&frame.depth, hint, None)
        .unwrap()
        .expect("the frame shows a hand");
    hand.mask
        .iter()
        .zip(frame.labels.labels())
        .filter(|&(&m, &l)| m && counted(l))
        .count()
}
