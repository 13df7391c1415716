//! Growing one tree breadth-first: each level's open nodes are scored together, then split or
//! closed as leaves, and their samples routed to the children.

use super::candidate::{Candidate, Split, node_candidates};
use super::dense::score_dense;
use super::level::{Level, Open};
use super::progress::{LevelDone, TrainLevel, TrainProgress};
use super::route::route;
use super::sample::Sample;
use super::sorted::score_sorted;
use super::sweep::Ctx;
use crate::data::TrainingSet;
use crate::feature::Offsets;
use crate::tree::{Node, Tree};
use rayon::prelude::*;
use std::time::Instant;

/// Trains tree `tree` on `samples` (which it reorders), reporting to `progress`; returns it and
/// the feature evaluations its training took.
pub(super) fn train_tree(
    set: &TrainingSet,
    tree: usize,
    mut samples: Vec<Sample>,
    progress: &(dyn Fn(TrainProgress) + Sync),
) -> (Tree, u64) {
    let p = set.params();
    let classes = p.num_classes();
    let ctx = Ctx::new(p, &samples);

    let mut nodes = vec![Node::placeholder()];
    let mut leaves: Vec<f32> = Vec::new();
    let mut frontier = vec![Open {
        node: 0,
        start: 0,
        end: samples.len(),
        depth: 0,
    }];
    let mut level = 0;
    let mut evaluations = 0;
    while !frontier.is_empty() {
        let level_start = Instant::now();
        // Label counts of every open node.
        let totals: Vec<Vec<u32>> = frontier
            .par_iter()
            .map(|o| {
                let mut t = vec![0u32; classes];
                for s in &samples[o.start..o.end] {
                    t[s.label as usize] += 1;
                }
                t
            })
            .collect();
        let splittable: Vec<usize> = (0..frontier.len())
            .filter(|&i| {
                let o = &frontier[i];
                o.depth < p.max_depth
                    && o.end - o.start >= p.min_samples_split
                    && totals[i].iter().filter(|&&c| c > 0).count() > 1
            })
            .collect();
        let work: u64 = splittable
            .iter()
            .map(|&i| (frontier[i].end - frontier[i].start) as u64 * p.candidate_offsets as u64)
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
        let candidates: Vec<Vec<Candidate>> = splittable
            .iter()
            .map(|&i| node_candidates(p, tree, frontier[i].node, &ctx))
            .collect();
        let best = score(
            &Level {
                set,
                ctx: &ctx,
                samples: &samples,
                frontier: &frontier,
                totals: &totals,
                splittable: &splittable,
                candidates: &candidates,
            },
            progress,
        );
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
                    let c = candidates[j][s.candidate];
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
    }
    (Tree { nodes, leaves }, evaluations)
}

/// The best split of every open node of `level` (`None` for those not splittable): densely
/// for the nodes with many samples, by sorting for the others.
fn score(level: &Level, progress: &(dyn Fn(TrainProgress) + Sync)) -> Vec<Option<Split>> {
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
                (o.end - o.start) as u64 * level.candidates[j].len() as u64,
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
