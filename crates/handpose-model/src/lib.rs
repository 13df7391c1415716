//! The 17-body convex hand model: bones, joints with anatomical limits, poses and forward kinematics.
#![warn(missing_docs)]
