//! Training: [`Forest::train`] and [`Forest::train_set`] grow the trees one after the other,
//! each breadth-first, one level at a time over all its samples.
//!
//! Every sample knows its node through its position: samples are kept sorted by node, and a
//! split partitions its node's range stably into the left then the right child's (`route`).
//! For each level the open nodes are scored either
//! - densely (`dense`), for nodes with many samples: histograms of the samples' threshold bins
//!   (`bins`) per candidate and label;
//! - or by sorting (`sorted`), for nodes with few samples, whose dense histogram would be
//!   mostly empty.
//!
//! Both feed the same sweep (`sweep`), which finds the threshold of least weighted child
//! entropy.

mod bins;
mod candidate;
mod dense;
mod grow;
mod level;
mod progress;
mod route;
mod sample;
mod sorted;
mod sweep;

use crate::data::{TrainingImage, TrainingSet};
use crate::error::{Error, Result};
use crate::feature::BACKGROUND_MM;
use crate::forest::{DataDescription, Forest, Header};
use crate::params::ValidForestParams;
use grow::train_tree;
pub use progress::{LevelDone, TrainLevel, TrainProgress};
use sample::sample_pixels;

/// What training did, for reports and throughput figures.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TrainStats {
    /// Samples per tree.
    pub samples: Vec<usize>,
    /// Feature evaluations (one sample × one candidate offset pair) over all trees and levels.
    pub feature_evaluations: u64,
    /// Nodes per tree.
    pub nodes: Vec<usize>,
    /// Leaves per tree.
    pub leaves: Vec<usize>,
}

impl Forest {
    /// Trains a forest on `images` without progress output.
    pub fn train(params: &ValidForestParams, images: &[TrainingImage]) -> Result<Forest> {
        let set = TrainingSet::from_images(params, images)?;
        Ok(Forest::train_set(&set, &|_| {})?.0)
    }

    /// Trains a forest on a prepared set (the parameters are the set's), reporting each tree
    /// level's start, evaluations and end to `progress` (pass `&|_| {}` for none). Trees are
    /// trained one after the other, each level in parallel.
    pub fn train_set(
        set: &TrainingSet,
        progress: &(dyn Fn(TrainProgress) + Sync),
    ) -> Result<(Forest, TrainStats)> {
        let p = set.params();
        let mut trees = Vec::with_capacity(p.trees);
        let mut stats = TrainStats::default();
        for t in 0..p.trees {
            let samples = sample_pixels(set, t);
            if samples.is_empty() {
                return Err(Error::NoSamples(format!(
                    "{} images hold no pixel with depth and a label in 0..{}",
                    set.images(),
                    p.num_classes()
                )));
            }
            stats.samples.push(samples.len());
            let (tree, evaluations) = train_tree(set, t, samples, progress);
            stats.feature_evaluations += evaluations;
            stats.nodes.push(tree.nodes.len());
            stats.leaves.push(tree.num_leaves(p.num_classes()));
            trees.push(tree);
        }
        let header = Header {
            num_classes: p.num_classes(),
            background: p.background_label(),
            class_names: Vec::new(),
            params: p.params().clone(),
            data: DataDescription {
                description: set.description().to_owned(),
                frames: set.frames(),
                images: set.images(),
                samples_per_tree: stats.samples.clone(),
            },
            background_mm: BACKGROUND_MM,
        };
        Ok((Forest { header, trees }, stats))
    }
}
