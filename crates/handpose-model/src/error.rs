use std::path::PathBuf;

/// Everything that can be wrong with a hand model or its files.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A lower layer failed.
    #[error(transparent)]
    Depth(#[from] handpose_depth::Error),
    /// The operating system refused a read or a write.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A file does not parse as a hand model (JSON, MessagePack or Intel's format).
    #[error("{path}: {message}")]
    Format {
        /// The file (or `<memory>`).
        path: PathBuf,
        /// What was expected and what was found.
        message: String,
    },
    /// A line of a text file (an Intel `.pose` sequence) does not parse.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The 1-based line number.
        line: usize,
        /// What was expected and what was found.
        message: String,
    },
    /// The model does not have one shape per bone, or one spec per joint.
    #[error("expected {expected} {what}, found {found}")]
    Count {
        /// "bones" or "joints".
        what: &'static str,
        /// How many the model must have.
        expected: usize,
        /// How many it has.
        found: usize,
    },
    /// A bone's hull cannot enclose a volume: fewer than 4 points not in one plane, or a value
    /// that is not finite.
    #[error("bone {bone}: degenerate hull ({reason})")]
    DegenerateHull {
        /// The bone's label.
        bone: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// A bone's vertices are not all on their convex hull: one lies inside it, so the file
    /// describes a non-convex body, which a convex bone would silently fill in.
    #[error(
        "bone {bone}: vertex {vertex} lies {depth_mm:.3} mm inside the hull of the others (expected every vertex on the convex hull's surface: bones are convex)"
    )]
    NonConvexBone {
        /// The bone's label.
        bone: usize,
        /// The vertex's index in the bone's hull.
        vertex: usize,
        /// How far inside the hull it lies (mm).
        depth_mm: f32,
    },
    /// A model file whose content is refused: the file, then why (`error`).
    ///
    /// The reason is part of the message (and deliberately not a `source()`, so that error
    /// chains do not print it twice).
    #[error("{path}: {error}")]
    InFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with the model it holds.
        error: Box<Error>,
    },
    /// A joint names a bone that does not exist.
    #[error("joint {joint}: {which} bone {bone} does not exist (the model has 17 bones)")]
    MissingBone {
        /// The joint's index.
        joint: usize,
        /// "parent" or "child".
        which: &'static str,
        /// The bone index it names.
        bone: usize,
    },
    /// The joints do not form the hand's tree (joint `j` must move bone `j + 1` from its
    /// anatomical parent); a cycle or a re-parented bone is caught here.
    #[error("joint {joint}: {message}")]
    Topology {
        /// The joint's index.
        joint: usize,
        /// What is wrong.
        message: String,
    },
    /// The joints, followed from child to parent, loop back instead of reaching the forearm.
    #[error("the joints form a cycle through bones {bones:?}")]
    Cycle {
        /// The bones on the cycle, in the order they were visited.
        bones: Vec<usize>,
    },
    /// An angle limit with min > max, or a limit that is not finite or exceeds ±π.
    #[error("joint {joint}, axis {axis}: limits {min}..{max} rad are invalid ({reason})")]
    Limits {
        /// The joint's index.
        joint: usize,
        /// 0 flexion (x), 1 abduction (y), 2 twist (z).
        axis: usize,
        /// The lower limit (radians).
        min: f32,
        /// The upper limit (radians).
        max: f32,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// A number in the model (an anchor, a frame, a scale, a density) is not finite or not usable.
    #[error("{what}: {message}")]
    Value {
        /// Which value.
        what: String,
        /// What is wrong.
        message: String,
    },
}

impl Error {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn format(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Format {
            path: path.into(),
            message: message.into(),
        }
    }

    pub(crate) fn parse(path: impl Into<PathBuf>, line: usize, message: impl Into<String>) -> Self {
        Error::Parse {
            path: path.into(),
            line,
            message: message.into(),
        }
    }

    /// This error, named as coming from `path`, unless it already names a file.
    pub(crate) fn in_file(self, path: &std::path::Path) -> Self {
        match self {
            Error::Io { .. }
            | Error::Format { .. }
            | Error::Parse { .. }
            | Error::InFile { .. } => self,
            other => Error::InFile {
                path: path.into(),
                error: Box::new(other),
            },
        }
    }

    pub(crate) fn value(what: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Value {
            what: what.into(),
            message: message.into(),
        }
    }
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
