//! Routing samples to the children of the nodes that split: each split node's range of the
//! sample buffer is partitioned stably into the left then the right child's, so samples stay
//! sorted by node.

use super::level::Open;
use super::sample::Sample;
use crate::data::TrainingSet;
use crate::feature::{Offsets, evaluate, inv_metres};
use rayon::prelude::*;

/// Partitions each split node's samples stably into left then right; returns the left counts.
/// `routes` holds (index into `frontier`, offsets, threshold) of the split nodes, ascending.
pub(super) fn route(
    set: &TrainingSet,
    samples: &mut [Sample],
    frontier: &[Open],
    routes: &[(usize, Offsets, i32)],
) -> Vec<usize> {
    // Cut the sample buffer into the split nodes' disjoint ranges (frontier ranges ascend).
    let mut parts: Vec<(&mut [Sample], Offsets, i32)> = Vec::with_capacity(routes.len());
    let mut rest = samples;
    let mut offset = 0;
    for &(i, o, t) in routes {
        let f = frontier[i];
        let (_, tail) = rest.split_at_mut(f.start - offset);
        let (mine, tail) = tail.split_at_mut(f.end - f.start);
        parts.push((mine, o, t));
        rest = tail;
        offset = f.end;
    }
    parts
        .into_par_iter()
        .map_init(Vec::new, |right: &mut Vec<Sample>, (part, o, t)| {
            right.clear();
            let mut nl = 0;
            for i in 0..part.len() {
                let s = part[i];
                let v = set.view(s.img);
                let f = evaluate(&v, s.x as f32, s.y as f32, inv_metres(s.depth), &o);
                if f < t {
                    part[nl] = s;
                    nl += 1;
                } else {
                    right.push(s);
                }
            }
            part[nl..].copy_from_slice(right);
            nl
        })
        .collect()
}
