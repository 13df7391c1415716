//! Hand pose estimation from depth: a randomised decision forest labels the hand's parts, and a
//! rigid-body hand model is pulled onto the labelled cloud (Krejov, Gilbert and Bowden, FG 2015).
//!
//! This facade re-exports each layer; use the layer crates directly for a smaller build.
#![warn(missing_docs)]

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
pub use handpose_voxel as voxel;
