//! Bad model files (ours in JSON and MessagePack, Intel's `model_hand.json` and `.pose`): each
//! is a typed [`Error`] whose message names the file, where in it, and what was expected. Each
//! test prints its message as a row of the table in `docs/reliability.md` (`cargo test
//! --release -p handpose-model --test bad_input -- --nocapture --test-threads 1 | grep '^| '`).

use handpose_model::{Error, HandModel, ModelFile, read_intel_pose_file};
use handpose_testdata::bad_input::report;
use nalgebra::Point3;
use std::path::{Path, PathBuf};

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn json_of(f: &ModelFile) -> String {
    serde_json::to_string_pretty(f).unwrap()
}

fn load_json(name: &str, f: &ModelFile) -> Error {
    let dir = tempfile::tempdir().unwrap();
    HandModel::load(write(dir.path(), name, json_of(f).as_bytes())).unwrap_err()
}

fn mean() -> ModelFile {
    ModelFile::from(&HandModel::mean())
}

#[test]
fn a_truncated_json_model() {
    let text = json_of(&mean());
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "cut.json", &text.as_bytes()[..text.len() / 2]);
    let e = HandModel::load(&p).unwrap_err();
    assert!(matches!(e, Error::Format { .. }));
    report("model JSON cut in half", &e, &["cut.json", "line ", "EOF"]);
}

#[test]
fn a_json_model_of_another_version() {
    let mut f = mean();
    f.version = 2;
    let e = load_json("v2.json", &f);
    report(
        "model JSON of version 2",
        &e,
        &["v2.json", "version 2", "expected 1"],
    );
}

#[test]
fn a_json_file_that_is_not_a_model() {
    let mut f = mean();
    f.format = "handpose-recording".into();
    let e = load_json("manifest.json", &f);
    report(
        "model JSON with format \"handpose-recording\"",
        &e,
        &["manifest.json", "expected \"handpose-model\""],
    );
}

#[test]
fn a_zero_size_bone() {
    let mut f = mean();
    f.hulls[9] = vec![Point3::new(1.0, 2.0, 3.0); 12];
    let e = load_json("zero.json", &f);
    assert!(
        matches!(&e, Error::InFile { error, .. } if matches!(**error, Error::DegenerateHull { bone: 9, .. }))
    );
    report(
        "model JSON whose bone 9 is 12 copies of one point",
        &e,
        &["zero.json", "bone 9", "coincide"],
    );
}

#[test]
fn a_flat_bone() {
    let mut f = mean();
    for p in &mut f.hulls[6] {
        p.y = 0.0;
    }
    let e = load_json("flat.json", &f);
    report(
        "model JSON whose bone 6 is flat (all y = 0)",
        &e,
        &["flat.json", "bone 6", "one plane"],
    );
}

#[test]
fn a_non_convex_bone() {
    // A vertex pushed into the middle of the bone: the file describes a dent that the convex
    // body would fill in.
    let mut f = mean();
    let h = &mut f.hulls[4];
    let centre = h
        .iter()
        .fold(Point3::origin(), |a, p| a + p.coords / h.len() as f32);
    h.push(centre);
    let last = h.len() - 1;
    let e = load_json("dent.json", &f);
    assert!(
        matches!(&e, Error::InFile { error, .. } if matches!(**error, Error::NonConvexBone { bone: 4, .. }))
    );
    report(
        "model JSON with a vertex inside bone 4",
        &e,
        &["dent.json", "bone 4", &format!("vertex {last}"), "inside"],
    );
}

#[test]
fn a_nan_vertex_in_messagepack() {
    // JSON cannot hold NaN; MessagePack can.
    let mut f = mean();
    f.hulls[2][1].x = f32::NAN;
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "nan.msgpack",
        &rmp_serde::to_vec_named(&f).unwrap(),
    );
    let e = HandModel::load(&p).unwrap_err();
    report(
        "model MessagePack with a NaN vertex in bone 2",
        &e,
        &["nan.msgpack", "bone 2", "vertex 1 is not finite"],
    );
}

#[test]
fn a_truncated_messagepack_model() {
    let b = HandModel::mean().to_msgpack();
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "cut.msgpack", &b[..b.len() / 2]);
    let e = HandModel::load(&p).unwrap_err();
    report(
        "model MessagePack cut in half",
        &e,
        &["cut.msgpack", "decoding stops at byte"],
    );
}

#[test]
fn a_garbled_messagepack_model() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "junk.mpk", &[0xc1, 0x00, 0x13]);
    let e = HandModel::load(&p).unwrap_err();
    report(
        "model MessagePack starting with a reserved byte",
        &e,
        &["junk.mpk", "decoding stops at byte"],
    );
}

#[test]
fn inverted_joint_limits() {
    let mut f = mean();
    f.joints[5].limits.min[0] = 1.0;
    f.joints[5].limits.max[0] = -1.0;
    let e = load_json("limits.json", &f);
    report(
        "model JSON with joint 5's flexion limits 1..-1 rad",
        &e,
        &["limits.json", "joint 5", "min > max"],
    );
}

const INTEL_CUBE: &str =
    r#"{"controlcages": [{"verts": [[0,0,0],[0.01,0,0],[0,0.01,0],[0,0,0.01]]}], "joints": []}"#;

#[test]
fn an_intel_model_with_one_bone() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "model_hand.json", INTEL_CUBE.as_bytes());
    let e = HandModel::from_intel_json(&p).unwrap_err();
    report(
        "Intel model_hand.json with 1 control cage",
        &e,
        &["model_hand.json", "expected 17 bones, found 1"],
    );
}

#[test]
fn a_truncated_intel_model() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "model_hand.json", &INTEL_CUBE.as_bytes()[..40]);
    let e = HandModel::from_intel_json(&p).unwrap_err();
    report(
        "Intel model_hand.json cut after 40 bytes",
        &e,
        &["model_hand.json", "line 1", "not an Intel model_hand.json"],
    );
}

#[test]
fn an_intel_joint_with_a_zero_quaternion() {
    let text = INTEL_CUBE.replace(
        r#""joints": []"#,
        r#""joints": [{"rbi0": 0, "rbi1": 1, "p0": [0,0,0], "p1": [0,0,0], "jointframe": [0,0,0,0], "rangemin": [0,0,0], "rangemax": [0,0,0]}]"#,
    );
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "model_hand.json", text.as_bytes());
    let e = HandModel::from_intel_json(&p).unwrap_err();
    report(
        "Intel joint whose jointframe is (0, 0, 0, 0)",
        &e,
        &["model_hand.json", "zero quaternion"],
    );
}

fn pose_line(n: usize) -> String {
    (0..n)
        .map(|i| if i % 7 == 6 { "1" } else { "0.01" })
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn an_intel_pose_line_with_missing_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{}\n{}\n", pose_line(119), pose_line(112));
    let p = write(dir.path(), "seq.pose", text.as_bytes());
    let e = read_intel_pose_file(&p, &HandModel::mean()).unwrap_err();
    report(
        "Intel .pose line with 112 of 119 numbers",
        &e,
        &["seq.pose:2", "expected 119 numbers", "found 112"],
    );
}

#[test]
fn an_intel_pose_with_nan() {
    let dir = tempfile::tempdir().unwrap();
    let text = pose_line(119).replacen("0.01", "NaN", 1);
    let p = write(dir.path(), "nan.pose", format!("{text}\r\n").as_bytes());
    let e = read_intel_pose_file(&p, &HandModel::mean()).unwrap_err();
    report(
        "Intel .pose line whose bone 0 holds NaN",
        &e,
        &["nan.pose:1", "bone 0 is not a rigid pose", "finite"],
    );
}
