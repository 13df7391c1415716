use std::path::PathBuf;

/// Everything that can go wrong reading, writing or capturing depth.
///
/// Each variant carries what a person needs to fix the input: the path, the line, what was
/// expected and what was found.
#[derive(Debug, thiserror::Error)]
pub enum Error {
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
    /// A text file (labels, predictions, manifest) has a line that does not parse.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The 1-based line number.
        line: usize,
        /// What was expected and what was found.
        message: String,
    },
    /// A binary or image file is not what its reader expects.
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What was expected and what was found.
        message: String,
    },
    /// A buffer's length does not match the frame's size.
    #[error(
        "buffer of {found} values does not match a {width}x{height} frame ({expected} expected)"
    )]
    BufferSize {
        /// Frame width.
        width: u32,
        /// Frame height.
        height: u32,
        /// `width * height`.
        expected: usize,
        /// The buffer's length.
        found: usize,
    },
    /// A frame inside one sequence has a different size from the first.
    #[error("{path}: frame is {found_width}x{found_height} but the sequence is {width}x{height}")]
    SizeChanged {
        /// The offending frame's file.
        path: PathBuf,
        /// The sequence's width.
        width: u32,
        /// The sequence's height.
        height: u32,
        /// The frame's width.
        found_width: u32,
        /// The frame's height.
        found_height: u32,
    },
    /// A sequence's list names a frame that is in none of the places it may be.
    #[error("{list}: frame {index} ({name}) not found; looked at {}", tried.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))]
    MissingFrame {
        /// The labels or list file that names the frame.
        list: PathBuf,
        /// The frame's 0-based position in the list.
        index: usize,
        /// The name as the list gives it.
        name: String,
        /// The paths tried, in order.
        tried: Vec<PathBuf>,
    },
    /// A parameter is out of its valid range.
    #[error("invalid parameter {name}: {message}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// What was expected and what was found.
        message: String,
    },
    /// A camera could not be opened or read.
    #[error("camera {device}: {message}")]
    Camera {
        /// Which device (a URI, a path such as `/dev/video0`, or "first device").
        device: String,
        /// What went wrong.
        message: String,
    },
    /// A live source delivered nothing within its timeout
    /// ([`Watchdog`](crate::source::Watchdog)): a camera unplugged, or a driver that hangs.
    #[error(
        "{device}: no {what} within {} s (after {frames} frames): the source stopped delivering",
        timeout.as_secs_f64()
    )]
    Stalled {
        /// Which source (as the command line names it).
        device: String,
        /// What was awaited: "opening" or "frame".
        what: &'static str,
        /// How long was waited.
        timeout: std::time::Duration,
        /// Frames the source had delivered before it stopped.
        frames: u64,
    },
}

impl Error {
    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            error: source,
        }
    }

    /// An [`Error::Format`] for `path`.
    pub fn format(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Format {
            path: path.into(),
            message: message.into(),
        }
    }

    /// An [`Error::Parse`] at `line` (1-based) of `path`.
    pub fn parse(path: impl Into<PathBuf>, line: usize, message: impl Into<String>) -> Self {
        Error::Parse {
            path: path.into(),
            line,
            message: message.into(),
        }
    }
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
