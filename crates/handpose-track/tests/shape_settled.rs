//! `Tracker::shape_settled`: false while the refined fit's size and digit searches run over a
//! new hand's first frames (`cargo xtask bench` times the frames after them apart), true once
//! both are over, false again after `reset()`; always true for a method that searches nothing.

mod common;

use handpose_track::Method;

#[test]
fn the_shape_settles_after_the_size_and_digit_searches_and_again_after_a_reset() {
    let frames = 100;
    let mut hand = common::Hand::new(frames);
    let params = common::params(Method::Refined);
    // Two rounds of each search, every one at least its frames long (a fresh start restarts
    // a digit round, so they can take longer).
    let searched = 2 * (params.get().size_search_frames + params.get().digit_search_frames);
    let mut tracker = common::tracker(params);
    assert!(!tracker.shape_settled(), "a new hand's shape is not known");
    let mut settled_at = None;
    for f in 0..frames {
        if settled_at.is_none() && tracker.shape_settled() {
            settled_at = Some(f);
        }
        let frame = hand.frame(f);
        tracker.track_labelled(&frame.depth, &frame.labels).unwrap();
    }
    let at = settled_at.expect("settled within 100 frames");
    eprintln!("settled before frame {at} (the searches' rounds: {searched} frames)");
    assert!(at >= searched, "settled at frame {at}");
    assert!(tracker.shape_settled());
    tracker.reset();
    assert!(!tracker.shape_settled(), "a reset starts a new hand");

    let tracker = common::tracker(common::params(Method::Combined));
    assert!(tracker.shape_settled(), "the combined fit searches nothing");
}
