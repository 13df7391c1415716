//! A node's candidate splits (random offsets, each with a grid of thresholds) and the best split
//! found among them.

use super::sweep::Ctx;
use crate::data::mix;
use crate::feature::Offsets;
use crate::params::ValidForestParams;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// A candidate split: offsets and the lowest threshold of its grid.
#[derive(Clone, Copy, Debug)]
pub(super) struct Candidate {
    pub offsets: Offsets,
    pub lo: i32,
}

/// The best split found for a node.
#[derive(Clone, Copy, Debug)]
pub(super) struct Split {
    pub gain: f64,
    pub candidate: usize,
    pub threshold: i32,
}

/// The candidates of a node, drawn from a generator seeded by (seed, tree, node): the same
/// whatever order nodes are processed in.
pub(super) fn node_candidates(
    p: &ValidForestParams,
    tree: usize,
    node: u32,
    ctx: &Ctx,
) -> Vec<Candidate> {
    draws(p, tree, node, ctx)
        .take(p.candidate_offsets)
        .collect()
}

/// Candidate `index` of a node's candidates (`None` past the last), drawn as
/// [`node_candidates`] draws it: the ones before it are drawn too, but not the ones after.
pub(super) fn node_candidate(
    p: &ValidForestParams,
    tree: usize,
    node: u32,
    ctx: &Ctx,
    index: usize,
) -> Option<Candidate> {
    if index >= p.candidate_offsets {
        return None;
    }
    draws(p, tree, node, ctx).nth(index)
}

/// A node's candidates, in the order they are drawn.
fn draws(
    p: &ValidForestParams,
    tree: usize,
    node: u32,
    ctx: &Ctx,
) -> impl Iterator<Item = Candidate> {
    let mut rng = Pcg64Mcg::seed_from_u64(mix(&[p.seed, 0xc4d1, tree as u64, node as u64]));
    let step = 1i32 << ctx.shift;
    let half = (p.thresholds as i32 * step) / 2;
    let (radius, p_zero) = (p.radius, p.zero_offset_probability);
    std::iter::repeat_with(move || Candidate {
        offsets: Offsets::random(&mut rng, radius, p_zero),
        lo: -half + rng.random_range(0..step),
    })
}

/// Keeps the better of the best so far and candidate `ci`'s result (ties: the lower index,
/// which is the one seen first).
#[inline]
pub(super) fn consider(
    best: &mut Option<Split>,
    r: Option<(usize, f64)>,
    ci: usize,
    c: &Candidate,
    ctx: &Ctx,
) {
    if let Some((k, gain)) = r
        && best.is_none_or(|b| gain > b.gain)
    {
        *best = Some(Split {
            gain,
            candidate: ci,
            threshold: c.lo + ((k as i32) << ctx.shift),
        });
    }
}
