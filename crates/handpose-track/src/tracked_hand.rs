//! The tracker's answer for one frame: status, pose, joints, fit error and stage timings.

use handpose_fit::FitResidual;
use handpose_model::HandPose;
use handpose_voxel::Rejection;
use nalgebra::{Isometry3, Point3};
use std::time::Duration;

/// What happened on a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Status {
    /// The model followed the hand from the previous frame.
    Tracked,
    /// The model was placed from the labels (first frame, or after a lost hand).
    Initialised,
    /// The fit had failed or the hand jumped; the model was placed again from the labels.
    Recovered,
    /// No hand in the frame; the pose fields hold the last estimate.
    NoHand,
}

/// Wall-clock time of each stage of one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimings {
    /// Segmentation, back-projection and voxel grid.
    pub segmentation: Duration,
    /// Forest labelling of the voxels.
    pub forest: Duration,
    /// Fit (constraints, simulation, residual) or, forest-only, the centroids.
    pub fit: Duration,
}

impl StageTimings {
    /// Sum of the stages.
    pub fn total(&self) -> Duration {
        self.segmentation + self.forest + self.fit
    }
}

/// The tracker's answer for one frame.
#[derive(Clone, Debug)]
pub struct TrackedHand {
    /// What happened.
    pub status: Status,
    /// Why there was no hand (with [`Status::NoHand`] from the segmentation).
    pub rejection: Option<Rejection>,
    /// World (camera) pose of each of the 17 bones, mm.
    pub bone_poses: [Isometry3<f32>; 17],
    /// The same as a hand pose (palm root and joint rotations).
    pub pose: HandPose,
    /// Bone centroids (the paper's output points), mm.
    pub centroids: [Point3<f32>; 17],
    /// ICVL's 16 joints, camera frame, mm.
    pub joints: [Point3<f32>; 16],
    /// The same joints as (u, v, d): pixels, pixels, mm.
    pub joints_uvd: [Point3<f32>; 16],
    /// The fit's residual against this frame's labelled voxels.
    pub residual: FitResidual,
    /// The model scale in use (the hand-size estimate).
    pub scale: f32,
    /// Voxels of the segmented hand.
    pub voxels: usize,
    /// Constraint points used by the fit.
    pub constraints: usize,
    /// Simulation steps run.
    pub steps: usize,
    /// Per-stage wall-clock times.
    pub timings: StageTimings,
}
