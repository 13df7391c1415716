//! Joint limits (clamping, checks) and hand sizes (scaling, finger lengths).

use handpose_model::{Bone, Error, Finger, HandDimensions, HandModel, HandPose, Joint, Landmark};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// The built-in model and Intel's; without the data, the built-in one alone (the skip of the
/// Intel part is printed).
fn models() -> Vec<HandModel> {
    let intel = handpose_testdata::require("models/intel_hand_tracking_samples/model_hand.json");
    std::iter::once(HandModel::mean())
        .chain(intel.map(|path| HandModel::from_intel_json(path).unwrap()))
        .collect()
}

#[test]
fn clamping_any_pose_lands_within_the_limits_and_is_idempotent() {
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    for m in models() {
        for _ in 0..500 {
            let mut pose = HandPose::rest(Isometry3::identity());
            for j in Joint::ALL {
                // Arbitrary rotations, not only angle triples.
                let axis = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0f32),
                );
                let angle = rng.random_range(-3.0..3.0f32);
                pose.joints[j.index()] = UnitQuaternion::from_scaled_axis(axis.normalize() * angle);
            }
            m.clamp_to_limits(&mut pose);
            assert!(
                m.within_limits(&pose, 1e-5),
                "{:?}",
                m.limit_violations(&pose, 1e-5)
            );
            assert!(m.limit_excess(&pose) <= 1e-5);
            let before = pose.clone();
            m.clamp_to_limits(&mut pose);
            for j in 0..16 {
                assert!(before.joints[j].angle_to(&pose.joints[j]) < 1e-5);
            }
        }
    }
}

#[test]
fn limits_are_reached_exactly_and_exceeded_poses_are_flagged() {
    let m = HandModel::mean();
    let mut pose = HandPose::rest(Isometry3::identity());
    pose.set_angles(Joint::IndexPip, 3.0, 0.0, 0.0);
    assert!(!m.within_limits(&pose, 1e-4));
    assert_eq!(m.limit_violations(&pose, 1e-4)[0].0, Joint::IndexPip);
    assert!((m.limit_excess(&pose) - (3.0 - 100f32.to_radians())).abs() < 1e-4);
    m.clamp_to_limits(&mut pose);
    let a = pose.angles(Joint::IndexPip);
    assert!((a.flex - 100f32.to_radians()).abs() < 1e-5, "{a:?}");
    // Locked axes clamp to zero: the PIP cannot abduct, no joint can twist.
    pose.set_angles(Joint::MiddlePip, 0.5, 0.3, 0.2);
    m.clamp_to_limits(&mut pose);
    let a = pose.angles(Joint::MiddlePip);
    assert!((a.flex - 0.5).abs() < 1e-5 && a.abd.abs() < 1e-6 && a.twist.abs() < 1e-6);
    // The rest pose is within the limits of both models.
    for m in models() {
        assert!(m.within_limits(&HandPose::rest(Isometry3::identity()), 0.0));
    }
}

#[test]
fn the_reference_limits_are_those_of_the_table() {
    let m = HandModel::mean();
    let deg = |j: Joint| {
        let l = m.joint(j).limits;
        (l.min.map(f32::to_degrees), l.max.map(f32::to_degrees))
    };
    let near = |a: [f32; 3], b: [f32; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-3);
    let (lo, hi) = deg(Joint::Wrist);
    assert!(near(lo, [-70.0, -20.0, 0.0]) && near(hi, [70.0, 30.0, 0.0]));
    let (lo, hi) = deg(Joint::PinkyMcp);
    assert!(near(lo, [-5.0, -30.0, 0.0]) && near(hi, [100.0, 10.0, 0.0]));
    let (lo, hi) = deg(Joint::RingDip);
    assert!(near(lo, [-5.0, 0.0, 0.0]) && near(hi, [90.0, 0.0, 0.0]));
    let (lo, hi) = deg(Joint::ThumbIp);
    assert!(near(lo, [0.0, 0.0, 0.0]) && near(hi, [80.0, 0.0, 0.0]));
}

fn middle_tip_from_wrist(m: &HandModel) -> f32 {
    let poses = m.bone_poses(&HandPose::rest(Isometry3::identity()));
    let tip = m.landmark(Landmark::Tip(Finger::Middle), &poses);
    (tip - m.joint_centre(Joint::Wrist, &poses)).z
}

#[test]
fn scaling_changes_length_breadth_and_mass_as_asked() {
    let m = HandModel::mean();
    assert!((middle_tip_from_wrist(&m) - 189.0).abs() < 1e-3);
    let s = m.scaled(1.1, 0.9).unwrap();
    assert!((middle_tip_from_wrist(&s) - 1.1 * 189.0).abs() < 1e-3);
    let width = |m: &HandModel| {
        let h = &m.bone(Bone::Palm).hull;
        h.iter().map(|p| p.x).fold(f32::MIN, f32::max)
            - h.iter().map(|p| p.x).fold(f32::MAX, f32::min)
    };
    assert!((width(&s) - 0.9 * width(&m)).abs() < 1e-3);
    // Volume scales by length x breadth x thickness(= breadth).
    assert!((s.total_mass() / m.total_mass() - 1.1 * 0.81).abs() < 1e-4);
    // The same from dimensions directly.
    let d = HandModel::from_dimensions(&HandDimensions {
        length: 1.1 * 189.0,
        ..HandDimensions::MEAN
    })
    .unwrap();
    assert!((middle_tip_from_wrist(&d) - 1.1 * 189.0).abs() < 1e-3);
    assert!(matches!(m.scaled(0.0, 1.0), Err(Error::Value { .. })));
    let bad = HandDimensions {
        breadth: -3.0,
        ..HandDimensions::MEAN
    };
    assert!(matches!(
        HandModel::from_dimensions(&bad),
        Err(Error::Value { .. })
    ));
}

#[test]
fn a_longer_index_moves_only_the_index_tip() {
    let m = HandModel::mean();
    let l = m.with_finger_lengths([1.0, 1.2, 1.0, 1.0, 1.0]).unwrap();
    let rest = HandPose::rest(Isometry3::identity());
    let (a, b) = (m.bone_poses(&rest), l.bone_poses(&rest));
    let tip = |m: &HandModel, p, f| m.landmark(Landmark::Tip(f), p);
    // Index MCP to tip: (0.265 + 0.143 + 0.097) * 189 = 95.4 mm, 20 % longer = +19.1 mm.
    let grow = (tip(&l, &b, Finger::Index) - m.joint_centre(Joint::IndexMcp, &a)).norm()
        - (tip(&m, &a, Finger::Index) - m.joint_centre(Joint::IndexMcp, &a)).norm();
    assert!((grow - 0.2 * 0.505 * 189.0).abs() < 1e-2, "{grow}");
    for f in [Finger::Thumb, Finger::Middle, Finger::Ring, Finger::Pinky] {
        assert!((tip(&l, &b, f) - tip(&m, &a, f)).norm() < 1e-4, "{f}");
    }
}
