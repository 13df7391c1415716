//! Drawing a tree's training pixels from the set, balanced as the parameters say.

use crate::data::{TrainingSet, mix};
use crate::params::ClassBalance;
use handpose_depth::LabelImage;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

/// One training pixel: its image, position, depth and label (12 bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Sample {
    pub img: u32,
    pub x: u16,
    pub y: u16,
    pub depth: u16,
    pub label: u8,
}

/// Draws the samples of one tree: `pixels_per_image` per image, balanced as the params say.
pub(crate) fn sample_pixels(set: &TrainingSet, tree: usize) -> Vec<Sample> {
    let p = set.params();
    let per_image: Vec<Vec<Sample>> = (0..set.images.len())
        .into_par_iter()
        .map(|i| {
            let mut rng = Pcg64Mcg::seed_from_u64(mix(&[
                p.seed,
                0x5a3b1e,
                tree as u64,
                set.global[i] as u64,
            ]));
            let s = set.images[i];
            let n = s.w as usize * s.h as usize;
            let labels = &set.labels[s.start..s.start + n];
            let depth = &set.depth[s.start..s.start + n];
            let make = |j: usize| Sample {
                img: i as u32,
                x: s.x0 + (j % s.w as usize) as u16,
                y: s.y0 + (j / s.w as usize) as u16,
                depth: depth[j],
                label: labels[j],
            };
            let want = p.pixels_per_image;
            match p.balance {
                ClassBalance::Uniform | ClassBalance::Weighting => {
                    let mut all: Vec<u32> = (0..n as u32)
                        .filter(|&j| labels[j as usize] != LabelImage::NONE)
                        .collect();
                    let take = want.min(all.len());
                    partial_shuffle(&mut all, take, &mut rng);
                    all[..take].iter().map(|&j| make(j as usize)).collect()
                }
                ClassBalance::Sampling => {
                    let mut by_class: Vec<Vec<u32>> = vec![Vec::new(); p.num_classes()];
                    for (j, &l) in labels.iter().enumerate() {
                        if l != LabelImage::NONE {
                            by_class[l as usize].push(j as u32);
                        }
                    }
                    // Water-filling: the smallest classes first, each gets an equal share of
                    // what is left.
                    let mut order: Vec<usize> = (0..by_class.len())
                        .filter(|&c| !by_class[c].is_empty())
                        .collect();
                    order.sort_by_key(|&c| (by_class[c].len(), c));
                    let mut left = want;
                    let mut out = Vec::with_capacity(want);
                    for (k, &c) in order.iter().enumerate() {
                        let share = left.div_ceil(order.len() - k);
                        let take = share.min(by_class[c].len());
                        partial_shuffle(&mut by_class[c], take, &mut rng);
                        out.extend(by_class[c][..take].iter().map(|&j| make(j as usize)));
                        left -= take;
                    }
                    out
                }
            }
        })
        .collect();
    per_image.concat()
}

/// Moves a uniform random `take`-subset of `v` to its front (partial Fisher–Yates).
fn partial_shuffle(v: &mut [u32], take: usize, rng: &mut impl Rng) {
    for i in 0..take {
        let j = rng.random_range(i..v.len());
        v.swap(i, j);
    }
}
