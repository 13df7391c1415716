//! Regression: on a poorly fitted tracked frame the fresh start, which tries every digit's
//! flexions, replaced the track whenever one digit had settled curled where the camera saw it
//! straight (or the reverse), though the rest of the track was right: a jump of the whole hand
//! for one digit. The track now has the same trial first.
//!
//! `cargo xtask synth --seqs 10 --frames 150 --seed 4242 --icvl-poses`, sequence 3 (held-out
//! panel A of docs/results.md), its first 60 frames with perfect labels.
//!
//! With `RefineParams::recover_keep` 0.9 (a poor frame tries a fresh start only when the
//! best nine tenths of its points are poor too; the default is 0.95 since session 22)
//! this sequence keeps its track even without the digits' trial, which is checked too; the
//! trial's own effect is measured with every point deciding (`recover_keep` 1).

mod common;

use handpose_model::HandModel;
use handpose_track::{Method, Status, Tracker, TrackerParams};

/// The frames after the first that (re-)initialised, over the first `frames` frames, with the
/// digits' trial on the track or not, and `keep` as `RefineParams::recover_keep`.
fn reinitialised(seed: u64, seq: usize, frames: usize, digits: bool, keep: f32) -> Vec<usize> {
    let mut params = TrackerParams::default();
    params.refine.recover_digits = digits;
    params.refine.recover_keep = keep;
    let params = params.with_method(Method::Refined).check().unwrap();
    let mut tracker = Tracker::without_forest(HandModel::mean(), params).unwrap();
    (0..frames)
        .filter(|&f| {
            let frame = common::held_out_frame(seed, seq, f);
            let hand = tracker.track_labelled(&frame.depth, &frame.labels).unwrap();
            f > 0 && matches!(hand.status, Status::Initialised | Status::Recovered)
        })
        .collect()
}

#[test]
fn a_poor_frame_tries_the_digits_on_its_track_before_a_fresh_start_replaces_it() {
    let (now, before) = (
        reinitialised(4242, 3, 60, true, 1.0),
        reinitialised(4242, 3, 60, false, 1.0),
    );
    let kept = reinitialised(4242, 3, 60, false, 0.9);
    eprintln!(
        "re-initialised at frames {now:?} with the digits' trial, {before:?} without, \
         {kept:?} without it when the best nine tenths decide"
    );
    // Measured: none with the trial; frames 2 and 50 without; none without the trial when the
    // best nine tenths of the points decide the fresh start.
    assert!(
        now.len() <= 1 && now.len() < before.len(),
        "{now:?} against {before:?}"
    );
    assert!(kept.len() < before.len(), "{kept:?} against {before:?}");
}
