//! Randomised decision forest on depth-difference features: breadth-first training and per-pixel inference.
#![warn(missing_docs)]
