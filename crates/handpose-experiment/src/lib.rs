//! handpose's experiments (not published): what `cargo xtask` and the CI regression test share.
//!
//! - [`spec`]: a whole synthetic experiment ([`ExperimentSpec`]: the `ci` and `demo` ones).
//! - [`synthetic`]: rendered sequences, the forest training set made of them, their truth.
//! - [`icvl_layout`]: labelled datasets on disk, frames masked to the hand, the hold-out split.
//! - [`masking`]: "label > 16 → no depth", what the forest sees after the segmentation.
//! - [`run`]: the run-and-score loop ([`run_method`]) and its accounting ([`RunStats`]).
//! - [`fit_figures`]: the fit alone: errors on seen and hidden bones, time quantiles.
//! - [`perturb`]: frames to converge from a perturbed start.
//! - [`faults`]: the tracker on sequences with a fault, against their fault-free twins.
//! - [`context_stage`]: the auto-context stage's training data: the forest's own output.
//! - [`confusion`]: per-pixel accuracy of forest labels, per bone and between parts.
//! - [`published`]: the published ICVL results and where ICVL's test sequences sit in them.
//! - [`open_palm`]: whether a hand held open is fitted open (issue 12's real SR305 check).
//! - [`nyu_frame`]: the real NYU frame: the forest's labels per voxel, the joints' error.
//! - [`overlay`]: pictures of a tracked frame (depth | labels | fitted model).

pub mod confusion;
pub mod context_stage;
mod error;
pub mod faults;
pub mod fit_figures;
pub mod icvl_layout;
pub mod mask_recall;
pub mod masking;
pub mod nyu_frame;
pub mod open_palm;
pub mod overlay;
pub mod perturb;
pub mod published;
pub mod run;
pub mod spec;
pub mod synthetic;

pub use confusion::Confusion;
pub use error::{Error, Result};
pub use fit_figures::SeenSplit;
pub use mask_recall::MaskRecall;
pub use perturb::{Convergence, PerturbSpec};
pub use run::{MethodRun, RunStats, TestFrame, TrackerSetup, run_method};
pub use spec::{ExperimentSpec, icvl_like_poses};
pub use synthetic::{
    synthetic_sequence, synthetic_sequences, synthetic_training_set, synthetic_truth, tiny_forest,
    train_synthetic_forest,
};

#[doc(inline)]
pub use handpose_testdata as testdata;
