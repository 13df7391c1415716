//! The container header of OpenNI `.oni` recordings (the `NI10` format both OpenNI 1 and 2
//! write), read without OpenNI, so that a file can be described and a recording without a
//! depth stream refused with a clear message before any driver sees it.
//!
//! Layout: a 24-byte header (`NI10`, version `u8 u8 u16 u32`, max timestamp `u64`, max node id
//! `u32`), then records, each `NIR\0`, type, node id, fields size (header included), payload
//! size (all `u32` little-endian) and an undo position (`u64`). A node-added record's fields
//! are the node's name (`u32` length, bytes with a trailing NUL), its type (`u32`: 1 device,
//! 2 depth, 3 image, 4 audio, 5 IR, ...), its codec (four characters), and in newer files its
//! frame count and timestamp range.

use crate::{Error, Result};
use std::path::Path;

const RECORD_HEADER: usize = 28;
const RECORD_NODE_ADDED_1_0_0_4: u32 = 0x02;
const RECORD_END: u32 = 0x0B;
const RECORD_NODE_ADDED_1_0_0_5: u32 = 0x0C;
const RECORD_NODE_ADDED: u32 = 0x0D;

/// The OpenNI node type of a depth stream.
pub const ONI_NODE_DEPTH: u32 = 2;

/// What an `.oni` file's header and node records say.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OniInfo {
    /// The file format version (major, minor, maintenance, build).
    pub version: (u8, u8, u16, u32),
    /// The recorded nodes (streams), in file order.
    pub nodes: Vec<OniNode>,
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
pub fn read_oni_info(path: impl AsRef<Path>) -> Result<OniInfo> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_oni_info(&bytes, path)
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    b.get(at..at + 4)
        .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

/// Parses the bytes of an `.oni` file; `path` only names the source in errors.
pub fn parse_oni_info(bytes: &[u8], path: &Path) -> Result<OniInfo> {
    if bytes.len() < 24 || &bytes[..4] != b"NI10" {
        return Err(Error::format(
            path,
            "not an OpenNI recording: expected the magic NI10 and a 24-byte header",
        ));
    }
    let version = (
        bytes[4],
        bytes[5],
        u16::from_le_bytes([bytes[6], bytes[7]]),
        u32_at(bytes, 8).unwrap_or_default(),
    );
    let mut nodes = Vec::new();
    let mut at = 24;
    while at < bytes.len() {
        let truncated = |what: &str| {
            Error::format(
                path,
                format!("truncated OpenNI recording: {what} at byte {at} runs past the end"),
            )
        };
        if bytes.len() - at < RECORD_HEADER {
            return Err(truncated("a record header"));
        }
        if &bytes[at..at + 4] != b"NIR\0" {
            return Err(Error::format(
                path,
                format!("corrupt OpenNI recording: no record (NIR) at byte {at}"),
            ));
        }
        let kind = u32_at(bytes, at + 4).unwrap_or_default();
        let id = u32_at(bytes, at + 8).unwrap_or_default();
        let fields = u32_at(bytes, at + 12).unwrap_or_default() as usize;
        let payload = u32_at(bytes, at + 16).unwrap_or_default() as usize;
        if fields < RECORD_HEADER {
            return Err(Error::format(
                path,
                format!("corrupt OpenNI recording: record at byte {at} has fields size {fields}"),
            ));
        }
        let end = at
            .checked_add(fields)
            .and_then(|e| e.checked_add(payload))
            .filter(|&e| e <= bytes.len())
            .ok_or_else(|| truncated("a record"))?;
        if kind == RECORD_END {
            break;
        }
        if matches!(
            kind,
            RECORD_NODE_ADDED | RECORD_NODE_ADDED_1_0_0_5 | RECORD_NODE_ADDED_1_0_0_4
        ) {
            let f = &bytes[at + RECORD_HEADER..at + fields];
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
            });
        }
        at = end;
    }
    Ok(OniInfo { version, nodes })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn shared(rel: &str) -> PathBuf {
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data")).join(rel)
    }
    fn fixture(rel: &str) -> PathBuf {
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data")).join(rel)
    }

    #[test]
    fn the_kinect_recording_has_one_image_node_and_no_depth() {
        let info = read_oni_info(shared("oni/recording.oni")).unwrap();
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
    fn foreign_truncated_and_corrupt_files_are_errors() {
        let good = std::fs::read(shared("oni/recording.oni")).unwrap();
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
