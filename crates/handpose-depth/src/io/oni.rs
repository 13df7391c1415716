//! The container header of OpenNI `.oni` recordings (the `NI10` format both OpenNI 1 and 2
//! write), read without OpenNI, so that a file can be described and a recording without a
//! depth stream refused with a clear message before any driver sees it.
//!
//! Layout: a 24-byte header (`NI10`, version `u8 u8 u16 u32`, max timestamp `u64`, max node id
//! `u32`), then records, each `NIR\0`, type, node id, fields size (header included), payload
//! size (all `u32` little-endian) and an undo position (`u64`). A node-added record's fields
//! are the node's name (`u32` length, bytes with a trailing NUL), its type (`u32`: 1 device,
//! 2 depth, 3 image, 4 audio, 5 IR, ...), its codec (four characters), and in newer files its
//! frame count and timestamp range. Property records (`u32` name length, name, then the
//! value: `u64` for ints, `u32` size + bytes for general ones) give a depth node's resolution
//! (`xnMapOutputMode`: width, height, fps) and unit (`oniPixelFormat`: 100 = 1 mm, 101 = 100 µm).
//! New-data records carry a frame: timestamp (`u64` µs) and frame number (`u32`) as fields,
//! the encoded image as payload: `16zT` (a table of the values used, then the `16z` stream of
//! table indices), `16z` (a first `u16`, then nibble pairs of differences in -6..=6, escapes
//! `0xF?`/`0xFF` for a byte difference in -64..=63 or a full big-endian value, and `0xE?`
//! for runs of unchanged pairs), or `NONE` (raw little-endian `u16`).

use crate::{Error, Result};
use std::path::Path;

const RECORD_HEADER: usize = 28;
const RECORD_NODE_ADDED_1_0_0_4: u32 = 0x02;
const RECORD_END: u32 = 0x0B;
const RECORD_NODE_ADDED_1_0_0_5: u32 = 0x0C;
const RECORD_NODE_ADDED: u32 = 0x0D;
const RECORD_INT_PROPERTY: u32 = 0x03;
const RECORD_GENERAL_PROPERTY: u32 = 0x06;
const RECORD_NEW_DATA: u32 = 0x0A;

/// The OpenNI node type of a depth stream.
pub const ONI_NODE_DEPTH: u32 = 2;

/// What an `.oni` file's header and node records say.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OniInfo {
    /// The file format version (major, minor, maintenance, build).
    pub version: (u8, u8, u16, u32),
    /// The recorded nodes (streams), in file order.
    pub nodes: Vec<OniNode>,
    /// Every recorded frame of every node, in file order.
    pub frames: Vec<OniFrameRecord>,
}

/// Where one recorded frame is in an `.oni` file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OniFrameRecord {
    /// The node (stream) it belongs to.
    pub node_id: u32,
    /// Its timestamp in µs.
    pub timestamp_us: u64,
    /// The recorder's frame number (from 1).
    pub frame_number: u32,
    /// Byte offset of the encoded image.
    pub offset: usize,
    /// Length of the encoded image in bytes.
    pub len: usize,
}

/// One recorded node (a stream) of an `.oni` file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OniNode {
    /// The node's id in the file.
    pub id: u32,
    /// The node's name, e.g. `Depth` or `Image1`.
    pub name: String,
    /// OpenNI's node type ([`ONI_NODE_DEPTH`] = depth).
    pub node_type: u32,
    /// The codec's four characters, e.g. `16zT` or `JPEG`.
    pub codec: String,
    /// The number of frames, when the file records it.
    pub frames: Option<u32>,
    /// Image size (`xnMapOutputMode`), when recorded.
    pub size: Option<(u32, u32)>,
    /// OpenNI's pixel format (`oniPixelFormat`: 100 = depth in 1 mm, 101 = in 100 µm).
    pub pixel_format: Option<u32>,
}

impl OniNode {
    /// A readable name of the node type.
    pub fn type_name(&self) -> &'static str {
        match self.node_type {
            1 => "device",
            2 => "depth",
            3 => "image",
            4 => "audio",
            5 => "IR",
            6 => "user",
            _ => "other",
        }
    }
}

impl OniInfo {
    /// The first depth node, if the recording has one.
    pub fn depth_node(&self) -> Option<&OniNode> {
        self.nodes.iter().find(|n| n.node_type == ONI_NODE_DEPTH)
    }

    /// The nodes as `name (type, codec, N frames)`, for messages.
    pub fn describe_nodes(&self) -> String {
        if self.nodes.is_empty() {
            return "none".into();
        }
        self.nodes
            .iter()
            .map(|n| {
                let frames = n.frames.map_or(String::new(), |f| format!(", {f} frames"));
                format!("{} ({}, codec {}{frames})", n.name, n.type_name(), n.codec)
            })
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// Reads the header and node records of an `.oni` recording.
///
/// The file is streamed: only record headers and fields are read, frame payloads are skipped,
/// so a recording of any length costs memory in proportion to its record count.
pub fn read_oni_info(path: impl AsRef<Path>) -> Result<OniInfo> {
    let path = path.as_ref();
    let io_err = |e| Error::io(path, e);
    let file = std::fs::File::open(path).map_err(io_err)?;
    let file_len = file.metadata().map_err(io_err)?.len();
    oni_info_from_reader(std::io::BufReader::new(file), file_len, path)
}

/// Reads the header and node records of an `.oni` recording of `file_len` bytes from `r`, as
/// [`read_oni_info`] reads a file (streamed: frame payloads are skipped, not read); `path` only
/// names the source in errors. Gives what [`parse_oni_info`] gives on the same bytes, errors
/// included.
pub fn oni_info_from_reader(
    mut r: impl std::io::Read + std::io::Seek,
    file_len: u64,
    path: &Path,
) -> Result<OniInfo> {
    use std::io::SeekFrom;
    let io_err = |e| Error::io(path, e);
    let mut head = [0u8; 24];
    let n = read_up_to(&mut r, &mut head).map_err(io_err)?;
    let mut records = Records::new(&head[..n], path)?;
    let mut at = n as u64;
    while at < file_len {
        let mut h = [0u8; RECORD_HEADER];
        let got = read_up_to(&mut r, &mut h).map_err(io_err)?;
        let Some((kind, fields, payload)) =
            records.header(&h[..got], at, file_len.saturating_sub(at))?
        else {
            break;
        };
        let mut f = vec![0u8; fields - RECORD_HEADER];
        r.read_exact(&mut f).map_err(io_err)?;
        let id = u32_at(&h, 8).unwrap_or_default();
        records.record(kind, id, &f, at as usize, payload)?;
        r.seek(SeekFrom::Current(payload as i64)).map_err(io_err)?;
        at += (fields + payload) as u64;
    }
    Ok(records.info)
}

/// Reads until `buf` is full or the input ends; returns the count read.
fn read_up_to(r: &mut impl std::io::Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    b.get(at..at + 4)
        .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

/// Parses the bytes of an `.oni` file; `path` only names the source in errors.
pub fn parse_oni_info(bytes: &[u8], path: &Path) -> Result<OniInfo> {
    let mut records = Records::new(&bytes[..24.min(bytes.len())], path)?;
    let mut at = 24;
    while at < bytes.len() {
        let h = &bytes[at..(at + RECORD_HEADER).min(bytes.len())];
        let Some((kind, fields, payload)) =
            records.header(h, at as u64, (bytes.len() - at) as u64)?
        else {
            break;
        };
        let id = u32_at(h, 8).unwrap_or_default();
        records.record(
            kind,
            id,
            &bytes[at + RECORD_HEADER..at + fields],
            at,
            payload,
        )?;
        at += fields + payload;
    }
    Ok(records.info)
}

/// The records of an `.oni` file read so far: what [`parse_oni_info`] (bytes in memory) and
/// [`oni_info_from_reader`] (a stream that skips payloads) share, so that both read and refuse
/// alike and name the same byte.
struct Records<'p> {
    path: &'p Path,
    info: OniInfo,
}

impl<'p> Records<'p> {
    /// Checks the 24-byte file header (`head` is what the file has of it).
    fn new(head: &[u8], path: &'p Path) -> Result<Self> {
        if head.len() < 24 || &head[..4] != b"NI10" {
            return Err(Error::format(
                path,
                "not an OpenNI recording: expected the magic NI10 and a 24-byte header",
            ));
        }
        let version = (
            head[4],
            head[5],
            u16::from_le_bytes([head[6], head[7]]),
            u32_at(head, 8).unwrap_or_default(),
        );
        Ok(Records {
            path,
            info: OniInfo {
                version,
                nodes: Vec::new(),
                frames: Vec::new(),
            },
        })
    }

    /// Checks the record header `h` (what the file has of it) at byte `at`, `left` bytes before
    /// the end: its type, fields size (header included) and payload size, or `None` at the end
    /// record.
    fn header(&self, h: &[u8], at: u64, left: u64) -> Result<Option<(u32, usize, usize)>> {
        let path = self.path;
        let truncated = |what: &str| {
            Error::format(
                path,
                format!("truncated OpenNI recording: {what} at byte {at} runs past the end"),
            )
        };
        if h.len() < RECORD_HEADER {
            return Err(truncated("a record header"));
        }
        if &h[..4] != b"NIR\0" {
            return Err(Error::format(
                path,
                format!("corrupt OpenNI recording: no record (NIR) at byte {at}"),
            ));
        }
        let kind = u32_at(h, 4).unwrap_or_default();
        let fields = u32_at(h, 12).unwrap_or_default();
        let payload = u32_at(h, 16).unwrap_or_default();
        if (fields as usize) < RECORD_HEADER {
            return Err(Error::format(
                path,
                format!("corrupt OpenNI recording: record at byte {at} has fields size {fields}"),
            ));
        }
        if u64::from(fields) + u64::from(payload) > left {
            return Err(truncated("a record"));
        }
        if kind == RECORD_END {
            return Ok(None);
        }
        Ok(Some((kind, fields as usize, payload as usize)))
    }

    /// Takes in the record of `kind` for node `id` at byte `at`: `f` its fields after the
    /// header, `payload` the size of the payload that follows them.
    fn record(&mut self, kind: u32, id: u32, f: &[u8], at: usize, payload: usize) -> Result<()> {
        let path = self.path;
        let nodes = &mut self.info.nodes;
        if matches!(
            kind,
            RECORD_NODE_ADDED | RECORD_NODE_ADDED_1_0_0_5 | RECORD_NODE_ADDED_1_0_0_4
        ) {
            let bad = || {
                Error::format(
                    path,
                    format!("corrupt OpenNI recording: node record at byte {at} is malformed"),
                )
            };
            let name_len = u32_at(f, 0).ok_or_else(bad)? as usize;
            let name_bytes = f.get(4..4 + name_len).ok_or_else(bad)?;
            let name = String::from_utf8_lossy(name_bytes)
                .trim_end_matches('\0')
                .to_owned();
            let rest = &f[4 + name_len..];
            let node_type = u32_at(rest, 0).ok_or_else(bad)?;
            let codec_bytes = rest.get(4..8).ok_or_else(bad)?;
            let codec = String::from_utf8_lossy(codec_bytes)
                .trim_end_matches('\0')
                .to_owned();
            let frames = if kind == RECORD_NODE_ADDED_1_0_0_4 {
                None
            } else {
                u32_at(rest, 8)
            };
            nodes.push(OniNode {
                id,
                name,
                node_type,
                codec,
                frames,
                size: None,
                pixel_format: None,
            });
        } else if matches!(kind, RECORD_INT_PROPERTY | RECORD_GENERAL_PROPERTY) {
            let name_len = u32_at(f, 0).unwrap_or(u32::MAX) as usize;
            let name = f.get(4..4 + name_len.min(f.len())).unwrap_or_default();
            let value = f.get(4 + name_len..).unwrap_or_default();
            if let Some(node) = nodes.iter_mut().find(|n| n.id == id) {
                match (kind, name) {
                    // General property: u32 size, then XnMapOutputMode { xres, yres, fps }.
                    (RECORD_GENERAL_PROPERTY, b"xnMapOutputMode\0") => {
                        if let (Some(w), Some(h)) = (u32_at(value, 4), u32_at(value, 8)) {
                            node.size = Some((w, h));
                        }
                    }
                    (RECORD_INT_PROPERTY, b"oniPixelFormat\0") => {
                        node.pixel_format = u32_at(value, 0);
                    }
                    _ => {}
                }
            }
        } else if kind == RECORD_NEW_DATA {
            let ts = f
                .get(0..8)
                .map(|b| u64::from_le_bytes(b.try_into().unwrap_or_default()));
            let (Some(timestamp_us), Some(frame_number)) = (ts, u32_at(f, 8)) else {
                return Err(Error::format(
                    path,
                    format!("corrupt OpenNI recording: frame record at byte {at} is malformed"),
                ));
            };
            self.info.frames.push(OniFrameRecord {
                node_id: id,
                timestamp_us,
                frame_number,
                offset: at + RECORD_HEADER + f.len(),
                len: payload,
            });
        }
        Ok(())
    }
}

/// Decodes a `16z` stream (`table` = `None`) or the index stream of `16zT` into `out`;
/// errors on truncated or overlong data and on indices outside the table.
fn decode_16z(
    data: &[u8],
    table: Option<&[u16]>,
    out: &mut [u16],
) -> std::result::Result<(), String> {
    let lookup = |v: u16| -> std::result::Result<u16, String> {
        match table {
            None => Ok(v),
            Some(t) => t
                .get(v as usize)
                .copied()
                .ok_or_else(|| format!("value index {v} outside the table of {}", t.len())),
        }
    };
    let mut n = 0usize;
    let mut push = |v: u16, n: &mut usize| -> std::result::Result<(), String> {
        let slot = out
            .get_mut(*n)
            .ok_or_else(|| "more pixels than the image holds".to_string())?;
        *slot = lookup(v)?;
        *n += 1;
        Ok(())
    };
    if data.len() < 2 {
        return Err("no first value".into());
    }
    // The first value is little-endian (as the machine wrote it); escaped full values below
    // are big-endian.
    let mut last = u16::from_le_bytes([data[0], data[1]]);
    push(last, &mut n)?;
    let mut i = 2;
    let byte = |i: usize| {
        data.get(i)
            .copied()
            .ok_or_else(|| "truncated frame".to_string())
    };
    // A byte diff (0x80..=0xFF encodes -64..=63 around 192) or a full value (high byte < 0x80).
    let escaped = |i: &mut usize, last: &mut u16| -> std::result::Result<(), String> {
        let b = byte(*i)?;
        if b & 0x80 != 0 {
            *last = last.wrapping_sub((i16::from(b) - 192) as u16);
            *i += 1;
        } else {
            *last = u16::from(b) << 8 | u16::from(byte(*i + 1)?);
            *i += 2;
        }
        Ok(())
    };
    while i < data.len() {
        let c = data[i];
        if c < 0xE0 {
            last = last.wrapping_sub((i16::from(c >> 4) - 6) as u16);
            push(last, &mut n)?;
            let low = c & 0x0F;
            i += 1;
            if low == 0x0F {
                escaped(&mut i, &mut last)?;
                push(last, &mut n)?;
            } else if low != 0x0D {
                last = last.wrapping_sub((i16::from(low) - 6) as u16);
                push(last, &mut n)?;
            }
        } else if c == 0xFF {
            i += 1;
            escaped(&mut i, &mut last)?;
            push(last, &mut n)?;
        } else {
            for _ in 0..2 * (c - 0xE0) {
                push(last, &mut n)?;
            }
            i += 1;
        }
    }
    if n != out.len() {
        return Err(format!("{n} pixels decoded, the image has {}", out.len()));
    }
    Ok(())
}

/// Decodes one recorded depth image of `codec` into `out` (row-major, `width * height`).
pub fn decode_oni_depth(
    codec: &str,
    data: &[u8],
    out: &mut [u16],
) -> std::result::Result<(), String> {
    match codec {
        "16zT" => {
            if data.len() < 2 {
                return Err("no value table".into());
            }
            let count = u16::from_le_bytes([data[0], data[1]]) as usize;
            let end = 2 + 2 * count;
            let table: Vec<u16> = data
                .get(2..end)
                .ok_or_else(|| "truncated value table".to_string())?
                .chunks_exact(2)
                .map(|b| u16::from_le_bytes([b[0], b[1]]))
                .collect();
            decode_16z(&data[end..], Some(&table), out)
        }
        "16z" => decode_16z(data, None, out),
        "NONE" => {
            if data.len() != 2 * out.len() {
                return Err(format!("{} bytes for {} pixels", data.len(), out.len()));
            }
            for (o, b) in out.iter_mut().zip(data.chunks_exact(2)) {
                *o = u16::from_le_bytes([b[0], b[1]]);
            }
            Ok(())
        }
        other => Err(format!(
            "codec {other:?} is not a depth codec this reader knows (16zT, 16z, NONE)"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn fixture(rel: &str) -> PathBuf {
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data")).join(rel)
    }

    #[test]
    fn the_kinect_recording_has_one_image_node_and_no_depth() {
        let recording = handpose_testdata::require_data!("oni/recording.oni");
        let info = read_oni_info(recording).unwrap();
        assert_eq!(info.version, (1, 0, 1, 0));
        assert_eq!(info.nodes.len(), 1, "{info:?}");
        let n = &info.nodes[0];
        assert_eq!(
            (n.name.as_str(), n.node_type, n.codec.as_str()),
            ("Image1", 3, "JPEG")
        );
        assert_eq!(n.frames, Some(0));
        assert!(info.depth_node().is_none());
        assert_eq!(
            info.describe_nodes(),
            "Image1 (image, codec JPEG, 0 frames)"
        );
    }

    #[test]
    fn an_openni2_recording_of_the_dummy_device_has_a_depth_node() {
        // Written by OpenNI 2.2.0.33's recorder from its dummy device (5 frames, 320x240).
        let info = read_oni_info(fixture("dummy_depth_5frames.oni")).unwrap();
        let d = info.depth_node().unwrap();
        assert_eq!(
            (d.name.as_str(), d.codec.as_str(), d.frames),
            ("Depth", "16zT", Some(5))
        );
    }

    #[test]
    fn streaming_the_file_agrees_with_parsing_its_bytes() {
        let p = fixture("dummy_depth_5frames.oni");
        let streamed = read_oni_info(&p).unwrap();
        assert_eq!(
            streamed,
            parse_oni_info(&std::fs::read(&p).unwrap(), &p).unwrap()
        );
        assert_eq!(streamed.frames.len(), 5);
        let dir = crate::io::test_util::tmp();
        let bytes = std::fs::read(&p).unwrap();
        let last = streamed.frames[4];
        for (name, data, needle) in [
            ("cut.oni", bytes[..last.offset + 10].to_vec(), "truncated"),
            ("head.oni", bytes[..30].to_vec(), "truncated"),
            ("png.oni", b"\x89PNG\r\n\x1a\n".to_vec(), "NI10"),
        ] {
            let q = dir.path().join(name);
            std::fs::write(&q, data).unwrap();
            let e = read_oni_info(&q).unwrap_err();
            assert!(e.to_string().contains(needle), "{name}: {e}");
        }
    }

    #[test]
    fn foreign_truncated_and_corrupt_files_are_errors() {
        let recording = handpose_testdata::require_data!("oni/recording.oni");
        let good = std::fs::read(recording).unwrap();
        let p = Path::new("x.oni");
        let e = parse_oni_info(b"\x89PNG\r\n\x1a\n", p).unwrap_err();
        assert!(e.to_string().contains("NI10"), "{e}");
        let e = parse_oni_info(&good[..60], p).unwrap_err();
        assert!(e.to_string().contains("truncated"), "{e}");
        let mut bad = good.clone();
        bad[0x63] = b'X'; // the second record's magic
        let e = parse_oni_info(&bad, p).unwrap_err();
        assert!(e.to_string().contains("no record (NIR) at byte 99"), "{e}");
    }
}
