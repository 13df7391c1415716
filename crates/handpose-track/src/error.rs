//! The crate's error type.

/// Everything that can go wrong setting up the tracker or tracking a frame.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Invalid tracker parameters: which one and what was expected.
    #[error("invalid parameter {name}: {message}")]
    Param {
        /// The parameter.
        name: &'static str,
        /// What was expected and what was found.
        message: String,
    },
    /// Tracking with the forest's labels, on a tracker made without a forest
    /// ([`Tracker::without_forest`](crate::Tracker::without_forest)).
    #[error("this tracker has no forest: give it one, or labels with each frame")]
    NoForest,
    /// The frame does not fit the tracker (e.g. a size that changed).
    #[error("frame: {0}")]
    Frame(String),
    /// From the fit (its parameters, the hand world).
    #[error(transparent)]
    Fit(#[from] handpose_fit::Error),
    /// From the segmentation.
    #[error(transparent)]
    Voxel(#[from] handpose_voxel::Error),
    /// From the hand model (scaling it for the size estimate).
    #[error(transparent)]
    Model(#[from] handpose_model::Error),
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
