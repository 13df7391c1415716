use std::path::PathBuf;

/// Everything that can go wrong in synthesis, labelling and dataset writing.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a frame, a label image or a joint file failed.
    #[error(transparent)]
    Depth(#[from] handpose_depth::Error),
    /// The hand model (or the arm's hull) is invalid or could not be built.
    #[error(transparent)]
    Model(#[from] handpose_model::Error),
    /// A parameter is out of its valid range.
    #[error("parameter {name}: {message}")]
    Param {
        /// The parameter's name, as in the params struct.
        name: &'static str,
        /// What was expected and what was found.
        message: String,
    },
    /// An annotation has the wrong number of joints for its dataset.
    #[error("{dataset} annotation: expected {expected} joints, found {found}")]
    JointCount {
        /// The dataset the annotation claims to be from.
        dataset: handpose_depth::Dataset,
        /// How many joints that dataset has.
        expected: usize,
        /// How many were given.
        found: usize,
    },
    /// The depth frame and the hand mask (or label image) differ in size.
    #[error("size mismatch: frame is {frame_w}x{frame_h}, {what} is {other_w}x{other_h}")]
    SizeMismatch {
        /// What was compared with the frame.
        what: &'static str,
        /// The frame's width.
        frame_w: u32,
        /// The frame's height.
        frame_h: u32,
        /// The other image's width.
        other_w: u32,
        /// The other image's height.
        other_h: u32,
    },
    /// The operating system refused a read or a write.
    ///
    /// The reason is part of the message (and deliberately not a `source()`, so that error
    /// chains do not print it twice).
    #[error("{path}: {error}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        error: std::io::Error,
    },
    /// The manifest could not be written or read as JSON.
    ///
    /// The reason is part of the message (and not a `source()`, as for [`Error::Io`]).
    #[error("{path}: {error}")]
    Json {
        /// The manifest file.
        path: PathBuf,
        /// The underlying error.
        error: serde_json::Error,
    },
}

impl Error {
    pub(crate) fn param(name: &'static str, message: impl Into<String>) -> Self {
        Error::Param {
            name,
            message: message.into(),
        }
    }

    pub(crate) fn io(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            error,
        }
    }
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    #[test]
    fn an_io_error_prints_its_reason_once() {
        let e = Error::io(
            "/nowhere/manifest.json",
            std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        );
        assert_eq!(e.to_string(), "/nowhere/manifest.json: no such file");
        assert!(e.source().is_none());
    }
}
