//! The crate's one error type.

/// Everything that can go wrong segmenting a frame.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A parameter is out of its range (from [`ExtractorParams::check`](crate::ExtractorParams::check)).
    #[error("parameter {name}: {message}")]
    Param {
        /// The field of [`ExtractorParams`](crate::ExtractorParams).
        name: &'static str,
        /// What was expected and what was found.
        message: String,
    },
    /// The frame cannot be segmented as given (its size or its intrinsics).
    #[error("frame {index} ({width}x{height}): {message}")]
    Frame {
        /// The frame's index in its source.
        index: u64,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
        /// What is wrong with it.
        message: String,
    },
    /// A depth-layer error (reading frames, for instance).
    #[error(transparent)]
    Depth(#[from] handpose_depth::Error),
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
