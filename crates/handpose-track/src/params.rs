//! The tracker's settings and their validation.

use crate::method::Method;
use crate::{Error, Result};
use handpose_fit::refine::{RefineParams, ValidRefineParams};
use handpose_fit::{FitParams, ValidFitParams, WorldParams};
use handpose_voxel::ExtractorParams;

/// Tracker settings, unchecked; [`TrackerParams::check`] validates them.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackerParams {
    /// The estimator.
    pub method: Method,
    /// Constraints and convergence loop.
    pub fit: FitParams,
    /// The simulation.
    pub world: WorldParams,
    /// The joint-space refinement ([`Method::Refined`]).
    pub refine: RefineParams,
    /// Segmentation; `None` picks `ExtractorParams::for_size` of the first frame.
    pub extractor: Option<ExtractorParams>,
    /// Scale of the model (1 = the model as given): the user's hand size when known, else the
    /// starting point of the online estimate.
    pub hand_scale: f32,
    /// Estimate the hand's scale online from the fit error.
    pub estimate_scale: bool,
    /// Smallest and largest scale the estimate may reach.
    pub scale_range: (f32, f32),
    /// Frames after the first initialisation during which the scale is searched every
    /// third frame; afterwards it is re-checked every `scale_recheck_frames` frames.
    pub calibration_frames: usize,
    /// Frames between scale re-checks after calibration (0 = never).
    pub scale_recheck_frames: usize,
    /// The refined fit's size search ([`handpose_fit::refine::size_search`]): the sizes
    /// tried side by side for a new hand, as factors of `hand_scale`.
    pub size_factors: Vec<f32>,
    /// Frames of each of the size search's two rounds.
    pub size_search_frames: usize,
    /// The second round's step either side of the first round's winner (0: one round).
    pub size_fine_step: f32,
    /// A fit residual (`FitResidual::total`, mm) above this tries a re-initialisation.
    pub recover_residual_mm: f32,
    /// The palm's labels this far (mm) from the model's palm count as a jump: re-initialise.
    pub jump_mm: f32,
    /// Fewer labelled voxels than this is "no hand".
    pub min_voxels: usize,
    /// Each voxel's forest distribution is averaged with those of the voxels within this
    /// radius (mm; 0: off) before its labels are read ([`handpose_voxel::NeighbourVote`]).
    pub label_vote_mm: f32,
}

impl Default for TrackerParams {
    fn default() -> Self {
        TrackerParams {
            method: Method::Combined,
            fit: FitParams::default(),
            world: WorldParams::default(),
            refine: RefineParams::default(),
            extractor: None,
            hand_scale: 1.0,
            estimate_scale: true,
            scale_range: (0.75, 1.3),
            calibration_frames: 30,
            scale_recheck_frames: 30,
            // Adult hand lengths spread by about 7 % (Buchholz et al. 1992): ±2 standard
            // deviations in steps under the 0.05 the search can tell apart.
            size_factors: vec![0.88, 1.0, 1.12],
            size_search_frames: 20,
            size_fine_step: 0.04,
            recover_residual_mm: 14.0,
            jump_mm: 50.0,
            min_voxels: 30,
            // Off: over the 20 held-out sequences with the demo's forest, a vote over 6 mm
            // takes the voxels' labels from 61.8 to 71.6 % right (12 mm: 76.2 %), but the
            // refined fit, which already weighs each point's label against the geometry, goes
            // from 6.65 to 7.31 mm mean joint error.
            label_vote_mm: 0.0,
        }
    }
}

impl TrackerParams {
    /// The same settings with another method.
    pub fn with_method(mut self, method: Method) -> Self {
        self.method = method;
        self
    }

    /// Validates every parameter; the error names the first that is out of range.
    pub fn check(self) -> Result<ValidTrackerParams> {
        let bad = |name: &'static str, message: String| Err(Error::Param { name, message });
        let fit = self.fit.clone().check()?;
        let refine = self.refine.clone().check()?;
        let pos = |x: f32| x.is_finite() && x > 0.0;
        for (name, x) in [
            ("world.dt", self.world.dt),
            ("hand_scale", self.hand_scale),
            ("recover_residual_mm", self.recover_residual_mm),
            ("jump_mm", self.jump_mm),
        ] {
            if !pos(x) {
                return bad(name, format!("{x} is not a positive number"));
            }
        }
        if !(self.label_vote_mm.is_finite() && self.label_vote_mm >= 0.0) {
            return bad(
                "label_vote_mm",
                format!("{} is not a non-negative number", self.label_vote_mm),
            );
        }
        let (lo, hi) = self.scale_range;
        if !(pos(lo) && pos(hi) && lo <= self.hand_scale && self.hand_scale <= hi) {
            return bad(
                "scale_range",
                format!(
                    "({lo}, {hi}) must be positive and hold hand_scale {}",
                    self.hand_scale
                ),
            );
        }
        if !(self.size_fine_step.is_finite() && (0.0..0.5).contains(&self.size_fine_step)) {
            return bad(
                "size_fine_step",
                format!("{} is not in [0, 0.5)", self.size_fine_step),
            );
        }
        if self.size_factors.is_empty() || !self.size_factors.iter().all(|&f| pos(f)) {
            return bad(
                "size_factors",
                format!(
                    "{:?} must be one or more positive numbers",
                    self.size_factors
                ),
            );
        }
        if let Some(e) = &self.extractor {
            e.check().map_err(|e| Error::Param {
                name: "extractor",
                message: e.to_string(),
            })?;
        }
        Ok(ValidTrackerParams {
            params: self,
            fit,
            refine,
        })
    }
}

/// Checked [`TrackerParams`].
#[derive(Clone, Debug, PartialEq)]
pub struct ValidTrackerParams {
    params: TrackerParams,
    fit: ValidFitParams,
    refine: ValidRefineParams,
}

impl ValidTrackerParams {
    /// The parameters.
    pub fn get(&self) -> &TrackerParams {
        &self.params
    }

    pub(crate) fn into_parts(self) -> (TrackerParams, ValidFitParams, ValidRefineParams) {
        (self.params, self.fit, self.refine)
    }
}
