//! The logger's errors.

use thiserror::Error;

/// What can go wrong between a snapshot and the viewer.
#[derive(Debug, Error)]
pub enum Error {
    /// Rerun could not open the viewer connection or the file.
    #[error("rerun: {0}")]
    Rerun(#[from] re_sdk::RecordingStreamError),
    /// Rerun could not flush what was logged to its sink.
    #[error("rerun: flushing: {0}")]
    Flush(#[from] re_sdk::sink::SinkFlushError),
    /// A snapshot on the input could not be decoded.
    #[error("snapshot {index} (at byte {offset} of the input): {source}")]
    Decode {
        /// Snapshots read before it.
        index: usize,
        /// Its first byte's offset in the input.
        offset: u64,
        /// What MessagePack found.
        source: rmp_serde::decode::Error,
    },
    /// A snapshot of a format version this logger does not know.
    #[error(
        "snapshot {index}: format version {found}, expected {expected} (the tracker and this \
         logger were built from different versions of handpose)"
    )]
    Version {
        /// Snapshots read before it.
        index: usize,
        /// The snapshot's version.
        found: u32,
        /// [`handpose_track::snapshot::SNAPSHOT_VERSION`].
        expected: u32,
    },
    /// A snapshot whose parts disagree (a depth image not of its size, labels not one per
    /// point, a triangle past its hull's corners).
    #[error("snapshot of frame {frame}: {message}")]
    Inconsistent {
        /// The snapshot's frame index.
        frame: u64,
        /// What disagrees.
        message: String,
    },
}

/// The logger's result.
pub type Result<T> = std::result::Result<T, Error>;
