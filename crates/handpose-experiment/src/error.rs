//! The crate's error type.

use std::path::PathBuf;

/// Everything an experiment can fail with: each layer's error, wrapped, and the datasets'.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// From `handpose-depth` (files, sequences).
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
    /// From `handpose-cache` (synthetic training sets, cached forests).
    #[error(transparent)]
    Cache(#[from] handpose_cache::Error),
    /// From `handpose-track`.
    #[error(transparent)]
    Track(#[from] handpose_track::Error),
    /// From `handpose-eval`.
    #[error(transparent)]
    Eval(#[from] handpose_eval::Error),
    /// A picture could not be written.
    #[error(transparent)]
    Image(#[from] image::ImageError),
    /// An oracle run met a frame without its label image.
    #[error("the frame has no label image, which the oracle labels come from (Labels/<seq>/)")]
    NoLabels,
    /// The ground truth has fewer frames than the run tracked.
    #[error("the ground truth has {truth} frames, the run {frames}")]
    TruthFrames {
        /// Frames of the ground truth.
        truth: usize,
        /// Frames tracked so far.
        frames: usize,
    },
    /// A frame of a run could not be read.
    #[error("frame {frame}")]
    Frame {
        /// The frame's index in its sequence.
        frame: usize,
        /// Why.
        source: handpose_depth::Error,
    },
    /// A dataset folder is not in the ICVL layout or misses a file.
    #[error("{path}: {message}")]
    Dataset {
        /// The folder or file.
        path: PathBuf,
        /// What was expected and what was found.
        message: String,
    },
    /// A parameter is out of its range.
    #[error("{name}: {message}")]
    Param {
        /// The parameter.
        name: &'static str,
        /// What was given and what is accepted.
        message: String,
    },
    /// The operating system refused a read.
    #[error("{path}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
