//! Regression: two fingers side by side, cut off from the hand by a depth step, were
//! dropped as one part too large to be a finger.
//!
//! `cargo xtask synth --seqs 10 --frames 150 --seed 4711 --icvl-poses`, sequence 2, frame 95
//! (a 208 mm hand, index and middle finger stretched towards the camera and touching): the
//! edge dropout leaves the two fingers joined to the palm only across a depth step, so they
//! are reached as a part, and the part they make together covers more than the 4 000 mm²
//! that was the largest a part could be. Both fingers vanished from the mask; with perfect
//! labels the refined fit then had to guess them, its data RMS rose from 1.5 to 4.2 mm, and
//! a fresh start replaced the track with a pose 44 mm off.

mod common;

use handpose_model::{Bone, Finger};
use handpose_voxel::{ExtractorParams, Hint};
use nalgebra::Point3;

#[test]
fn two_touching_fingers_across_a_step_stay_in_the_mask() {
    let frame = common::held_out_frame(4711, 2, 95);
    // The refined tracker's palm centre after frame 94 of the same sequence (oracle labels).
    let palm = Point3::new(-14.60, -5.78, 405.34);
    let bones: Vec<u8> = [Finger::Index, Finger::Middle]
        .into_iter()
        .flat_map(|f| (0..3).filter_map(move |s| Bone::of_finger(f, s)))
        .map(|b| b.index() as u8)
        .collect();
    let shown = frame
        .labels
        .labels()
        .iter()
        .filter(|l| bones.contains(l))
        .count();
    let kept = |max_part_area_mm2: f32| {
        let params = ExtractorParams {
            max_part_area_mm2,
            ..ExtractorParams::qvga()
        };
        common::pixels_kept(&frame, params, Some(Hint::Previous(palm)), |l| {
            bones.contains(&l)
        })
    };
    let (now, before) = (
        kept(ExtractorParams::qvga().max_part_area_mm2),
        kept(4000.0),
    );
    eprintln!(
        "index and middle pixels: {shown} in the frame, {now} kept, {before} with a 4 000 mm² cap"
    );
    assert!(now as f32 > 0.8 * shown as f32, "{now} of {shown} kept");
    assert!(
        (before as f32) < 0.5 * shown as f32,
        "{before} of {shown} kept before"
    );
}
