//! The benchmark joint maps: consistency with the model and with the real ground truth.

use handpose_depth::{Dataset, Intrinsics, labels::read_joint_file};
use handpose_model::{
    Bone, Finger, HandModel, HandPose, Joint, JointAngles, Landmark, benchmark_joint_names,
    icvl_bone_points,
};
use handpose_testdata::require_data;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};

const ICVL_GT: &str = "icvl/groundtruth";

fn median(mut v: Vec<f32>) -> f32 {
    v.sort_by(f32::total_cmp);
    v[v.len() / 2]
}

#[test]
fn each_benchmark_gets_its_joint_count_and_names() {
    let m = HandModel::mean();
    let poses = m.bone_poses(&HandPose::facing_camera(Point3::new(0.0, 60.0, 400.0)));
    for d in [Dataset::Icvl, Dataset::Nyu, Dataset::Msra] {
        let j = m.benchmark_joints(&poses, d);
        assert_eq!(j.len(), d.joint_count(), "{d}");
        assert_eq!(benchmark_joint_names(d).len(), d.joint_count(), "{d}");
        // All distinct points.
        for a in 0..j.len() {
            for b in a + 1..j.len() {
                assert!((j[a] - j[b]).norm() > 3.0, "{d}: {a} and {b} coincide");
            }
        }
    }
    let msra = m.msra_joints(&poses);
    assert!(
        (msra[0] - Point3::new(0.0, 60.0, 400.0)).norm() < 1e-3,
        "wrist"
    );
    assert_eq!(msra[4], m.landmark(Landmark::Tip(Finger::Index), &poses));
    let nyu = m.nyu_joints(&poses);
    // NYU's F1 is the little finger: its tip is the one farthest from the thumb tip.
    assert!((nyu[0] - nyu[8]).norm() > (nyu[6] - nyu[8]).norm());
    // In the camera-facing rest pose the radial wrist point (PALM_2) is right of the ulnar.
    assert!(nyu[12].x > nyu[11].x);
}

#[test]
fn landmarks_follow_the_bones_they_ride_on() {
    let m = HandModel::mean();
    let mut pose = HandPose::rest(Isometry3::identity());
    pose.set_angles(Joint::IndexDip, 1.0, 0.0, 0.0);
    let a = m.bone_poses(&HandPose::rest(Isometry3::identity()));
    let b = m.bone_poses(&pose);
    let tip = Landmark::Tip(Finger::Index);
    // The DIP itself does not move; the tip swings about it on a circle.
    let dip_a = m.joint_centre(Joint::IndexDip, &a);
    assert!((dip_a - m.joint_centre(Joint::IndexDip, &b)).norm() < 1e-3);
    let (ra, rb) = (
        (m.landmark(tip, &a) - dip_a).norm(),
        (m.landmark(tip, &b) - dip_a).norm(),
    );
    assert!((ra - rb).abs() < 1e-3);
    assert!((m.landmark(tip, &a) - m.landmark(tip, &b)).norm() > 10.0);
}

/// ICVL's 16 joints in 3D (mm), all 1596 test frames (the tests check first that they are
/// there: `require_data!`).
fn icvl_ground_truth() -> Vec<[Point3<f32>; 16]> {
    let dir = handpose_testdata::default_data_dir().join(ICVL_GT);
    let k = Intrinsics::ICVL;
    let mut out = Vec::new();
    for s in 1..=2 {
        let p = dir.join(format!("test_seq_{s}.txt"));
        for f in read_joint_file(&p, 16).unwrap() {
            out.push(std::array::from_fn(|i| k.uvd_to_xyz(&f.joints[i])));
        }
    }
    out
}

#[test]
fn icvl_finger_joints_are_pip_dip_and_tip_as_the_ground_truth_shows() {
    require_data!(ICVL_GT);
    let gt = icvl_ground_truth();
    assert_eq!(gt.len(), 1596);
    let m = HandModel::mean();
    let rest = m.bone_poses(&HandPose::rest(Isometry3::identity()));
    for f in [Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky] {
        let r = 1 + 3 * f.index();
        let icvl = median(gt.iter().map(|j| (j[r] - j[r + 1]).norm()).collect())
            / median(gt.iter().map(|j| (j[r + 1] - j[r + 2]).norm()).collect());
        let jc = |j: Joint| m.joint_centre(j, &rest);
        let [mcp, pip, dip] = f.joints().map(jc);
        let tip = m.landmark(Landmark::Tip(f), &rest);
        let ours = (pip - dip).norm() / (dip - tip).norm();
        let other = (mcp - pip).norm() / (pip - tip).norm();
        // Measured: ICVL 1.54 1.57 1.48 1.26 vs ours (PIP-DIP : DIP-tip, Buchholz) 1.47 1.57
        // 1.54 1.26; the MCP-PIP : PIP-tip reading would give 1.10 1.00 0.95 0.98.
        assert!(
            (icvl / ours - 1.0).abs() < 0.08,
            "{f}: icvl {icvl} ours {ours}"
        );
        assert!(
            (icvl / other - 1.0).abs() > 0.25,
            "{f}: icvl {icvl} other {other}"
        );
    }
    // The roots move with the fingers (a joint of the palm would not): the palm-root distance
    // falls by more than 5 mm from straight to curled fingers (measured 10.8 mm for the index).
    let bend = |j: &[Point3<f32>; 16], r: usize| {
        let (u, v) = (j[r] - j[0], j[r + 1] - j[r]);
        u.angle(&v).to_degrees()
    };
    let straight = median(
        gt.iter()
            .filter(|j| bend(j, 4) < 20.0)
            .map(|j| (j[4] - j[0]).norm())
            .collect(),
    );
    let curled = median(
        gt.iter()
            .filter(|j| bend(j, 4) > 80.0)
            .map(|j| (j[4] - j[0]).norm())
            .collect(),
    );
    assert!(straight - curled > 5.0, "{straight} vs {curled}");
}

#[test]
fn icvl_palm_sits_where_the_ground_truth_puts_it() {
    require_data!(ICVL_GT);
    let gt = icvl_ground_truth();
    let m = HandModel::mean();
    let rest = m.icvl_joints(&m.bone_poses(&HandPose::rest(Isometry3::identity())));
    // Distances palm -> finger roots with straight fingers. Measured: ICVL 56.9 53.7 45.3 42.5
    // mm (medians); the mean model 59.9 51.7 43.9 44.5 mm.
    for r in [4, 7, 10, 13] {
        let icvl = median(gt.iter().map(|j| (j[r] - j[0]).norm()).collect());
        let ours = (rest[r] - rest[0]).norm();
        assert!(
            (icvl - ours).abs() < 5.0,
            "root {r}: icvl {icvl} ours {ours}"
        );
    }
}

#[test]
fn icvl_bone_points_recover_the_models_bone_centres() {
    let m = HandModel::mean();
    let mut worst = [0.0f32; 17];
    for k in 0..6 {
        let mut pose = HandPose::rest(Isometry3::from_parts(
            Translation3::new(20.0, -10.0, 350.0),
            UnitQuaternion::from_euler_angles(0.4 * k as f32, -0.3, 0.9 * k as f32),
        ));
        // From straight to half-curled fingers, thumb across the palm.
        let c = k as f32 / 5.0;
        for f in [Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky] {
            let [mcp, pip, dip] = f.joints();
            pose.set_joint_angles(mcp, JointAngles::degrees(45.0 * c, 0.0, 0.0));
            pose.set_joint_angles(pip, JointAngles::degrees(70.0 * c, 0.0, 0.0));
            pose.set_joint_angles(dip, JointAngles::degrees(35.0 * c, 0.0, 0.0));
        }
        pose.set_joint_angles(Joint::ThumbCmc, JointAngles::degrees(15.0 * c, 10.0, 0.0));
        let poses = m.bone_poses(&pose);
        let truth = m.bone_centre_points(&poses);
        let est = icvl_bone_points(&m.icvl_joints(&poses));
        for i in 0..17 {
            worst[i] = worst[i].max((truth[i] - est[i]).norm());
        }
    }
    // Measured worst: forearm 18.9 mm, palm 5.8, thumb metacarpal 5.5 (the placed palm turns
    // with the CMC), proximal phalanges 0.5-2.4 (knuckle placement), the rest exact.
    for (i, w) in worst.iter().enumerate() {
        let limit = match Bone::ALL[i] {
            Bone::Forearm => 25.0,
            Bone::Palm | Bone::ThumbMetacarpal => 8.0,
            _ => 4.0,
        };
        assert!(*w < limit, "bone {i}: {w} mm");
    }
}

#[test]
fn icvl_bone_points_on_real_frames_are_finite_and_ordered() {
    require_data!(ICVL_GT);
    for j in icvl_ground_truth() {
        let p = icvl_bone_points(&j);
        assert!(p.iter().all(|q| q.coords.iter().all(|c| c.is_finite())));
        // Forearm farther from the fingertips than the palm is.
        let tips = (j[6].coords + j[9].coords + j[12].coords) / 3.0;
        assert!((p[0].coords - tips).norm() > (p[1].coords - tips).norm());
    }
}
