//! The tracker: where the layers meet. Per frame, segmentation and voxels
//! ([`handpose_voxel`]), forest labels ([`handpose_forest`]) and the rigid-body fit
//! ([`handpose_fit`]); across frames, initialisation from the labels, recovery from a lost or
//! jumping hand, and the online hand-size estimate.
//!
//! - [`Tracker`]: the per-frame loop and its state; [`Method`] selects the paper's method or a
//!   baseline; [`TrackerParams`] → [`TrackerParams::check`] → [`ValidTrackerParams`].
//! - [`TrackedHand`]: one frame's answer (status, bone poses, centroids, ICVL joints, the fit's
//!   residual, per-stage times); [`record::FrameRecord`] writes it as a line of a poses file,
//!   [`snapshot::Snapshot`] holds it with the frame, cloud and hulls for a viewer.
//!
//! Units: mm throughout. `docs/fit.md` in the repository has the design and the measured figures.

mod error;
mod geometry;
mod method;
mod params;
pub mod record;
pub mod snapshot;
mod tracked_hand;
mod tracker;

pub use error::{Error, Result};
pub use method::Method;
pub use params::{TrackerParams, ValidTrackerParams};
pub use tracked_hand::{StageTimings, Status, TrackedHand};
pub use tracker::Tracker;

#[cfg(test)]
mod tests;
