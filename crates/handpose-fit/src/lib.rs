//! Rigid-body fitting of the hand model to the labelled cloud: model + labelled points (+ the
//! previous pose) → pose.
//!
//! The paper's Section III-B (Krejov, Gilbert and Bowden 2015): the forest's labels bind each
//! voxel to its bone; a rapier rigid-body simulation of the 17-body hand pulls the model onto
//! the cloud while joints with limits, self-collision and momentum keep the pose plausible.
//!
//! - [`HandWorld`]: the rapier world built from a [`handpose_model::HandModel`].
//! - [`Fitter`]: point-to-surface constraints (Eq. 4), the convergence loop and the
//!   [`FitResidual`] that says how well the pose explains the cloud;
//!   [`FitParams`] → [`FitParams::check`] → [`ValidFitParams`].
//! - [`kabsch`]: the rigid alignment that places the rest model on the labels' centroids.
//! - [`refine`]: beyond the paper, the pose as its ~27 free parameters fitted by
//!   Levenberg–Marquardt with analytic Jacobians ([`refine::Refiner`]): data-to-model,
//!   silhouette, free-space and prior terms.
//!
//! The points and their labels come from outside (the tracker in `handpose-track` gets them
//! from the segmentation and the forest); the only depth type used is the masked hand depth
//! ([`handpose_depth::DepthFrame`]) that keeps unseen bodies behind the observed surface and
//! scores free space.
//!
//! Units: mm throughout, also inside the physics world (see [`world`]). `docs/fit.md` in the
//! repository has the design and the measured figures.

mod align;
mod convert;
mod error;
pub mod fit;
pub mod refine;
pub mod world;

pub use align::kabsch;
pub use error::{Error, Result};
pub use fit::{Binding, FitParams, FitResidual, Fitter, ValidFitParams};
pub use world::{BODIES, BodyJoint, BodySpec, HandSpec, HandWorld, Pull, WorldParams};

#[cfg(test)]
mod tests;
