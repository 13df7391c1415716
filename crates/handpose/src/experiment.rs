//! Synthetic experiments: train a forest on rendered frames, then run the tracker over a held-out
//! rendered sequence and score it on the benchmarks' terms. `cargo xtask demo`, `cargo xtask bench`
//! and the CI regression test are all built from these pieces, so they measure the same thing.

use crate::Result;
use handpose_depth::{DepthFrame, Intrinsics, LabelImage};
use handpose_eval::{JointErrors, Summary};
use handpose_forest::{CheckedForestParams, Forest, TrainingSet};
use handpose_model::HandModel;
use handpose_synth::dataset::{FrameMaker, SynthConfig, SynthFrame, plan_sequence};
use handpose_track::{Method, Status, TrackedHand, Tracker, TrackerParams};
use nalgebra::Point3;
use rayon::prelude::*;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The largest bone label (pinky distal); labels above it are background or no depth.
const LAST_BONE: u8 = 16;

/// `depth` with every pixel that is not hand (label > 16) set to 0: what the forest sees at
/// run time once the segmentation has removed the background.
pub fn hand_only(depth: &DepthFrame, labels: &LabelImage) -> DepthFrame {
    let mut out = depth.clone();
    for (d, &l) in out.depth_mut().iter_mut().zip(labels.labels()) {
        if l > LAST_BONE {
            *d = 0;
        }
    }
    out
}

/// Renders sequence `index` of `synth` (deterministic for the seed; frames in parallel).
pub fn synthetic_sequence(synth: &SynthConfig, index: usize) -> Result<Vec<SynthFrame>> {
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
    params: &CheckedForestParams,
    synth: &SynthConfig,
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
            set.push(&hand_only(&f.depth, &f.labels), &f.labels)?;
        }
        progress(s + 1);
    }
    Ok(set)
}

/// Trains a forest on the sequences of `synth`.
pub fn train_synthetic_forest(
    params: &CheckedForestParams,
    synth: &SynthConfig,
    progress: bool,
) -> Result<Forest> {
    let set = synthetic_training_set(params, synth, &|_| {})?;
    let (forest, _stats) = Forest::train_set(&set, progress)?;
    Ok(forest)
}

/// Per-frame accounting of a tracker run: time in `track` alone, time per stage, frames without
/// a hand, and (re-)initialisations. Shared by the experiments, `cargo xtask eval` and `bench`.
#[derive(Clone, Copy, Debug, Default)]
pub struct RunStats {
    frames: usize,
    tracking: Duration,
    stage: [Duration; 3],
    no_hand: usize,
    initialisations: usize,
}

impl RunStats {
    /// Counts one frame whose `track` call took `elapsed` and returned `hand`.
    pub fn add(&mut self, elapsed: Duration, hand: &TrackedHand) {
        self.frames += 1;
        self.tracking += elapsed;
        self.stage[0] += hand.timings.segmentation;
        self.stage[1] += hand.timings.forest;
        self.stage[2] += hand.timings.fit;
        match hand.status {
            Status::NoHand => self.no_hand += 1,
            Status::Initialised | Status::Recovered => self.initialisations += 1,
            Status::Tracked => {}
        }
    }

    /// Frames counted.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Frames per second of `track` alone.
    pub fn fps(&self) -> f64 {
        self.frames as f64 / self.tracking.as_secs_f64().max(1e-9)
    }

    /// Mean milliseconds per frame in `track`.
    pub fn ms_per_frame(&self) -> f64 {
        self.tracking.as_secs_f64() * 1e3 / self.frames.max(1) as f64
    }

    /// Mean milliseconds per frame of segmentation + voxels, forest, and fit.
    pub fn ms_per_stage(&self) -> [f64; 3] {
        let n = self.frames.max(1) as f64;
        self.stage.map(|d| d.as_secs_f64() * 1e3 / n)
    }

    /// Frames in which the tracker found no hand.
    pub fn no_hand_frames(&self) -> usize {
        self.no_hand
    }

    /// Frames (re-)initialised from the forest.
    pub fn initialisations(&self) -> usize {
        self.initialisations
    }
}

/// One method's run over a sequence: predictions, their scores and the tracker's speed.
#[derive(Clone, Debug)]
pub struct MethodRun {
    /// The estimator.
    pub method: Method,
    /// ICVL's 16 joints per frame as `(u, v, d)`.
    pub predictions_uvd: Vec<Vec<Point3<f32>>>,
    /// The benchmark's summary (mean error, frames within 40 mm, curves).
    pub summary: Summary,
    /// Per-frame mean joint error, mm.
    pub frame_mean_mm: Vec<f64>,
    /// Frames per second of the tracker alone (this thread only).
    pub fps: f64,
    /// Mean time per frame of segmentation + voxels, forest, fit: milliseconds.
    pub ms_per_stage: [f64; 3],
    /// Frames in which the tracker reported no hand.
    pub no_hand_frames: usize,
    /// Frames (re-)initialised from the forest.
    pub initialisations: usize,
    /// The hand scale the tracker settled on.
    pub final_scale: f32,
}

/// Runs a tracker with `method` over each sequence in turn (reset between sequences, so each
/// starts from the forest) and scores all their frames together against the ground truth.
pub fn run_method(
    forest: Arc<Forest>,
    model: &HandModel,
    params: &TrackerParams,
    method: Method,
    sequences: &[Vec<SynthFrame>],
    intrinsics: &Intrinsics,
) -> Result<MethodRun> {
    let mut tracker = Tracker::new(
        forest,
        model.clone(),
        params.clone().with_method(method).check()?,
    )?;
    let total: usize = sequences.iter().map(Vec::len).sum();
    let mut predictions = Vec::with_capacity(total);
    let mut stats = RunStats::default();
    for sequence in sequences {
        tracker.reset();
        for f in sequence {
            let t = Instant::now();
            let hand: TrackedHand = tracker.track(&f.depth)?;
            stats.add(t.elapsed(), &hand);
            predictions.push(hand.joints_uvd.to_vec());
        }
    }
    let gt: Vec<Vec<Point3<f32>>> = sequences
        .iter()
        .flatten()
        .map(|f| f.joints_uvd.clone())
        .collect();
    let errors = JointErrors::from_uvd(&gt, &predictions, intrinsics)?;
    let summary = Summary::new(method.name(), "", "synthetic", 0, &errors);
    Ok(MethodRun {
        method,
        frame_mean_mm: errors.per_frame_mean(),
        predictions_uvd: predictions,
        summary,
        fps: stats.fps(),
        ms_per_stage: stats.ms_per_stage(),
        no_hand_frames: stats.no_hand_frames(),
        initialisations: stats.initialisations(),
        final_scale: tracker.scale(),
    })
}

/// A whole synthetic experiment: what to train on, what to test on, which forest.
#[derive(Clone, Debug)]
pub struct ExperimentSpec {
    /// Seed of the training sequences.
    pub train_seed: u64,
    /// Number of training sequences.
    pub train_sequences: usize,
    /// Frames per training sequence.
    pub train_frames: usize,
    /// Seed of the held-out test sequences (a different seed: other hands, poses, backgrounds).
    pub test_seed: u64,
    /// Number of held-out test sequences.
    pub test_sequences: usize,
    /// Frames per test sequence.
    pub test_frames: usize,
    /// The forest's parameters.
    pub forest: handpose_forest::ForestParams,
    /// Poses and motion of both the training and the test sequences.
    pub pose: handpose_synth::sampler::PoseParams,
}

/// ICVL-like poses: the palm towards the camera (ICVL's test sequences rarely show the back of
/// the hand), within 30 degrees of pitch and yaw, any roll. The generator's default range (back
/// views, ±60° pitch, ±70° yaw) is harder than the benchmark and, with the few thousand frames
/// these experiments can afford, starves the forest (see docs/forest.md).
pub fn icvl_like_poses() -> handpose_synth::sampler::PoseParams {
    handpose_synth::sampler::PoseParams {
        back_facing: 0.0,
        max_pitch_deg: 30.0,
        max_yaw_deg: 30.0,
        ..Default::default()
    }
}

impl ExperimentSpec {
    /// The CI regression: the `ci` forest on 24 × 40 frames, three 100-frame test sequences
    /// with noise and background; well under a minute in release.
    pub fn ci() -> ExperimentSpec {
        ExperimentSpec {
            train_seed: 11,
            train_sequences: 24,
            train_frames: 40,
            test_seed: 20_000,
            test_sequences: 3,
            test_frames: 100,
            forest: handpose_forest::ForestParams::ci().with_seed(1),
            pose: icvl_like_poses(),
        }
    }

    /// `cargo xtask demo`: a `ci` forest with more depth, trees and candidates on 200 × 30 frames (100 pixels each: more
    /// poses and hands beat more pixels of each, see docs/forest.md), four 150-frame test
    /// sequences; a few minutes on two cores.
    pub fn demo() -> ExperimentSpec {
        ExperimentSpec {
            train_seed: 1,
            train_sequences: 200,
            train_frames: 30,
            test_seed: 10_000,
            test_sequences: 4,
            test_frames: 150,
            // Between `ci` and `default`: `default` takes over ten minutes on this many frames
            // on two cores.
            forest: handpose_forest::ForestParams {
                trees: 3,
                max_depth: 18,
                pixels_per_image: 100,
                candidate_offsets: 200,
                thresholds: 32,
                ..handpose_forest::ForestParams::ci()
            }
            .with_seed(1),
            pose: icvl_like_poses(),
        }
    }

    /// The checked synthetic parameters of the training set (ICVL-like, noise and background on).
    pub fn train_config(&self) -> Result<SynthConfig> {
        let mut p = handpose_synth::dataset::SynthParams::icvl(
            self.train_seed,
            self.train_sequences,
            self.train_frames,
        );
        p.pose = self.pose;
        Ok(p.check()?)
    }

    /// The checked synthetic parameters of the held-out test sequences.
    pub fn test_config(&self) -> Result<SynthConfig> {
        Ok(handpose_synth::dataset::SynthParams::icvl(
            self.test_seed,
            self.test_sequences,
            self.test_frames,
        )
        .check()?)
    }
}

/// Renders every sequence of `synth`.
pub fn synthetic_sequences(synth: &SynthConfig) -> Result<Vec<Vec<SynthFrame>>> {
    (0..synth.params().sequences)
        .map(|s| synthetic_sequence(synth, s))
        .collect()
}
