//! The crate's error type.

use std::path::PathBuf;

/// Everything getting, training or listing cached forests can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// From `handpose-synth` (a recipe's synthetic parameters are invalid).
    #[error(transparent)]
    Synth(#[from] handpose_synth::Error),
    /// From `handpose-forest` (training, encoding or decoding a forest).
    #[error(transparent)]
    Forest(#[from] handpose_forest::Error),
    /// A recipe's forest parameters are invalid.
    #[error(transparent)]
    ForestParams(#[from] handpose_forest::ParamsError),
    /// Neither the override variable nor the platform names a cache folder (no home folder).
    #[error(
        "no cache folder: set {var} to a folder, or give the forest explicitly (e.g. --forest FILE)",
        var = crate::CACHE_ENV
    )]
    NoCacheFolder,
    /// The forest is not cached and training was turned off.
    #[error(
        "the {recipe} forest is not cached ({path}) and training it was turned off; \
         train it once (e.g. `cargo xtask forests --train`) or give a forest file"
    )]
    NotCached {
        /// The recipe's name.
        recipe: String,
        /// Where it would be.
        path: PathBuf,
    },
    /// The cached forest is damaged (unreadable, or its bytes do not match its record) and
    /// training it again was turned off. With training allowed, a damaged entry is trained
    /// again instead, and reported as [`Event::Damaged`](crate::Event::Damaged).
    #[error("the cached forest {path} is damaged ({reason}) and training it again was turned off")]
    Damaged {
        /// The forest file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A record could not be encoded.
    #[error("encoding the record of {path}: {source}")]
    Record {
        /// The record's file.
        path: PathBuf,
        /// The underlying error.
        source: serde_json::Error,
    },
    /// The operating system refused a read, a write, a rename or a lock.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl Error {
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Error {
        let path = path.into();
        move |source| Error::Io { path, source }
    }
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
