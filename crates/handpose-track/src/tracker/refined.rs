//! The joint-space refinement's frame ([`Method::Refined`](crate::Method::Refined)): the
//! silhouette built once, the size search for a new hand, tracking with its own recovery, and
//! the tracker's answer from the refiner in charge.

use super::Tracker;
use crate::tracked_hand::{StageTimings, Status, TrackedHand};
use handpose_depth::DepthFrame;
use handpose_fit::refine::Observation;
use handpose_fit::refine::digit_search::DigitSearch;
use handpose_fit::refine::size_search::SizeSearch;
use handpose_fit::{BODIES, FitResidual};
use handpose_model::Bone;
use std::time::Duration;

impl Tracker {
    /// The joint-space refinement's frame: a fresh start when not initialised, else tracking
    /// (which may recover by itself); the fitted palm centres the next frame's hand sphere,
    /// which the segmentation's own centre, drawn down the forearm, would not.
    pub(super) fn refined(&mut self, frame: &DepthFrame, masked: &DepthFrame) -> TrackedHand {
        self.silhouette.update(masked);
        let obs = Observation {
            points: &self.points,
            labels: &self.labels,
            weights: &self.weights,
            alternatives: &self.alternatives,
            silhouette: Some(&self.silhouette),
        };
        let searching = self.params.estimate_scale && !self.sized;
        let (report, status) = if searching {
            let search = self.size_search.get_or_insert_with(|| {
                let search = SizeSearch::new(
                    &self.refiner,
                    &self.params.size_factors,
                    self.params.size_search_frames,
                    self.params.size_fine_step,
                );
                match self.params.size_prune_ratio {
                    r if r >= 1.0 => search.with_pruning(self.params.size_prune_frames, r),
                    _ => search,
                }
            });
            let fresh = !self.initialised;
            let Some(r) = search.track(&obs, fresh) else {
                return self.no_hand(None, Duration::ZERO);
            };
            if search.is_done()
                && let Some(search) = self.size_search.take()
            {
                self.refiner = search.finish();
                self.sized = true;
            }
            let status = match (fresh, r.initialised) {
                (true, _) => Status::Initialised,
                (false, true) => Status::Recovered,
                (false, false) => Status::Tracked,
            };
            if fresh {
                self.initialised = true;
                self.frames_since_init = 0;
            }
            (r, status)
        } else if self.initialised {
            if !self.shaped && self.digit_search.is_none() && self.params.digit_search_frames > 0 {
                match DigitSearch::new(
                    &self.refiner,
                    &self.params.digit_steps,
                    self.params.digit_search_frames,
                    self.params.digit_margin,
                ) {
                    Ok(search) => self.digit_search = Some(search),
                    // A model whose digits cannot be lengthened keeps its lengths.
                    Err(_) => self.shaped = true,
                }
            }
            let r = match self.digit_search.as_mut().map(|s| s.track(&obs)) {
                Some(Ok(r)) => {
                    if let Some(search) = self.digit_search.take_if(|s| s.is_done()) {
                        self.digit_lengths = search.lengths();
                        self.refiner = search.finish();
                        self.shaped = true;
                    }
                    r
                }
                Some(Err(_)) => {
                    // The same: the search stops where it is, the track goes on as it was.
                    self.digit_search = None;
                    self.shaped = true;
                    self.refiner.track(&obs)
                }
                None => self.refiner.track(&obs),
            };
            let status = if r.initialised {
                Status::Recovered
            } else {
                Status::Tracked
            };
            (r, status)
        } else {
            // A hand found again: a digit search under way tracked the hand that was lost,
            // and would speak for the tracker from there; it starts again from the new start.
            self.digit_search = None;
            let Some(r) = self.refiner.initialise(&obs) else {
                return self.no_hand(None, Duration::ZERO);
            };
            self.initialised = true;
            self.frames_since_init = 0;
            (r, Status::Initialised)
        };
        self.frames_since_init += 1;
        // While the size or digit search runs, its leader speaks for the tracker.
        let refiner = self.active_refiner();
        let s = refiner.scale();
        let model = refiner.model();
        let poses = refiner.bone_poses();
        let palm = Bone::Palm.index();
        let joints = refiner.icvl_joints();
        let pose = refiner.pose();
        let centroids = std::array::from_fn(|b| poses[b] * (model.bones[b].centroid * s));
        self.hint = Some(centroids[palm]);
        TrackedHand {
            status,
            rejection: None,
            bone_poses: poses,
            pose,
            centroids,
            joints,
            joints_uvd: joints.map(|p| frame.intrinsics.xyz_to_uvd(&p)),
            residual: FitResidual {
                mean_distance: report.data_rms_mm,
                total: report.data_rms_mm,
                ..FitResidual::default()
            },
            scale: self.scale * s,
            voxels: 0,
            constraints: self
                .labels
                .iter()
                .filter(|&&l| (l as usize) < BODIES)
                .count(),
            steps: report.steps,
            timings: StageTimings::default(),
        }
    }
}
