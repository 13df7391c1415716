//! Regression: a poorly fitted tracked frame went straight to a fresh start, and the start
//! replaced the track on most such frames; more steps from where the track was usually fit
//! the hand as well, with no jump.
//!
//! `cargo xtask synth --seqs 10 --frames 150 --seed 4711 --icvl-poses`, sequence 2 (held-out
//! panel B of docs/results.md), its first 20 frames with perfect labels: a fast hand whose
//! tracked frames fell short of it every few frames, and a fresh start won each time.
//!
//! With `RefineParams::recover_keep` 0.9 (a poor frame tries a fresh start only when the
//! best nine tenths of its points are poor too; the default is 0.95 since session 22)
//! this sequence keeps its track even without the extra steps, which is checked too; their
//! own effect is measured with every point deciding (`recover_keep` 1).

mod common;

use handpose_model::HandModel;
use handpose_track::{Method, Status, Tracker, TrackerParams};

/// Re-initialisations over the first `frames` frames, with `extra` more steps on a poor frame
/// and `keep` as `RefineParams::recover_keep`.
fn reinitialisations(seed: u64, seq: usize, frames: usize, extra: usize, keep: f32) -> usize {
    let mut params = TrackerParams::default();
    params.refine.recover_extra_iterations = extra;
    params.refine.recover_keep = keep;
    let params = params.with_method(Method::Refined).check().unwrap();
    let mut tracker = Tracker::without_forest(HandModel::mean(), params).unwrap();
    let mut count = 0;
    for f in 0..frames {
        let frame = common::held_out_frame(seed, seq, f);
        let hand = tracker.track_labelled(&frame.depth, &frame.labels).unwrap();
        if f > 0 && matches!(hand.status, Status::Initialised | Status::Recovered) {
            count += 1;
        }
    }
    count
}

#[test]
fn a_poor_frame_takes_more_steps_before_a_fresh_start_replaces_the_track() {
    let extra = TrackerParams::default().refine.recover_extra_iterations;
    let (now, before) = (
        reinitialisations(4711, 2, 20, extra, 1.0),
        reinitialisations(4711, 2, 20, 0, 1.0),
    );
    let kept = reinitialisations(4711, 2, 20, 0, 0.9);
    eprintln!(
        "re-initialisations in 20 frames: {now} with {extra} more steps, {before} without, \
         {kept} without them when the best nine tenths decide"
    );
    // Measured: 4 with 10 more steps, 5 without (8 when the bug was found); 0 without them
    // when the best nine tenths of the points decide the fresh start.
    assert!(now <= 5 && now < before, "{now} against {before}");
    assert!(kept < before, "{kept} against {before}");
}
