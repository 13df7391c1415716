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
    /// After this many frames of a size-search round, a size whose summed energy is more than
    /// `size_prune_ratio` times the leader's stops being tracked (each size costs a whole fit
    /// a frame). A ratio of 0 keeps every size to the round's end. At 8 frames and 2 the
    /// three held-out panels' figures are the same to the last digit as without, and 16 % of
    /// the search's fits are saved (docs/results.md, session 18); at 5 frames and 1.1 (the
    /// default) 97 of their 120 sequences are the same, and the bench's instructions 7.8 %
    /// fewer (session 26).
    pub size_prune_frames: usize,
    /// See `size_prune_frames`.
    pub size_prune_ratio: f64,
    /// The refined fit's digit search ([`handpose_fit::refine::digit_search`]), after the
    /// size: frames of each round (0: the digits keep the model's lengths).
    pub digit_search_frames: usize,
    /// The digit search's relative steps, one round each.
    pub digit_steps: Vec<f32>,
    /// A digit changes its length in the search only when the energy of its points and
    /// samples is this fraction lower at the other length (see
    /// [`DigitSearch::new`](handpose_fit::refine::digit_search::DigitSearch::new)).
    pub digit_margin: f32,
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
            // Session 26, over the three held-out panels (120 sequences) with the demo's
            // forest: 97 sequences' figures the same as at 8 frames and 2 (session 18), 10
            // better and 13 worse by more than 0.05 mm; 4.03 / 5.49 / 4.49 mm mean joint
            // error against 4.06 / 5.63 / 4.46; oracle labels 115 the same, 1.98 / 1.98 /
            // 1.90 against 1.97 / 1.98 / 1.87 mm. The bench's instructions fall by 7.8 %
            // (33.29 -> 30.68 G); 1.25 after 5 frames saved 2 %.
            size_prune_frames: 5,
            size_prune_ratio: 1.1,
            // 10, with the margin below: over the 20 held-out sequences (seeds 31337, 4242,
            // 777; their digits drawn ±6 %) with oracle labels 2.40 → 2.16 mm mean joint error,
            // 1.17 → 0.90 re-initialisations per 100 frames; with the demo's forest 4.79 →
            // 4.71 mm, 95.7 → 95.5 % of frames within 40 mm, 1.43 → 1.57 re-initialisations.
            // Without the margin: 10 frames oracle 2.14, forest 4.81 mm; 15 frames 2.18 and
            // 4.84 mm, each digit's length (factor × scale) then off by 2.0 % of the mean
            // hand's against 3.1 % with the size alone (oracle), 3.7 against 5.1 % (forest);
            // 20 frames 2.24 and 4.69 mm. The synthetic hands' ±6 % is about a digit's spread
            // across adults.
            digit_search_frames: 10,
            digit_steps: vec![0.06, 0.03],
            // 0.15: with the weak `ci` forest of the CI regression any lower energy moved the
            // lengths by its labels' noise (refined 11.44 → 13.01 mm with margin 0, 12.90 with
            // 0.05, 11.47 with 0.15; oracle 2.79 → 2.39, 2.26, 2.30 mm).
            digit_margin: 0.15,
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
        if !(self.size_prune_ratio == 0.0 || self.size_prune_ratio >= 1.0) {
            return bad(
                "size_prune_ratio",
                format!(
                    "{} is neither 0 (off) nor at least 1",
                    self.size_prune_ratio
                ),
            );
        }
        if !(self.size_fine_step.is_finite() && (0.0..0.5).contains(&self.size_fine_step)) {
            return bad(
                "size_fine_step",
                format!("{} is not in [0, 0.5)", self.size_fine_step),
            );
        }
        if !self
            .digit_steps
            .iter()
            .all(|&d| d.is_finite() && d > 0.0 && d < 0.5)
        {
            return bad(
                "digit_steps",
                format!("{:?} must each be in (0, 0.5)", self.digit_steps),
            );
        }
        if !(self.digit_margin.is_finite() && (0.0..1.0).contains(&self.digit_margin)) {
            return bad(
                "digit_margin",
                format!("{} is not in [0, 1)", self.digit_margin),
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
