//! Synthetic labelled depth rendered from the hand model, with sensor realism, and the paper's
//! nearest-bone labelling of annotated real frames.
//!
//! - [`plane`]: planes, for backgrounds and for the bodies' faces.
//! - [`mod@render`]: the exact ray-casting [`Renderer`] of the model's bone shapes (their faces
//!   as the model computed them) and its brute-force reference.
//! - [`hand`]: a posed [`HandModel`](handpose_model::HandModel) through the renderer
//!   ([`HandRenderer`], [`render()`]).
//! - [`sensor`]: noise ∝ depth², quantisation, dropout at discontinuities, holes.
//! - [`sampler`]: poses over the joint limits with couplings, and smooth 30 fps sequences.
//! - [`dataset`]: planned sequences (hand shape, background, poses) and
//!   [`write_dataset`](dataset::write_dataset) in the ICVL layout.
//! - [`faults`]: sequences with a fault (the hand leaves, a second hand, a sudden turn, dropped
//!   frames, depth holes) and their fault-free twins, for testing the tracker.
//! - [`nearest`]: labelling real ICVL / NYU frames by the nearest bone centre.
//! - [`vis`]: colour maps and contact sheets.
//!
//! Labels: 0..=16 the bones (the project's order), [`BACKGROUND`] (17) a reading that is not
//! the hand, [`NO_DEPTH`] (255) no reading. See `docs/synth.md`.

pub mod dataset;
mod error;
pub mod faults;
pub mod hand;
pub mod nearest;
pub mod plane;
pub mod render;
pub mod sampler;
pub mod sensor;
pub mod vis;

pub use error::{Error, Result};
pub use hand::{HandRenderer, render};
pub use plane::Plane;
pub use render::{BACKGROUND, NO_DEPTH, Renderer};

/// The generator's version. Raised whenever the same [`dataset::SynthParams`] render different
/// frames (depth, labels or joints), e.g. after a change to the sampler, the renderer, the
/// sensor model or the hand model underneath, because forests trained on synthetic frames and
/// cached for later (`handpose-cache`) are keyed by it. `tests/generator_version.rs` pins the
/// frames this version stands for, so a change of output fails it until the version is raised.
pub const GENERATOR_VERSION: u32 = 1;

/// This crate's version, as Cargo knows it, for the records of forests trained on its frames.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
