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
//! - [`nearest`]: labelling real ICVL / NYU frames by the nearest bone centre.
//! - [`vis`]: colour maps and contact sheets.
//!
//! Labels: 0..=16 the bones (the project's order), [`BACKGROUND`] (17) a reading that is not
//! the hand, [`NO_DEPTH`] (255) no reading. See `docs/synth.md`.

pub mod dataset;
mod error;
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
