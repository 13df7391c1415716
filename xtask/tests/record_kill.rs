//! `cargo xtask track --record DIR` killed with SIGKILL (no handler runs, no destructor) leaves a
//! recording that replays every frame it had written: the real binary in a child process,
//! killed by its pid mid-run.

use handpose::depth::io::write_depth_png;
use handpose::depth::{DepthFrame, Recording};
use handpose::synth::dataset::{FrameMaker, SceneParams, SynthParams, plan_sequence};
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Frames the run could track, far more than it gets to before the kill.
const FRAMES: usize = 600;
/// Frames rendered (and repeated) to make them.
const RENDERED: usize = 40;

/// Writes the source folder of PNG frames and a forest; returns the frames.
fn source_and_forest(dir: &Path) -> Vec<DepthFrame> {
    let mut p = SynthParams::icvl(5, 1, RENDERED);
    p.scene = SceneParams::empty();
    let config = p.check().unwrap();
    let plan = plan_sequence(&config, 0).unwrap();
    let mut maker = FrameMaker::new(&config, &plan.model).unwrap();
    let rendered: Vec<_> = (0..RENDERED).map(|f| maker.make(&plan, 0, f)).collect();
    // Its labels do not matter: the run is killed, not scored.
    let forest = handpose_experiment::tiny_forest().unwrap();
    forest.save(dir.join("tiny.forest")).unwrap();
    let src = dir.join("src");
    std::fs::create_dir_all(&src).unwrap();
    (0..FRAMES)
        .map(|i| {
            let f = rendered[i % RENDERED].depth.clone();
            write_depth_png(src.join(format!("frame_{i:04}.png")), &f).unwrap();
            f
        })
        .collect()
}

fn journal_lines(rec: &Path) -> usize {
    std::fs::read(rec.join("frames.jsonl"))
        .map(|b| b.iter().filter(|&&c| c == b'\n').count())
        .unwrap_or(0)
}

#[test]
fn a_recording_killed_with_sigkill_replays_every_frame_written() {
    let tmp = tempfile::tempdir().unwrap();
    let frames = source_and_forest(tmp.path());
    let rec = tmp.path().join("rec");
    let mut child = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["track", "--camera", "icvl", "--source"])
        .arg(format!("dir:{}", tmp.path().join("src").display()))
        .arg("--forest")
        .arg(tmp.path().join("tiny.forest"))
        .arg("--record")
        .arg(&rec)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let seen = loop {
        let n = journal_lines(&rec);
        if n >= 20 {
            break n;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before the kill"
        );
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no 20 frames recorded in 120 s"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    // `Child::kill` is SIGKILL on Unix, sent to the child's pid.
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.signal(), Some(9), "{status:?}");

    let recording = Recording::open(&rec).unwrap();
    let n = recording.len();
    let pngs = std::fs::read_dir(rec.join("frames")).unwrap().count();
    eprintln!("killed after {seen} journal lines seen; {n} frames replay, {pngs} PNG files");
    assert!(
        n >= seen,
        "{n} frames replay, {seen} were written before the kill"
    );
    // At most the PNG the kill interrupted is not in the journal.
    assert!(pngs <= n + 1, "{pngs} PNG files, {n} in the journal");
    assert!(n < FRAMES, "the kill came after the last frame");
    for (i, frame) in recording.enumerate() {
        let frame = frame.unwrap_or_else(|e| panic!("frame {i}: {e}"));
        assert_eq!(frame.index, i as u64);
        assert_eq!(frame.depth(), frames[i].depth(), "frame {i}");
    }
}
