//! Model files: the magic bytes `HPFOREST`, a little-endian `u32` format version, then the
//! [`Forest`] (header and flat trees) in MessagePack (rmp-serde).
//!
//! Loading reads one buffer and decodes the trees' node and leaf vectors directly: one
//! allocation per tree, none per node.

use crate::error::{Error, Result};
use crate::forest::Forest;
use std::path::Path;

/// The file's first bytes.
pub const MAGIC: &[u8; 8] = b"HPFOREST";
/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

impl Forest {
    /// The model file's bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let mut out = Vec::with_capacity(16 + self.num_nodes() * 32);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        rmp_serde::encode::write(&mut out, self).map_err(|e| Error::Encode(e.to_string()))?;
        Ok(out)
    }

    /// A forest from a model file's bytes; `path` only names the source in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Forest> {
        let len = bytes.len();
        if len < MAGIC.len() {
            return Err(if MAGIC.starts_with(bytes) {
                Error::Truncated {
                    path: path.into(),
                    len,
                }
            } else {
                Error::NotAForest { path: path.into() }
            });
        }
        if &bytes[..MAGIC.len()] != MAGIC {
            return Err(Error::NotAForest { path: path.into() });
        }
        let Some(v) = bytes.get(8..12) else {
            return Err(Error::Truncated {
                path: path.into(),
                len,
            });
        };
        let version = u32::from_le_bytes([v[0], v[1], v[2], v[3]]);
        if version != FORMAT_VERSION {
            return Err(Error::UnsupportedVersion {
                path: path.into(),
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let forest: Forest = rmp_serde::from_slice(&bytes[12..]).map_err(|e| {
            if is_eof(&e) {
                Error::Truncated {
                    path: path.into(),
                    len,
                }
            } else {
                Error::Corrupt {
                    path: path.into(),
                    message: format!("{e} (decoding stops at byte {})", failing_offset(bytes)),
                }
            }
        })?;
        forest.validate().map_err(|message| Error::Corrupt {
            path: path.into(),
            message,
        })?;
        Ok(forest)
    }

    /// Writes the model file.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let bytes = self.to_bytes()?;
        std::fs::write(path, bytes).map_err(|source| Error::Io {
            path: path.into(),
            source,
        })
    }

    /// Reads a model file.
    pub fn load(path: impl AsRef<Path>) -> Result<Forest> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.into(),
            source,
        })?;
        Forest::from_bytes(&bytes, path)
    }

    fn validate(&self) -> std::result::Result<(), String> {
        let c = self.header.num_classes;
        if c == 0 || c > 255 {
            return Err(format!("{c} classes (1..=255 expected)"));
        }
        if let Some(b) = self.header.background.filter(|&b| usize::from(b) >= c) {
            return Err(format!(
                "background label {b} outside the {c} classes (0..{c} expected)"
            ));
        }
        if self.trees.is_empty() {
            return Err("no trees".into());
        }
        for (i, t) in self.trees.iter().enumerate() {
            t.validate(c).map_err(|m| format!("tree {i}: {m}"))?;
        }
        Ok(())
    }
}

/// Where in `bytes` (a whole model file) MessagePack decoding stops, for the message of a
/// file that does not decode. Decoded again from a reader, whose unread rest gives the
/// position; only on this error path, so loading a good file pays nothing for it.
fn failing_offset(bytes: &[u8]) -> usize {
    let body = &bytes[12..];
    let mut rest = body;
    let mut de = rmp_serde::Deserializer::new(&mut rest);
    let _ = <Forest as serde::Deserialize>::deserialize(&mut de);
    drop(de);
    12 + body.len() - rest.len()
}

fn is_eof(e: &rmp_serde::decode::Error) -> bool {
    use rmp_serde::decode::Error as D;
    match e {
        D::InvalidMarkerRead(io) | D::InvalidDataRead(io) => {
            io.kind() == std::io::ErrorKind::UnexpectedEof
        }
        _ => false,
    }
}
