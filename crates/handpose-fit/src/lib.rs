//! Rigid-body fitting of the hand model to the labelled cloud, and the tracker.
#![warn(missing_docs)]
