//! Walking a group of pixels down one tree in lockstep, to the leaves they reach: a portable
//! version and an AVX2 one that gathers the nodes' fields and the probes' depths for eight
//! pixels at a time. Both take the same float operations in the same order as
//! [`crate::feature::evaluate`], so they reach the same leaves bit for bit.

#[cfg(target_arch = "x86_64")]
use crate::feature::avx2::Probes;
use crate::feature::{DepthView, evaluate};
use crate::tree::{LEAF, Node};

/// Pixels walked together: two AVX2 vectors, so that the cache misses of one hide behind the
/// other's work (a deep tree does not fit the cache).
pub(crate) const LANES: usize = 16;

/// One group: pixel coordinates and `1 / depth_m` (0 for a pixel without depth, which then
/// probes itself; its leaf is ignored by the caller).
pub(crate) struct Group {
    pub xs: [f32; LANES],
    pub ys: [f32; LANES],
    pub inv: [f32; LANES],
}

/// The node index of the leaf each of the first `n` pixels reaches, into `leaf`. Lanes from
/// `n` on are walked too (with whatever the group holds there) and must be ignored.
#[inline]
pub(crate) fn walk(nodes: &[Node], view: &DepthView, g: &Group, leaf: &mut [u32; LANES]) {
    #[cfg(target_arch = "x86_64")]
    if view.data.len() >= 2 && !nodes.is_empty() && std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2 (checked above), `nodes` is not empty (a tree has a
        // root) and the depth has at least two values.
        unsafe { walk_avx2(nodes, view, g, leaf) };
        return;
    }
    walk_scalar(nodes, view, g, leaf);
}

pub(crate) fn walk_scalar(nodes: &[Node], view: &DepthView, g: &Group, leaf: &mut [u32; LANES]) {
    let mut idx = [0usize; LANES];
    loop {
        let mut open = false;
        for j in 0..LANES {
            let node = &nodes[idx[j]];
            if node.next & LEAF == 0 {
                let f = evaluate(view, g.xs[j], g.ys[j], g.inv[j], &node.offsets);
                idx[j] = node.next as usize + usize::from(f >= node.threshold);
                open = true;
            }
        }
        if !open {
            break;
        }
    }
    for (l, &i) in leaf.iter_mut().zip(&idx) {
        *l = i as u32;
    }
}

/// Sixteen pixels down `nodes` as two halves of eight lanes, gathering each lane's node fields.
///
/// # Safety
/// The processor must support AVX2, `nodes` must not be empty and `view.data` must hold at
/// least two values (a 4-byte gather then always has a whole pair to read).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn walk_avx2(nodes: &[Node], view: &DepthView, g: &Group, leaf: &mut [u32; LANES]) {
    use std::arch::x86_64::*;
    const _: () = assert!(std::mem::size_of::<Node>() == 24);
    // A node is 6 dwords (the gathers' index scale is 4 bytes).
    let base = nodes.as_ptr() as *const i32;
    // SAFETY: AVX2 is available (the caller's contract). The loads read lanes `8 h..8 h + 8`,
    // h < 2, of the group's 16-lane arrays; node gathers read dword `6 i + k`, k < 6, of a node
    // index `i` that is 0 or clamped to the last node (`nodes` is not empty); depth reads are
    // clamped (`read::<true>`, `last_pair = len - 2 >= 0`) so both halves of every 4-byte
    // gather are inside the slice; the two stores fill `leaf`'s 16 lanes.
    unsafe {
        let zero = _mm256_setzero_si256();
        let one = _mm256_set1_epi32(1);
        let last_node = _mm256_set1_epi32(nodes.len() as i32 - 1);
        let ld = |a: &[f32; LANES], h: usize| _mm256_loadu_ps(a.as_ptr().add(8 * h));
        let half = |h: usize| Probes {
            x: ld(&g.xs, h),
            y: ld(&g.ys, h),
            inv: ld(&g.inv, h),
            x0: _mm256_set1_epi32(view.x0),
            y0: _mm256_set1_epi32(view.y0),
            w: _mm256_set1_epi32(view.w as i32),
            h: _mm256_set1_epi32(view.h as i32),
            data: view.data.as_ptr() as *const i32,
            last_pair: _mm256_set1_epi32(view.data.len() as i32 - 2),
        };
        let probes = [half(0), half(1)];
        let mut idx = [zero, zero];
        let mut open = [true, true];
        while open[0] | open[1] {
            for h in 0..2 {
                if !open[h] {
                    continue;
                }
                // idx · 6 as (idx · 4 + idx · 2): 2 cycles on the dependency chain, where
                // `vpmulld` takes 10.
                let f0 =
                    _mm256_add_epi32(_mm256_slli_epi32(idx[h], 2), _mm256_slli_epi32(idx[h], 1));
                let next = _mm256_i32gather_epi32::<4>(base.add(5), f0);
                // LEAF is the sign bit.
                let is_leaf = _mm256_cmpgt_epi32(zero, next);
                if _mm256_movemask_ps(_mm256_castsi256_ps(is_leaf)) == 0xff {
                    open[h] = false;
                    continue;
                }
                let ux = _mm256_i32gather_ps::<4>(base as *const f32, f0);
                let uy = _mm256_i32gather_ps::<4>(base.add(1) as *const f32, f0);
                let vx = _mm256_i32gather_ps::<4>(base.add(2) as *const f32, f0);
                let vy = _mm256_i32gather_ps::<4>(base.add(3) as *const f32, f0);
                let thr = _mm256_i32gather_epi32::<4>(base.add(4), f0);
                let p = &probes[h];
                let f = _mm256_sub_epi32(p.read::<true>(ux, uy), p.read::<true>(vx, vy));
                // Right child (next + 1) when f >= threshold, i.e. not threshold > f.
                let left = _mm256_cmpgt_epi32(thr, f);
                let child = _mm256_add_epi32(next, _mm256_andnot_si256(left, one));
                // Clamped so that even a tree built by hand with bad indices cannot make the
                // gathers read outside it.
                let child = _mm256_min_epu32(child, last_node);
                idx[h] = _mm256_blendv_epi8(child, idx[h], is_leaf);
            }
        }
        _mm256_storeu_si256(leaf.as_mut_ptr() as *mut __m256i, idx[0]);
        _mm256_storeu_si256(leaf.as_mut_ptr().add(8) as *mut __m256i, idx[1]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX2 walk itself against the portable one, on a full tree of random splits over a
    /// frame with holes and readings up to its last pixel; the public walk would fall back to
    /// the portable code without AVX2 and compare it with itself.
    #[test]
    fn vector_and_scalar_walks_reach_the_same_leaves() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            use crate::feature::{Offsets, inv_metres};
            use rand::{Rng, SeedableRng};
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
            let (w, h) = (40u32, 30u32);
            let data: Vec<u16> = (0..w * h)
                .map(|i| {
                    if i + 1 < w * h && rng.random::<f32>() < 0.3 {
                        0
                    } else {
                        350 + (i * 37 % 401) as u16
                    }
                })
                .collect();
            let view = DepthView {
                data: &data,
                x0: 0,
                y0: 0,
                w,
                h,
            };
            // A full tree of depth 6, breadth-first: node i's children are 2i + 1 and 2i + 2.
            let inner = 63u32;
            let nodes: Vec<Node> = (0..2 * inner + 1)
                .map(|i| Node {
                    offsets: Offsets::random(&mut rng, 8.0, 0.2),
                    threshold: rng.random_range(-300..300),
                    next: if i < inner {
                        2 * i + 1
                    } else {
                        LEAF | (i - inner)
                    },
                })
                .collect();
            let pixels: Vec<(u32, u32)> =
                (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).collect();
            let mut leaves = std::collections::HashSet::new();
            for group in pixels.chunks_exact(LANES) {
                let mut g = Group {
                    xs: [0.0; LANES],
                    ys: [0.0; LANES],
                    inv: [0.0; LANES],
                };
                for (j, &(x, y)) in group.iter().enumerate() {
                    let d = data[(y * w + x) as usize];
                    g.xs[j] = x as f32;
                    g.ys[j] = y as f32;
                    g.inv[j] = if d != 0 { inv_metres(d) } else { 0.0 };
                }
                let (mut scalar, mut vector) = ([0u32; LANES], [0u32; LANES]);
                walk_scalar(&nodes, &view, &g, &mut scalar);
                // SAFETY: AVX2 checked above, `nodes` is not empty and the depth holds more
                // than two values.
                unsafe { walk_avx2(&nodes, &view, &g, &mut vector) };
                assert_eq!(scalar, vector, "group at {:?}", group[0]);
                leaves.extend(scalar);
            }
            assert!(leaves.len() > 20, "{} leaves reached", leaves.len());
            return;
        }
        eprintln!(
            "vector_and_scalar_walks_reach_the_same_leaves: skipped, this processor has no AVX2"
        );
    }
}
