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
//!
//! Where the samples are is the reducer's business (`reduce`): [`LocalReduce`] has them all;
//! a distributed one sums the workers' counts and histograms and gets the same trees.

mod bins;
mod candidate;
mod dense;
mod grow;
mod level;
mod progress;
mod reduce;
mod route;
mod sample;
mod sorted;
mod sweep;

use crate::data::{TrainingImage, TrainingSet};
use crate::error::{Error, Result};
use crate::feature::BACKGROUND_MM;
use crate::forest::{DataDescription, Forest, Header};
use crate::params::{ForestParams, ValidForestParams};
use crate::tree::Tree;
pub use grow::TreeState;
use grow::train_tree;
pub use progress::{LevelDone, TrainLevel, TrainProgress};
pub use reduce::{LevelReduce, LevelView, LocalReduce, NodeDecision, NodeHistogram};
use sample::sample_pixels;
use serde::{Deserialize, Serialize};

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

/// A tree finished within a run, as a checkpoint keeps it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DoneTree {
    /// The tree's index in the forest.
    pub index: usize,
    /// The tree.
    pub tree: Tree,
    /// Its samples over all workers.
    pub samples: u64,
    /// The feature evaluations it took.
    pub evaluations: u64,
}

/// Where a training run stands after a level: the trees done, the tree being grown, and what
/// identifies the run (its parameters; every random choice derives from their seed and the
/// tree, node and image numbers, so the seed is the whole generator state).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The parameters of the run.
    pub params: ForestParams,
    /// The trees the run trains, in order.
    pub trees: Vec<usize>,
    /// Those finished.
    pub done: Vec<DoneTree>,
    /// The tree being grown, after its last finished level.
    pub current: Option<TreeState>,
}

/// How a run goes beyond training every tree from scratch.
#[derive(Default)]
pub struct TrainRun<'a> {
    /// The trees to train, in order (default: all of the parameters' trees). The forest
    /// holds those only, so that forests of single trees can be joined.
    pub trees: Option<Vec<usize>>,
    /// Continue from this checkpoint (its parameters and trees must be the run's).
    pub resume: Option<Checkpoint>,
    /// Called after every level with the run's state; `Ok(false)` stops the run there (the
    /// training then returns `None`).
    #[allow(clippy::type_complexity)]
    pub after_level: Option<&'a mut dyn FnMut(&Checkpoint) -> Result<bool>>,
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
        Forest::train_with(set, &mut LocalReduce, TrainRun::default(), progress)?
            .ok_or_else(|| Error::Reduce("the run stopped without a checkpoint hook".into()))
    }

    /// Trains with the levels decided by `reducer` (every worker of a distributed run calls
    /// this with its share of the images, seeded by their global numbers, see
    /// [`TrainingSet::push_frame`]); `run` selects trees, resumes and checkpoints. Returns
    /// `None` when `run.after_level` stopped it.
    pub fn train_with(
        set: &TrainingSet,
        reducer: &mut dyn LevelReduce,
        run: TrainRun<'_>,
        progress: &(dyn Fn(TrainProgress) + Sync),
    ) -> Result<Option<(Forest, TrainStats)>> {
        let p = set.params();
        let TrainRun {
            trees: which,
            resume,
            mut after_level,
        } = run;
        let which = which.unwrap_or_else(|| (0..p.trees).collect());
        if let Some(&t) = which.iter().find(|&&t| t >= p.trees) {
            return Err(Error::Reduce(format!(
                "tree {t} asked for, the parameters have {} trees",
                p.trees
            )));
        }
        let mut state = match resume {
            Some(c) => {
                if c.params != *p.params() || c.trees != which {
                    return Err(Error::Reduce(
                        "the checkpoint is of another run (parameters or trees differ)".into(),
                    ));
                }
                c
            }
            None => Checkpoint {
                params: p.params().clone(),
                trees: which.clone(),
                done: Vec::new(),
                current: None,
            },
        };
        // Frames, images and focal-length sums over all workers, for the header.
        let f = set.focal_sums;
        let mut sizes = [
            set.frames() as u64,
            set.images() as u64,
            f[0],
            f[1],
            f[2],
            f[3],
        ];
        reducer.sum_counts(&mut sizes)?;
        for &t in &which[state.done.len()..] {
            let samples = sample_pixels(set, t);
            let mut total = [samples.len() as u64];
            reducer.sum_counts(&mut total)?;
            if total[0] == 0 {
                return Err(Error::NoSamples(format!(
                    "{} images hold no pixel with depth and a label in 0..{}",
                    sizes[1],
                    p.num_classes()
                )));
            }
            let resume = state.current.take().filter(|c| c.tree == t);
            let done_before = &state.done;
            let which = &which;
            let mut hook = after_level.as_mut().map(|f| {
                move |st: &TreeState| -> Result<bool> {
                    f(&Checkpoint {
                        params: p.params().clone(),
                        trees: which.clone(),
                        done: done_before.clone(),
                        current: Some(st.clone()),
                    })
                }
            });
            let hook = hook.as_mut().map(|h| h as grow::LevelHook<'_>);
            let Some((tree, evaluations, n)) =
                train_tree(set, t, samples, reducer, progress, resume, hook)?
            else {
                return Ok(None);
            };
            state.done.push(DoneTree {
                index: t,
                tree,
                samples: n,
                evaluations,
            });
        }
        let mut stats = TrainStats::default();
        let mut trees = Vec::with_capacity(state.done.len());
        for d in state.done {
            stats.samples.push(d.samples as usize);
            stats.feature_evaluations += d.evaluations;
            stats.nodes.push(d.tree.nodes.len());
            stats.leaves.push(d.tree.num_leaves(p.num_classes()));
            trees.push(d.tree);
        }
        let header = Header {
            num_classes: p.num_classes(),
            background: p.background_label(),
            class_names: Vec::new(),
            params: p.params().clone(),
            data: DataDescription {
                description: set.description().to_owned(),
                frames: sizes[0] as usize,
                images: sizes[1] as usize,
                samples_per_tree: stats.samples.clone(),
            },
            background_mm: BACKGROUND_MM,
            focal_px: crate::forest::common_focal(
                &[sizes[2], sizes[3], sizes[4], sizes[5]],
                sizes[0],
            ),
        };
        Ok(Some((Forest { header, trees }, stats)))
    }
}
