//! Forward kinematics against hand-computed cases, and its inverse.

use handpose_model::{Bone, HandModel, HandPose, Joint, JointAngles};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

fn close(a: Point3<f32>, b: Point3<f32>, tol: f32) -> bool {
    (a - b).norm() <= tol
}

#[test]
fn the_mean_model_builds_with_plausible_masses() {
    let m = HandModel::mean();
    assert_eq!(m.bones.len(), 17);
    assert_eq!(m.joints.len(), 16);
    for (i, b) in m.bones.iter().enumerate() {
        assert!(b.mass > 0.0 && b.volume > 0.0, "bone {i}");
        assert!(
            (4..=24).contains(&b.hull.len()),
            "bone {i}: {}",
            b.hull.len()
        );
    }
    // Hand (without forearm) of an adult: about 0.6 % of body mass, 400 g for 70 kg
    // (Clauser et al. 1969). Measured 271 g: the palm hull is thin. The band catches a unit
    // slip (kg, mm³ vs cm³), which would be off by a factor of 1000.
    let hand: f32 = m.bones[1..].iter().map(|b| b.mass).sum();
    assert!((240.0..450.0).contains(&hand), "hand mass {hand} g");
}

#[test]
fn at_rest_every_joint_centre_sits_where_its_anchors_say() {
    let m = HandModel::mean();
    let root = Isometry3::from_parts(
        Translation3::new(10.0, -20.0, 400.0),
        UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1),
    );
    let poses = m.bone_poses(&HandPose::rest(root));
    assert_eq!(poses[Bone::Palm.index()], root);
    for j in Joint::ALL {
        let s = m.joint(j);
        let a = poses[s.parent] * s.anchor_parent;
        let b = poses[s.child] * s.anchor_child;
        assert!(close(a, b, 1e-3), "{j}: {a} vs {b}");
        // At rest the child is oriented as the joint frame in its parent.
        let rel = poses[s.parent].rotation.inverse() * poses[s.child].rotation;
        assert!(rel.angle_to(&s.frame) < 1e-5, "{j}");
    }
}

#[test]
fn a_flat_hand_facing_the_camera_points_its_middle_finger_up_the_image() {
    let m = HandModel::mean();
    let wrist = Point3::new(0.0, 80.0, 500.0);
    let poses = m.bone_poses(&HandPose::facing_camera(wrist));
    // The middle finger has no splay and its knuckle is 0.12 breadths (10.08 mm) radial of
    // the wrist, so its tip is that far right and one hand length (palm 189 * (1 - 0.555) plus
    // finger 189 * 0.555 = 189 mm) up the image from the wrist.
    let tip = m.landmark(
        handpose_model::Landmark::Tip(handpose_model::Finger::Middle),
        &poses,
    );
    assert!(
        close(tip, Point3::new(10.08, 80.0 - 189.0, 500.0), 1e-3),
        "{tip}"
    );
    // The thumb is on the right of the image (+x) and the back of the hand away from the camera.
    let thumb = poses[Bone::ThumbDistal.index()].translation.vector;
    assert!(thumb.x > 30.0, "{thumb}");
    let back = poses[Bone::Palm.index()].rotation * Vector3::y();
    assert!((back - Vector3::z()).norm() < 1e-6);
}

#[test]
fn ninety_degrees_of_pip_flexion_turns_the_middle_phalanx_palmar() {
    let m = HandModel::mean();
    let mut pose = HandPose::rest(Isometry3::identity());
    pose.set_angles(Joint::MiddlePip, 90f32.to_radians(), 0.0, 0.0);
    let poses = m.bone_poses(&pose);
    let l_prox = 0.277 * 189.0;
    let l_mid = 0.170 * 189.0;
    let l_dist = 0.108 * 189.0;
    let mcp = m.joint(Joint::MiddleMcp).anchor_parent;
    // Palm frame = world; the middle finger runs along +z from its knuckle, the PIP bends it
    // towards -y (palmar): DIP at pip - y * l_mid, tip at pip - y * (l_mid + l_dist).
    let pip = mcp + Vector3::z() * l_prox;
    let dip = m.joint_centre(Joint::MiddleDip, &poses);
    assert!(
        close(dip, pip - Vector3::y() * l_mid, 1e-3),
        "{dip} vs {pip}"
    );
    let tip = poses[Bone::MiddleDistal.index()] * m.landmarks.tips[2];
    assert!(
        close(tip, pip - Vector3::y() * (l_mid + l_dist), 1e-3),
        "{tip}"
    );
    // The other fingers did not move.
    let rest = m.bone_poses(&HandPose::rest(Isometry3::identity()));
    for b in [
        Bone::IndexDistal,
        Bone::RingDistal,
        Bone::ThumbDistal,
        Bone::MiddleProximal,
    ] {
        assert_eq!(poses[b.index()], rest[b.index()], "{b}");
    }
}

#[test]
fn pose_from_bone_poses_inverts_forward_kinematics() {
    let m = HandModel::mean();
    let mut pose = HandPose::rest(Isometry3::from_parts(
        Translation3::new(-30.0, 15.0, 350.0),
        UnitQuaternion::from_euler_angles(-1.0, 0.4, 2.5),
    ));
    for (k, j) in Joint::ALL.iter().enumerate() {
        let a = JointAngles::new(0.05 * k as f32, 0.02 * (k % 3) as f32 - 0.02, 0.0);
        pose.set_joint_angles(*j, a);
    }
    let poses = m.bone_poses(&pose);
    let back = m.pose_from_bone_poses(&poses);
    assert_eq!(back.root, pose.root);
    for j in Joint::ALL {
        let (a, b) = (pose.angles(j), back.angles(j));
        assert!(
            (a.flex - b.flex).abs() < 1e-4 && (a.abd - b.abd).abs() < 1e-4,
            "{j}"
        );
    }
    let again = m.bone_poses(&back);
    for i in 0..17 {
        assert!(close(
            Point3::from(again[i].translation.vector),
            Point3::from(poses[i].translation.vector),
            1e-3
        ));
    }
}

#[test]
fn abduction_turns_radially_and_wrist_flexion_swings_the_forearm_palmar() {
    let m = HandModel::mean();
    let rest = m.bone_poses(&HandPose::rest(Isometry3::identity()));
    let mut pose = HandPose::rest(Isometry3::identity());
    pose.set_angles(Joint::IndexMcp, 0.0, 20f32.to_radians(), 0.0);
    pose.set_angles(Joint::Wrist, 30f32.to_radians(), 0.0, 0.0);
    let p = m.bone_poses(&pose);
    let tip = |poses: &[Isometry3<f32>; 17]| poses[Bone::IndexDistal.index()] * m.landmarks.tips[1];
    // The index tip swings towards the thumb (+x) about its knuckle, at the same distance.
    let mcp = m.joint_centre(Joint::IndexMcp, &rest);
    assert!(tip(&p).x > tip(&rest).x + 20.0);
    assert!(((tip(&p) - mcp).norm() - (tip(&rest) - mcp).norm()).abs() < 1e-3);
    // With the palm held still, flexing the wrist by 30 degrees tilts the forearm's far end
    // palmar (-y) by sin(30) x 150 mm = 75 mm: the concave side of a flexed wrist is palmar.
    let far = p[Bone::Forearm.index()] * Point3::origin();
    assert!(
        (far - Point3::new(0.0, -75.0, -150.0 * 30f32.to_radians().cos())).norm() < 1e-2,
        "{far}"
    );
}

#[test]
fn the_intel_model_at_rest_keeps_its_anchors_together() {
    let path =
        handpose_testdata::require_data!("models/intel_hand_tracking_samples/model_hand.json");
    let m = HandModel::from_intel_json(path).unwrap();
    let poses = m.bone_poses(&HandPose::facing_camera(Point3::new(0.0, 50.0, 400.0)));
    for j in Joint::ALL {
        let s = m.joint(j);
        assert!(close(
            poses[s.parent] * s.anchor_parent,
            poses[s.child] * s.anchor_child,
            1e-3
        ));
    }
    // Its middle fingertip is up the image from its wrist, as in the built-in model.
    let tip = poses[Bone::MiddleDistal.index()] * m.landmarks.tips[2];
    assert!(tip.y < 50.0 - 120.0, "{tip}");
}
