//! What the forest sees once the segmentation has removed everything but the hand: depth with
//! every pixel whose label is not a bone (label > 16) set to "no depth". The functions live in
//! `handpose-cache`, whose synthetic training sets (the default forest's) mask the same way.

pub use handpose_cache::synthetic::{hand_only, mask_to_hand};
