//! Regression: a large hand's palm and fingers, one part across a depth step from its thumb
//! and forearm, were dropped because a fingertip lay just beyond the sphere round where the
//! hand was in the previous frame.
//!
//! `cargo xtask synth --seqs 10 --frames 150 --seed 999 --icvl-poses`, sequence 9, frame 112
//! (held-out panel A of docs/results.md): the object grown from the seed is the thumb, held
//! in front of the palm, and the forearm; the palm and the four fingers behind it are one part
//! across the step. Its farthest fingertip lay 151 mm from the previous frame's fitted palm
//! (the hint), 1 mm beyond the sphere a part had to stay in, so the part was rejected and the
//! refined fit, left with thumb and arm, lost the hand for 17 frames. The sphere round the
//! hint now also allows for the hand's motion since (`hint_motion_mm`).

mod common;

use handpose_model::{Bone, Finger};
use handpose_voxel::{ExtractorParams, Hint};
use nalgebra::Point3;

#[test]
fn a_hand_that_moved_keeps_its_fingers_across_a_step() {
    let frame = common::held_out_frame(999, 9, 112);
    // The refined tracker's palm centre after frame 111 of the same sequence (demo forest).
    let palm = Point3::new(41.05, -11.01, 301.42);
    // Everything but the forearm and the thumb.
    let behind = |l: u8| {
        let b = l as usize;
        b < Bone::COUNT
            && b != Bone::Forearm.index()
            && Bone::from_index(b).and_then(|b| b.finger()) != Some(Finger::Thumb)
    };
    let shown = frame.labels.labels().iter().filter(|&&l| behind(l)).count();
    let kept = |hint_motion_mm: f32| {
        let params = ExtractorParams {
            hint_motion_mm,
            ..ExtractorParams::qvga()
        };
        common::pixels_kept(&frame, params, Some(Hint::Previous(palm)), behind)
    };
    let (now, before) = (kept(ExtractorParams::qvga().hint_motion_mm), kept(0.0));
    eprintln!("palm and fingers: {shown} pixels in the frame, {now} kept, {before} before");
    // Measured: 5 058 of 6 457 kept, 693 without the allowance (the thumb's edge of the palm,
    // which the object reaches). The rest of the fingertips lie beyond the hand sphere round
    // the centre, which is found on the object before the part joins.
    assert!(
        (before as f32) < 0.2 * shown as f32,
        "{before} of {shown} kept without the allowance"
    );
    assert!(now as f32 > 0.7 * shown as f32, "{now} of {shown} kept");
}
