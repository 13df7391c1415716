//! What the tracker's integration tests share: a synthetic hand on an empty scene, its frames
//! made on demand, and a refined-fit tracker without a forest (the frames' own labels).

use handpose_model::HandModel;
use handpose_synth::dataset::{
    FrameMaker, SceneParams, SequencePlan, SynthFrame, SynthParams, plan_sequence,
};
use handpose_track::{Method, Tracker, TrackerParams, ValidTrackerParams};

/// Sequence 0 of ICVL-like synthetic hands (seed 31), `frames` long, nothing but the hand.
pub struct Hand {
    plan: SequencePlan,
    maker: FrameMaker,
}

impl Hand {
    pub fn new(frames: usize) -> Hand {
        let mut p = SynthParams::icvl(31, 1, frames);
        p.scene = SceneParams::empty();
        let config = p.check().unwrap();
        let plan = plan_sequence(&config, 0).unwrap();
        let maker = FrameMaker::new(&config, &plan.model).unwrap();
        Hand { plan, maker }
    }

    /// Frame `f`.
    pub fn frame(&mut self, f: usize) -> SynthFrame {
        self.maker.make(&self.plan, 0, f)
    }
}

/// The default tracker settings with `method`.
pub fn params(method: Method) -> ValidTrackerParams {
    TrackerParams::default()
        .with_method(method)
        .check()
        .unwrap()
}

/// A tracker of the mean hand without a forest, for `track_labelled`.
pub fn tracker(params: ValidTrackerParams) -> Tracker {
    Tracker::without_forest(HandModel::mean(), params).unwrap()
}
