//! Growing one tree breadth-first: each level's open nodes are scored together, then split or
//! closed as leaves, and their samples routed to the children.

use super::candidate::{Candidate, Split};
use super::dense::score_dense;
use super::level::{Level, Open};
use super::progress::{LevelDone, TrainLevel, TrainProgress};
use super::reduce::{LevelReduce, LevelView};
use super::route::route;
use super::sample::Sample;
use super::sorted::score_sorted;
use super::sweep::Ctx;
use crate::data::TrainingSet;
use crate::error::{Error, Result};
use crate::feature::{Offsets, evaluate, inv_metres};
use crate::tree::{Node, Tree};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Mutex;
use std::time::Instant;

/// A tree part-grown, after one of its levels: everything training needs to continue at the
/// next level, given the same data (checkpoints, `--resume`). The samples are not in it: they
/// are drawn again from the data and routed through `nodes`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TreeState {
    /// The tree (0-based).
    pub tree: usize,
    /// The next level to grow.
    pub level: usize,
    /// Nodes so far; those of the frontier are placeholders.
    pub nodes: Vec<Node>,
    /// Leaf distributions so far.
    pub leaves: Vec<f32>,
    /// The open nodes of the next level, in sample order: (node, depth).
    pub frontier: Vec<(u32, usize)>,
    /// Feature evaluations so far.
    pub evaluations: u64,
}

/// Called with a tree's state after each level; `Ok(false)` stops the training there.
pub(super) type LevelHook<'a> = &'a mut dyn FnMut(&TreeState) -> Result<bool>;

/// Trains tree `tree` on `samples` (which it reorders), reporting to `progress` and handing
/// the state after every level to `after_level`; starts from `resume` if given. Returns the
/// tree, the feature evaluations its training took and its samples over all workers.
pub(super) fn train_tree(
    set: &TrainingSet,
    tree: usize,
    mut samples: Vec<Sample>,
    reducer: &mut dyn LevelReduce,
    progress: &(dyn Fn(TrainProgress) + Sync),
    resume: Option<TreeState>,
    mut after_level: Option<LevelHook<'_>>,
) -> Result<Option<(Tree, u64, u64)>> {
    let p = set.params();
    let classes = p.num_classes();

    // The class weights are the tree's, over all workers' samples.
    let mut counts = vec![0u64; classes];
    for s in &samples {
        counts[s.label as usize] += 1;
    }
    reducer.sum_counts(&mut counts)?;
    let global_samples: u64 = counts.iter().sum();
    let ctx = Ctx::new(p, &counts);

    let (mut nodes, mut leaves, mut frontier, mut level, mut evaluations) = match resume {
        None => (
            vec![Node::placeholder()],
            Vec::new(),
            vec![Open {
                node: 0,
                start: 0,
                end: samples.len(),
                depth: 0,
            }],
            0,
            0,
        ),
        Some(st) => {
            let frontier = route_to_frontier(set, &mut samples, &st)?;
            (st.nodes, st.leaves, frontier, st.level, st.evaluations)
        }
    };
    let arena = Mutex::new(Vec::new());
    while !frontier.is_empty() {
        let level_start = Instant::now();
        // Label counts of every open node, over all workers.
        let mut flat: Vec<u64> = vec![0; frontier.len() * classes];
        flat.par_chunks_mut(classes)
            .zip(frontier.par_iter())
            .for_each(|(t, o)| {
                for s in &samples[o.start..o.end] {
                    t[s.label as usize] += 1;
                }
            });
        reducer.sum_counts(&mut flat)?;
        let totals: Vec<Vec<u32>> = flat
            .chunks_exact(classes)
            .map(|t| t.iter().map(|&c| c as u32).collect())
            .collect();
        let sizes: Vec<u64> = flat.chunks_exact(classes).map(|t| t.iter().sum()).collect();
        let splittable: Vec<usize> = (0..frontier.len())
            .filter(|&i| {
                let o = &frontier[i];
                o.depth < p.max_depth
                    && sizes[i] >= p.min_samples_split as u64
                    && totals[i].iter().filter(|&&c| c > 0).count() > 1
            })
            .collect();
        let work: u64 = splittable
            .iter()
            .map(|&i| sizes[i] * p.candidate_offsets as u64)
            .sum();
        let report = TrainLevel {
            tree,
            level,
            open_nodes: frontier.len(),
            scored_nodes: splittable.len(),
            evaluations: work,
        };
        if work > 0 {
            progress(TrainProgress::LevelStarted(report));
        }
        let scored = Level {
            set,
            ctx: &ctx,
            samples: &samples,
            frontier: &frontier,
            totals: &totals,
            splittable: &splittable,
            tree,
            arena: &arena,
        };
        let view = LevelView {
            level: scored,
            depth: level,
            progress,
        };
        let decided = reducer.reduce_level(&view)?;
        if decided.len() != splittable.len() {
            return Err(Error::Reduce(format!(
                "tree {tree} level {level}: {} decisions for {} nodes",
                decided.len(),
                splittable.len()
            )));
        }
        let mut best: Vec<Option<Split>> = vec![None; frontier.len()];
        for (&i, d) in splittable.iter().zip(decided) {
            best[i] = d.map(Split::from);
        }
        // The winning candidate of each node that splits (`None` also for a decision naming
        // a candidate the node does not have), drawn again: the level keeps none.
        let chosen: Vec<Option<Candidate>> = splittable
            .par_iter()
            .enumerate()
            .map(|(j, &i)| match best[i] {
                Some(s) if s.gain > 1e-9 => scored.candidate(j, s.candidate),
                _ => None,
            })
            .collect();
        evaluations += work;
        if work > 0 {
            progress(TrainProgress::LevelFinished(LevelDone {
                level: report,
                elapsed: level_start.elapsed(),
            }));
        }

        // Apply: split nodes get two children, the rest become leaves.
        let mut next_frontier = Vec::new();
        let mut routes: Vec<(usize, Offsets, i32)> = Vec::new();
        for (i, o) in frontier.iter().enumerate() {
            let cand_of = |i: usize| splittable.binary_search(&i).ok();
            match (best[i], cand_of(i)) {
                (Some(s), Some(j)) if s.gain > 1e-9 => {
                    let Some(c) = chosen[j] else {
                        return Err(Error::Reduce(format!(
                            "tree {tree} node {}: candidate {} of {}",
                            o.node, s.candidate, p.candidate_offsets
                        )));
                    };
                    let left = nodes.len() as u32;
                    nodes[o.node as usize] = Node {
                        offsets: c.offsets,
                        threshold: s.threshold,
                        next: left,
                    };
                    nodes.push(Node::placeholder());
                    nodes.push(Node::placeholder());
                    routes.push((i, c.offsets, s.threshold));
                }
                _ => {
                    let leaf = (leaves.len() / classes) as u32;
                    let t = &totals[i];
                    let wsum: f64 = t
                        .iter()
                        .enumerate()
                        .map(|(l, &n)| ctx.w[l] * n as f64)
                        .sum();
                    leaves.extend(
                        t.iter().enumerate().map(|(l, &n)| {
                            (ctx.w[l] * n as f64 / wsum.max(f64::MIN_POSITIVE)) as f32
                        }),
                    );
                    nodes[o.node as usize] = Node::leaf(leaf);
                }
            }
        }
        let lefts = route(set, &mut samples, &frontier, &routes);
        for (&(i, _, _), &nl) in routes.iter().zip(&lefts) {
            let o = frontier[i];
            let left = nodes[o.node as usize].next;
            next_frontier.push(Open {
                node: left,
                start: o.start,
                end: o.start + nl,
                depth: o.depth + 1,
            });
            next_frontier.push(Open {
                node: left + 1,
                start: o.start + nl,
                end: o.end,
                depth: o.depth + 1,
            });
        }
        frontier = next_frontier;
        level += 1;
        if let Some(f) = after_level.as_mut() {
            let state = TreeState {
                tree,
                level,
                nodes: nodes.clone(),
                leaves: leaves.clone(),
                frontier: frontier.iter().map(|o| (o.node, o.depth)).collect(),
                evaluations,
            };
            if !f(&state)? {
                return Ok(None);
            }
        }
    }
    Ok(Some((Tree { nodes, leaves }, evaluations, global_samples)))
}

/// Puts freshly drawn `samples` where a tree part-grown to `st` left them: each walks the
/// partial tree to its open node (those that reach a leaf are dropped, as growing drops
/// them), then they are ordered by open node, stably. Returns the frontier's ranges.
fn route_to_frontier(
    set: &TrainingSet,
    samples: &mut Vec<Sample>,
    st: &TreeState,
) -> Result<Vec<Open>> {
    let bad = |what: String| Error::Reduce(format!("tree {} checkpoint: {what}", st.tree));
    let mut slot = vec![u32::MAX; st.nodes.len()];
    for (k, &(node, _)) in st.frontier.iter().enumerate() {
        let s = slot
            .get_mut(node as usize)
            .ok_or_else(|| bad(format!("open node {node} of {}", st.nodes.len())))?;
        *s = k as u32;
    }
    let mut keyed: Vec<(u32, Sample)> = Vec::with_capacity(samples.len());
    for &s in samples.iter() {
        let v = set.view(s.img);
        let inv = inv_metres(s.depth);
        let mut n = 0usize;
        let mut steps = 0;
        loop {
            if slot[n] != u32::MAX {
                keyed.push((slot[n], s));
                break;
            }
            let node = &st.nodes[n];
            if node.leaf_index().is_some() {
                break;
            }
            let f = evaluate(&v, s.x as f32, s.y as f32, inv, &node.offsets);
            n = node.next as usize + usize::from(f >= node.threshold);
            steps += 1;
            if n >= st.nodes.len() || steps > crate::params::MAX_DEPTH {
                return Err(bad(format!("node {n} is not in the tree")));
            }
        }
    }
    keyed.sort_by_key(|&(k, _)| k);
    samples.clear();
    samples.extend(keyed.iter().map(|&(_, s)| s));
    let mut frontier = Vec::with_capacity(st.frontier.len());
    let mut start = 0;
    for (k, &(node, depth)) in st.frontier.iter().enumerate() {
        let end = start + keyed[start..].partition_point(|&(x, _)| x as usize == k);
        frontier.push(Open {
            node,
            start,
            end,
            depth,
        });
        start = end;
    }
    Ok(frontier)
}

/// The best split of every open node of `level` (`None` for those not splittable): densely
/// for the nodes with many samples, by sorting for the others.
pub(super) fn score(
    level: &Level,
    progress: &(dyn Fn(TrainProgress) + Sync),
) -> Vec<Option<Split>> {
    let mut best: Vec<Option<Split>> = vec![None; level.frontier.len()];
    // Dense when the histogram is cheaper than sorting the keys.
    let dense_min = level.ctx.bins() * level.ctx.classes / 8;
    let (dense, sparse): (Vec<usize>, Vec<usize>) = (0..level.splittable.len()).partition(|&j| {
        let o = level.open(j);
        o.end - o.start >= dense_min
    });
    let sparse_best: Vec<(usize, Option<Split>)> = sparse
        .par_iter()
        .map(|&j| {
            let o = level.open(j);
            let r = score_sorted(level, j);
            progress(TrainProgress::Evaluated(
                (o.end - o.start) as u64 * level.set.params().candidate_offsets as u64,
            ));
            (level.splittable[j], r)
        })
        .collect();
    for (i, r) in sparse_best {
        best[i] = r;
    }
    score_dense(level, &dense, progress, &mut best);
    best
}
