use std::path::PathBuf;

/// Everything that can go wrong scoring, reading or plotting.
///
/// Each variant names the file and what was expected, so that a wrong file on the command line
/// can be fixed from the message alone.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading a label or prediction file failed (missing file, a line of the wrong shape).
    #[error(transparent)]
    Depth(#[from] handpose_depth::Error),
    /// A prediction file does not have as many frames as the ground truth.
    #[error("{pred}: {pred_frames} frames, but the ground truth {gt} has {gt_frames}{range_note}")]
    FrameCount {
        /// The ground-truth file.
        gt: PathBuf,
        /// Frames in the ground truth.
        gt_frames: usize,
        /// The prediction file.
        pred: PathBuf,
        /// Frames in the prediction file.
        pred_frames: usize,
        /// Extra advice, e.g. how many frames the selected range has.
        range_note: String,
    },
    /// Two joint sets that are compared have different numbers of joints.
    #[error("{what}: frame {frame} has {found} joints, expected {expected}")]
    JointCount {
        /// Which input (a file name or "predictions").
        what: String,
        /// 0-based frame index.
        frame: usize,
        /// The number of joints expected (the dataset's or the other input's).
        expected: usize,
        /// The number found.
        found: usize,
    },
    /// Ground truth and prediction name different images on the same line.
    #[error(
        "{pred}:{line}: names image {found:?} but the ground truth {gt} has {expected:?} there"
    )]
    NameMismatch {
        /// The ground-truth file.
        gt: PathBuf,
        /// The prediction file.
        pred: PathBuf,
        /// 1-based line of the prediction file.
        line: usize,
        /// The ground truth's image name.
        expected: String,
        /// The prediction's image name.
        found: String,
    },
    /// A frame range does not parse or does not fit the sequence.
    #[error("frame range {range:?}: {message}")]
    FrameRange {
        /// The range as given.
        range: String,
        /// What is wrong with it.
        message: String,
    },
    /// There is nothing to score (no frames, no joints or no prediction files).
    #[error("nothing to score: {0}")]
    Empty(String),
    /// A hand mask's buffer does not match its size.
    #[error("hand mask of {found} pixels does not match {width}x{height}")]
    MaskSize {
        /// Mask width.
        width: u32,
        /// Mask height.
        height: u32,
        /// The buffer's length.
        found: usize,
    },
    /// A different number of hand masks and ground-truth frames.
    #[error("{masks} hand masks for {frames} ground-truth frames")]
    MaskCount {
        /// The number of masks.
        masks: usize,
        /// The number of frames.
        frames: usize,
    },
    /// Writing a plot failed.
    #[error("plot {path}: {message}")]
    Plot {
        /// The image being written.
        path: PathBuf,
        /// The drawing backend's message.
        message: String,
    },
    /// Creating a folder or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
