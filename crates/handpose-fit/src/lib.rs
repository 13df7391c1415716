//! Rigid-body fitting of the hand model to the labelled cloud, and the tracker.
#![warn(missing_docs)]

mod convert;
mod error;
pub mod fit;
pub mod world;

pub use error::{Error, Result};
pub use fit::{Binding, FitError, FitParams, Fitter};
pub use world::{BODIES, BodySpec, HandSpec, HandWorld, JointSpec, WorldParams};

#[cfg(test)]
mod tests;
