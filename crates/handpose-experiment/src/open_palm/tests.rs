//! The measurement on constructed hands: the model rendered into its own mask, curled, moved
//! off its mask, seen from behind; and the frame reader's errors.

use super::*;
use handpose_depth::io::write_depth_png;
use handpose_fit::FitResidual;
use handpose_model::{Bone, HandPose, Joint};
use handpose_synth::render::Renderer;
use handpose_track::StageTimings;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

const K: Intrinsics = Intrinsics::SR305;

/// `pose` of the mean hand at `scale` as the tracker would report it.
fn tracked(pose: &HandPose, scale: f32) -> TrackedHand {
    let model = HandModel::mean().scaled(scale, scale).unwrap();
    let poses = model.bone_poses(pose);
    let joints = model.icvl_joints(&poses);
    TrackedHand {
        status: Status::Tracked,
        rejection: None,
        bone_poses: poses,
        pose: pose.clone(),
        centroids: model.bone_centroids(&poses),
        joints,
        joints_uvd: joints.map(|p| K.xyz_to_uvd(&p)),
        residual: FitResidual::default(),
        scale,
        voxels: 0,
        constraints: 0,
        steps: 0,
        timings: StageTimings::default(),
    }
}

/// The hand's mask as the renderer draws it (forearm left out, as the segmentation cuts it),
/// every bone moved by `shift` (camera frame, mm).
fn mask(hand: &TrackedHand, shift: Vector3<f32>) -> DepthFrame {
    let model = HandModel::mean().scaled(hand.scale, hand.scale).unwrap();
    let mut r = Renderer::new(640, 480, K);
    r.clear(None, 2000.0);
    for b in Bone::ALL.into_iter().skip(1) {
        let pose = Translation3::from(shift) * hand.bone_poses[b.index()];
        r.draw(model.bone(b), &pose, b.index() as u8);
    }
    r.to_images().0
}

/// A right hand facing the camera 45 cm away, its palm's centre near the image centre.
fn open_hand() -> HandPose {
    HandPose::facing_camera(Point3::new(0.0, 60.0, 450.0))
}

fn curl(pose: &mut HandPose) {
    for f in &Finger::ALL[1..] {
        for (j, deg) in f.joints().into_iter().zip([60.0f32, 80.0, 40.0]) {
            pose.set_angles(j, deg.to_radians(), 0.0, 0.0);
        }
    }
    pose.set_angles(Joint::ThumbCmc, 10f32.to_radians(), 0.0, 0.0);
    pose.set_angles(Joint::ThumbMcp, 40f32.to_radians(), 0.0, 0.0);
    pose.set_angles(Joint::ThumbIp, 60f32.to_radians(), 0.0, 0.0);
}

fn frame(name: &str, hand: &TrackedHand, mask: &DepthFrame) -> PalmFrame {
    let check = OpenPalmCheck::new(&HandModel::mean(), DEFAULT_SPACING_MM).unwrap();
    PalmFrame {
        name: name.into(),
        status: hand.status,
        fingers: Some(check.measure(hand, mask, &K)),
    }
}

#[test]
fn the_open_hand_in_its_own_mask_is_all_inside_and_straight() {
    for scale in [1.0, 0.9] {
        let hand = tracked(&open_hand(), scale);
        let f = frame("open", &hand, &mask(&hand, Vector3::zeros()));
        let fingers = f.fingers.unwrap();
        for g in &fingers {
            assert!(g.visible > 100, "{g:?}");
            assert!(g.flexion_deg.abs() < 1e-3, "{g:?}");
        }
        let inside = f.inside_fraction().unwrap();
        eprintln!("scale {scale}: {inside:.4} inside, {} visible", f.visible());
        assert!(inside > 0.99, "scale {scale}: {inside}");
        assert!(f.straight(GOAL_FLEXION_DEG));
    }
}

#[test]
fn a_curled_hand_is_not_straight() {
    let mut pose = open_hand();
    curl(&mut pose);
    let hand = tracked(&pose, 1.0);
    let f = frame("curled", &hand, &mask(&hand, Vector3::zeros()));
    let fingers = f.fingers.unwrap();
    assert!((fingers[0].flexion_deg - 110.0).abs() < 0.01, "{fingers:?}");
    for g in &fingers[1..] {
        assert!((g.flexion_deg - 180.0).abs() < 0.01, "{g:?}");
    }
    assert!(!f.straight(GOAL_FLEXION_DEG));
    assert!(f.max_flexion_deg().unwrap() > GOAL_FLEXION_DEG);
    // Curled or not, the model drawn into its own mask lies inside it.
    assert!(
        f.inside_fraction().unwrap() > 0.98,
        "{:?}",
        f.inside_fraction()
    );
}

#[test]
fn fingers_longer_than_the_mask_stick_out_of_it() {
    let hand = tracked(&open_hand(), 1.0);
    // The mask 30 mm towards the wrist: every finger's last 30 mm are off the hand.
    let f = frame("moved", &hand, &mask(&hand, Vector3::new(0.0, 30.0, 0.0)));
    let inside = f.inside_fraction().unwrap();
    eprintln!("mask 30 mm short: {inside:.3} inside");
    assert!(inside < 0.8, "{inside}");
    let report = OpenPalmReport {
        method: Method::Refined,
        frames: vec![f],
    };
    assert!(!report.meets_goal());
    assert_eq!(report.straight_frames(GOAL_FLEXION_DEG), 1);
}

#[test]
fn the_back_of_a_fist_hides_the_curled_fingers() {
    let back = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -std::f32::consts::FRAC_PI_2);
    let mut pose = HandPose::rest(Isometry3::from_parts(
        // Fingers down the image from a wrist above its centre.
        Translation3::new(0.0, -60.0, 450.0),
        back,
    ));
    for f in &Finger::ALL[1..] {
        for (j, deg) in f.joints().into_iter().zip([90.0f32, 100.0, 80.0]) {
            pose.set_angles(j, deg.to_radians(), 0.0, 0.0);
        }
    }
    let hand = tracked(&pose, 1.0);
    let check = OpenPalmCheck::new(&HandModel::mean(), DEFAULT_SPACING_MM).unwrap();
    let fingers = check.measure(&hand, &mask(&hand, Vector3::zeros()), &K);
    // What the faces alone would show, without the other bones in the way.
    for g in &fingers[1..] {
        let facing: usize = g
            .finger
            .bones()
            .iter()
            .map(|&b| {
                let pose = &hand.bone_poses[b.index()];
                check
                    .surface
                    .points(b)
                    .iter()
                    .filter(|sp| (pose.rotation * sp.normal).dot(&(pose * sp.point).coords) < 0.0)
                    .count()
            })
            .sum();
        eprintln!("{}: {} visible of {facing} facing", g.finger, g.visible);
        assert!(g.visible * 2 < facing, "{g:?}, {facing} facing");
    }
}

#[test]
fn a_hand_not_found_fails_the_flexion_criterion_and_adds_no_points() {
    let hand = tracked(&open_hand(), 1.0);
    let found = frame("found", &hand, &mask(&hand, Vector3::zeros()));
    let lost = PalmFrame {
        name: "lost".into(),
        status: Status::NoHand,
        fingers: None,
    };
    assert!(!lost.straight(GOAL_FLEXION_DEG));
    assert_eq!(lost.inside_fraction(), None);
    let report = OpenPalmReport {
        method: Method::Combined,
        frames: vec![found.clone(), lost],
    };
    assert_eq!(report.inside_fraction(), found.inside_fraction());
    assert_eq!(report.straight_frames(GOAL_FLEXION_DEG), 1);
}

#[test]
fn a_spacing_below_a_tenth_of_a_millimetre_is_refused() {
    for s in [0.0, -1.0, f32::NAN, 0.05] {
        let e = OpenPalmCheck::new(&HandModel::mean(), s).unwrap_err();
        assert!(e.to_string().contains("spacing_mm"), "{e}");
    }
}

#[test]
fn frames_are_read_in_numerical_order_and_bad_files_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let f = DepthFrame::new(4, 2, vec![8; 8], K).unwrap();
    for n in ["100", "30", "5"] {
        write_depth_png(dir.path().join(format!("{n}.png")), &f).unwrap();
    }
    std::fs::write(dir.path().join("notes.png"), b"not a frame").unwrap();
    let frames = numbered_frames(dir.path(), &K, DepthUnit::SR305).unwrap();
    let names: Vec<&str> = frames.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["5", "30", "100"]);
    assert_eq!(frames[0].1.depth()[0], 1, "8 eighths of a mm are 1 mm");

    std::fs::write(dir.path().join("7.png"), b"not a png").unwrap();
    let e = numbered_frames(dir.path(), &K, DepthUnit::SR305).unwrap_err();
    assert!(e.to_string().contains("7.png"), "{e}");

    let missing = dir.path().join("missing");
    let e = numbered_frames(&missing, &K, DepthUnit::SR305).unwrap_err();
    assert!(e.to_string().contains("missing"), "{e}");

    let empty = tempfile::tempdir().unwrap();
    let e = numbered_frames(empty.path(), &K, DepthUnit::SR305).unwrap_err();
    assert!(e.to_string().contains("no numbered depth PNGs"), "{e}");
}
