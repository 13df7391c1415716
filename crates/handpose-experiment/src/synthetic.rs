//! Synthetic sets: rendered sequences, the forest training set made of them, a forest trained
//! on it, and the sequences' ground truth as a benchmark joint file would hold it.

use crate::Result;
use handpose_depth::{Intrinsics, JointFrame};
use handpose_eval::{JointFormat, JointSequence};
use handpose_forest::{Forest, TrainProgress, ValidForestParams};
use handpose_synth::dataset::{SynthFrame, ValidSynthParams};

/// Rendering sequences and the training set made of them are `handpose-cache`'s, which trains
/// the default forest from them.
pub use handpose_cache::synthetic::{synthetic_sequence, synthetic_training_set};

/// Renders every sequence of `synth`.
pub fn synthetic_sequences(synth: &ValidSynthParams) -> Result<Vec<Vec<SynthFrame>>> {
    (0..synth.params().sequences)
        .map(|s| Ok(synthetic_sequence(synth, s)?))
        .collect()
}

/// Trains a forest on the sequences of `synth`.
pub fn train_synthetic_forest(
    params: &ValidForestParams,
    synth: &ValidSynthParams,
    progress: &(dyn Fn(TrainProgress) + Sync),
) -> Result<Forest> {
    let set = synthetic_training_set(params, synth, &|_| {})?;
    let (forest, _stats) = Forest::train_set(&set, progress)?;
    Ok(forest)
}

/// A forest of one shallow tree trained on two frames in a moment: for runs whose labels come
/// from the frames (oracle runs, where a `TrackerSetup` needs a forest all the same) or whose
/// labels do not matter (a run timed or killed, not scored).
pub fn tiny_forest() -> Result<Forest> {
    let tiny = handpose_forest::ForestParams {
        trees: 1,
        max_depth: 4,
        candidate_offsets: 8,
        thresholds: 4,
        pixels_per_image: 20,
        ..handpose_forest::ForestParams::ci()
    };
    train_synthetic_forest(
        &tiny.check()?,
        &handpose_synth::dataset::SynthParams::icvl(5, 1, 2).check()?,
        &|_| {},
    )
}

/// The name a synthetic dataset gives frame `frame` of sequence `sequence` in its joint files.
pub fn synthetic_frame_name(sequence: usize, frame: usize) -> String {
    format!("synth_{sequence:03}/image_{frame:04}.png")
}

/// The ground truth of `sequences` (ICVL's 16 joints), with the frames named as a synthetic
/// dataset's joint files name them.
pub fn synthetic_truth(sequences: &[Vec<SynthFrame>], intrinsics: &Intrinsics) -> JointSequence {
    let frames = sequences
        .iter()
        .enumerate()
        .flat_map(|(s, frames)| {
            frames.iter().enumerate().map(move |(i, f)| JointFrame {
                name: Some(synthetic_frame_name(s, i)),
                joints: f.joints_uvd.clone(),
            })
        })
        .collect();
    JointSequence::from_frames("synthetic", frames, intrinsics, JointFormat::Uvd)
}
