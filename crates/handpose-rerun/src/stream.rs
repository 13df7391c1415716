//! Snapshots on a byte stream: what `cargo xtask track --rerun` writes to the logger's input,
//! one MessagePack value after another ([`Snapshot::write_to`]).

use crate::{Error, Result};
use handpose_track::snapshot::{SNAPSHOT_VERSION, Snapshot};
use std::io::BufRead;

/// Reads snapshots until the input ends.
pub struct SnapshotReader<R> {
    input: CountingReader<R>,
    index: usize,
}

impl<R: BufRead> SnapshotReader<R> {
    /// A reader of `input`.
    pub fn new(input: R) -> SnapshotReader<R> {
        SnapshotReader {
            input: CountingReader {
                inner: input,
                offset: 0,
            },
            index: 0,
        }
    }

    /// The next snapshot; `None` at the end of the input (between two snapshots: an input
    /// that ends inside one is an error).
    pub fn next_snapshot(&mut self) -> Result<Option<Snapshot>> {
        let offset = self.input.offset;
        // The end between two values is the only clean one: the writer closed its side.
        match self.input.fill_buf() {
            Ok([]) => return Ok(None),
            Ok(_) => {}
            Err(e) => {
                return Err(Error::Decode {
                    index: self.index,
                    offset,
                    source: rmp_serde::decode::Error::InvalidDataRead(e),
                });
            }
        }
        let s: Snapshot =
            rmp_serde::from_read(&mut self.input).map_err(|source| Error::Decode {
                index: self.index,
                offset,
                source,
            })?;
        if s.version != SNAPSHOT_VERSION {
            return Err(Error::Version {
                index: self.index,
                found: s.version,
                expected: SNAPSHOT_VERSION,
            });
        }
        self.index += 1;
        Ok(Some(s))
    }
}

/// A buffered reader that counts the bytes taken from it, so that an error names its offset.
struct CountingReader<R> {
    inner: R,
    offset: u64,
}

impl<R: BufRead> CountingReader<R> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        self.inner.fill_buf()
    }
}

impl<R: BufRead> std::io::Read for CountingReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.offset += n as u64;
        Ok(n)
    }
}
