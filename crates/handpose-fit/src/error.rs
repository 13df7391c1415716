//! The crate's error type.

/// Everything that can go wrong building the hand world or tracking a frame.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The hand model cannot be simulated (degenerate hull, wrong body count, bad joint).
    #[error("hand model: {0}")]
    Model(String),
    /// Invalid tracker parameters: which one and what was expected.
    #[error("invalid parameter {name}: {message}")]
    Param {
        /// The parameter.
        name: &'static str,
        /// What was expected and what was found.
        message: String,
    },
    /// The frame does not fit the tracker (e.g. a size that changed).
    #[error("frame: {0}")]
    Frame(String),
    /// From the depth layer.
    #[error(transparent)]
    Depth(#[from] handpose_depth::Error),
    /// From the segmentation.
    #[error(transparent)]
    Voxel(#[from] handpose_voxel::Error),
    /// From the forest.
    #[error(transparent)]
    Forest(#[from] handpose_forest::Error),
    /// From the hand model.
    #[error(transparent)]
    HandModel(#[from] handpose_model::Error),
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
