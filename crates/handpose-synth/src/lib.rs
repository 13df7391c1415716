//! Synthetic labelled depth rendered from the hand model, with sensor realism.
//!
//! - [`hull`]: convex hulls from points, as planes and triangles.
//! - [`render`]: the ray-casting renderer and its brute-force reference.
#![warn(missing_docs)]

pub mod dataset;
mod error;
pub mod hand;
pub mod hull;
pub mod nearest;
pub mod render;
pub mod sampler;
pub mod sensor;
pub mod vis;

pub use error::{Error, Result};
pub use hand::{HandRenderer, render};
pub use hull::{ConvexHull, Plane};
pub use render::{BACKGROUND, NO_DEPTH, Renderer};
