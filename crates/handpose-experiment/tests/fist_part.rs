//! Regression: a fist across a depth step from its thumb and forearm was dropped, because the
//! hand centre, found before the parts are joined, slid down the arm and the fist poked out
//! of the sphere round it.
//!
//! `cargo xtask synth --seqs 10 --frames 150 --seed 8080 --icvl-poses`, sequence 3, frame 24
//! (held-out panel B of docs/results.md): the object grown from the seed is the forearm and
//! the thumb; the curled fingers and the palm's back are one part 4 959 mm² across a step. The
//! centre of the object without them lay 68 mm further down the arm than in frame 23, the
//! part left its sphere and was rejected, and with perfect labels the refined fit lost the
//! hand (a fresh start 54 mm off) for 8 frames. A part may now also lie round the previous
//! frame's hand.

mod common;

use handpose_model::Bone;
use handpose_voxel::{ExtractorParams, Hint};
use nalgebra::Point3;

#[test]
fn a_fist_across_a_step_from_its_arm_stays_in_the_mask() {
    let frame = common::held_out_frame(8080, 3, 24);
    // The refined tracker's palm centre after frame 23 of the same sequence (oracle labels).
    let palm = Point3::new(-57.12, -13.06, 398.40);
    // Everything but the forearm and the thumb.
    let fist = |l: u8| {
        let b = l as usize;
        b < Bone::COUNT
            && b != Bone::Forearm.index()
            && Bone::from_index(b).and_then(|b| b.finger()) != Some(handpose_model::Finger::Thumb)
    };
    let shown = frame.labels.labels().iter().filter(|&&l| fist(l)).count();
    let kept =
        |hint: Option<Hint>| common::pixels_kept(&frame, ExtractorParams::qvga(), hint, fist);
    let (hinted, free) = (kept(Some(Hint::Previous(palm))), kept(None));
    eprintln!(
        "palm and fingers: {shown} pixels in the frame, {hinted} kept with the hint, {free} without"
    );
    // Measured: 2 417 of 2 490 with the hint; 66 without it, as with the hint before the
    // change (the centre is the same either way: it lies within 150 mm of the hint).
    assert!(
        hinted as f32 > 0.9 * shown as f32,
        "{hinted} of {shown} kept"
    );
    assert!(
        (free as f32) < 0.1 * shown as f32,
        "{free} of {shown} kept without the hint"
    );
}
