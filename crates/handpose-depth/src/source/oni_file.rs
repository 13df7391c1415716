//! `.oni` depth playback in pure Rust (no OpenNI needed): the recording's depth stream, decoded
//! from its `16zT` / `16z` / raw frames.

use super::DepthSource;
use crate::io::{OniFrameRecord, OniInfo, OniNode, decode_oni_depth, read_oni_info};
use crate::{DepthFrame, Error, Intrinsics, Result, YAxis};
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// OpenNI's pixel format code for depth in 100 µm units.
const DEPTH_100_UM: u32 = 101;

/// The depth stream of a parsed `.oni` recording: what [`OniFile`] needs to decode its frames,
/// whether their bytes come from a file or from memory.
#[derive(Clone, Debug)]
pub struct OniDepthStream {
    node: OniNode,
    records: Vec<OniFrameRecord>,
    width: u32,
    height: u32,
    intrinsics: Intrinsics,
}

impl OniDepthStream {
    /// The (first) depth stream of `info`; errors, naming the streams it has, if there is none,
    /// and on a depth stream without a recorded size or of a size no reader accepts. `path`
    /// only names the source in errors.
    pub fn new(info: &OniInfo, path: &Path) -> Result<Self> {
        let Some(node) = info.depth_node().cloned() else {
            return Err(Error::format(
                path,
                format!(
                    "the recording has no depth stream; its streams: {}",
                    info.describe_nodes()
                ),
            ));
        };
        let Some((width, height)) = node.size else {
            return Err(Error::format(
                path,
                format!(
                    "depth stream {} records no image size (xnMapOutputMode)",
                    node.name
                ),
            ));
        };
        crate::io::check_frame_size(
            path,
            &format!("depth stream {}'s xnMapOutputMode", node.name),
            width.into(),
            height.into(),
        )?;
        let records: Vec<OniFrameRecord> = info
            .frames
            .iter()
            .filter(|r| r.node_id == node.id)
            .copied()
            .collect();
        Ok(OniDepthStream {
            node,
            records,
            width,
            height,
            intrinsics: Intrinsics {
                y_axis: YAxis::Down,
                ..Intrinsics::NYU.scaled(width as f32 / 640.0)
            },
        })
    }

    /// The stream's frames, in file order.
    pub fn records(&self) -> &[OniFrameRecord] {
        &self.records
    }

    /// Decodes frame `i` from `payload`, the `records()[i].len` bytes at `records()[i].offset`
    /// of the file; `path` only names the source in errors.
    pub fn decode(&self, i: usize, payload: &[u8], path: &Path) -> Result<DepthFrame> {
        let r = self.records[i];
        let mut depth = vec![0u16; self.width as usize * self.height as usize];
        decode_oni_depth(&self.node.codec, payload, &mut depth).map_err(|m| {
            Error::format(
                path,
                format!("frame {} (byte {}): {m}", r.frame_number, r.offset),
            )
        })?;
        if self.node.pixel_format == Some(DEPTH_100_UM) {
            for d in &mut depth {
                *d = ((u32::from(*d) + 5) / 10) as u16;
            }
        }
        Ok(
            DepthFrame::new(self.width, self.height, depth, self.intrinsics)?
                .with_time(u64::from(r.frame_number), r.timestamp_us),
        )
    }
}

/// Replays the depth stream of an `.oni` recording without OpenNI.
///
/// `.oni` files carry no pinhole model, so the intrinsics are a Kinect 1's scaled to the
/// resolution unless [`OniFile::with_intrinsics`] says otherwise. Frames keep the recorder's
/// frame numbers and timestamps (µs).
#[derive(Debug)]
pub struct OniFile {
    path: PathBuf,
    file: File,
    stream: OniDepthStream,
    next: usize,
    buf: Vec<u8>,
}

impl OniFile {
    /// Opens the recording's (first) depth stream; errors, naming the streams it has, if there
    /// is none, and on a depth stream without a recorded size.
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        let info = read_oni_info(&path)?;
        let stream = OniDepthStream::new(&info, &path)?;
        let file = File::open(&path).map_err(|e| Error::io(&path, e))?;
        Ok(OniFile {
            path,
            file,
            stream,
            next: 0,
            buf: Vec::new(),
        })
    }

    /// Uses these intrinsics.
    pub fn with_intrinsics(mut self, intrinsics: Intrinsics) -> Self {
        self.stream.intrinsics = intrinsics;
        self
    }

    /// Number of depth frames.
    pub fn len(&self) -> usize {
        self.stream.records.len()
    }

    /// True if the depth stream has no frame.
    pub fn is_empty(&self) -> bool {
        self.stream.records.is_empty()
    }

    /// The depth stream's size (width, height).
    pub fn size(&self) -> (u32, u32) {
        (self.stream.width, self.stream.height)
    }

    /// Loads frame `i` (0-based position in the file, not the recorder's frame number).
    pub fn load(&mut self, i: usize) -> Result<DepthFrame> {
        let r = self.stream.records[i];
        self.buf.resize(r.len, 0);
        self.file
            .seek(SeekFrom::Start(r.offset as u64))
            .and_then(|_| self.file.read_exact(&mut self.buf))
            .map_err(|e| Error::io(&self.path, e))?;
        self.stream.decode(i, &self.buf, &self.path)
    }
}

impl Iterator for OniFile {
    type Item = Result<DepthFrame>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.next >= self.stream.records.len() {
            return None;
        }
        self.next += 1;
        Some(self.load(self.next - 1))
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.stream.records.len() - self.next;
        (n, Some(n))
    }
}

impl DepthSource for OniFile {
    fn intrinsics(&self) -> Intrinsics {
        self.stream.intrinsics
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture() -> PathBuf {
        PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/data/dummy_depth_5frames.oni"
        ))
    }

    #[test]
    fn the_dummy_recording_decodes_to_five_depth_frames() {
        let src = OniFile::open(fixture()).unwrap();
        assert_eq!((src.len(), src.size()), (5, (320, 240)));
        let frames: Vec<DepthFrame> = src.map(Result::unwrap).collect();
        for (k, f) in frames.iter().enumerate() {
            assert_eq!(f.index, k as u64 + 1);
            assert_eq!(f.timestamp_us, 33_000 * k as u64);
            // The dummy device draws readings of at most 2000 mm on an empty background,
            // a few hundred pixels of them (375-479 seen live).
            let (_, hi) = f.depth_range().unwrap();
            assert_eq!(hi, 2000);
            assert!((300..600).contains(&f.valid_count()), "{}", f.valid_count());
        }
    }

    #[test]
    fn recordings_without_depth_and_corrupt_frames_are_errors() {
        let dir = crate::io::test_util::tmp();
        let mut bytes = std::fs::read(fixture()).unwrap();
        // Cut the first frame's payload short by overwriting its end with a table escape.
        let first = crate::io::read_oni_info(fixture()).unwrap().frames[0];
        for b in &mut bytes[first.offset + 50..first.offset + first.len] {
            *b = 0xFF;
        }
        let p = dir.path().join("bad.oni");
        std::fs::write(&p, bytes).unwrap();
        let e = OniFile::open(&p).unwrap().next().unwrap().unwrap_err();
        assert!(e.to_string().contains("frame 1"), "{e}");
        // Last, as it needs the real data (an image-only Kinect recording).
        let shared = handpose_testdata::require_data!("oni/recording.oni");
        let e = OniFile::open(shared).unwrap_err();
        assert!(e.to_string().contains("no depth stream"), "{e}");
    }
}
