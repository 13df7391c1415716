//! Regression: the previous frame's palm, given as the segmentation's hint, sent the hand
//! centre to the forearm's end and lost a hand the frame shows.
//!
//! `cargo xtask synth --seqs 10 --frames 150 --seed 2024 --icvl-poses`, sequence 6, frame 19
//! (held-out set 5 of docs/results.md): the object grown round the hint leaves the growing
//! sphere at the forearm, the hops that find its free end do not cross the missing readings
//! that join the hand to the arm, and the "free end" was the arm's, 496 mm away. The hand
//! sphere cut round it kept 3 033 mm², below `min_area_mm2`, so the tracker found no hand
//! and started again from scratch.

mod common;

use handpose_voxel::{ExtractorParams, HandExtractor, Hint};
use nalgebra::Point3;

#[test]
fn a_hint_keeps_the_hand_centre_off_the_arms_end() {
    let frame = common::held_out_frame(2024, 6, 19);
    let mut ex = HandExtractor::new(ExtractorParams::qvga().check().unwrap());

    let free = ex
        .extract(&frame.depth, None, None)
        .unwrap()
        .map(|h| (h.centre, h.area_mm2));
    let (centre, area) = free.expect("the frame segments without a hint");
    // The refined tracker's palm centre after frame 18 of the same sequence (demo forest),
    // 48 mm behind the hand's surface: the fingers point at the camera.
    let palm = Point3::new(-58.77, 40.91, 292.59);
    let hinted = ex
        .extract(&frame.depth, Some(Hint::Previous(palm)), None)
        .unwrap()
        .map(|h| (h.centre, h.area_mm2));
    let (hinted_centre, hinted_area) =
        hinted.unwrap_or_else(|| panic!("lost: {:?}", ex.last_rejection()));
    eprintln!("hint: {hinted_centre:?}, {hinted_area} mm²; none: {centre:?}, {area} mm²");
    // Measured: centres 12 mm apart, 6 714 mm² without the hint; lost (3 033 mm²) before.
    assert!(
        (hinted_centre - centre).norm() < 20.0,
        "{hinted_centre:?} against {centre:?} without the hint"
    );
    assert!(
        (hinted_area - area).abs() < 0.1 * area,
        "{hinted_area} mm² against {area} mm² without the hint"
    );
}
