//! One level of a tree being grown: its open nodes and what scoring their splits reads.

use super::candidate::{Candidate, node_candidate, node_candidates};
use super::sample::Sample;
use super::sweep::Ctx;
use crate::data::TrainingSet;
use std::sync::Mutex;

/// An open node of the current level and its samples' range.
#[derive(Clone, Copy, Debug)]
pub(super) struct Open {
    pub node: u32,
    pub start: usize,
    pub end: usize,
    pub depth: usize,
}

/// Everything the scoring of one level reads, borrowed for the time of the scoring.
#[derive(Clone, Copy)]
pub(super) struct Level<'a> {
    pub set: &'a TrainingSet,
    pub ctx: &'a Ctx,
    /// All samples, sorted by node.
    pub samples: &'a [Sample],
    /// The level's open nodes, in sample order.
    pub frontier: &'a [Open],
    /// Label counts of each open node.
    pub totals: &'a [Vec<u32>],
    /// The open nodes that may split (indices into `frontier`, ascending).
    pub splittable: &'a [usize],
    /// The tree being grown (0-based): with the seed and a node's id it draws the node's
    /// candidates.
    pub tree: usize,
    /// The dense scorer's histograms (`dense.rs`), kept over a tree's levels so that their
    /// pages are faulted in once, not at every level.
    pub arena: &'a Mutex<Vec<u32>>,
}

impl<'a> Level<'a> {
    /// Splittable node `j`'s open node.
    #[inline]
    pub fn open(&self, j: usize) -> Open {
        self.frontier[self.splittable[j]]
    }

    /// Splittable node `j`'s samples.
    #[inline]
    pub fn samples_of(&self, j: usize) -> &'a [Sample] {
        let o = self.open(j);
        &self.samples[o.start..o.end]
    }

    /// Splittable node `j`'s candidate splits, drawn where they are used: they are seeded by
    /// (seed, tree, node), so each draw gives the same ones, and no level holds all of its
    /// nodes' at once (deep in a tree of the paper's preset, 40 KB for each of tens of
    /// thousands of nodes).
    pub fn candidates(&self, j: usize) -> Vec<Candidate> {
        node_candidates(self.set.params(), self.tree, self.open(j).node, self.ctx)
    }

    /// Candidate `index` of splittable node `j` (`None` past its last).
    pub fn candidate(&self, j: usize, index: usize) -> Option<Candidate> {
        node_candidate(
            self.set.params(),
            self.tree,
            self.open(j).node,
            self.ctx,
            index,
        )
    }

    /// Splittable node `j`'s label counts.
    #[inline]
    pub fn total(&self, j: usize) -> &'a [u32] {
        &self.totals[self.splittable[j]]
    }
}
