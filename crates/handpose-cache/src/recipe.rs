//! What a cached forest is trained from: a [`Recipe`] (synthetic frames and forest
//! parameters), the versions of the code that turn it into a forest, and the key made of both.

use crate::synthetic::{icvl_like_poses, synthetic_training_set};
use crate::{Event, Result};
use handpose_depth::seed::hash_bytes;
use handpose_forest::{Forest, ForestParams, TrainProgress, TrainStats, ValidForestParams};
use handpose_synth::dataset::{SynthParams, ValidSynthParams};
use handpose_synth::sampler::PoseParams;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The version of this crate's own part of training: how a recipe becomes a training set (the
/// masking to the hand, the order of the frames). Raised whenever the same recipe, generator and
/// trainer would give another forest through a change here; `tests/cache.rs` pins the forest of
/// a small recipe, which notices such a change.
pub const TRAINING_SET_VERSION: u32 = 1;

/// A forest's recipe: the synthetic frames it is trained on and the forest's parameters. The
/// same recipe trained by the same versions of the generator and the trainer gives the same
/// forest, bit for bit, which is why a cached forest is looked up by [`Recipe::key`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Recipe {
    /// A short name for people and file names (`default`, `ci`); not part of the key.
    pub name: String,
    /// The synthetic training frames (their seed, count, camera, poses, hands, scenes, noise).
    pub synth: SynthParams,
    /// The forest's parameters (their seed too).
    pub forest: ForestParams,
    /// How long training took when it was measured, in seconds on a 2-core machine, for the
    /// notice printed before training; not part of the key.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measured_seconds: Option<f64>,
}

/// The versions of the code that turn a recipe into a forest. Part of the key: a new trainer or
/// generator gives another key, so their forests are trained again, not silently reused.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Versions {
    /// `handpose-cache`'s crate version.
    pub handpose_cache: String,
    /// [`TRAINING_SET_VERSION`].
    pub training_set: u32,
    /// `handpose-forest`'s crate version.
    pub handpose_forest: String,
    /// [`handpose_forest::TRAINER_VERSION`].
    pub trainer: u32,
    /// [`handpose_forest::FORMAT_VERSION`], the model file's format.
    pub forest_format: u32,
    /// `handpose-synth`'s crate version.
    pub handpose_synth: String,
    /// [`handpose_synth::GENERATOR_VERSION`].
    pub generator: u32,
}

impl Versions {
    /// The versions of the code this program was built with.
    pub fn current() -> Versions {
        Versions {
            handpose_cache: env!("CARGO_PKG_VERSION").to_string(),
            training_set: TRAINING_SET_VERSION,
            handpose_forest: handpose_forest::VERSION.to_string(),
            trainer: handpose_forest::TRAINER_VERSION,
            forest_format: handpose_forest::FORMAT_VERSION,
            handpose_synth: handpose_synth::VERSION.to_string(),
            generator: handpose_synth::GENERATOR_VERSION,
        }
    }
}

/// A recipe trained: the forest, and what training it took.
#[derive(Clone, Debug)]
pub struct Trained {
    /// The forest.
    pub forest: Forest,
    /// What the trainer reports: samples, nodes and leaves per tree, feature evaluations.
    pub stats: TrainStats,
    /// Frames rendered and trained on.
    pub frames: usize,
    /// Wall time of rendering and training, seconds.
    pub seconds: f64,
}

impl Recipe {
    /// The default forest: `cargo xtask demo`'s, on which every figure of the README and
    /// docs/results.md "with the demo's forest" was measured. 6000 ICVL-like synthetic frames
    /// (200 sequences of 30 frames, seed 1: 200 hands, scenes and motions; the palm towards the
    /// camera within 30°, noise and backgrounds on), 3 trees of depth 18, 200 candidate offsets
    /// × 32 thresholds, 100 pixels per frame. More poses and hands beat more pixels of each
    /// (docs/forest.md), and the `default` preset's 400 offsets × 400 pixels would take over
    /// ten minutes on this many frames on two cores.
    pub fn default_forest() -> Recipe {
        let mut synth = SynthParams::icvl(1, 200, 30);
        synth.pose = icvl_like_poses();
        Recipe {
            name: "default".into(),
            synth,
            forest: ForestParams {
                trees: 3,
                max_depth: 18,
                pixels_per_image: 100,
                candidate_offsets: 200,
                thresholds: 32,
                ..ForestParams::ci()
            }
            .with_seed(1),
            // `nice cargo xtask forests --train` in release, 2026-12-18, on the project's
            // 2-core machine shared with other builds (load average 11-13): 3 min 29 s wall,
            // 99 s of CPU, 0.66 GB peak memory.
            measured_seconds: Some(209.0),
        }
    }

    /// The default forest's recipe with the data of another camera
    /// ([`SynthParams::nyu`], [`SynthParams::sr305`], …: its intrinsics, sensor model and
    /// working distances; the same poses, hands, scenes and forest), named `name`.
    pub fn camera_forest(name: &str, camera: SynthParams) -> Recipe {
        let default = Recipe::default_forest();
        let synth = SynthParams {
            pose: PoseParams {
                depth_range_mm: camera.pose.depth_range_mm,
                ..default.synth.pose
            },
            ..camera
        };
        Recipe {
            name: name.into(),
            synth,
            measured_seconds: None,
            ..default
        }
    }

    /// The default forest's recipe for a Kinect v1 as NYU's (structured light, halved 640 ×
    /// 480 frames, palms 650–1050 mm away).
    pub fn nyu_forest() -> Recipe {
        let d = Recipe::default_forest().synth;
        Recipe::camera_forest("nyu", SynthParams::nyu(d.seed, d.sequences, d.frames))
    }

    /// The default forest's recipe for the SR305 (coded light, halved 640 × 480 frames, palms
    /// 300–600 mm away).
    pub fn sr305_forest() -> Recipe {
        let d = Recipe::default_forest().synth;
        Recipe::camera_forest("sr305", SynthParams::sr305(d.seed, d.sequences, d.frames))
    }

    /// Six ICVL-like frames and one tree of depth 6, trained in well under a second: for
    /// tests of the cache and of what uses it, never for tracking.
    pub fn tiny() -> Recipe {
        let mut synth = SynthParams::icvl(3, 2, 3);
        synth.pose = icvl_like_poses();
        Recipe::new(
            "tiny",
            synth,
            ForestParams {
                trees: 1,
                max_depth: 6,
                candidate_offsets: 20,
                thresholds: 8,
                pixels_per_image: 100,
                ..ForestParams::ci()
            }
            .with_seed(2),
        )
    }

    /// A recipe named `name` from synthetic parameters and forest parameters.
    pub fn new(name: impl Into<String>, synth: SynthParams, forest: ForestParams) -> Recipe {
        Recipe {
            name: name.into(),
            synth,
            forest,
            measured_seconds: None,
        }
    }

    /// Validates both halves.
    pub fn check(&self) -> Result<(ValidSynthParams, ValidForestParams)> {
        Ok((self.synth.clone().check()?, self.forest.clone().check()?))
    }

    /// The key of this recipe trained by this program's code: 16 hex digits of a stable hash
    /// of the synthetic and forest parameters and of [`Versions::current`].
    pub fn key(&self) -> String {
        self.key_with(&Versions::current())
    }

    /// The key of this recipe trained by code of `versions`.
    pub fn key_with(&self, versions: &Versions) -> String {
        #[derive(Serialize)]
        struct Keyed<'a> {
            synth: &'a SynthParams,
            forest: &'a ForestParams,
            versions: &'a Versions,
        }
        let keyed = Keyed {
            synth: &self.synth,
            forest: &self.forest,
            versions,
        };
        // Plain data of numbers and strings, which serde_json always encodes.
        let bytes = serde_json::to_vec(&keyed).unwrap_or_default();
        format!("{:016x}", hash_bytes(&bytes))
    }

    /// Frames the recipe trains on.
    pub fn frames(&self) -> usize {
        self.synth.sequences * self.synth.frames
    }

    /// One line on what the forest is trained on, for notices and listings.
    pub fn summary(&self) -> String {
        let (s, f) = (&self.synth, &self.forest);
        format!(
            "{} synthetic frames ({} sequences x {}, seed {}), {} trees of depth {}, {} offsets x {} \
             thresholds, {} pixels per frame, forest seed {}",
            self.frames(),
            s.sequences,
            s.frames,
            s.seed,
            f.trees,
            f.max_depth,
            f.candidate_offsets,
            f.thresholds,
            f.pixels_per_image,
            f.seed
        )
    }

    /// Renders the frames and trains the forest, reporting [`Event::Rendering`] after each
    /// sequence and [`Event::Level`] for the trainer's levels. Deterministic: the same recipe
    /// gives the same forest whatever the number of threads.
    pub fn train(&self, report: &(dyn Fn(&Event) + Sync)) -> Result<Trained> {
        let started = Instant::now();
        let (synth, forest) = self.check()?;
        let sequences = self.synth.sequences;
        let set = synthetic_training_set(&forest, &synth, &|done| {
            report(&Event::Rendering { done, sequences })
        })?;
        let frames = set.frames();
        let (forest, stats) =
            Forest::train_set(&set, &|e: TrainProgress| report(&Event::Level(e)))?;
        Ok(Trained {
            forest,
            stats,
            frames,
            seconds: started.elapsed().as_secs_f64(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_key_follows_the_recipe_and_the_versions_but_not_the_name() {
        let r = Recipe::default_forest();
        assert_eq!(r.key().len(), 16);
        let renamed = Recipe {
            name: "other".into(),
            measured_seconds: Some(1.0),
            ..r.clone()
        };
        assert_eq!(renamed.key(), r.key());
        let mut reseeded = r.clone();
        reseeded.synth.seed += 1;
        assert_ne!(reseeded.key(), r.key());
        let mut deeper = r.clone();
        deeper.forest.max_depth += 1;
        assert_ne!(deeper.key(), r.key());
        let trainer = Versions {
            trainer: handpose_forest::TRAINER_VERSION + 1,
            ..Versions::current()
        };
        assert_ne!(r.key_with(&trainer), r.key());
        let generator = Versions {
            generator: handpose_synth::GENERATOR_VERSION + 1,
            ..Versions::current()
        };
        assert_ne!(r.key_with(&generator), r.key());
        r.check().unwrap();
    }
}
