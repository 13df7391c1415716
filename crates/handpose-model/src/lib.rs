//! The 17-body convex hand model: bones, joints with anatomical limits, poses and forward
//! kinematics.
//!
//! - [`Bone`] (17, the label order), [`Joint`] (16), [`Finger`] (5) name the parts.
//! - [`HandModel`] holds one convex hull per bone (mm, in the bone's frame), masses from hull
//!   volumes, joints with anchors, frames and per-axis limits, and landmarks. Build the mean
//!   adult hand with [`HandModel::mean`], any size with [`HandModel::from_dimensions`], or load
//!   Intel's model with [`HandModel::from_intel_json`].
//! - [`HandPose`] is the palm's world pose plus each joint's rotation; [`JointAngles`] turns
//!   angles into rotations and back exactly.
//! - Forward kinematics: [`HandModel::bone_poses`], [`HandModel::world_hull`],
//!   [`HandModel::bone_centroids`]; the benchmarks' joints from bone poses alone:
//!   [`HandModel::benchmark_joints`]; the inverse [`HandModel::pose_from_bone_poses`].
//!
//! Frames, limits and the benchmark mappings are documented in `docs/model.md`.

mod anthropometry;
mod bone;
mod error;
mod hull;
mod intel;
mod io;
mod kinematics;
mod landmarks;
mod model;
mod pose;

pub use anthropometry::{HandDimensions, METACARPAL_LENGTHS, SEGMENT_LENGTHS};
pub use bone::{Bone, Finger, Joint};
pub use error::{Error, Result};
pub use hull::{HullFace, MAX_HULL_VERTICES};
pub use intel::{
    intel_json_pose, intel_json_pose_from_text, parse_intel_pose_text, read_intel_pose_file,
};
pub use io::ModelFile;
pub use landmarks::{
    ICVL_LANDMARKS, ICVL_NAMES, Landmark, MSRA_LANDMARKS, MSRA_NAMES, NYU_LANDMARKS, NYU_NAMES,
    benchmark_joint_names, benchmark_landmarks, icvl_bone_points,
};
pub use model::{BoneShape, HandModel, JointLimits, JointSpec, Landmarks, WATER_DENSITY};
pub use pose::{HandPose, JointAngles};
