//! The auto-context stage's training parameters: [`ContextParams`] → [`ContextParams::check`]
//! → [`ValidContextParams`].

use serde::{Deserialize, Serialize};

/// Parameters of the auto-context stage, unchecked.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContextParams {
    /// Trees in the stage.
    pub trees: usize,
    /// The deepest split (root = 0).
    pub max_depth: usize,
    /// Probe offsets drawn once for the stage; each split picks one of them and a channel.
    pub offsets: usize,
    /// The offsets lie in a ball of this radius (mm): a hand's length reaches from a
    /// fingertip to the palm.
    pub radius_mm: f32,
    /// The cells the first stage's labels are pooled into (mm).
    pub cell_mm: f32,
    /// (offset, channel) pairs tried at each split.
    pub candidates: usize,
    /// Voxels drawn from each training frame.
    pub samples_per_frame: usize,
    /// The fewest samples a child may have.
    pub min_samples_leaf: usize,
    /// Weight each sample by the inverse of its bone's frequency, so that small bones (the
    /// fingertips) count as much as the palm in the gain.
    pub balance: bool,
    /// Turn the offsets with the hand in the image plane: their first axis along the line
    /// from the first stage's forearm (class 0; the palm, class 1, when little forearm is
    /// seen) to its digits (classes 2 and up), so that a probe "towards the fingers" reads
    /// towards the fingers whatever the hand's roll.
    #[serde(default)]
    pub orient: bool,
    /// Seed of the offsets, the samples and the candidates.
    pub seed: u64,
}

impl Default for ContextParams {
    fn default() -> Self {
        ContextParams {
            trees: 3,
            max_depth: 16,
            offsets: 64,
            radius_mm: 60.0,
            cell_mm: 8.0,
            candidates: 160,
            samples_per_frame: 120,
            min_samples_leaf: 8,
            balance: true,
            orient: true,
            seed: 1,
        }
    }
}

/// What is wrong with [`ContextParams`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ContextParamsError {
    /// A count that must be at least 1 is 0.
    #[error("{0} must be at least 1 (found 0)")]
    Zero(&'static str),
    /// `max_depth` out of range.
    #[error("max_depth must be between 1 and 24, found {0}")]
    Depth(usize),
    /// More offsets than a node can name.
    #[error("offsets must be at most 4096, found {0}")]
    Offsets(usize),
    /// A length that must be positive and finite is not.
    #[error("{name} must be positive and finite (mm), found {value}")]
    Length {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f32,
    },
}

/// [`ContextParams`] that passed [`ContextParams::check`].
#[derive(Clone, Debug, PartialEq)]
pub struct ValidContextParams(pub(crate) ContextParams);

impl ContextParams {
    /// The same parameters with `seed`.
    pub fn with_seed(mut self, seed: u64) -> ContextParams {
        self.seed = seed;
        self
    }

    /// Checks every parameter.
    pub fn check(self) -> Result<ValidContextParams, ContextParamsError> {
        for (name, v) in [
            ("trees", self.trees),
            ("offsets", self.offsets),
            ("candidates", self.candidates),
            ("samples_per_frame", self.samples_per_frame),
            ("min_samples_leaf", self.min_samples_leaf),
        ] {
            if v == 0 {
                return Err(ContextParamsError::Zero(name));
            }
        }
        if !(1..=24).contains(&self.max_depth) {
            return Err(ContextParamsError::Depth(self.max_depth));
        }
        if self.offsets > 4096 {
            return Err(ContextParamsError::Offsets(self.offsets));
        }
        for (name, value) in [("radius_mm", self.radius_mm), ("cell_mm", self.cell_mm)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ContextParamsError::Length { name, value });
            }
        }
        Ok(ValidContextParams(self))
    }
}

impl ValidContextParams {
    /// The parameters.
    pub fn get(&self) -> &ContextParams {
        &self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_parameters_are_named() {
        assert!(ContextParams::default().check().is_ok());
        let e = ContextParams {
            candidates: 0,
            ..ContextParams::default()
        }
        .check()
        .unwrap_err();
        assert_eq!(e.to_string(), "candidates must be at least 1 (found 0)");
        let e = ContextParams {
            cell_mm: f32::NAN,
            ..ContextParams::default()
        }
        .check()
        .unwrap_err();
        assert!(e.to_string().starts_with("cell_mm must be positive"), "{e}");
        assert!(
            ContextParams {
                max_depth: 0,
                ..ContextParams::default()
            }
            .check()
            .is_err()
        );
    }
}
