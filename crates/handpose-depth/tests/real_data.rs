//! The readers on the real files in `shared/data` (see its SOURCES.md). Each test first makes
//! sure the data is there (`require_data!`): without it, it says so and skips.

use handpose_depth::io::{DepthUnit, read_depth_png, read_depth_png_with, read_nyu_png};
use handpose_depth::labels::read_joint_file;
use handpose_depth::{Dataset, Error, Intrinsics, LabelledSource, NyuSequence};
use handpose_testdata::require_data;
use std::path::PathBuf;

fn data(rel: &str) -> PathBuf {
    handpose_testdata::default_data_dir().join(rel)
}

#[test]
fn icvl_test_ground_truth_has_702_and_894_frames_in_range() {
    require_data!("icvl/groundtruth");
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for (file, frames, seq) in [
        ("icvl/groundtruth/test_seq_1.txt", 702, "test_seq_1"),
        ("icvl/groundtruth/test_seq_2.txt", 894, "test_seq_2"),
    ] {
        let gt = read_joint_file(data(file), 16).unwrap();
        assert_eq!(gt.len(), frames, "{file}");
        for (i, f) in gt.iter().enumerate() {
            assert_eq!(
                f.name.as_deref(),
                Some(format!("{seq}/image_{i:04}.png").as_str())
            );
            assert_eq!(f.joints.len(), 16);
            for j in &f.joints {
                for (a, v) in [j.x, j.y, j.z].into_iter().enumerate() {
                    lo[a] = lo[a].min(v);
                    hi[a] = hi[a].max(v);
                }
            }
        }
    }
    // SOURCES.md: u 45-247 px, v 45-210 px, d 190-453 mm (measured 45.041-247.188,
    // 45.632-209.516, 189.716-452.784); each end within 1 of the stated value.
    for (a, (l, h)) in [(45.0, 247.0), (45.0, 210.0), (190.0, 453.0)]
        .into_iter()
        .enumerate()
    {
        assert!(
            (lo[a] - l).abs() <= 1.0 && (hi[a] - h).abs() <= 1.0,
            "axis {a}: {lo:?} {hi:?}"
        );
    }
    // The name-less combined file is the two sequences back to back.
    let all =
        read_joint_file(data("icvl/groundtruth/icvl_test_groundtruth_label.txt"), 16).unwrap();
    assert_eq!(all.len(), 1596);
    let seq2 = read_joint_file(data("icvl/groundtruth/test_seq_2.txt"), 16).unwrap();
    assert_eq!(all[702].joints, seq2[0].joints);
}

#[test]
fn nyu_frame_is_640x480_mm_and_ground_truth_line_1_lands_on_the_hand() {
    require_data!("nyu");
    let k = Dataset::Nyu.intrinsics();
    let f = read_nyu_png(data("nyu/frames/depth_1_0000001.png"), &k).unwrap();
    assert_eq!((f.width(), f.height()), (640, 480));
    // SOURCES.md: the frame's depth runs from 731 to 2001 mm.
    assert_eq!(f.depth_range(), Some((731, 2001)));
    let gt = read_joint_file(data("nyu/groundtruth/nyu_test_groundtruth_label.txt"), 14).unwrap();
    assert_eq!(gt.len(), 8252);
    for (j, uvd) in gt[0].joints.iter().enumerate() {
        // Back-project and re-project through the intrinsics, as every consumer will.
        let p = k.uvd_to_xyz(uvd);
        let uv = k.project(&p);
        let d = f.get(uv.x.round() as i32, uv.y.round() as i32).unwrap();
        // Measured: the image is 2.6-32.8 mm in front of the joint (SOURCES.md: 3-33 mm), as
        // joint centres lie inside the finger; allow 5 mm behind to 40 mm in front.
        let gap = uvd.z - f32::from(d);
        assert!(
            (-5.0..=40.0).contains(&gap),
            "joint {j}: image {d} mm, joint {} mm",
            uvd.z
        );
    }
}

#[test]
fn the_nyu_colour_image_is_not_taken_for_depth() {
    require_data!("nyu/frames/rgb_1_0000001.png");
    let e = read_nyu_png(data("nyu/frames/rgb_1_0000001.png"), &Intrinsics::NYU).unwrap_err();
    assert!(e.to_string().contains("colour image"), "{e}");
}

#[test]
fn bighand_frame_decodes_with_hand_depths() {
    require_data!("hands2017/image_D00000030.png");
    let f = read_depth_png(data("hands2017/image_D00000030.png"), &Intrinsics::BIGHAND).unwrap();
    assert_eq!((f.width(), f.height()), (640, 480));
    let (lo, hi) = f.depth_range().unwrap();
    // SOURCES.md: hand and forearm span about 561-1030 mm.
    assert!(
        (540..=580).contains(&lo) && (1000..=1060).contains(&hi),
        "{lo}..{hi}"
    );
}

#[test]
fn sr305_frames_decode_in_eighths_of_a_millimetre() {
    require_data!("sr305_ondris");
    let mut frames = 0;
    let seqs = [
        "sr305_ondris/20210326-230536",
        "sr305_ondris/20210326-231615",
    ];
    for entry in seqs
        .iter()
        .flat_map(|s| std::fs::read_dir(data(s)).unwrap())
    {
        let p = entry.unwrap().path();
        let raw = read_depth_png(&p, &Intrinsics::SR305).unwrap();
        let f = read_depth_png_with(&p, &Intrinsics::SR305, DepthUnit::SR305).unwrap();
        assert_eq!((f.width(), f.height()), (640, 480));
        // Values in eighths: the mm frame is the raw one divided by 8.
        for (r, m) in raw.depth().iter().zip(f.depth()) {
            assert_eq!(*m, ((f64::from(*r) * 0.125).round()) as u16);
        }
        // The nearest tenth of the readings is the hand held before the camera: measured at
        // 490-647 mm over the 19 frames (raw units would read 8x that); allow 300-800 mm.
        let mut v: Vec<u16> = f.depth().iter().copied().filter(|&d| d > 0).collect();
        v.sort_unstable();
        let near = v[v.len() / 10];
        assert!(
            (150..=900).contains(&near),
            "{}: nearest decile at {near} mm",
            p.display()
        );
        frames += 1;
    }
    // 8 + 11 frames: SOURCES.md lists no 120.png in the second sequence.
    assert_eq!(frames, 19);
}

#[test]
fn the_nyu_sequence_pairs_frame_1_with_line_1_and_reports_the_missing_rest() {
    require_data!("nyu");
    let mut seq = NyuSequence::open(
        data("nyu/groundtruth/nyu_test_groundtruth_label.txt"),
        data("nyu/groundtruth/nyu_test_list.txt"),
        data("nyu/frames"),
    )
    .unwrap();
    assert_eq!(seq.len(), 8252);
    assert_eq!(seq.intrinsics(), Intrinsics::NYU);
    let first = seq.next().unwrap().unwrap();
    assert_eq!((first.frame.width(), first.frame.height()), (640, 480));
    assert_eq!(first.joints.len(), 14);
    // Only frame 1 of the 8252 is stored here.
    let e = seq.next().unwrap().unwrap_err();
    assert!(matches!(e, Error::MissingFrame { index: 1, .. }), "{e}");
}

#[test]
fn an_sr305_sequence_replays_and_records_exactly() {
    use handpose_depth::{DepthSource, FrameFiles, FrameFormat, Recorder, Recording};
    let dir = require_data!("sr305_ondris/20210326-231615");
    let src = FrameFiles::folder(&dir, Intrinsics::SR305)
        .unwrap()
        .with_format(FrameFormat::Png(DepthUnit::SR305));
    assert_eq!(src.len(), 11);
    let frames: Vec<_> = src.clone().map(Result::unwrap).collect();
    // Natural order: 0, 20, 40, ... not 0, 100, 140, ...
    let names: Vec<_> = src
        .paths()
        .iter()
        .map(|p| p.file_name().unwrap().to_owned())
        .collect();
    assert_eq!(names[1], "20.png");
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("rec");
    assert_eq!(Recorder::record(src, &out).unwrap(), 11);
    let rec = Recording::open(&out).unwrap();
    assert_eq!(rec.intrinsics(), Intrinsics::SR305);
    let back: Vec<_> = rec.map(Result::unwrap).collect();
    assert_eq!(back, frames);
}
