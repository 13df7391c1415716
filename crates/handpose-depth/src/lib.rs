//! Depth frames, camera intrinsics, dataset formats, file replay and camera capture.
//!
//! Every depth in this crate is in millimetres as `u16`, with 0 meaning "no reading". Every 3D
//! point is in millimetres in the camera frame (x right, z forward, y as the [`Intrinsics`] say).

mod dataset;
mod error;
mod frame;
mod intrinsics;
pub mod io;
pub mod labels;
pub mod seed;
pub mod source;

pub use dataset::Dataset;
pub use error::{Error, Result};
pub use frame::{DepthFrame, LabelImage};
pub use intrinsics::{Intrinsics, YAxis};
pub use labels::JointFrame;
pub use source::{
    DepthOnly, DepthSource, FrameFiles, FrameFormat, IcvlSequence, LabelledFrame, LabelledSource,
    MsraSequence, NyuSequence, OniDepthStream, OniFile, Recorder, Recording, Watchdog,
};
