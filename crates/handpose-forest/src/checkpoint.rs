//! Checkpoint files: a training run's [`Checkpoint`] after a level, written atomically.

use crate::error::{Error, Result};
use crate::train::Checkpoint;
use std::path::Path;

/// The first bytes of a checkpoint file, then a format version.
const CHECKPOINT_MAGIC: &[u8; 8] = b"HPCHKPT\0";
const CHECKPOINT_VERSION: u32 = 1;

impl Checkpoint {
    /// The checkpoint as the bytes of its file (a header, then MessagePack): what
    /// [`Checkpoint::save`] writes, for a store other than a local folder (an object store's
    /// put is atomic by itself).
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let mut bytes = CHECKPOINT_MAGIC.to_vec();
        bytes.extend_from_slice(&CHECKPOINT_VERSION.to_le_bytes());
        rmp_serde::encode::write(&mut bytes, self).map_err(|e| Error::Encode(e.to_string()))?;
        Ok(bytes)
    }

    /// Writes the checkpoint to `path` atomically: to a temporary file beside it, flushed to
    /// disk, then renamed over it, so that a run killed while writing leaves the previous
    /// checkpoint whole.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        use std::io::Write;
        let path = path.as_ref();
        let bytes = self.to_bytes()?;
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        let tmp = std::path::PathBuf::from(tmp);
        let io = |source| Error::Io {
            path: tmp.clone(),
            source,
        };
        let mut f = std::fs::File::create(&tmp).map_err(io)?;
        f.write_all(&bytes).map_err(io)?;
        f.sync_all().map_err(io)?;
        drop(f);
        std::fs::rename(&tmp, path).map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })
    }

    /// Reads a checkpoint written by [`Checkpoint::save`].
    pub fn load(path: impl AsRef<Path>) -> Result<Checkpoint> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })?;
        Checkpoint::from_bytes(&bytes, path)
    }

    /// A checkpoint from the bytes of its file ([`Checkpoint::to_bytes`]); `path` names it
    /// in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Checkpoint> {
        let corrupt = |message: String| Error::CorruptCheckpoint {
            path: path.to_owned(),
            message,
        };
        if bytes.len() < 12 || &bytes[..8] != CHECKPOINT_MAGIC {
            return Err(corrupt(
                "not a handpose checkpoint (no HPCHKPT header)".into(),
            ));
        }
        let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
        if version != CHECKPOINT_VERSION {
            return Err(corrupt(format!(
                "checkpoint format {version}, this build reads {CHECKPOINT_VERSION}"
            )));
        }
        let c: Checkpoint =
            rmp_serde::from_slice(&bytes[12..]).map_err(|e| corrupt(e.to_string()))?;
        if let Some(st) = &c.current
            && let Some(&(node, _)) = st
                .frontier
                .iter()
                .find(|(n, _)| *n as usize >= st.nodes.len())
        {
            return Err(corrupt(format!(
                "open node {node} of tree {} is not among its {} nodes",
                st.tree,
                st.nodes.len()
            )));
        }
        if c.done.len() > c.trees.len() {
            return Err(corrupt(format!(
                "{} trees done of {}",
                c.done.len(),
                c.trees.len()
            )));
        }
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ForestParams;

    #[test]
    fn checkpoints_round_trip_and_damage_is_a_typed_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.ckpt");
        let c = Checkpoint {
            params: ForestParams::ci(),
            trees: vec![0, 1],
            done: Vec::new(),
            current: None,
        };
        c.save(&path).unwrap();
        assert_eq!(Checkpoint::load(&path).unwrap(), c);
        assert!(!dir.path().join("run.ckpt.tmp").exists());
        let mut bytes = std::fs::read(&path).unwrap();
        bytes.truncate(bytes.len() - 3);
        std::fs::write(&path, &bytes).unwrap();
        let e = Checkpoint::load(&path).unwrap_err();
        assert!(matches!(e, Error::CorruptCheckpoint { .. }), "{e}");
        assert!(e.to_string().contains("run.ckpt"), "{e}");
        std::fs::write(&path, b"HPFOREST").unwrap();
        assert!(matches!(
            Checkpoint::load(&path).unwrap_err(),
            Error::CorruptCheckpoint { .. }
        ));
    }
}
