//! Rigid-body fitting of the hand model to the labelled cloud, and the tracker.
//!
//! The paper's Section III-B (Krejov, Gilbert and Bowden 2015): the forest's labels bind each
//! voxel to its bone; a rapier rigid-body simulation of the 17-body hand pulls the model onto
//! the cloud while joints with limits, self-collision and momentum keep the pose plausible.
//!
//! - [`HandWorld`]: the rapier world built from a [`handpose_model::HandModel`].
//! - [`Fitter`]: point-to-surface constraints (Eq. 4) and the convergence loop.
//! - [`Tracker`]: segmentation → voxels → forest → fit per frame, initialisation, recovery and
//!   the online hand-size estimate; [`Method`] selects the paper's method or a baseline.
//!
//! Units: mm throughout, also inside the physics world (see [`world`]). `docs/fit.md` in the
//! repository has the design and the measured figures.

mod align;
mod convert;
mod error;
pub mod fit;
mod tracker;
pub mod world;

pub use align::kabsch;
pub use error::{Error, Result};
pub use fit::{Binding, FitError, FitParams, Fitter};
pub use handpose_forest::Forest;
pub use tracker::tracker_without_forest;
pub use tracker::{
    Method, StageTimings, Status, TrackedHand, Tracker, TrackerParams, ValidTrackerParams,
};
pub use world::{BODIES, BodySpec, HandSpec, HandWorld, JointSpec, WorldParams};

#[cfg(test)]
mod tests;
