//! Synthetic labelled depth rendered from the hand model, with sensor realism.
#![warn(missing_docs)]
