//! Hand segmentation, back-projection and voxel-grid subsampling of depth frames.
#![warn(missing_docs)]
