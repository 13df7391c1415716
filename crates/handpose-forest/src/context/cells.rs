//! The first stage's labels pooled into cubic cells, the context the second stage reads.
//!
//! A probe at a 3-D offset from a voxel reads the mean distribution of the cell it lands in.
//! Pooling over a cell instead of reading the nearest voxel makes a probe's answer depend on
//! the hand's shape there, not on which voxel the grid happened to put nearest, and makes the
//! read O(1): the cells live in a dense box around the cloud, rebuilt each frame with no
//! allocation once the buffers have grown.

use nalgebra::Point3;

/// Channels a cell offers: one per class, then how full the cell is.
pub(crate) fn channels(classes: usize) -> usize {
    classes + 1
}

/// A probability as the byte the trees compare against their thresholds. Training and
/// inference both go through it, so the two see the same values bit for bit.
#[inline(always)]
pub(crate) fn quantise(p: f32) -> u8 {
    (p.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

/// The points of a cell as a byte: 0 for an empty cell, growing by 32 a point up to 255.
#[inline(always)]
fn fullness(points: u32) -> u8 {
    (points.saturating_mul(32)).min(255) as u8
}

/// No cell at this grid position.
const EMPTY: u32 = u32::MAX;

/// `v.floor() as i32`, exactly, without the call into the software `floorf` this workspace's
/// maths links (it was an eighth of the stage's time).
#[inline(always)]
fn floor_i32(v: f32) -> i32 {
    let t = v as i32;
    t.saturating_sub((v < t as f32) as i32)
}

/// The cells of one frame: a dense index over the cloud's box (grown by the probes' reach),
/// and each occupied cell's quantised channels.
#[derive(Clone, Debug, Default)]
pub struct ContextCells {
    cell_mm: f32,
    /// `1 / cell_mm`.
    inv: f32,
    origin: [i32; 3],
    dims: [i32; 3],
    /// Grid position → occupied cell, or [`EMPTY`].
    index: Vec<u32>,
    /// The grid positions set this frame, cleared before the next.
    touched: Vec<u32>,
    /// Per occupied cell: the summed distributions, then the point count.
    sums: Vec<f32>,
    counts: Vec<u32>,
    /// Per occupied cell: its channels as bytes.
    bytes: Vec<u8>,
    channels: usize,
}

impl ContextCells {
    /// Empty cells (buffers grow on first use).
    pub fn new() -> ContextCells {
        ContextCells::default()
    }

    #[inline(always)]
    fn cell_of(&self, x: f32, y: f32, z: f32) -> [i32; 3] {
        let inv = self.inv;
        [floor_i32(x * inv), floor_i32(y * inv), floor_i32(z * inv)]
    }

    #[inline(always)]
    fn slot(&self, c: [i32; 3]) -> Option<usize> {
        let l = [
            c[0].wrapping_sub(self.origin[0]),
            c[1].wrapping_sub(self.origin[1]),
            c[2].wrapping_sub(self.origin[2]),
        ];
        let inside = (l[0] as u32) < self.dims[0] as u32
            && (l[1] as u32) < self.dims[1] as u32
            && (l[2] as u32) < self.dims[2] as u32;
        inside.then(|| ((l[2] * self.dims[1] + l[1]) * self.dims[0] + l[0]) as usize)
    }

    /// Pools `dist` (`classes` values per point, in the order of `points`) into cells of
    /// `cell_mm`, in a box that reaches `reach_mm` beyond the cloud. Does nothing useful (every
    /// probe reads an empty cell) when the lengths disagree or the cloud is empty.
    pub fn build(
        &mut self,
        points: &[Point3<f32>],
        dist: &[f32],
        classes: usize,
        cell_mm: f32,
        reach_mm: f32,
    ) {
        for &t in &self.touched {
            self.index[t as usize] = EMPTY;
        }
        self.touched.clear();
        self.sums.clear();
        self.counts.clear();
        self.bytes.clear();
        self.cell_mm = cell_mm;
        self.inv = 1.0 / cell_mm;
        self.channels = channels(classes);
        self.dims = [0; 3];
        if points.is_empty()
            || dist.len() != points.len() * classes
            || cell_mm.is_nan()
            || cell_mm <= 0.0
        {
            return;
        }
        let mut lo = [i32::MAX; 3];
        let mut hi = [i32::MIN; 3];
        for p in points {
            let c = self.cell_of(p.x, p.y, p.z);
            for a in 0..3 {
                lo[a] = lo[a].min(c[a]);
                hi[a] = hi[a].max(c[a]);
            }
        }
        let margin = (reach_mm / cell_mm).ceil() as i32 + 1;
        let mut cells = 1usize;
        for a in 0..3 {
            self.origin[a] = lo[a] - margin;
            self.dims[a] = hi[a] - lo[a] + 1 + 2 * margin;
            cells = cells.saturating_mul(self.dims[a] as usize);
        }
        // A cloud no hand could make (points metres apart): no context rather than a grid
        // of gigabytes.
        const MAX_CELLS: usize = 1 << 24;
        if cells > MAX_CELLS {
            self.dims = [0; 3];
            return;
        }
        if self.index.len() < cells {
            self.index.resize(cells, EMPTY);
        }
        for (p, d) in points.iter().zip(dist.chunks_exact(classes)) {
            let s = self
                .slot(self.cell_of(p.x, p.y, p.z))
                .expect("the box holds every point");
            let mut cell = self.index[s];
            if cell == EMPTY {
                cell = self.counts.len() as u32;
                self.index[s] = cell;
                self.touched.push(s as u32);
                self.counts.push(0);
                self.sums.extend(std::iter::repeat_n(0.0, classes));
            }
            let c = cell as usize;
            self.counts[c] += 1;
            for (s, &v) in self.sums[c * classes..(c + 1) * classes].iter_mut().zip(d) {
                *s += v;
            }
        }
        for (c, &n) in self.counts.iter().enumerate() {
            let inv = 1.0 / n as f32;
            let sums = &self.sums[c * classes..(c + 1) * classes];
            self.bytes.extend(sums.iter().map(|&s| quantise(s * inv)));
            self.bytes.push(fullness(n));
        }
    }

    /// Channel `channel` of the cell at `p + offset`; 0 where no point fell.
    #[inline(always)]
    pub(crate) fn read(&self, p: &Point3<f32>, offset: &[f32; 3], channel: usize) -> u8 {
        let c = self.cell_of(p.x + offset[0], p.y + offset[1], p.z + offset[2]);
        match self.slot(c) {
            Some(s) if self.index[s] != EMPTY => {
                self.bytes[self.index[s] as usize * self.channels + channel]
            }
            _ => 0,
        }
    }

    /// The number of occupied cells.
    pub fn occupied(&self) -> usize {
        self.counts.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_probe_reads_the_mean_of_the_cell_it_lands_in() {
        let points = [
            Point3::new(1.0, 1.0, 500.0),
            Point3::new(2.0, 2.0, 501.0),
            Point3::new(30.0, 1.0, 500.0),
        ];
        let dist = [1.0, 0.0, 0.0, 1.0, 0.0, 1.0];
        let mut cells = ContextCells::new();
        cells.build(&points, &dist, 2, 8.0, 40.0);
        assert_eq!(cells.occupied(), 2);
        let here = [0.0; 3];
        assert_eq!(cells.read(&points[0], &here, 0), quantise(0.5));
        assert_eq!(cells.read(&points[0], &here, 1), quantise(0.5));
        assert_eq!(cells.read(&points[0], &here, 2), 64, "two points");
        let right = [29.0, 0.0, 0.0];
        assert_eq!(cells.read(&points[0], &right, 1), 255);
        assert_eq!(cells.read(&points[0], &[0.0, 20.0, 0.0], 1), 0, "empty");
        assert_eq!(
            cells.read(&points[0], &[0.0, 0.0, 1e4], 0),
            0,
            "off the box"
        );
        // Rebuilt with fewer points, the old cells are gone.
        cells.build(&points[2..], &dist[4..], 2, 8.0, 40.0);
        assert_eq!(cells.read(&points[0], &here, 0), 0);
        assert_eq!(cells.read(&points[2], &here, 1), 255);
    }

    #[test]
    fn the_fast_floor_is_floor() {
        for v in [
            0.0f32,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999,
            -2.999,
            1e-8,
            -1e-8,
            7.0,
            -7.0,
            16_777_216.0,
            -16_777_216.0,
            3e9,
            -3e9,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ] {
            assert_eq!(floor_i32(v), v.floor() as i32, "{v}");
        }
    }

    #[test]
    fn mismatched_input_gives_no_context() {
        let mut cells = ContextCells::new();
        let p = [Point3::new(0.0, 0.0, 400.0)];
        cells.build(&p, &[0.5], 2, 8.0, 40.0);
        assert_eq!(cells.occupied(), 0);
        assert_eq!(cells.read(&p[0], &[0.0; 3], 0), 0);
    }
}
