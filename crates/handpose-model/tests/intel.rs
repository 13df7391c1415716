//! Intel's model_hand.json as a second, independent model, and its stored poses. Each test
//! first makes sure the data is there (`require_data!`): without it, it says so and skips.

use handpose_model::{HandModel, Joint, intel_json_pose, read_intel_pose_file};
use handpose_testdata::require_data;
use nalgebra::{Isometry3, Point3};
use std::path::PathBuf;

const INTEL: &str = "models/intel_hand_tracking_samples";

fn model_path() -> PathBuf {
    handpose_testdata::default_data_dir()
        .join(INTEL)
        .join("model_hand.json")
}

fn seq_path() -> PathBuf {
    handpose_testdata::default_data_dir()
        .join(INTEL)
        .join("hand_data_example.pose")
}

fn gaps(m: &HandModel, poses: &[Isometry3<f32>; 17]) -> [f32; 16] {
    std::array::from_fn(|j| {
        let s = &m.joints[j];
        (poses[s.parent] * s.anchor_parent - poses[s.child] * s.anchor_child).norm()
    })
}

#[test]
fn intel_model_loads_in_millimetres() {
    require_data!(INTEL);
    let m = HandModel::from_intel_json(model_path()).unwrap();
    // SOURCES.md: the forearm body is about 9.6 x 8.1 x 25.7 cm.
    let f = &m.bones[0].hull;
    let ext = |k: usize| {
        let hi = f.iter().map(|p| p[k]).fold(f32::MIN, f32::max);
        let lo = f.iter().map(|p| p[k]).fold(f32::MAX, f32::min);
        hi - lo
    };
    assert!((ext(0) - 96.0).abs() < 1.0, "{}", ext(0));
    assert!((ext(1) - 81.0).abs() < 1.0, "{}", ext(1));
    assert!((ext(2) - 257.0).abs() < 1.0, "{}", ext(2));
    // Index MCP limits: -5..100 degrees flexion, -10..20 spread.
    let l = m.joint(Joint::IndexMcp).limits;
    assert!((l.max[0] - 100f32.to_radians()).abs() < 1e-6);
    assert!((l.min[1] + 10f32.to_radians()).abs() < 1e-6);
    assert!(m.bones.iter().all(|b| b.mass > 0.0));
    // Tips derived at the far end of the distal hulls (index: 23.4 mm in the file).
    assert!(
        (m.landmarks.tips[1].z - 23.4).abs() < 0.1,
        "{}",
        m.landmarks.tips[1]
    );
}

#[test]
fn intel_stored_pose_keeps_its_joints_together_and_fk_reproduces_it() {
    require_data!(INTEL);
    let m = HandModel::from_intel_json(model_path()).unwrap();
    let stored = intel_json_pose(model_path(), &m).unwrap();
    let g = gaps(&m, &stored);
    // Measured: digit joints 0.2-2.0 mm, palm-to-digit joints 5.1-6.6 mm (the palm's centre of
    // mass in Intel's engine sits 2 mm from our hull centroid), wrist 22.4 mm (the forearm's
    // 8 mm). Margins of about a third.
    for j in Joint::ALL {
        let limit = match j {
            Joint::Wrist => 30.0,
            j if j.parent() == handpose_model::Bone::Palm => 9.0,
            _ => 3.0,
        };
        assert!(g[j.index()] < limit, "{j}: gap {} mm", g[j.index()]);
    }
    // FK of the recovered pose reproduces every orientation exactly, and each position to
    // within the gaps accumulated from the palm outwards (measured worst 6.6 mm).
    let pose = m.pose_from_bone_poses(&stored);
    let fk = m.bone_poses(&pose);
    let mut worst = 0.0f32;
    for i in 0..17 {
        assert!(
            fk[i].rotation.angle_to(&stored[i].rotation) < 1e-4,
            "bone {i}"
        );
        if i > 0 {
            let d =
                Point3::from(fk[i].translation.vector) - Point3::from(stored[i].translation.vector);
            worst = worst.max(d.norm());
        }
    }
    assert!(worst < 9.0, "{worst}");
    // The file's pose is not quite within the file's limits: the pinky MCP is twisted by
    // 0.243 rad although twist is locked (measured).
    let excess = m.limit_excess(&pose);
    assert!(excess < 0.3, "{excess}");
}

#[test]
fn intel_pose_sequence_reads_and_stays_near_its_limits() {
    require_data!(INTEL);
    let m = HandModel::from_intel_json(model_path()).unwrap();
    let seq = read_intel_pose_file(seq_path(), &m).unwrap();
    assert_eq!(seq.len(), 69);
    let mut worst_gap = [0.0f32; 16];
    let mut worst_excess = 0.0f32;
    for f in &seq {
        for (w, g) in worst_gap.iter_mut().zip(gaps(&m, f)) {
            *w = w.max(g);
        }
        worst_excess = worst_excess.max(m.limit_excess(&m.pose_from_bone_poses(f)));
    }
    // Tracked poses hold together better than the file's own pose. Measured over the 69 frames:
    // wrist 10.2 mm, palm-to-digit joints 2.2-2.6 mm, digit joints 0.2-1.7 mm; limits exceeded
    // by at most 0.122 rad (Intel's limits are soft). Margins of about a quarter.
    for j in Joint::ALL {
        let limit = if j == Joint::Wrist { 13.0 } else { 3.5 };
        assert!(
            worst_gap[j.index()] < limit,
            "{j}: {}",
            worst_gap[j.index()]
        );
    }
    assert!(worst_excess < 0.16, "{worst_excess}");
}

/// Intel's cages have vertices inside their hulls (the forearm's vertex 9, 2 mm in), which our
/// format refuses; saved in our format the model keeps its surface vertices only, and loads
/// back as the same bodies.
#[test]
fn intel_model_saved_in_our_format_loads_as_the_same_bodies() {
    require_data!(INTEL);
    let m = HandModel::from_intel_json(model_path()).unwrap();
    let back = HandModel::from_json(&m.to_json(), std::path::Path::new("intel.json")).unwrap();
    assert!(back.bones[0].hull.len() < m.bones[0].hull.len());
    for (a, b) in m.bones.iter().zip(&back.bones) {
        assert!((a.volume - b.volume).abs() <= 1e-3 * a.volume);
        assert!((a.centroid - b.centroid).norm() < 1e-3);
        assert_eq!(a.faces.len(), b.faces.len());
    }
}
