//! Training parameters: unchecked [`ForestParams`] → [`ForestParams::check`] → [`ValidForestParams`].

use crate::error::ParamsError;
use serde::{Deserialize, Serialize};

/// Deepest tree supported: node indices and the breadth-first frontier stay small.
pub const MAX_DEPTH: usize = 32;

/// Most thresholds per candidate: training keeps a feature's bin (0..=thresholds) in a byte.
pub const MAX_THRESHOLDS: usize = 255;

/// How training copes with the hand's uneven label frequencies (the forearm and palm cover most
/// hand pixels, each finger bone 1–2 %).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ClassBalance {
    /// Pixels drawn uniformly from each image's sampleable pixels; histograms unweighted.
    Uniform,
    /// Per image, the pixel budget is shared equally among the labels present (labels with too
    /// few pixels give their share to the others).
    Sampling,
    /// Pixels drawn uniformly, histograms and leaves weighted by the inverse of each label's
    /// frequency among the tree's samples.
    Weighting,
}

/// Parameters of forest training, unchecked. Build one from a preset ([`ForestParams::paper`],
/// [`ForestParams::default`], [`ForestParams::ci`]), adjust fields, then [`ForestParams::check`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForestParams {
    /// Trees in the forest.
    pub trees: usize,
    /// Largest depth of a leaf (the root is depth 0).
    pub max_depth: usize,
    /// Candidate offset pairs (u, v) drawn at every node.
    pub candidate_offsets: usize,
    /// Thresholds tried per candidate: a grid of this many values, a power-of-two step apart,
    /// spanning at least `2 * threshold_range_mm`, at a random phase per candidate.
    pub thresholds: usize,
    /// Half-width in mm of the thresholds' grid, centred on 0.
    pub threshold_range_mm: u32,
    /// Largest offset length in pixel·metres: an offset of `r` pixel·metres moves a probe by
    /// `r / depth_in_m` pixels, i.e. `r * 1000 / fx` mm on the hand at any depth.
    pub radius: f32,
    /// Probability that one of a candidate's two offsets is zero (the feature then compares a
    /// probe with the pixel itself).
    pub zero_offset_probability: f32,
    /// Pixels sampled per training image (per tree).
    pub pixels_per_image: usize,
    /// A node with fewer samples becomes a leaf.
    pub min_samples_split: usize,
    /// How label frequencies are balanced.
    pub balance: ClassBalance,
    /// Hand classes: labels `0..classes` (17 bones for a hand).
    pub classes: u8,
    /// Also learn the background label (`classes`, i.e. 17 for a hand). The frames given to
    /// training must then keep the background's depth; by default the segmentation removes the
    /// background, so only hand pixels are sampled.
    pub include_background: bool,
    /// Rotated duplicates of every training image (0 = none).
    pub rotations: usize,
    /// Rotated duplicates turn by a uniform angle in `[-max_rotation_deg, max_rotation_deg]`.
    pub max_rotation_deg: f32,
    /// Largest memory for the histograms of one chunk of nodes; a level's nodes are processed
    /// in chunks that fit.
    pub histogram_budget_bytes: usize,
    /// Seed of every random choice (pixels, offsets, thresholds, rotations).
    pub seed: u64,
}

impl ForestParams {
    /// Section IV-A of the paper: 3 trees, depth 20, 2000 offsets, radius 20, 100 thresholds,
    /// 1000 pixels per image.
    ///
    /// The paper's "offset radius of 20 pixels" is read as 20 pixel·metres, the unit in which
    /// Shotton et al. give offsets: 20 pixels at 1 m, 57 pixels at the ICVL hand's 0.35 m, and
    /// 83 mm on the hand with ICVL's focal length (241 px), at any depth.
    pub fn paper() -> Self {
        ForestParams {
            trees: 3,
            max_depth: 20,
            candidate_offsets: 2000,
            thresholds: 100,
            threshold_range_mm: 200,
            radius: 20.0,
            zero_offset_probability: 0.25,
            pixels_per_image: 1000,
            min_samples_split: 20,
            balance: ClassBalance::Sampling,
            classes: 17,
            include_background: false,
            rotations: 0,
            max_rotation_deg: 180.0,
            histogram_budget_bytes: 1 << 30,
            seed: 0,
        }
    }

    /// A preset that trains in a few minutes on two cores for about 2000 frames.
    #[allow(clippy::should_implement_trait)]
    pub fn default() -> Self {
        ForestParams {
            trees: 3,
            max_depth: 18,
            candidate_offsets: 400,
            thresholds: 32,
            pixels_per_image: 400,
            ..Self::paper()
        }
    }

    /// A preset that trains in seconds on a few hundred small frames (tests, CI).
    pub fn ci() -> Self {
        ForestParams {
            trees: 2,
            max_depth: 12,
            candidate_offsets: 100,
            thresholds: 16,
            pixels_per_image: 200,
            histogram_budget_bytes: 64 << 20,
            ..Self::paper()
        }
    }

    /// The same parameters with another seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Number of classes the forest predicts (hand classes plus the background if learnt).
    pub fn num_classes(&self) -> usize {
        self.classes as usize + usize::from(self.include_background)
    }

    /// Bytes of one candidate's histogram (`(thresholds + 1) * classes` counters).
    pub fn candidate_histogram_bytes(&self) -> usize {
        (self.thresholds + 1) * self.num_classes() * std::mem::size_of::<u32>()
    }

    /// Validates the parameters.
    pub fn check(self) -> Result<ValidForestParams, ParamsError> {
        if self.trees == 0 {
            return Err(ParamsError::ZeroTrees);
        }
        if self.max_depth == 0 || self.max_depth > MAX_DEPTH {
            return Err(ParamsError::Depth {
                max: MAX_DEPTH,
                found: self.max_depth,
            });
        }
        if self.candidate_offsets == 0 {
            return Err(ParamsError::ZeroCandidates);
        }
        if self.thresholds == 0 || self.thresholds > MAX_THRESHOLDS {
            return Err(ParamsError::Thresholds(self.thresholds));
        }
        if self.threshold_range_mm == 0 {
            return Err(ParamsError::ZeroThresholdRange);
        }
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return Err(ParamsError::Radius(self.radius));
        }
        if !(0.0..=1.0).contains(&self.zero_offset_probability) {
            return Err(ParamsError::ZeroOffsetProbability(
                self.zero_offset_probability,
            ));
        }
        if self.pixels_per_image == 0 {
            return Err(ParamsError::ZeroPixelsPerImage);
        }
        if self.min_samples_split < 2 {
            return Err(ParamsError::MinSamplesSplit(self.min_samples_split));
        }
        // Labels are u8 with 255 reserved for "none", so at most 255 classes overall.
        let max = 255 - usize::from(self.include_background);
        if self.classes == 0 || self.classes as usize > max {
            return Err(ParamsError::Classes {
                max,
                found: self.classes as usize,
                background: self.include_background,
            });
        }
        if self.rotations > 0 && !(self.max_rotation_deg > 0.0 && self.max_rotation_deg <= 180.0) {
            return Err(ParamsError::RotationRange(self.max_rotation_deg));
        }
        let needed = self.candidate_histogram_bytes();
        if self.histogram_budget_bytes < needed {
            return Err(ParamsError::HistogramBudget {
                found: self.histogram_budget_bytes,
                needed,
            });
        }
        Ok(ValidForestParams(self))
    }
}

impl Default for ForestParams {
    fn default() -> Self {
        ForestParams::default()
    }
}

/// Parameters that passed [`ForestParams::check`].
#[derive(Clone, Debug, PartialEq)]
pub struct ValidForestParams(ForestParams);

impl ValidForestParams {
    /// The validated values.
    pub fn params(&self) -> &ForestParams {
        &self.0
    }

    /// The label of the background class, if it is learnt.
    pub fn background_label(&self) -> Option<u8> {
        self.0.include_background.then_some(self.0.classes)
    }

    /// log2 of the thresholds' grid step (mm): the smallest power of two with
    /// `thresholds * step >= 2 * threshold_range_mm`. A power of two makes the bin of a feature
    /// value an exact shift, identical in training and inference.
    pub fn threshold_shift(&self) -> u32 {
        let p = &self.0;
        let step = (2 * p.threshold_range_mm as usize).div_ceil(p.thresholds);
        step.max(1).next_power_of_two().trailing_zeros()
    }
}

impl std::ops::Deref for ValidForestParams {
    type Target = ForestParams;
    fn deref(&self) -> &ForestParams {
        &self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_pass_the_check() {
        for p in [
            ForestParams::paper(),
            ForestParams::default(),
            ForestParams::ci(),
        ] {
            p.check().unwrap();
        }
    }

    #[test]
    fn nonsense_gets_a_typed_error() {
        let base = ForestParams::ci;
        let cases: Vec<(ForestParams, ParamsError)> = vec![
            (ForestParams { trees: 0, ..base() }, ParamsError::ZeroTrees),
            (
                ForestParams {
                    max_depth: 0,
                    ..base()
                },
                ParamsError::Depth {
                    max: MAX_DEPTH,
                    found: 0,
                },
            ),
            (
                ForestParams {
                    candidate_offsets: 0,
                    ..base()
                },
                ParamsError::ZeroCandidates,
            ),
            (
                ForestParams {
                    thresholds: 0,
                    ..base()
                },
                ParamsError::Thresholds(0),
            ),
            (
                ForestParams {
                    thresholds: 256,
                    ..base()
                },
                ParamsError::Thresholds(256),
            ),
            (
                ForestParams {
                    threshold_range_mm: 0,
                    ..base()
                },
                ParamsError::ZeroThresholdRange,
            ),
            (
                ForestParams {
                    radius: 0.0,
                    ..base()
                },
                ParamsError::Radius(0.0),
            ),
            (
                ForestParams {
                    pixels_per_image: 0,
                    ..base()
                },
                ParamsError::ZeroPixelsPerImage,
            ),
            (
                ForestParams {
                    min_samples_split: 1,
                    ..base()
                },
                ParamsError::MinSamplesSplit(1),
            ),
            (
                ForestParams {
                    zero_offset_probability: 1.5,
                    ..base()
                },
                ParamsError::ZeroOffsetProbability(1.5),
            ),
            (
                ForestParams {
                    classes: 0,
                    ..base()
                },
                ParamsError::Classes {
                    max: 255,
                    found: 0,
                    background: false,
                },
            ),
            (
                ForestParams {
                    classes: 255,
                    include_background: true,
                    ..base()
                },
                ParamsError::Classes {
                    max: 254,
                    found: 255,
                    background: true,
                },
            ),
            (
                ForestParams {
                    rotations: 2,
                    max_rotation_deg: 0.0,
                    ..base()
                },
                ParamsError::RotationRange(0.0),
            ),
            (
                ForestParams {
                    histogram_budget_bytes: 10,
                    ..base()
                },
                ParamsError::HistogramBudget {
                    found: 10,
                    needed: 17 * 17 * 4,
                },
            ),
        ];
        for (p, want) in cases {
            assert_eq!(p.check().unwrap_err(), want);
        }
        let e = ForestParams {
            radius: f32::NAN,
            ..base()
        }
        .check()
        .unwrap_err();
        assert!(matches!(e, ParamsError::Radius(r) if r.is_nan()));
    }

    #[test]
    fn threshold_grid_covers_the_range_with_a_power_of_two_step() {
        let p = ForestParams::paper().check().unwrap();
        // 100 thresholds over ±200 mm: 4 mm steps.
        assert_eq!(p.threshold_shift(), 2);
        let c = ForestParams::ci().check().unwrap();
        // 16 thresholds over ±200 mm: 25 mm rounds up to 32.
        assert_eq!(c.threshold_shift(), 5);
    }
}
