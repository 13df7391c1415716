//! Hand segmentation, back-projection and voxel-grid subsampling of depth frames.
//!
//! The first stage of the tracker (Krejov et al. 2015, Section III-A): a raw depth frame in, the
//! hand out, as a pixel mask and contour, a depth frame in which everything else is 0 (what
//! the forest reads), a cloud in millimetres and its voxel-grid subsampling, each voxel linked
//! to a representative pixel.
//!
//! The hand is the nearest connected object to the camera: region growing over depth
//! continuity from the nearest reading (or from the reading nearest a [`Hint`]), then a sphere
//! of hand size around its centre; parts of the hand that continuity does not reach (a finger
//! whose base is hidden behind curled ones) are joined across the depth step when they are
//! small and stay inside the sphere. An object that fills the sphere (a wall, a table), or goes
//! on beyond it along a long cut, or is too small, is "no hand". `docs/segmentation.md` in the
//! repository has the details and the measured figures.

mod error;
mod extractor;
mod hand;
mod outliers;
mod params;
mod raster;
mod region;
mod vote;
mod voxel;

pub use error::{Error, Result};
pub use extractor::{HandExtractor, Hint};
pub use hand::{Aabb, Hand, OwnedHand, Rejection};
pub use params::{ExtractorParams, ValidExtractorParams};
pub use vote::NeighbourVote;
