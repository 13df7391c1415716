//! Auto-context files: the magic bytes `HPCONTXT`, a little-endian `u32` format version, then
//! the [`ContextChain`] (one or more stages) in MessagePack.
//!
//! Version 2 holds the leaves' probabilities as bytes; version 1 (session 20's files) held
//! them as floats, and is read by rounding them to the bytes version 2 would hold.

use super::cells::quantise;
use super::{ContextChain, ContextForest, ContextNode, ContextParams, ContextTree};
use crate::error::{Error, Result};
use crate::tree::LEAF;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The file's first bytes.
pub const CONTEXT_MAGIC: &[u8; 8] = b"HPCONTXT";
const CONTEXT_VERSION: u32 = 2;

/// A version 1 chain: [`ContextChain`] with float leaves, field for field (MessagePack keeps
/// the fields' order, not their names).
#[derive(Serialize, Deserialize)]
struct ChainV1 {
    stages: Vec<StageV1>,
}

#[derive(Serialize, Deserialize)]
struct StageV1 {
    classes: usize,
    offsets: Vec<[f32; 3]>,
    trees: Vec<TreeV1>,
    params: ContextParams,
    frames: usize,
    samples: usize,
}

#[derive(Serialize, Deserialize)]
struct TreeV1 {
    nodes: Vec<ContextNode>,
    leaves: Vec<f32>,
}

impl From<ChainV1> for ContextChain {
    fn from(v1: ChainV1) -> ContextChain {
        let stages = v1
            .stages
            .into_iter()
            .map(|s| ContextForest {
                classes: s.classes,
                offsets: s.offsets,
                trees: s
                    .trees
                    .into_iter()
                    .map(|t| ContextTree {
                        nodes: t.nodes,
                        leaves: t.leaves.into_iter().map(quantise).collect(),
                    })
                    .collect(),
                params: s.params,
                frames: s.frames,
                samples: s.samples,
            })
            .collect();
        ContextChain { stages }
    }
}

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
        let body = &bytes[12..];
        let chain: ContextChain = match version {
            CONTEXT_VERSION => rmp_serde::from_slice(body).map_err(|e| corrupt(e.to_string()))?,
            1 => rmp_serde::from_slice::<ChainV1>(body)
                .map_err(|e| corrupt(e.to_string()))?
                .into(),
            _ => {
                return Err(corrupt(format!(
                    "format version {version}, this build reads versions 1 and {CONTEXT_VERSION}"
                )));
            }
        };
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A version 1 file (float leaves) loads, its leaves rounded to the bytes a version 2
    /// file holds; saved again it is version 2 and loads the same.
    #[test]
    fn a_version_1_file_loads_with_byte_leaves() {
        let v1 = ChainV1 {
            stages: vec![StageV1 {
                classes: 2,
                offsets: vec![[0.0; 3]],
                trees: vec![TreeV1 {
                    nodes: vec![ContextNode {
                        offset: 0,
                        channel: 0,
                        threshold: 0,
                        next: LEAF,
                    }],
                    leaves: vec![0.25, 0.75],
                }],
                params: ContextParams::default(),
                frames: 1,
                samples: 1,
            }],
        };
        let mut bytes = CONTEXT_MAGIC.to_vec();
        bytes.extend(1u32.to_le_bytes());
        rmp_serde::encode::write(&mut bytes, &v1).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("v1.ctx");
        std::fs::write(&path, &bytes).unwrap();
        let chain = ContextChain::load(&path).unwrap();
        assert_eq!(chain.stages[0].trees[0].leaves, vec![64, 191]);
        chain.save(&path).unwrap();
        assert_eq!(std::fs::read(&path).unwrap()[8], 2);
        assert_eq!(ContextChain::load(&path).unwrap(), chain);
    }
}
