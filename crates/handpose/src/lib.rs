//! # handpose
//!
//! Real-time 3D hand pose from a depth camera. A randomised decision forest gives a coarse,
//! per-voxel labelling of the hand's 17 bones; a 17-body convex hand model is pulled onto the
//! labelled cloud inside a rigid-body simulation that enforces joint limits, prevents
//! self-intersection and carries momentum between frames. This is the combined method of
//! P. Krejov, A. Gilbert and R. Bowden, *Combining Discriminative and Model Based Approaches for
//! Hand Pose Estimation*, IEEE FG 2015.
//!
//! ## The pipeline
//!
//! ```text
//!   DepthSource ──▶ DepthFrame (u16 mm)                                   [depth]
//!        │
//!        ▼
//!   hand segmentation ──▶ hand mask, masked depth                         [voxel]
//!        │
//!        ▼
//!   back-projection ──▶ point cloud (mm) ──▶ voxel-grid centroids          [voxel]
//!        │                                        │ representative pixels
//!        ▼                                        ▼
//!   decision forest, depth-difference features (Eq. 1) ──▶ P(bone | voxel) [forest]
//!        │
//!        ▼
//!   point-to-surface constraints (closest point, Eq. 4) on the labelled body,
//!   rigid-body simulation with joint limits and self-collision             [fit, model]
//!        │
//!        ▼
//!   TrackedHand: 17 bone poses and centroids, ICVL / NYU / MSRA joints      [track, eval]
//! ```
//!
//! ## Layers
//!
//! This crate only re-exports the layers and adds the short path, a [`Pipeline`] (a tracker
//! with a loaded forest and model, over any depth source). Without a forest given, the
//! pipeline uses the default one ([`cache::DefaultForest`]), trained on the first use on a
//! machine (minutes) and loaded from the user's cache folder after that.
//!
//! | module | crate | what it holds |
//! |---|---|---|
//! | [`depth`] | `handpose-depth` | frames, intrinsics, dataset formats, replay, recording, OpenNI2 / V4L2 capture |
//! | [`model`] | `handpose-model` | the 17-body hand, joint limits, poses, forward kinematics, benchmark joints |
//! | [`synth`] | `handpose-synth` | synthetic labelled depth with sensor realism |
//! | [`forest`] | `handpose-forest` | training and inference of the randomised decision forest |
//! | [`voxel`] | `handpose-voxel` | segmentation, point cloud, voxel grid |
//! | [`fit`] | `handpose-fit` | the rigid-body fit of the model to labelled points |
//! | [`track`] | `handpose-track` | the tracker: segmentation → voxels → forest → fit per frame, initialisation, recovery, hand size |
//! | [`eval`] | `handpose-eval` | the benchmarks' metrics and plots |
//! | [`cache`] | `handpose-cache` | the default forest: its recipe, trained on first use, cached in the user's cache folder |
//!
//! ## Features
//!
//! - `openni2`: capture from OpenNI2 devices and `.oni` playback (needs `libopenni2-dev`).
//! - `v4l2`: capture from V4L2 depth cameras streaming `Z16`.

#[doc(inline)]
pub use handpose_cache as cache;
#[doc(inline)]
pub use handpose_depth as depth;
#[doc(inline)]
pub use handpose_eval as eval;
#[doc(inline)]
pub use handpose_fit as fit;
#[doc(inline)]
pub use handpose_forest as forest;
#[doc(inline)]
pub use handpose_model as model;
#[doc(inline)]
pub use handpose_synth as synth;
#[doc(inline)]
pub use handpose_track as track;
#[doc(inline)]
pub use handpose_voxel as voxel;

mod error;
mod pipeline;

pub use error::{Error, Result};
pub use pipeline::{Pipeline, PipelineBuilder};
