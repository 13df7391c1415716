//! A whole synthetic experiment: what to train on, what to test on, which forest. `cargo xtask
//! demo`, `cargo xtask bench` and the CI regression test are all built from these, so they
//! measure the same thing.

use crate::Result;
use handpose_synth::dataset::ValidSynthParams;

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
    pub fn train_config(&self) -> Result<ValidSynthParams> {
        let mut p = handpose_synth::dataset::SynthParams::icvl(
            self.train_seed,
            self.train_sequences,
            self.train_frames,
        );
        p.pose = self.pose;
        Ok(p.check()?)
    }

    /// The experiment's forest, trained on its training sequences (deterministic); the
    /// regression test, the open-palm check and `cargo xtask bench` train the same one.
    pub fn train_forest(&self) -> Result<handpose_forest::Forest> {
        crate::train_synthetic_forest(
            &self.forest.clone().check()?,
            &self.train_config()?,
            &|_| {},
        )
    }

    /// The checked synthetic parameters of the held-out test sequences.
    pub fn test_config(&self) -> Result<ValidSynthParams> {
        let mut p = handpose_synth::dataset::SynthParams::icvl(
            self.test_seed,
            self.test_sequences,
            self.test_frames,
        );
        p.pose = self.pose;
        Ok(p.check()?)
    }
}
