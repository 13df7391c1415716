//! Benchmark metrics for hand pose estimation (ICVL, NYU, MSRA) and their plots.
//!
//! The measures are those of the public evaluation scripts (awesome-hand-pose-estimation
//! `evaluation/src`): joints given as `(u, v, d)` are back-projected with the dataset's
//! evaluation intrinsics ([`handpose_depth::Dataset::intrinsics`]) and compared in millimetres.
//! They are checked against the published ICVL results in `tests/published_icvl.rs`.
//!
//! ```no_run
//! use handpose_eval::{score_files, PredictionSpec, ScoreRequest};
//! use handpose_depth::Dataset;
//! let request = ScoreRequest::new(
//!     Dataset::Icvl,
//!     "icvl_test_groundtruth_label.txt",
//!     vec![PredictionSpec::new("CVPR18_ICVL_V2V_PoseNet.txt")],
//! );
//! for s in score_files(&request)? {
//!     println!("{}: {:.3} mm, {:.1} % within 40 mm", s.summary.name,
//!         s.summary.mean_error_mm, 100.0 * s.summary.frames_within_40mm);
//! }
//! # Ok::<(), handpose_eval::Error>(())
//! ```

mod bitmap_text;
mod contour;
mod error;
mod font;
mod joints;
mod metrics;
pub mod plot;
mod score;

pub use contour::{HandMask, joints_outside_per_frame};
pub use error::{Error, Result};
pub use joints::{ICVL_JOINTS, MSRA_JOINTS, NYU_JOINTS, joint_names};
pub use metrics::{
    CURVE_THRESHOLDS_MM, HEADLINE_THRESHOLD_MM, JointErrors, Summary, cumulative_moving_average,
    curve, fraction_within,
};
pub use score::{
    FrameRange, JointFormat, JointSequence, PredictionSpec, ScoreRequest, Scored, score_files,
    score_sequences,
};
