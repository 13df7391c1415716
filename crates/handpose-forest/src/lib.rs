//! Randomised decision forest on depth-difference features: breadth-first training and
//! per-pixel inference (Section III-A of Krejov, Gilbert and Bowden 2015, after Shotton et al.
//! 2011).
//!
//! - Feature (Eq. 1): `f = I(x + u / I(x)) − I(x + v / I(x))` with offsets `u`, `v` in
//!   pixel·metres (an offset moves a probe by `u / depth_in_m` pixels); a probe off the image or
//!   on a pixel without a reading reads [`BACKGROUND_MM`]. The forest is given frames in which
//!   everything that is not hand is 0.
//! - Training ([`Forest::train`], [`Forest::train_set`]): breadth-first, one level at a time
//!   over all samples, Shannon information gain over random offsets × thresholds, leaves keep
//!   the full distribution. Deterministic for a seed, whatever the thread count. Progress goes
//!   to a callback ([`TrainProgress`]); the library draws nothing.
//! - Inference: [`Forest::predict_pixels`] (Eq. 2, the averaged distributions),
//!   [`Forest::label_frame`] (Eq. 3, argmax).
//! - A second, auto-context stage over the voxels ([`ContextForest`]): trees whose features
//!   read the first forest's distributions at 3-D offsets, trained on its output.
//! - Model files ([`Forest::save`], [`Forest::load`]): a versioned header and flat trees.
//!
//! ```
//! use handpose_forest::{Forest, ForestParams};
//! let params = ForestParams::ci().check().unwrap();
//! assert_eq!(params.num_classes(), 17);
//! ```

mod checkpoint;
mod context;
mod data;
mod error;
mod feature;
mod forest;
mod model_file;
mod params;
mod train;
mod tree;
mod walk;

pub use context::{
    CONTEXT_MAGIC, ContextCells, ContextChain, ContextForest, ContextNode, ContextParams,
    ContextParamsError, ContextSamples, ContextScratch, ContextTree, ValidContextParams,
};
pub use data::{TrainingImage, TrainingSet};
pub use error::{Error, ParamsError, Result};
pub use feature::{BACKGROUND_MM, Offsets};
pub use forest::{DataDescription, Forest, Header, argmax};
pub use model_file::{FORMAT_VERSION, MAGIC};
pub use params::{ClassBalance, ForestParams, MAX_DEPTH, MAX_THRESHOLDS, ValidForestParams};
pub use train::{
    Checkpoint, DoneTree, LevelDone, LevelReduce, LevelView, LocalReduce, NodeDecision,
    NodeHistogram, TrainLevel, TrainProgress, TrainRun, TrainStats, TreeState,
};
pub use tree::{Node, Tree};

/// The trainer's version. Raised whenever the same training set and parameters give a
/// different forest, because forests cached for later (`handpose-cache`) are keyed by it: a
/// forest trained by another trainer is then trained again rather than silently reused.
/// `tests/trainer_version.rs` pins the forest this version stands for, so a change of output
/// fails it until the version is raised. 2: the header records the training frames' focal
/// lengths ([`Header::focal_px`]); the trees are those of 1.
pub const TRAINER_VERSION: u32 = 2;

/// This crate's version, as Cargo knows it, for the records of trained forests.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
