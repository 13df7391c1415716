//! Regression: a hand lost while the refined fit's digit search ran (frames 40-60 of a new
//! hand) and found again elsewhere was reported at the lost hand's old pose: the fresh start
//! went to the tracker's refiner while the search's refiners, still speaking for the tracker,
//! had not seen the new frame. Measured on this sequence: 166.3 mm mean joint error on the
//! frame the hand is found again before the fix, 1.7 mm after; the bound, 15 mm, is far from
//! both.

mod common;

use handpose_depth::DepthFrame;
use handpose_track::{Method, Status};

#[test]
fn a_hand_found_again_during_the_digit_search_is_reported_where_it_is() {
    let frames = 120;
    let mut hand = common::Hand::new(frames);
    let mut tracker = common::tracker(common::params(Method::Refined));
    // 45 frames: the size search (40) is over, the digit search's first round runs.
    for f in 0..45 {
        let frame = hand.frame(f);
        tracker.track_labelled(&frame.depth, &frame.labels).unwrap();
    }
    let like = hand.frame(45);
    let (w, h, k) = (
        like.depth.width(),
        like.depth.height(),
        like.depth.intrinsics,
    );
    let empty = DepthFrame::new(w, h, vec![0; (w * h) as usize], k).unwrap();
    let lost = tracker.track_labelled(&empty, &like.labels);
    assert!(lost.is_ok_and(|h| h.status == Status::NoHand));
    // The hand comes back at the sequence's last frame, far from where it was lost.
    let back = hand.frame(frames - 1);
    let out = tracker.track_labelled(&back.depth, &back.labels).unwrap();
    assert_eq!(out.status, Status::Initialised);
    let error = out
        .joints
        .iter()
        .zip(&back.joints_uvd)
        .map(|(j, t)| nalgebra::distance(j, &k.back_project(t.x, t.y, t.z)))
        .sum::<f32>()
        / 16.0;
    eprintln!("mean joint error on the frame the hand is found again: {error:.1} mm");
    assert!(error < 15.0, "{error:.1} mm");
}
