//! `Tracker::shape_settled`: false while the refined fit's size and digit searches run over a
//! new hand's first frames (`cargo xtask bench` times the frames after them apart), true once
//! both are over, false again after `reset()`; always true for a method that searches nothing.

use handpose_model::HandModel;
use handpose_synth::dataset::{FrameMaker, SceneParams, SynthParams, plan_sequence};
use handpose_track::{Method, Tracker, TrackerParams};

#[test]
fn the_shape_settles_after_the_size_and_digit_searches_and_again_after_a_reset() {
    let frames = 100;
    let mut p = SynthParams::icvl(31, 1, frames);
    p.scene = SceneParams::empty();
    let config = p.check().unwrap();
    let plan = plan_sequence(&config, 0).unwrap();
    let mut maker = FrameMaker::new(&config, &plan.model).unwrap();
    let params = TrackerParams::default()
        .with_method(Method::Refined)
        .check()
        .unwrap();
    // Two rounds of each search, every one at least its frames long (a fresh start restarts
    // a digit round, so they can take longer).
    let searched = 2 * (params.get().size_search_frames + params.get().digit_search_frames);
    let mut tracker = Tracker::without_forest(HandModel::mean(), params).unwrap();
    assert!(!tracker.shape_settled(), "a new hand's shape is not known");
    let mut settled_at = None;
    for f in 0..frames {
        if settled_at.is_none() && tracker.shape_settled() {
            settled_at = Some(f);
        }
        let frame = maker.make(&plan, 0, f);
        tracker.track_labelled(&frame.depth, &frame.labels).unwrap();
    }
    let at = settled_at.expect("settled within 100 frames");
    eprintln!("settled before frame {at} (the searches' rounds: {searched} frames)");
    assert!(at >= searched, "settled at frame {at}");
    assert!(tracker.shape_settled());
    tracker.reset();
    assert!(!tracker.shape_settled(), "a reset starts a new hand");

    let combined = TrackerParams::default()
        .with_method(Method::Combined)
        .check()
        .unwrap();
    let tracker = Tracker::without_forest(HandModel::mean(), combined).unwrap();
    assert!(tracker.shape_settled(), "the combined fit searches nothing");
}
