//! A whole synthetic experiment: what to train on, what to test on, which forest. `cargo xtask
//! demo`, `cargo xtask bench` and the CI regression test are all built from these, so they
//! measure the same thing.

use crate::Result;
use handpose_cache::Recipe;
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

/// The poses of every experiment's frames (defined beside the default forest's recipe).
pub use handpose_cache::synthetic::icvl_like_poses;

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

    /// `cargo xtask demo`: the default forest's recipe ([`Recipe::default_forest`]: 200 × 30
    /// frames, 100 pixels each, since more poses and hands beat more pixels of each, see
    /// docs/forest.md) and four 150-frame test sequences; a few minutes on two cores, seconds
    /// once the forest is cached.
    pub fn demo() -> ExperimentSpec {
        let recipe = Recipe::default_forest();
        ExperimentSpec {
            train_seed: recipe.synth.seed,
            train_sequences: recipe.synth.sequences,
            train_frames: recipe.synth.frames,
            test_seed: 10_000,
            test_sequences: 4,
            test_frames: 150,
            forest: recipe.forest,
            pose: recipe.synth.pose,
        }
    }

    /// The experiment's forest as a recipe named `name`, for the forest cache: the demo's is
    /// the default forest's.
    pub fn recipe(&self, name: &str) -> Recipe {
        let mut synth = handpose_synth::dataset::SynthParams::icvl(
            self.train_seed,
            self.train_sequences,
            self.train_frames,
        );
        synth.pose = self.pose;
        Recipe::new(name, synth, self.forest.clone())
    }

    /// The checked synthetic parameters of the training set (ICVL-like, noise and background on).
    pub fn train_config(&self) -> Result<ValidSynthParams> {
        Ok(self.recipe("train").synth.check()?)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_demo_trains_the_default_forest() {
        let demo = ExperimentSpec::demo().recipe("demo");
        let default = Recipe::default_forest();
        assert_eq!(demo.key(), default.key());
        assert_eq!(demo.synth, default.synth);
        assert_eq!(demo.forest, default.forest);
    }
}
