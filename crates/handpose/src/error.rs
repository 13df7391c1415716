/// Everything the facade can fail with: each layer's error, wrapped.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// From `handpose-depth` (files, sources, cameras).
    #[error(transparent)]
    Depth(#[from] handpose_depth::Error),
    /// From `handpose-model`.
    #[error(transparent)]
    Model(#[from] handpose_model::Error),
    /// From `handpose-synth`.
    #[error(transparent)]
    Synth(#[from] handpose_synth::Error),
    /// From `handpose-forest`.
    #[error(transparent)]
    Forest(#[from] handpose_forest::Error),
    /// Invalid forest parameters.
    #[error(transparent)]
    ForestParams(#[from] handpose_forest::ParamsError),
    /// From `handpose-voxel`.
    #[error(transparent)]
    Voxel(#[from] handpose_voxel::Error),
    /// From `handpose-fit` (the hand world).
    #[error(transparent)]
    Fit(#[from] handpose_fit::Error),
    /// From `handpose-track` (the tracker).
    #[error(transparent)]
    Track(#[from] handpose_track::Error),
    /// From `handpose-eval`.
    #[error(transparent)]
    Eval(#[from] handpose_eval::Error),
    /// The pipeline was built without something it needs.
    #[error("pipeline: {0}")]
    Missing(&'static str),
}

/// The facade's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
