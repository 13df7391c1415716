//! Regression: a tracked frame whose local steps pulled a finger half-way closed (or open) in
//! one frame, into the wrong basin, was kept as long as its data RMS looked ordinary, and the
//! next frames tracked on from there. A digit whose summed flexion jumps by more than
//! `RefineParams::flexion_jump_deg` now tries its other flexions, as a fresh start does.
//!
//! `cargo xtask synth --seqs 10 --frames 150 --seed 4242 --icvl-poses`, sequence 5 (held-out
//! panel A of docs/results.md), its first 8 frames with perfect labels (frame 0 initialised, frames 1–7 tracked).

mod common;

use handpose_model::HandModel;
use handpose_track::{Method, Tracker, TrackerParams};

/// Each frame's mean joint error (mm) over the first `frames` frames.
fn errors(seed: u64, seq: usize, frames: usize, jump: Option<f32>) -> Vec<f32> {
    let mut params = TrackerParams::default();
    params.refine.flexion_jump_deg = jump;
    let params = params.with_method(Method::Refined).check().unwrap();
    let mut tracker = Tracker::without_forest(HandModel::mean(), params).unwrap();
    (0..frames)
        .map(|f| {
            let frame = common::held_out_frame(seed, seq, f);
            let hand = tracker.track_labelled(&frame.depth, &frame.labels).unwrap();
            let k = frame.depth.intrinsics;
            let sum: f32 = hand
                .joints
                .iter()
                .zip(&frame.joints_uvd)
                .map(|(p, t)| (p - k.back_project(t.x, t.y, t.z)).norm())
                .sum();
            sum / hand.joints.len() as f32
        })
        .collect()
}

#[test]
fn a_digit_whose_flexion_jumps_tries_its_other_flexions() {
    let jump = TrackerParams::default().refine.flexion_jump_deg;
    assert!(jump.is_some(), "the trial is on by default");
    // The tracked frames: the first is an initialisation, the same with or without.
    let worst = |v: Vec<f32>| v.into_iter().skip(1).fold(0.0f32, f32::max);
    let (now, before) = (
        worst(errors(4242, 5, 8, jump)),
        worst(errors(4242, 5, 8, None)),
    );
    eprintln!(
        "worst tracked frame's mean joint error: {now:.1} mm with the trial, {before:.1} without"
    );
    // Measured: 5.9 mm with the trial (45°), 28.6 mm without (frames 2-4 fitted 22-29 mm off).
    assert!(now < 10.0 && now < before, "{now} against {before}");
}
