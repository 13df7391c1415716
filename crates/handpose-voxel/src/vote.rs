//! Neighbour voting over per-voxel class distributions.
//!
//! A forest labels each pixel on its own, so its mistakes are speckle: a voxel called "ring"
//! among voxels called "middle". A bone is a solid a centimetre or more across, so the
//! distributions of the voxels within a few millimetres are evidence about each voxel's bone
//! too; averaging them (weighted by distance) removes the speckle and keeps the boundaries,
//! which lie where the neighbourhood's evidence changes, not in the middle of a bone.

use nalgebra::Point3;

/// Each cell key packs one axis into this many bits (ample for a hand at any cell size).
const AXIS_BITS: u32 = 20;

/// Smooths per-voxel class distributions by a Gaussian-weighted vote of the voxels within a
/// radius; keeps its buffers from frame to frame.
#[derive(Clone, Debug, Default)]
pub struct NeighbourVote {
    /// Each point's cell key and index, sorted by key.
    sorted: Vec<(u64, u32)>,
    /// The smoothed distributions, written here before they replace the input.
    out: Vec<f32>,
}

impl NeighbourVote {
    /// An empty vote (buffers grow on first use).
    pub fn new() -> NeighbourVote {
        NeighbourVote::default()
    }

    /// Replaces each point's distribution (`classes` values a point, `dist` in the order of
    /// `points`) by the average of the distributions of the points within `radius_mm` of it,
    /// itself included, each weighted by `exp(-d² / (2σ²))` with `σ = radius_mm / 2`.
    /// Does nothing when `radius_mm` is not positive or the lengths disagree.
    pub fn smooth(
        &mut self,
        points: &[Point3<f32>],
        dist: &mut [f32],
        classes: usize,
        radius_mm: f32,
    ) {
        if radius_mm.is_nan()
            || radius_mm <= 0.0
            || classes == 0
            || dist.len() != points.len() * classes
        {
            return;
        }
        let inv = 1.0 / radius_mm;
        let cell = |p: &Point3<f32>| {
            // Offset so that any hand in front of the camera has non-negative cells.
            let c = |t: f32| ((t * inv).floor() as i64 + (1 << (AXIS_BITS - 1))) as u64;
            (c(p.x), c(p.y), c(p.z))
        };
        let key = |(x, y, z): (u64, u64, u64)| (x << (2 * AXIS_BITS)) | (y << AXIS_BITS) | z;
        self.sorted.clear();
        self.sorted.extend(
            points
                .iter()
                .enumerate()
                .map(|(i, p)| (key(cell(p)), i as u32)),
        );
        self.sorted.sort_unstable();
        self.out.clear();
        self.out.resize(dist.len(), 0.0);
        let r2 = radius_mm * radius_mm;
        let k = -2.0 / r2;
        for (i, p) in points.iter().enumerate() {
            let (cx, cy, cz) = cell(p);
            let acc = &mut self.out[i * classes..(i + 1) * classes];
            let mut total = 0.0f32;
            for x in cx - 1..=cx + 1 {
                for y in cy - 1..=cy + 1 {
                    // The three cells along z are adjacent keys: one range covers them.
                    let lo = key((x, y, cz - 1));
                    let hi = key((x, y, cz + 1));
                    let start = self.sorted.partition_point(|&(q, _)| q < lo);
                    for &(q, j) in &self.sorted[start..] {
                        if q > hi {
                            break;
                        }
                        let d2 = (points[j as usize] - p).norm_squared();
                        if d2 > r2 {
                            continue;
                        }
                        let w = (k * d2).exp();
                        total += w;
                        let j = j as usize;
                        for (a, &s) in acc.iter_mut().zip(&dist[j * classes..(j + 1) * classes]) {
                            *a += w * s;
                        }
                    }
                }
            }
            // The point itself is always in range, so total ≥ 1.
            let norm = 1.0 / total;
            acc.iter_mut().for_each(|a| *a *= norm);
        }
        dist.copy_from_slice(&self.out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A speckle (one point of another class inside a block of one class) is outvoted; a
    /// straight boundary between two blocks stays where it was; points beyond the radius do not
    /// vote; the distributions stay normalised.
    #[test]
    fn speckle_is_outvoted_and_boundaries_stay() {
        let mut points = Vec::new();
        let mut dist = Vec::new();
        // Two 10 × 10 sheets of points 4 mm apart, class 0 for x < 20 mm, class 1 beyond.
        for i in 0..10 {
            for j in 0..10 {
                let p = Point3::new(i as f32 * 4.0, j as f32 * 4.0, 400.0);
                let class = usize::from(p.x >= 20.0);
                let mut d = [0.0f32; 3];
                d[class] = 1.0;
                points.push(p);
                dist.extend_from_slice(&d);
            }
        }
        // One speckle in class 0's middle: class 2.
        let speckle = 2 * 10 + 5;
        dist[speckle * 3..speckle * 3 + 3].copy_from_slice(&[0.0, 0.0, 1.0]);
        // A far point of its own class: nothing within the radius but itself.
        points.push(Point3::new(500.0, 0.0, 400.0));
        dist.extend_from_slice(&[0.0, 0.0, 1.0]);
        let mut vote = NeighbourVote::new();
        vote.smooth(&points, &mut dist, 3, 8.0);
        let argmax = |i: usize| {
            let d = &dist[i * 3..i * 3 + 3];
            (0..3).max_by(|&a, &b| d[a].total_cmp(&d[b])).unwrap()
        };
        assert_eq!(
            argmax(speckle),
            0,
            "{:?}",
            &dist[speckle * 3..speckle * 3 + 3]
        );
        for i in 0..100 {
            let x = points[i].x;
            assert_eq!(argmax(i), usize::from(x >= 20.0), "point {i} at x = {x}");
            let sum: f32 = dist[i * 3..i * 3 + 3].iter().sum();
            assert!((sum - 1.0).abs() < 1e-5, "point {i}: sum {sum}");
        }
        assert_eq!(&dist[100 * 3..], &[0.0, 0.0, 1.0]);
    }

    /// The vote is the brute-force weighted average over all points within the radius.
    #[test]
    fn the_vote_is_the_brute_force_average() {
        let mut state = 7u32;
        let mut next = || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as f32 / (1u32 << 24) as f32
        };
        let points: Vec<_> = (0..300)
            .map(|_| {
                Point3::new(
                    next() * 60.0 - 30.0,
                    next() * 60.0 - 30.0,
                    380.0 + next() * 40.0,
                )
            })
            .collect();
        let dist: Vec<f32> = (0..300 * 4).map(|_| next()).collect();
        let r = 9.0f32;
        let mut smoothed = dist.clone();
        NeighbourVote::new().smooth(&points, &mut smoothed, 4, r);
        for (i, p) in points.iter().enumerate() {
            let mut acc = [0.0f32; 4];
            let mut total = 0.0;
            for (j, q) in points.iter().enumerate() {
                let d2 = (q - p).norm_squared();
                if d2 <= r * r {
                    let w = (-2.0 * d2 / (r * r)).exp();
                    total += w;
                    for c in 0..4 {
                        acc[c] += w * dist[j * 4 + c];
                    }
                }
            }
            for c in 0..4 {
                let want = acc[c] / total;
                assert!(
                    (smoothed[i * 4 + c] - want).abs() < 1e-4,
                    "point {i} class {c}"
                );
            }
        }
    }
}
