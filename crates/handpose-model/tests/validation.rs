//! Bad models are typed errors, never panics; models survive JSON and MessagePack round trips.

use handpose_model::{Error, HandModel, HandPose, Joint, ModelFile};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use std::path::Path;

fn file() -> ModelFile {
    ModelFile::from(&HandModel::mean())
}

fn build(f: ModelFile) -> Result<HandModel, Error> {
    f.into_model(Path::new("test.json"))
}

#[test]
fn a_flat_hull_is_a_degenerate_hull_error() {
    let mut f = file();
    for p in &mut f.hulls[6] {
        p.y = 0.0;
    }
    match build(f) {
        Err(Error::DegenerateHull { bone: 6, reason }) => {
            assert!(reason.contains("plane"), "{reason}")
        }
        other => panic!("{other:?}"),
    }
    let mut f = file();
    f.hulls[3].truncate(3);
    assert!(matches!(
        build(f),
        Err(Error::DegenerateHull { bone: 3, .. })
    ));
    let mut f = file();
    f.hulls[9] = vec![Point3::new(1.0, 2.0, 3.0); 12];
    assert!(matches!(
        build(f),
        Err(Error::DegenerateHull { bone: 9, .. })
    ));
}

#[test]
fn a_missing_parent_bone_is_an_error() {
    let mut f = file();
    f.joints[5].parent = 40;
    assert!(matches!(
        build(f),
        Err(Error::MissingBone {
            joint: 5,
            which: "parent",
            bone: 40
        })
    ));
}

#[test]
fn min_above_max_is_a_limits_error() {
    let mut f = file();
    f.joints[Joint::RingPip.index()].limits.min[0] = 2.0;
    let e = build(f).unwrap_err();
    assert!(
        matches!(
            e,
            Error::Limits {
                joint: 11,
                axis: 0,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("min > max"), "{e}");
}

#[test]
fn a_cycle_is_reported_with_its_bones() {
    let mut f = file();
    // Index proximal hangs from its own distal bone: 5 -> 7 -> 6 -> 5.
    f.joints[Joint::IndexMcp.index()].parent = 7;
    match build(f) {
        Err(Error::Cycle { bones }) => {
            let mut b = bones.clone();
            b.sort();
            assert_eq!(b, vec![5, 6, 7], "{bones:?}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn wrong_counts_and_a_rewired_tree_are_errors() {
    let mut f = file();
    f.hulls.pop();
    assert!(matches!(
        build(f),
        Err(Error::Count {
            what: "bones",
            expected: 17,
            found: 16
        })
    ));
    let mut f = file();
    f.joints.pop();
    assert!(matches!(
        build(f),
        Err(Error::Count {
            what: "joints",
            expected: 16,
            found: 15
        })
    ));
    let mut f = file();
    // A valid tree, but not the hand's: the ring finger hung from the middle finger.
    f.joints[Joint::RingMcp.index()].parent = 8;
    assert!(matches!(build(f), Err(Error::Topology { joint: 10, .. })));
    let mut f = file();
    f.joints[3].anchor_child.x = f32::NAN;
    assert!(matches!(build(f), Err(Error::Value { .. })));
}

#[test]
fn bad_files_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("broken.json");
    std::fs::write(&p, "{\"format\": \"handpose-model\", \"version\": 1,").unwrap();
    let e = HandModel::load(&p).unwrap_err();
    assert!(
        matches!(e, Error::Format { .. }) && e.to_string().contains("broken.json"),
        "{e}"
    );
    let e = HandModel::load(dir.path().join("missing.json")).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e}");
    let e = HandModel::from_intel_json(&p).unwrap_err();
    assert!(e.to_string().contains("broken.json"), "{e}");
    let mp = dir.path().join("junk.msgpack");
    std::fs::write(&mp, [0xc1u8, 0x00, 0x13]).unwrap();
    assert!(matches!(HandModel::load(&mp), Err(Error::Format { .. })));
}

#[test]
fn json_and_messagepack_round_trips_give_the_same_model() {
    let m = HandModel::mean().scaled(0.9, 1.05).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for name in ["m.json", "m.msgpack"] {
        let p = dir.path().join(name);
        m.save(&p).unwrap();
        let back = HandModel::load(&p).unwrap();
        assert_eq!(back, m, "{name}");
    }
    // And serde through the type itself.
    let text = serde_json::to_string(&m).unwrap();
    let back: HandModel = serde_json::from_str(&text).unwrap();
    assert_eq!(back, m);
    // A pose round-trips too.
    let mut pose = HandPose::rest(Isometry3::from_parts(
        Translation3::new(1.0, 2.0, 300.0),
        UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
    ));
    pose.set_angles(Joint::IndexPip, 0.7, 0.0, 0.0);
    let text = serde_json::to_string(&pose).unwrap();
    assert_eq!(serde_json::from_str::<HandPose>(&text).unwrap(), pose);
    let bytes = rmp_serde::to_vec(&pose).unwrap();
    assert_eq!(rmp_serde::from_slice::<HandPose>(&bytes).unwrap(), pose);
}

#[test]
fn serde_refuses_a_bad_model() {
    let mut f = file();
    f.joints[2].limits.max[1] = -1.0;
    let text = serde_json::to_string(&f).unwrap();
    let e = serde_json::from_str::<HandModel>(&text).unwrap_err();
    assert!(e.to_string().contains("min > max"), "{e}");
}
