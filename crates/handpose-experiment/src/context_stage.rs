//! Training data for an auto-context stage ([`handpose_forest::ContextForest`]): the
//! distributions that the forest and the stages before this one give the voxels of rendered
//! frames none of them was trained on, with the voxels' true bones from the frames' label
//! images.

use crate::Result;
use crate::confusion::label_at_point;
use crate::run::{TestFrame, TrackerSetup, track_frame};
use handpose_depth::{Intrinsics, LabelImage};
use handpose_forest::{ContextChain, ContextForest, ContextSamples, ValidContextParams};
use handpose_synth::dataset::ValidSynthParams;
use handpose_track::{Method, Status};
use nalgebra::Point3;
use rayon::prelude::*;
use std::sync::Arc;

/// One tracked frame's voxels, their distributions and their true bones.
type FrameSamples = (Vec<Point3<f32>>, Vec<f32>, Vec<u8>);

/// The bone at each point's pixel in `truth` (255 off the image).
pub fn point_truth(points: &[Point3<f32>], truth: &LabelImage, k: &Intrinsics) -> Vec<u8> {
    points
        .iter()
        .map(|p| label_at_point(truth, k, p).unwrap_or(LabelImage::NONE))
        .collect()
}

/// Tracks `frames` (one sequence) with `setup`'s forest and its auto-context stages (the ones
/// before the stage to train), without the vote (the stage sees what it will be given), and
/// keeps each labelled frame's voxels.
fn sequence_samples<F: TestFrame>(
    setup: &TrackerSetup,
    frames: impl IntoIterator<Item = F>,
) -> Result<Vec<FrameSamples>> {
    let mut setup = setup.clone();
    setup.params.label_vote_mm = 0.0;
    let mut tracker = setup.tracker(Method::ForestOnly)?;
    let mut out = Vec::new();
    for frame in frames {
        let hand = track_frame(&mut tracker, false, &frame)?;
        let Some(labels) = frame.labels() else {
            continue;
        };
        if hand.status == Status::NoHand {
            continue;
        }
        let points = tracker.last_points().to_vec();
        let truth = point_truth(&points, labels, &frame.depth().intrinsics);
        out.push((points, tracker.last_distributions().to_vec(), truth));
    }
    Ok(out)
}

/// Renders every sequence of `synth`, tracks it with `setup`'s forest and adds its frames to
/// `samples`, in sequence order (so the samples are the same whatever the thread count).
/// Sequences are rendered and tracked a few at a time in parallel.
pub fn add_synthetic_context_samples(
    setup: &TrackerSetup,
    synth: &ValidSynthParams,
    samples: &mut ContextSamples,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<()> {
    let n = synth.params().sequences;
    let batch = 2 * rayon::current_num_threads().max(1);
    let mut start = 0;
    while start < n {
        let end = (start + batch).min(n);
        let done: Vec<Result<Vec<FrameSamples>>> = (start..end)
            .into_par_iter()
            .map(|s| {
                let frames = crate::synthetic::synthetic_sequence(synth, s)?;
                sequence_samples(setup, frames)
            })
            .collect();
        for seq in done {
            for (points, dist, truth) in seq? {
                samples.add_frame(&points, &dist, &truth)?;
            }
        }
        progress(end, n);
        start = end;
    }
    Ok(())
}

/// Trains `stages` auto-context stages in turn after `setup`'s forest and chain: stage `i`
/// on the rendered sequences of `synth` with its seed raised by `i` (frames no stage nor the
/// forest saw, if the forest's seed is below `synth`'s) and the stage seed raised by `i`.
/// Returns `setup`'s chain with the new stages after it.
pub fn train_synthetic_chain(
    setup: &TrackerSetup,
    synth: &ValidSynthParams,
    params: &ValidContextParams,
    stages: usize,
    progress: &mut dyn FnMut(usize, usize, usize),
) -> Result<ContextChain> {
    let mut setup = setup.clone();
    let mut chain = setup.context.as_deref().cloned().unwrap_or_default();
    for i in 0..stages {
        let mut s = synth.params().clone();
        s.seed = s.seed.wrapping_add(i as u64);
        let p = params.get().clone();
        let seed = p.seed.wrapping_add(i as u64);
        let stage = train_synthetic_context(
            &setup,
            &s.check()?,
            &p.with_seed(seed)
                .check()
                .map_err(handpose_forest::Error::from)?,
            &mut |done, n| progress(i, done, n),
        )?;
        chain.stages.push(stage);
        setup.context = Some(Arc::new(chain.clone()));
    }
    Ok(chain)
}

/// Trains an auto-context stage to follow `setup`'s forest and stages, on the rendered
/// sequences of `synth`.
pub fn train_synthetic_context(
    setup: &TrackerSetup,
    synth: &ValidSynthParams,
    params: &ValidContextParams,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<ContextForest> {
    let mut samples = ContextSamples::new(params, setup.forest.num_classes());
    add_synthetic_context_samples(setup, synth, &mut samples, progress)?;
    Ok(ContextForest::train(&samples, params)?)
}
