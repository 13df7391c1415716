//! Synthetic sequences and their writing in the ICVL layout.
//!
//! A dataset is planned sequence by sequence (a hand shape, a background and a smooth pose
//! sequence, each from the sequence's own random stream), then every frame is rendered and
//! degraded independently from its own stream, so frames can be made in parallel and the bytes
//! written do not depend on the number of threads.
//!
//! Layout under `DIR`:
//! - `Depth/<seq>/image_NNNN.png`: 16-bit depth in mm (0 = no reading);
//! - `Labels/<seq>/image_NNNN.png`: 8-bit labels (bones 0..=16, 17 background, 255 no depth);
//! - `<seq>.txt`: one line a frame, `<seq>/image_NNNN.png` then ICVL's 16 joints as `u v d`;
//! - `manifest.json`: the parameters, intrinsics, frame counts and each sequence's hand.

mod frames;
mod params;
mod plan;
mod seed;
mod write;

pub use frames::{FrameMaker, SynthFrame};
pub use params::{SceneParams, ShapeParams, SynthParams, ValidSynthParams};
pub use plan::{SequencePlan, plan_sequence};
pub use write::{Manifest, SequenceRecord, write_dataset};
