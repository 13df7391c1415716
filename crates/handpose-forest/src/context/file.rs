//! Auto-context files: the magic bytes `HPCONTXT`, a little-endian `u32` format version, then
//! the [`ContextChain`] (one or more stages) in MessagePack.

use super::{ContextChain, ContextForest};
use crate::error::{Error, Result};
use crate::tree::LEAF;
use std::path::Path;

/// The file's first bytes.
pub const CONTEXT_MAGIC: &[u8; 8] = b"HPCONTXT";
const CONTEXT_VERSION: u32 = 1;

impl ContextChain {
    /// Writes the chain to `path` (through a temporary file renamed over it, so a failed
    /// write leaves what was there).
    pub fn save(&self, path: &Path) -> Result<()> {
        let nodes: usize = self.stages.iter().map(ContextForest::num_nodes).sum();
        let mut out = Vec::with_capacity(16 + nodes * 16);
        out.extend_from_slice(CONTEXT_MAGIC);
        out.extend_from_slice(&CONTEXT_VERSION.to_le_bytes());
        rmp_serde::encode::write(&mut out, self).map_err(|e| Error::Encode(e.to_string()))?;
        let io = |source| Error::Io {
            path: path.into(),
            source,
        };
        let tmp = path.with_extension("partial");
        std::fs::write(&tmp, &out).map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// Reads a chain written by [`ContextChain::save`].
    pub fn load(path: &Path) -> Result<ContextChain> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.into(),
            source,
        })?;
        let corrupt = |message: String| Error::CorruptContext {
            path: path.into(),
            message,
        };
        if bytes.len() < 12 || &bytes[..8] != CONTEXT_MAGIC {
            return Err(corrupt(
                "it does not start with the magic bytes \"HPCONTXT\"".into(),
            ));
        }
        let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
        if version != CONTEXT_VERSION {
            return Err(corrupt(format!(
                "format version {version}, this build reads version {CONTEXT_VERSION}"
            )));
        }
        let chain: ContextChain =
            rmp_serde::from_slice(&bytes[12..]).map_err(|e| corrupt(e.to_string()))?;
        for (i, stage) in chain.stages.iter().enumerate() {
            stage
                .validate()
                .map_err(|m| corrupt(format!("stage {i}: {m}")))?;
            if stage.classes != chain.stages[0].classes {
                return Err(corrupt(format!(
                    "stage {i} has {} classes, stage 0 {}",
                    stage.classes, chain.stages[0].classes
                )));
            }
        }
        Ok(chain)
    }
}

impl ContextForest {
    /// Checks that every node points inside its tree and every read inside the features, so
    /// that [`ContextForest::refine`] cannot index out of bounds on a loaded stage.
    fn validate(&self) -> std::result::Result<(), String> {
        let c = self.classes;
        if c == 0 || c > 255 {
            return Err(format!("{c} classes (expected 1 to 255)"));
        }
        if self.offsets.is_empty() || self.offsets.len() > u16::MAX as usize {
            return Err(format!("{} offsets", self.offsets.len()));
        }
        for (t, tree) in self.trees.iter().enumerate() {
            if tree.leaves.len() % c != 0 {
                return Err(format!("tree {t}: leaves are not whole distributions"));
            }
            let leaves = tree.leaves.len() / c;
            for (i, n) in tree.nodes.iter().enumerate() {
                let ok = if n.next & LEAF != 0 {
                    ((n.next & !LEAF) as usize) < leaves
                } else {
                    // Children after their parent: the walk cannot loop.
                    let l = n.next as usize;
                    l > i
                        && l + 1 < tree.nodes.len()
                        && (n.offset as usize) < self.offsets.len()
                        && (n.channel as usize) <= c
                };
                if !ok {
                    return Err(format!("tree {t}, node {i}: {n:?} points outside the tree"));
                }
            }
            if tree.nodes.is_empty() {
                return Err(format!("tree {t} has no node"));
            }
        }
        Ok(())
    }
}
