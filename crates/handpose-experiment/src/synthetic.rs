//! Synthetic sets: rendered sequences, the forest training set made of them, a forest trained
//! on it, and the sequences' ground truth as a benchmark joint file would hold it.

use crate::Result;
use crate::masking::hand_only;
use handpose_depth::{Intrinsics, JointFrame};
use handpose_eval::{JointFormat, JointSequence};
use handpose_forest::{Forest, TrainProgress, TrainingSet, ValidForestParams};
use handpose_synth::dataset::{FrameMaker, SynthFrame, ValidSynthParams, plan_sequence};
use rayon::prelude::*;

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

/// Renders every sequence of `synth`.
pub fn synthetic_sequences(synth: &ValidSynthParams) -> Result<Vec<Vec<SynthFrame>>> {
    (0..synth.params().sequences)
        .map(|s| synthetic_sequence(synth, s))
        .collect()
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
