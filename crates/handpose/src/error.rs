/// Everything the [`Pipeline`](crate::Pipeline) can fail with: each layer's error it meets,
/// wrapped.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// From `handpose-depth` (files, sources, cameras).
    #[error(transparent)]
    Depth(#[from] handpose_depth::Error),
    /// From `handpose-model`.
    #[error(transparent)]
    Model(#[from] handpose_model::Error),
    /// From `handpose-forest`.
    #[error(transparent)]
    Forest(#[from] handpose_forest::Error),
    /// From `handpose-track` (the tracker).
    #[error(transparent)]
    Track(#[from] handpose_track::Error),
    /// From `handpose-cache` (the default forest: its cache folder, training, a damaged or
    /// missing entry when training is off).
    #[error(transparent)]
    Cache(#[from] handpose_cache::Error),
}

/// The facade's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
