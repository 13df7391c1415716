//! The logger end to end: a short recording of a synthetic hand is replayed and tracked, its
//! snapshots go through the binary's input as `cargo xtask track --rerun-save` sends them, and
//! the `.rrd` file it writes is read back: every entity of the view is there, on every frame.

use handpose_depth::{DepthFrame, Recorder, Recording};
use handpose_model::{Bone, HandModel};
use handpose_rerun::{Snapshot, paths};
use handpose_synth::dataset::{FrameMaker, SceneParams, SynthParams, plan_sequence};
use handpose_track::{Method, Tracker, TrackerParams};
use std::collections::{BTreeMap, BTreeSet};
use std::io::{BufReader, Write};
use std::path::Path;
use std::process::{Command, Stdio};

/// Frames of the recording; the last is empty (no hand), so that the view's clearing of the
/// hand is logged too.
const FRAMES: usize = 8;

/// The snapshots of tracking a recorded synthetic sequence (seed 31, the hand alone) with its
/// own labels, the recording written into `dir` first.
fn tracked_recording(dir: &Path) -> Vec<Snapshot> {
    let mut p = SynthParams::icvl(31, 1, FRAMES);
    p.scene = SceneParams::empty();
    let config = p.check().unwrap();
    let plan = plan_sequence(&config, 0).unwrap();
    let mut maker = FrameMaker::new(&config, &plan.model).unwrap();
    let made: Vec<_> = (0..FRAMES - 1).map(|f| maker.make(&plan, 0, f)).collect();
    let k = made[0].depth.intrinsics;
    let mut rec = Recorder::create(dir, k).unwrap();
    for m in &made {
        rec.write(&m.depth).unwrap();
    }
    let (w, h) = (made[0].depth.width(), made[0].depth.height());
    rec.write(&DepthFrame::empty(w, h, k).with_time(FRAMES as u64 - 1, 0))
        .unwrap();
    let dir = rec.finish().unwrap();

    let params = TrackerParams::default()
        .with_method(Method::Refined)
        .check()
        .unwrap();
    let mut tracker = Tracker::without_forest(HandModel::mean(), params).unwrap();
    let replayed: Vec<DepthFrame> = Recording::open(&dir).unwrap().map(|f| f.unwrap()).collect();
    assert_eq!(replayed.len(), FRAMES, "the recording replays every frame");
    replayed
        .iter()
        .enumerate()
        .map(|(i, frame)| {
            let labels = match made.get(i) {
                Some(m) => m.labels.clone(),
                None => handpose_depth::LabelImage::filled(w, h, handpose_depth::LabelImage::NONE),
            };
            let hand = tracker.track_labelled(frame, &labels).unwrap();
            Snapshot::new(frame, &hand, &tracker)
        })
        .collect()
}

/// Each entity path of `rrd` with the `frame` timeline's values it was logged at.
fn entities(rrd: &Path) -> BTreeMap<String, BTreeSet<i64>> {
    let file = BufReader::new(std::fs::File::open(rrd).unwrap());
    let decoder = re_log_encoding::DecoderApp::decode_eager(file).unwrap();
    let mut out: BTreeMap<String, BTreeSet<i64>> = BTreeMap::new();
    for msg in decoder {
        let re_sdk::log::LogMsg::ArrowMsg(_, arrow) = msg.unwrap() else {
            continue;
        };
        let chunk = re_sdk::log::Chunk::from_arrow_msg(&arrow).unwrap();
        // Paths read back with a leading `/`, which the logging side may leave out.
        let path = chunk.entity_path().to_string();
        let frames = out
            .entry(path.trim_start_matches('/').to_string())
            .or_default();
        if let Some(t) = chunk.timelines().get(&"frame".into()) {
            frames.extend(t.times_raw().iter().copied());
        }
    }
    out
}

/// Runs the binary on `input`, saving to `rrd`: its exit status and standard error.
fn run_logger(input: &[u8], rrd: &Path) -> (bool, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_handpose-rerun"))
        .arg("--save")
        .arg(rrd)
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(input).unwrap();
    let out = child.wait_with_output().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_tracked_recording_is_saved_and_reads_back_with_every_entity() {
    let tmp = tempfile::tempdir().unwrap();
    let snapshots = tracked_recording(&tmp.path().join("recording"));
    assert!(
        snapshots[..FRAMES - 1]
            .iter()
            .all(|s| s.record.status != "no_hand"),
        "the hand is found in every frame but the last"
    );
    assert_eq!(snapshots[FRAMES - 1].record.status, "no_hand");
    let mut input = Vec::new();
    for s in &snapshots {
        s.write_to(&mut input).unwrap();
    }
    let rrd = tmp.path().join("view.rrd");
    let (ok, stderr) = run_logger(&input, &rrd);
    assert!(ok, "the logger failed: {stderr}");
    assert!(stderr.contains(&format!("{FRAMES} frames")), "{stderr}");

    let found = entities(&rrd);
    let all: BTreeSet<i64> = snapshots.iter().map(|s| s.record.frame as i64).collect();
    let with_hand: BTreeSet<i64> = all.iter().copied().take(FRAMES - 1).collect();
    let on = |path: &str| found.get(path).cloned().unwrap_or_default();
    // Every frame has its depth image and times; the hand's entities every frame it was found.
    for path in [
        paths::DEPTH.to_string(),
        format!("{}/total", paths::TIMINGS),
        format!("{}/fit", paths::TIMINGS),
    ] {
        assert_eq!(on(&path), all, "{path}");
    }
    let mut hand_paths = vec![
        paths::CLOUD.to_string(),
        paths::JOINTS.to_string(),
        paths::SKELETON.to_string(),
        paths::FIT_ERROR.to_string(),
    ];
    hand_paths.extend(
        Bone::ALL
            .iter()
            .map(|b| format!("{}/{}", paths::BONES, b.name())),
    );
    for path in &hand_paths {
        assert_eq!(on(path), with_hand, "{path}");
    }
    // The hulls when the model's size changed (at least on the first frame); the camera once;
    // the clear on the frame without a hand.
    for b in Bone::ALL {
        let path = format!("{}/{}/hull", paths::BONES, b.name());
        assert!(on(&path).contains(&0), "{path}: {:?}", on(&path));
    }
    assert!(on(paths::CAMERA).contains(&0));
    assert!(
        on(paths::HAND).contains(&(FRAMES as i64 - 1)),
        "{:?}",
        on(paths::HAND)
    );
    assert!(found.contains_key("world"), "the bones' annotation context");
}

#[test]
fn a_bad_snapshot_ends_the_logger_with_an_error_and_keeps_the_frames_before_it() {
    let tmp = tempfile::tempdir().unwrap();
    let snapshots = tracked_recording(&tmp.path().join("recording"));
    let mut input = Vec::new();
    for s in &snapshots[..3] {
        s.write_to(&mut input).unwrap();
    }
    let good = input.len();
    input.extend_from_slice(&[0xc1, 0x00, 0x17]);
    let rrd = tmp.path().join("view.rrd");
    let (ok, stderr) = run_logger(&input, &rrd);
    assert!(!ok, "garbage must fail the logger");
    assert!(
        stderr.contains(&format!("snapshot 3 (at byte {good} of the input)")),
        "{stderr}"
    );
    let depth = entities(&rrd).remove(paths::DEPTH).unwrap_or_default();
    assert_eq!(
        depth,
        (0..3).collect::<BTreeSet<i64>>(),
        "the frames before it"
    );

    // A snapshot of another format version is refused by name.
    let mut other = snapshots[0].clone();
    other.version += 1;
    let mut input = Vec::new();
    other.write_to(&mut input).unwrap();
    let (ok, stderr) = run_logger(&input, &tmp.path().join("other.rrd"));
    assert!(!ok);
    assert!(stderr.contains("format version 2, expected 1"), "{stderr}");
}
