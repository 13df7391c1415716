//! The real frames in `shared/data`: NYU (Kinect 1), BigHand (SR300) and the SR305
//! recordings. None has a hand mask, so the checks are that the hand is found, that its size
//! is a hand's, and (NYU, whose ground truth is stored) that it is where the joints are.

mod common;

use common::frames;
use handpose_depth::labels::read_joint_file;
use handpose_depth::{DepthFrame, Intrinsics};
use handpose_testdata::require_data;
use handpose_voxel::{ExtractorParams, Hand, HandExtractor, Hint};
use nalgebra::Point3;

fn extractor(f: &DepthFrame) -> HandExtractor {
    HandExtractor::new(
        ExtractorParams::for_size(f.width(), f.height())
            .check()
            .unwrap(),
    )
}

/// A hand (with up to 50 mm of forearm) spans 100–300 mm along its longest axis, covers
/// 5,000–40,000 mm², and with 4 mm voxels keeps 400–4,000 points; every value finite.
fn assert_plausible(name: &str, hand: &Hand) {
    let e = hand.bounds.extent();
    let longest = e.x.max(e.y).max(e.z);
    println!(
        "{name}: {} px, {} voxels, area {:.0} mm², cut {:.0} mm, extent {:.0}x{:.0}x{:.0} mm, centre ({:.0}, {:.0}, {:.0})",
        hand.pixel_count(),
        hand.points.len(),
        hand.area_mm2,
        hand.cut_mm,
        e.x,
        e.y,
        e.z,
        hand.centre.x,
        hand.centre.y,
        hand.centre.z
    );
    assert!((100.0..=300.0).contains(&longest), "{name}: extent {e:?}");
    assert!(
        (5000.0..=40000.0).contains(&hand.area_mm2),
        "{name}: area {}",
        hand.area_mm2
    );
    assert!(
        (400..=4000).contains(&hand.points.len()),
        "{name}: {} voxels",
        hand.points.len()
    );
    assert!(
        hand.points
            .iter()
            .chain(hand.cloud)
            .all(|p| p.coords.iter().all(|v| v.is_finite())),
        "{name}: non-finite point"
    );
}

#[test]
fn nyu_hand_is_found_where_its_ground_truth_joints_are() {
    require_data!("nyu");
    let f = frames::nyu();
    let mut ex = extractor(&f);
    let gt = read_joint_file(
        frames::data_dir().join("nyu/groundtruth/nyu_test_groundtruth_label.txt"),
        14,
    )
    .unwrap();
    let joints = &gt[0].joints;
    let k = Intrinsics::NYU;
    let hand = ex.extract(&f, None, None).unwrap().expect("NYU: no hand");
    assert_plausible("nyu", &hand);
    let inside = joints.iter().filter(|j| hand.contains(j.x, j.y)).count();
    let mean = Point3::from(
        joints
            .iter()
            .map(|j| k.uvd_to_xyz(j).coords)
            .sum::<nalgebra::Vector3<f32>>()
            / 14.0,
    );
    let off = (hand.centre - mean).norm();
    println!(
        "nyu: {inside}/14 ground-truth joints inside the mask, centre {off:.1} mm from their mean"
    );
    // Measured: 14/14 inside, centre 11.6 mm from the joints' mean (the sphere centre sits
    // lower than the joints' mean: it includes the wrist, the joints are mostly fingers).
    assert!(inside >= 13, "{inside}/14 joints in the mask");
    assert!(off < 30.0, "centre {off} mm from the joints' mean");

    // With the joints' mean as a dataset centre the same pixels are found, to within a few
    // percent (only the sphere moves).
    let n_free = hand.pixel_count();
    let hint = Hint::CentreUvd(k.xyz_to_uvd(&mean));
    let hinted = ex
        .extract(&f, Some(hint), None)
        .unwrap()
        .expect("NYU with hint");
    let inside = joints.iter().filter(|j| hinted.contains(j.x, j.y)).count();
    let ratio = hinted.pixel_count() as f64 / n_free as f64;
    println!(
        "nyu with centre hint: {} px ({ratio:.3} of free), {inside}/14 joints inside",
        hinted.pixel_count()
    );
    assert!(
        inside >= 13 && (0.8..1.25).contains(&ratio),
        "{inside} {ratio}"
    );
}

#[test]
fn bighand_hand_not_elbow_is_found() {
    require_data!("hands2017");
    let f = frames::bighand();
    let mut ex = extractor(&f);
    let hand = ex
        .extract(&f, None, None)
        .unwrap()
        .expect("BigHand: no hand");
    assert_plausible("bighand", &hand);
    // The arm runs from the elbow (row ~450) to the V-sign's fingertips (row ~110), all at
    // 560–600 mm: the nearest pixel is mid-forearm, so only the free-end search finds the
    // hand. Measured: centre at row 181.
    let v = Intrinsics::BIGHAND.project(&hand.centre).y;
    println!("bighand: centre at row {v:.0}");
    assert!((130.0..240.0).contains(&v), "centre row {v}");
}

#[test]
fn every_sr305_frame_has_a_hand_of_plausible_size() {
    require_data!("sr305_ondris");
    let all = frames::sr305();
    // SOURCES.md lists 20 frames; 19 are stored (231615/120.png is missing).
    assert!(all.len() >= 19, "{} SR305 frames", all.len());
    let mut ex = extractor(&all[0].1);
    for (name, f) in &all {
        if ex.extract(f, None, None).unwrap().is_none() {
            panic!("{name}: no hand ({:?})", ex.last_rejection());
        }
        let hand = ex.extract(f, None, None).unwrap().unwrap();
        assert_plausible(name, &hand);
    }
}

#[test]
fn real_frames_are_segmented_deterministically() {
    require_data!("nyu");
    require_data!("hands2017");
    let f = frames::nyu();
    let mut a = extractor(&f);
    let mut b = extractor(&f);
    let ha = a.extract(&f, None, None).unwrap().unwrap().to_owned_hand();
    let hb = b
        .extract(&frames::bighand(), None, None)
        .unwrap()
        .unwrap()
        .points
        .len();
    assert!(hb > 0);
    let hb = b.extract(&f, None, None).unwrap().unwrap();
    assert_eq!(ha.points, hb.points);
    assert_eq!(ha.pixels, hb.pixels);
    assert_eq!(ha.mask, hb.mask);
    assert_eq!(&ha.masked_depth, hb.masked_depth);
    assert_eq!(ha, hb.to_owned_hand());
    assert_eq!(ha.contains(330.0, 200.0), hb.contains(330.0, 200.0));
}

#[test]
fn sr305_sequences_track_with_the_previous_centre_as_hint() {
    require_data!("sr305_ondris");
    let all = frames::sr305();
    let mut free = extractor(&all[0].1);
    let mut tracked = extractor(&all[0].1);
    let mut hint = None;
    let mut worst = 0.0f32;
    for (name, f) in &all {
        let want = free.extract(f, None, None).unwrap().expect("free").centre;
        let got = tracked
            .extract(f, hint, None)
            .unwrap()
            .unwrap_or_else(|| panic!("{name}: lost"));
        let off = (got.centre - want).norm();
        worst = worst.max(off);
        hint = Some(Hint::Previous(got.centre));
    }
    // Measured: worst 7.7 mm. The hint only restricts where the seed and the object are
    // looked for (the hand moves less than 150 mm between these frames, 20 apart); the
    // object grown inside the 300 mm sphere around the hint rather than around the nearest
    // pixel has its roots elsewhere, which moves the free end a little.
    println!("sr305 tracking: worst centre difference {worst:.1} mm");
    assert!(worst < 20.0, "{worst} mm");
}
