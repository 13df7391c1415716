//! Bad model files and odd frames: every bad file is a typed [`Error`] naming the file and what
//! was expected, and no frame (empty, all zero, of any size) makes inference panic. Each test
//! prints its message as a row of the table in `docs/reliability.md` (`cargo test --release -p
//! handpose-forest --test bad_input -- --nocapture --test-threads 1 | grep '^| '`).

use handpose_depth::{DepthFrame, Intrinsics, LabelImage};
use handpose_forest::{
    DataDescription, Error, FORMAT_VERSION, Forest, ForestParams, Header, MAGIC, Node, Offsets,
    Tree,
};
use handpose_testdata::bad_input::report;
use std::path::{Path, PathBuf};

fn split(next: u32) -> Node {
    Node {
        offsets: Offsets {
            u: [3.0, 0.0],
            v: [-3.0, 0.0],
        },
        threshold: 0,
        next,
    }
}

fn leaf(index: u32) -> Node {
    Node {
        next: (1 << 31) | index,
        ..split(0)
    }
}

/// A hand-made two-class forest of one tree: a root split and its two leaves.
fn tiny() -> Forest {
    Forest {
        header: Header {
            num_classes: 2,
            background: None,
            class_names: vec!["a".into(), "b".into()],
            params: ForestParams {
                classes: 2,
                include_background: false,
                ..ForestParams::ci()
            },
            data: DataDescription {
                description: "hand-made".into(),
                frames: 0,
                images: 0,
                samples_per_tree: vec![0],
            },
            background_mm: 10_000,
            focal_px: None,
        },
        trees: vec![Tree {
            nodes: vec![split(1), leaf(0), leaf(1)],
            leaves: vec![1.0, 0.0, 0.0, 1.0],
        }],
    }
}

fn save(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn load_bytes(name: &str, bytes: &[u8]) -> Error {
    let dir = tempfile::tempdir().unwrap();
    Forest::load(save(dir.path(), name, bytes)).unwrap_err()
}

fn load_forest(name: &str, f: &Forest) -> Error {
    load_bytes(name, &f.to_bytes().unwrap())
}

#[test]
fn the_tiny_forest_itself_loads() {
    let dir = tempfile::tempdir().unwrap();
    let p = save(dir.path(), "tiny.forest", &tiny().to_bytes().unwrap());
    assert_eq!(Forest::load(p).unwrap(), tiny());
}

#[test]
fn a_file_that_is_not_a_forest() {
    let e = load_bytes("frame.png", b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR");
    assert!(matches!(e, Error::NotAForest { .. }));
    report(
        "a PNG read as a forest",
        &e,
        &["frame.png", "expected the magic bytes \"HPFOREST\""],
    );
}

#[test]
fn a_forest_of_another_version() {
    let mut b = tiny().to_bytes().unwrap();
    b[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    let e = load_bytes("v2.forest", &b);
    assert!(matches!(e, Error::UnsupportedVersion { .. }));
    report(
        "forest file of format version 2",
        &e,
        &["v2.forest", "version 2", "reads version 1"],
    );
}

#[test]
fn a_forest_cut_in_its_magic() {
    let e = load_bytes("magic.forest", &MAGIC[..5]);
    assert!(matches!(e, Error::Truncated { .. }));
    report(
        "forest file of 5 bytes",
        &e,
        &["magic.forest", "ends at byte 5"],
    );
}

#[test]
fn a_forest_cut_in_its_version() {
    let b = tiny().to_bytes().unwrap();
    let e = load_bytes("version.forest", &b[..10]);
    assert!(matches!(e, Error::Truncated { .. }));
    report(
        "forest file cut inside its version",
        &e,
        &["version.forest", "ends at byte 10"],
    );
}

#[test]
fn a_forest_cut_in_its_trees() {
    let b = tiny().to_bytes().unwrap();
    let n = b.len() - 7;
    let e = load_bytes("cut.forest", &b[..n]);
    assert!(matches!(e, Error::Truncated { .. }));
    report(
        "forest file 7 bytes short",
        &e,
        &["cut.forest", &format!("ends at byte {n}")],
    );
}

#[test]
fn a_forest_whose_body_does_not_decode() {
    let mut b = tiny().to_bytes().unwrap();
    // The MessagePack of the header's first field (`num_classes`) replaced by a string marker.
    let at = 12 + b[12..].iter().position(|&x| x == 2).unwrap();
    b[at] = 0xA1;
    let e = load_bytes("garbled.forest", &b);
    assert!(matches!(e, Error::Corrupt { .. }));
    report(
        "forest file whose class count is a string",
        &e,
        &["garbled.forest", "decoding stops at byte"],
    );
}

#[test]
fn a_child_index_out_of_range() {
    let mut f = tiny();
    f.trees[0].nodes[0].next = 1_000_000;
    let e = load_forest("range.forest", &f);
    assert!(matches!(e, Error::Corrupt { .. }));
    report(
        "forest node naming child 1000000 of 3",
        &e,
        &["range.forest", "tree 0", "node 0", "1000000"],
    );
}

#[test]
fn a_cycle_of_nodes() {
    // Node 1 splits back to the root: a walk would never end.
    let mut f = tiny();
    f.trees[0].nodes = vec![split(1), split(0), leaf(0), leaf(1)];
    let e = load_forest("cycle.forest", &f);
    assert!(matches!(e, Error::Corrupt { .. }));
    report(
        "forest node 1 whose children are the root (a cycle)",
        &e,
        &["cycle.forest", "node 1", "expected indices after 1"],
    );
}

#[test]
fn a_leaf_index_out_of_range() {
    let mut f = tiny();
    f.trees[0].nodes[2] = leaf(7);
    let e = load_forest("leaf.forest", &f);
    report(
        "forest leaf naming distribution 7 of 2",
        &e,
        &["leaf.forest", "node 2 names leaf 7 of 2"],
    );
}

#[test]
fn a_nan_leaf_distribution() {
    let mut f = tiny();
    f.trees[0].leaves[3] = f32::NAN;
    let e = load_forest("nan.forest", &f);
    report(
        "forest leaf with a NaN probability",
        &e,
        &["nan.forest", "leaf 1", "class 1", "finite and >= 0"],
    );
}

#[test]
fn a_background_outside_the_classes() {
    let mut f = tiny();
    f.header.background = Some(5);
    let e = load_forest("bg.forest", &f);
    report(
        "forest whose background label 5 is outside its 2 classes",
        &e,
        &["bg.forest", "background label 5"],
    );
}

#[test]
fn zero_classes_and_zero_trees() {
    let mut f = tiny();
    f.header.num_classes = 0;
    let e = load_forest("zero.forest", &f);
    report(
        "forest of 0 classes",
        &e,
        &["zero.forest", "0 classes (1..=255 expected)"],
    );
    let mut f = tiny();
    f.trees.clear();
    let e = load_forest("empty.forest", &f);
    report("forest of no trees", &e, &["empty.forest", "no trees"]);
}

#[test]
fn empty_all_zero_and_odd_sized_frames_label_without_panicking() {
    let f = tiny();
    let k = Intrinsics::ICVL;
    // 0 x 0, all zero, one pixel, and a size no forest was trained for.
    for frame in [
        DepthFrame::empty(0, 0, k),
        DepthFrame::empty(320, 240, k),
        DepthFrame::new(1, 1, vec![500], k).unwrap(),
        DepthFrame::new(7, 3, vec![600; 21], k).unwrap(),
    ] {
        let labels = f.label_frame(&frame);
        assert_eq!(labels, f.label_frame_par(&frame));
        let with_depth = frame.valid_count();
        let none = labels
            .labels()
            .iter()
            .filter(|&&l| l == LabelImage::NONE)
            .count();
        assert_eq!(none, labels.labels().len() - with_depth);
        // Pixels off the frame get all zeros rather than a panic.
        let pixels = [(0, 0), (6, 2), (400, 300), (u16::MAX, u16::MAX)];
        let mut out = vec![1.0; pixels.len() * 2];
        f.predict_pixels(&frame, &pixels, &mut out);
        assert!(out[4..].iter().all(|&p| p == 0.0));
    }
}
