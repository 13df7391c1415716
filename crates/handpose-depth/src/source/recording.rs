//! Our own recording format: a folder of 16-bit PNG frames and a `manifest.json`.
//!
//! ```text
//! DIR/manifest.json   {"format": "handpose-recording", "version": 1, "width", "height",
//!                      "intrinsics": {fx, fy, cx, cy, y_axis},
//!                      "frames": [{"file": "frames/000000.png", "index": 0, "timestamp_us": 0}, ...]}
//! DIR/frames/000000.png ...
//! DIR/frames.jsonl    while recording: one line a frame, {"file", "index", "timestamp_us"}
//! ```
//!
//! A process can die at any instruction (SIGKILL, a power cut aside), so the recorder never
//! relies on running at the end: `manifest.json` is written when the recording starts (no
//! frames yet) and again after its first frame (the size), and each frame's line is appended to
//! `frames.jsonl` after its PNG is complete. [`Recorder::finish`] writes the full manifest and
//! removes the journal; a folder that still has one was not finished, and [`Recording::open`]
//! replays the frames the journal lists. A line the kill cut short (no line end) is the frame
//! that was being written and is left out; a whole line that does not parse is an error naming
//! the journal's line. Frames written before a kill are in the page cache, which outlives the
//! process, so no `fsync` is needed for that case.

use super::{DepthSource, SizeCheck};
use crate::io;
use crate::{DepthFrame, Error, Intrinsics, Result};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The `format` field of every manifest.
pub const RECORDING_FORMAT: &str = "handpose-recording";
/// The manifest version this crate writes and reads.
pub const RECORDING_VERSION: u32 = 1;
const MANIFEST: &str = "manifest.json";
const JOURNAL: &str = "frames.jsonl";

/// A recording's `manifest.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Always [`RECORDING_FORMAT`].
    pub format: String,
    /// Always [`RECORDING_VERSION`].
    pub version: u32,
    /// Frame width in pixels.
    pub width: u32,
    /// Frame height in pixels.
    pub height: u32,
    /// The camera.
    pub intrinsics: Intrinsics,
    /// The frames, in order.
    pub frames: Vec<ManifestFrame>,
}

/// One frame of a [`Manifest`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ManifestFrame {
    /// The PNG, relative to the recording's folder.
    pub file: String,
    /// The frame's index in its source.
    pub index: u64,
    /// The frame's timestamp in microseconds.
    pub timestamp_us: u64,
}

/// Writes frames into a recording folder. Every frame is in the folder's journal
/// (`frames.jsonl`) as soon as [`Recorder::write`] returns, so a capture killed at any point,
/// SIGKILL included, keeps the frames written so far and [`Recording::open`] replays them;
/// [`Recorder::finish`] (or, as a fallback, dropping the recorder) writes the whole manifest
/// and removes the journal.
#[derive(Debug)]
pub struct Recorder {
    dir: PathBuf,
    manifest: Manifest,
    size: SizeCheck,
    journal: std::fs::File,
    finished: bool,
}

impl Recorder {
    /// Starts a recording in `dir` (created if needed); errors if `dir` already holds one.
    pub fn create(dir: impl AsRef<Path>, intrinsics: Intrinsics) -> Result<Self> {
        let dir = dir.as_ref().to_path_buf();
        if dir.join(MANIFEST).exists() {
            return Err(Error::format(
                &dir,
                "already holds a recording (manifest.json); choose an empty folder",
            ));
        }
        let frames = dir.join("frames");
        std::fs::create_dir_all(&frames).map_err(|e| Error::io(&frames, e))?;
        let journal_path = dir.join(JOURNAL);
        let journal =
            std::fs::File::create(&journal_path).map_err(|e| Error::io(&journal_path, e))?;
        let rec = Recorder {
            dir,
            manifest: Manifest {
                format: RECORDING_FORMAT.into(),
                version: RECORDING_VERSION,
                width: 0,
                height: 0,
                intrinsics,
                frames: Vec::new(),
            },
            size: SizeCheck::default(),
            journal,
            finished: false,
        };
        // The camera is known now; a kill before the first frame leaves an empty recording.
        rec.write_manifest()?;
        Ok(rec)
    }

    /// Appends a frame; errors if its size or intrinsics differ from the recording's.
    pub fn write(&mut self, frame: &DepthFrame) -> Result<()> {
        let file = format!("frames/{:06}.png", self.manifest.frames.len());
        let path = self.dir.join(&file);
        // Refused here rather than left to the PNG encoder, which calls it an I/O error.
        io::check_frame_size(
            &path,
            &format!("frame {}", frame.index),
            frame.width().into(),
            frame.height().into(),
        )?;
        self.size.check(&path, frame.width(), frame.height())?;
        if frame.intrinsics != self.manifest.intrinsics {
            return Err(Error::format(
                &path,
                format!(
                    "frame {} has intrinsics {:?}, the recording {:?}",
                    frame.index, frame.intrinsics, self.manifest.intrinsics
                ),
            ));
        }
        io::write_depth_png(&path, frame)?;
        let entry = ManifestFrame {
            file,
            index: frame.index,
            timestamp_us: frame.timestamp_us,
        };
        // The PNG is whole before its line exists; one `write` of a whole line, so a kill
        // leaves whole lines and at most one cut-short last line.
        let mut line = serde_json::to_string(&entry)
            .map_err(|e| Error::format(&path, format!("cannot encode the journal line: {e}")))?;
        line.push('\n');
        if self.manifest.frames.is_empty() {
            // Before the first line: a journal's frames always have the manifest's size.
            self.manifest.width = frame.width();
            self.manifest.height = frame.height();
            self.write_manifest_header()?;
        }
        let journal = self.dir.join(JOURNAL);
        self.journal
            .write_all(line.as_bytes())
            .map_err(|e| Error::io(&journal, e))?;
        self.manifest.frames.push(entry);
        Ok(())
    }

    /// Number of frames written.
    pub fn len(&self) -> usize {
        self.manifest.frames.len()
    }

    /// True before the first frame.
    pub fn is_empty(&self) -> bool {
        self.manifest.frames.is_empty()
    }

    /// Writes the manifest and removes the journal; returns the recording's folder.
    pub fn finish(mut self) -> Result<PathBuf> {
        self.write_manifest()?;
        let journal = self.dir.join(JOURNAL);
        std::fs::remove_file(&journal).map_err(|e| Error::io(&journal, e))?;
        self.finished = true;
        Ok(self.dir.clone())
    }

    /// Records every frame of `source` into `dir`; returns the number of frames. Stops at the
    /// source's first error (the frames before it are kept and the manifest is written).
    pub fn record<S: DepthSource>(source: S, dir: impl AsRef<Path>) -> Result<usize> {
        let mut rec = Recorder::create(dir, source.intrinsics())?;
        let mut outcome = Ok(());
        for frame in source {
            if let Err(e) = frame.and_then(|f| rec.write(&f)) {
                outcome = Err(e);
                break;
            }
        }
        let n = rec.len();
        rec.finish()?;
        outcome.map(|()| n)
    }

    /// The manifest with the size but no frame list (the journal has that): written once, so
    /// that a recording's cost per frame does not grow with its length.
    fn write_manifest_header(&self) -> Result<()> {
        self.write_manifest_of(&Manifest {
            frames: Vec::new(),
            ..self.manifest.clone()
        })
    }

    fn write_manifest(&self) -> Result<()> {
        self.write_manifest_of(&self.manifest)
    }

    fn write_manifest_of(&self, manifest: &Manifest) -> Result<()> {
        let path = self.dir.join(MANIFEST);
        let tmp = self.dir.join("manifest.json.tmp");
        let text = serde_json::to_string_pretty(manifest)
            .map_err(|e| Error::format(&path, format!("cannot encode the manifest: {e}")))?;
        // Write then rename, so that a reader never sees half a manifest.
        std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, e))?;
        std::fs::rename(&tmp, &path).map_err(|e| Error::io(&path, e))
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        if !self.finished {
            // Best effort: an error here has nowhere to go, and the journal already lists the
            // frames; with the manifest whole, the journal is no longer needed.
            if self.write_manifest().is_ok() {
                let _ = std::fs::remove_file(self.dir.join(JOURNAL));
            }
        }
    }
}

/// Replays a recording written by [`Recorder`], with its own indices and timestamps.
#[derive(Clone, Debug)]
pub struct Recording {
    dir: PathBuf,
    manifest: Manifest,
    next: usize,
}

impl Recording {
    /// Whether `dir` holds a recording rather than a dataset: a `manifest.json` and no `Depth/`
    /// folder (a synthetic dataset in the ICVL layout has a manifest of its own).
    pub fn is_recording(dir: impl AsRef<Path>) -> bool {
        let dir = dir.as_ref();
        dir.join(MANIFEST).is_file() && !dir.join("Depth").is_dir()
    }

    /// Reads `dir/manifest.json`, and the frames of `dir/frames.jsonl` if the recording was not
    /// finished (its recorder was killed).
    pub fn open(dir: impl AsRef<Path>) -> Result<Self> {
        let dir = dir.as_ref().to_path_buf();
        let path = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        let mut manifest = Manifest::from_json(&text, &path)?;
        if let Some(frames) = read_journal(&dir.join(JOURNAL))? {
            manifest.frames = frames;
        }
        Ok(Recording {
            dir,
            manifest,
            next: 0,
        })
    }

    /// The manifest.
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.manifest.frames.len()
    }

    /// True if the recording has no frame.
    pub fn is_empty(&self) -> bool {
        self.manifest.frames.is_empty()
    }

    /// Loads frame `i`.
    pub fn load(&self, i: usize) -> Result<DepthFrame> {
        let path = self.dir.join(&self.manifest.frames[i].file);
        let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
        self.manifest.frame_from_png(i, &bytes, &path)
    }
}

impl Manifest {
    /// Parses and checks the text of a `manifest.json` (its format and version, its intrinsics);
    /// `path` only names the source in errors.
    pub fn from_json(text: &str, path: &Path) -> Result<Manifest> {
        let manifest: Manifest = serde_json::from_str(text)
            .map_err(|e| Error::parse(path, e.line(), format!("not a recording manifest: {e}")))?;
        if manifest.format != RECORDING_FORMAT || manifest.version != RECORDING_VERSION {
            return Err(Error::format(
                path,
                format!(
                    "format {:?} version {}: expected {RECORDING_FORMAT:?} version {RECORDING_VERSION}",
                    manifest.format, manifest.version
                ),
            ));
        }
        manifest
            .intrinsics
            .check()
            .map_err(|e| Error::format(path, format!("field \"intrinsics\": {e}")))?;
        Ok(manifest)
    }

    /// Decodes frame `i` of the recording from the bytes of its PNG (`frames[i].file`): a
    /// 16-bit depth PNG of the manifest's size, given the manifest's intrinsics and the frame's
    /// index and timestamp; `path` only names the source in errors.
    pub fn frame_from_png(&self, i: usize, png: &[u8], path: &Path) -> Result<DepthFrame> {
        let m = &self.frames[i];
        let frame =
            io::depth_png_from_bytes(png, path, &self.intrinsics, io::DepthUnit::MILLIMETRE)?;
        SizeCheck(Some((self.width, self.height))).check(path, frame.width(), frame.height())?;
        Ok(frame.with_time(m.index, m.timestamp_us))
    }
}

/// Parses the bytes of an unfinished recording's journal (`frames.jsonl`): its whole lines, in
/// order, each a frame named `frames/NNNNNN.png` by its position; what follows the last line
/// end is the line a kill cut short and is left out. `path` only names the source in errors.
pub fn parse_journal(bytes: &[u8], path: &Path) -> Result<Vec<ManifestFrame>> {
    // What follows the last line end is the line the kill cut short.
    let whole = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let text = std::str::from_utf8(&bytes[..whole]).map_err(|e| {
        Error::format(
            path,
            format!(
                "byte {}: not UTF-8 text: a journal holds JSON lines",
                e.valid_up_to()
            ),
        )
    })?;
    text.lines()
        .enumerate()
        .map(|(i, line)| {
            let frame: ManifestFrame = serde_json::from_str(line).map_err(|e| {
                Error::parse(path, i + 1, format!("not a recording journal line: {e}"))
            })?;
            let expected = format!("frames/{i:06}.png");
            if frame.file != expected {
                return Err(Error::parse(
                    path,
                    i + 1,
                    format!(
                        "names {:?}: expected {expected:?} (frames in order)",
                        frame.file
                    ),
                ));
            }
            Ok(frame)
        })
        .collect()
}

/// The frames an unfinished recording's journal lists (`None` without a journal): its whole
/// lines, in order.
fn read_journal(path: &Path) -> Result<Option<Vec<ManifestFrame>>> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(Error::io(path, e)),
    };
    parse_journal(&bytes, path).map(Some)
}

impl Iterator for Recording {
    type Item = Result<DepthFrame>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.next >= self.manifest.frames.len() {
            return None;
        }
        self.next += 1;
        Some(self.load(self.next - 1))
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.manifest.frames.len() - self.next;
        (n, Some(n))
    }
}

impl DepthSource for Recording {
    fn intrinsics(&self) -> Intrinsics {
        self.manifest.intrinsics
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::YAxis;
    use crate::io::test_util::tmp;
    use proptest::prelude::*;

    /// An in-memory source for the tests.
    struct Frames(std::vec::IntoIter<DepthFrame>, Intrinsics);
    impl Iterator for Frames {
        type Item = Result<DepthFrame>;
        fn next(&mut self) -> Option<Self::Item> {
            self.0.next().map(Ok)
        }
    }
    impl DepthSource for Frames {
        fn intrinsics(&self) -> Intrinsics {
            self.1
        }
    }

    fn arb_intrinsics() -> impl Strategy<Value = Intrinsics> {
        (
            1.0f32..2000.0,
            1.0f32..2000.0,
            -10.0f32..700.0,
            -10.0f32..500.0,
            any::<bool>(),
        )
            .prop_map(|(fx, fy, cx, cy, up)| Intrinsics {
                fx,
                fy,
                cx,
                cy,
                y_axis: if up { YAxis::Up } else { YAxis::Down },
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        #[test]
        fn recording_round_trip_is_exact(
            k in arb_intrinsics(),
            w in 1u32..24,
            h in 1u32..16,
            n in 0usize..5,
            seed in any::<u64>(),
            times in proptest::collection::vec(any::<u64>(), 5),
        ) {
            let frames: Vec<DepthFrame> = (0..n)
                .map(|i| {
                    let d = (0..w * h)
                        .map(|p| {
                            let x = seed
                                .wrapping_add(u64::from(p).wrapping_mul(0x9E37_79B9_7F4A_7C15))
                                .wrapping_add(i as u64)
                                .wrapping_mul(6_364_136_223_846_793_005);
                            (x >> 48) as u16
                        })
                        .collect();
                    DepthFrame::new(w, h, d, k).unwrap().with_time(seed.wrapping_add(i as u64), times[i])
                })
                .collect();
            let dir = tmp();
            let out = dir.path().join("rec");
            let count = Recorder::record(Frames(frames.clone().into_iter(), k), &out).unwrap();
            prop_assert_eq!(count, n);
            let rec = Recording::open(&out).unwrap();
            prop_assert_eq!(rec.intrinsics(), k);
            let back: Vec<DepthFrame> = rec.map(Result::unwrap).collect();
            prop_assert_eq!(back, frames);
        }
    }

    #[test]
    fn size_and_intrinsics_changes_are_refused() {
        let dir = tmp();
        let mut rec = Recorder::create(dir.path(), Intrinsics::ICVL).unwrap();
        rec.write(&DepthFrame::empty(4, 4, Intrinsics::ICVL))
            .unwrap();
        let e = rec
            .write(&DepthFrame::empty(5, 4, Intrinsics::ICVL))
            .unwrap_err();
        assert!(matches!(e, Error::SizeChanged { .. }), "{e}");
        let e = rec
            .write(&DepthFrame::empty(4, 4, Intrinsics::NYU))
            .unwrap_err();
        assert!(e.to_string().contains("intrinsics"), "{e}");
        rec.finish().unwrap();
        let e = Recorder::create(dir.path(), Intrinsics::ICVL).unwrap_err();
        assert!(e.to_string().contains("already holds a recording"), "{e}");
        assert_eq!(Recording::open(dir.path()).unwrap().len(), 1);
    }

    #[test]
    fn a_dropped_recorder_still_leaves_a_manifest() {
        let dir = tmp();
        {
            let mut rec = Recorder::create(dir.path(), Intrinsics::ICVL).unwrap();
            rec.write(&DepthFrame::empty(4, 4, Intrinsics::ICVL))
                .unwrap();
        }
        assert_eq!(Recording::open(dir.path()).unwrap().len(), 1);
    }

    #[test]
    fn a_recorder_that_never_finishes_leaves_every_written_frame() {
        let dir = tmp();
        let frames: Vec<DepthFrame> = (0..3u16)
            .map(|i| {
                DepthFrame::new(4, 3, vec![100 + i; 12], Intrinsics::ICVL)
                    .unwrap()
                    .with_time(u64::from(i) + 7, u64::from(i) * 33_333)
            })
            .collect();
        {
            let rec = Recorder::create(dir.path(), Intrinsics::ICVL).unwrap();
            // Killed before the first frame: a recording of none.
            std::mem::forget(rec);
        }
        assert_eq!(Recording::open(dir.path()).unwrap().len(), 0);
        let dir = tmp();
        let mut rec = Recorder::create(dir.path(), Intrinsics::ICVL).unwrap();
        for f in &frames {
            rec.write(f).unwrap();
        }
        // No `finish`, no `Drop`: what a SIGKILL leaves. The kill also cut the next frame's
        // line short.
        std::mem::forget(rec);
        let journal = dir.path().join(JOURNAL);
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&journal)
            .unwrap();
        f.write_all(br#"{"file": "frames/0000"#).unwrap();
        let back: Vec<DepthFrame> = Recording::open(dir.path())
            .unwrap()
            .map(Result::unwrap)
            .collect();
        assert_eq!(back, frames);

        // A whole line that is not a frame is an error naming the journal's line.
        f.write_all(b"\n").unwrap();
        let e = Recording::open(dir.path()).unwrap_err();
        assert!(matches!(e, Error::Parse { line: 4, .. }), "{e}");

        // A finished recording has no journal left.
        let dir = tmp();
        let mut rec = Recorder::create(dir.path(), Intrinsics::ICVL).unwrap();
        rec.write(&frames[0]).unwrap();
        rec.finish().unwrap();
        assert!(!dir.path().join(JOURNAL).exists());
        assert_eq!(Recording::open(dir.path()).unwrap().len(), 1);
    }

    #[test]
    fn bad_manifests_and_frames_are_errors() {
        let dir = tmp();
        let e = Recording::open(dir.path()).unwrap_err();
        assert!(matches!(e, Error::Io { .. }), "{e}");
        std::fs::write(dir.path().join(MANIFEST), "{\n\"format\": 3\n}").unwrap();
        let e = Recording::open(dir.path()).unwrap_err();
        assert!(matches!(e, Error::Parse { line: 2, .. }), "{e}");
        std::fs::remove_file(dir.path().join(MANIFEST)).unwrap();
        let mut rec = Recorder::create(dir.path(), Intrinsics::ICVL).unwrap();
        rec.write(&DepthFrame::empty(4, 4, Intrinsics::ICVL))
            .unwrap();
        rec.finish().unwrap();
        // A frame replaced by one of another size.
        io::write_depth_png(
            dir.path().join("frames/000000.png"),
            &DepthFrame::empty(2, 2, Intrinsics::ICVL),
        )
        .unwrap();
        let e = Recording::open(dir.path())
            .unwrap()
            .next()
            .unwrap()
            .unwrap_err();
        assert!(matches!(e, Error::SizeChanged { .. }), "{e}");
        let text = std::fs::read_to_string(dir.path().join(MANIFEST)).unwrap();
        std::fs::write(
            dir.path().join(MANIFEST),
            text.replace("\"version\": 1", "\"version\": 9"),
        )
        .unwrap();
        let e = Recording::open(dir.path()).unwrap_err();
        assert!(e.to_string().contains("version 9"), "{e}");
    }
}
