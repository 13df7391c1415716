//! Synthetic labelled depth rendered from the hand model, with sensor realism.
//!
//! - [`hull`]: convex hulls from points, as planes and triangles.
//! - [`render`]: the ray-casting renderer and its brute-force reference.
#![warn(missing_docs)]

mod error;
pub mod hull;
pub mod nearest;
pub mod render;
pub mod sensor;

pub use error::{Error, Result};
pub use hull::{ConvexHull, Plane};
pub use render::{BACKGROUND, NO_DEPTH, Renderer};
