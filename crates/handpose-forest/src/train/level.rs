//! One level of a tree being grown: its open nodes and what scoring their splits reads.

use super::candidate::Candidate;
use super::sample::Sample;
use super::sweep::Ctx;
use crate::data::TrainingSet;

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
    /// The candidates of each splittable node (same order as `splittable`).
    pub candidates: &'a [Vec<Candidate>],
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

    /// Splittable node `j`'s label counts.
    #[inline]
    pub fn total(&self, j: usize) -> &'a [u32] {
        &self.totals[self.splittable[j]]
    }
}
