//! The forest's error types: invalid parameters, and what training, saving and loading can
//! meet.

use std::path::PathBuf;

/// A parameter set that makes no sense, found by [`crate::ForestParams::check`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParamsError {
    /// A forest needs at least one tree.
    #[error("the forest needs at least one tree (trees = 0)")]
    ZeroTrees,
    /// A tree of depth 0 is a single leaf and learns only the class prior.
    #[error("max_depth must be between 1 and {max}, found {found}")]
    Depth {
        /// The largest supported depth.
        max: usize,
        /// The value given.
        found: usize,
    },
    /// No candidate offsets means no split can be found.
    #[error("candidate_offsets must be at least 1 (found 0)")]
    ZeroCandidates,
    /// Thresholds per candidate, 1..=255 (training keeps a feature's bin in a byte).
    #[error("thresholds must be between 1 and 255, found {0}")]
    Thresholds(usize),
    /// The thresholds' range in mm must be positive.
    #[error("threshold_range_mm must be at least 1 mm (found 0)")]
    ZeroThresholdRange,
    /// The offsets' radius (pixel·metres) must be positive and finite.
    #[error("radius must be positive and finite (pixel·metres), found {0}")]
    Radius(f32),
    /// A probability outside [0, 1].
    #[error("zero_offset_probability must be in [0, 1], found {0}")]
    ZeroOffsetProbability(f32),
    /// No pixels sampled from an image means no training data.
    #[error("pixels_per_image must be at least 1 (found 0)")]
    ZeroPixelsPerImage,
    /// A node with fewer than two samples cannot be split.
    #[error("min_samples_split must be at least 2, found {0}")]
    MinSamplesSplit(usize),
    /// The label set: 1..=254 classes (label 255 is reserved for "no label").
    #[error("classes must be between 1 and {max}, found {found} (with background: {background})")]
    Classes {
        /// The largest count allowed with this background setting.
        max: usize,
        /// The value given.
        found: usize,
        /// Whether the background class was requested too.
        background: bool,
    },
    /// A rotation range outside (0, 180] degrees while rotations are requested.
    #[error("max_rotation_deg must be in (0, 180] when rotations > 0, found {0}")]
    RotationRange(f32),
    /// The histogram budget cannot hold the histogram of a single candidate.
    #[error(
        "histogram_budget_bytes = {found} cannot hold one candidate's histogram ({needed} bytes)"
    )]
    HistogramBudget {
        /// The budget given.
        found: usize,
        /// The bytes one candidate needs.
        needed: usize,
    },
}

/// Everything that can go wrong training, saving or loading a forest.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Invalid parameters. The message leaves the parameter error to the source chain, so a
    /// chain printer (`{:#}` of anyhow) shows it once.
    #[error("invalid forest parameters")]
    Params(#[from] ParamsError),
    /// An error from the depth layer (reading frames).
    #[error(transparent)]
    Depth(#[from] handpose_depth::Error),
    /// Reading or writing a file failed. The message names the file only; the operating
    /// system's error is the source, so a chain printer shows it once.
    #[error("{path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file does not start with the forest magic bytes.
    #[error("{path}: not a handpose forest file (expected the magic bytes \"HPFOREST\")")]
    NotAForest {
        /// The file.
        path: PathBuf,
    },
    /// The file is a forest in a format version this build cannot read.
    #[error("{path}: forest format version {found}, this build reads version {supported}")]
    UnsupportedVersion {
        /// The file.
        path: PathBuf,
        /// The version in the file.
        found: u32,
        /// The version this build reads.
        supported: u32,
    },
    /// The file ends before the forest does.
    #[error("{path}: truncated forest file: it ends at byte {len}, before the forest does")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Its length.
        len: usize,
    },
    /// The file decodes but its content is inconsistent (or does not decode for another reason).
    #[error("{path}: corrupt forest file: {message}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A checkpoint file that does not decode or does not hold together.
    #[error("{path}: corrupt checkpoint: {message}")]
    CorruptCheckpoint {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An auto-context file that is not one, is of another format version, or does not
    /// decode or hold together.
    #[error("{path}: not a usable auto-context file: {message}")]
    CorruptContext {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A frame given to the auto-context stage's samples whose lengths disagree.
    #[error(
        "auto-context frame {frame}: {points} points, {values} distribution values and {labels} labels (expected {classes} values and one label a point)"
    )]
    ContextFrame {
        /// The frame's position among those added.
        frame: usize,
        /// Points given.
        points: usize,
        /// Distribution values given.
        values: usize,
        /// Labels given.
        labels: usize,
        /// Classes of a distribution.
        classes: usize,
    },
    /// The auto-context stage was asked to train on no sample.
    #[error("no auto-context sample in {frames} frames: no voxel had a true bone")]
    NoContextSamples {
        /// Frames added.
        frames: usize,
    },
    /// Invalid auto-context parameters.
    #[error("invalid auto-context parameters")]
    ContextParams(#[from] crate::context::ContextParamsError),
    /// Encoding the forest failed.
    #[error("encoding the forest: {0}")]
    Encode(String),
    /// A training image whose depth and labels differ in size.
    #[error(
        "training image {image}: depth is {depth_w}x{depth_h} but labels are {label_w}x{label_h}"
    )]
    SizeMismatch {
        /// The image's position in the training set.
        image: usize,
        /// Depth width.
        depth_w: u32,
        /// Depth height.
        depth_h: u32,
        /// Label width.
        label_w: u32,
        /// Label height.
        label_h: u32,
    },
    /// A training label outside the forest's label set.
    #[error(
        "training image {image}: label {label} at pixel ({x}, {y}) is outside the label set \
         (0..{classes}, background {background:?}, or 255 for none)"
    )]
    LabelOutOfRange {
        /// The image's position in the training set.
        image: usize,
        /// Column.
        x: u32,
        /// Row.
        y: u32,
        /// The label found.
        label: u8,
        /// The number of hand classes.
        classes: u8,
        /// The background label, if the set has one.
        background: Option<u8>,
    },
    /// Training was given no pixel it could sample.
    #[error("no training samples: {0}")]
    NoSamples(String),
    /// A level's reduction failed: a distributed run lost a peer or disagreed, or a
    /// checkpoint does not fit the run.
    #[error("training run: {0}")]
    Reduce(String),
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    /// The whole chain as a chain printer writes it: every message, joined by ": ".
    fn chain(e: &Error) -> String {
        let mut out = e.to_string();
        let mut source = e.source();
        while let Some(s) = source {
            out += &format!(": {s}");
            source = s.source();
        }
        out
    }

    #[test]
    fn a_chain_printer_shows_each_cause_once() {
        let io = Error::Io {
            path: "out.forest".into(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        };
        assert_eq!(chain(&io), "out.forest: no such file");
        let params = Error::from(ParamsError::ZeroTrees);
        assert_eq!(
            chain(&params),
            "invalid forest parameters: the forest needs at least one tree (trees = 0)"
        );
    }
}
