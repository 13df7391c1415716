//! The voxel grid: the hand's cloud subsampled to one point per occupied cubic voxel, each
//! voxel linked to a representative pixel.

use nalgebra::{Point3, Vector3};

/// A free slot of the voxel table (voxel indices use 42 bits).
const EMPTY_KEY: u64 = u64::MAX;

/// Each voxel index packs one axis into this many bits (`ExtractorParams::check` keeps the
/// hand sphere within 16,000 voxels an axis).
const AXIS_BITS: u32 = 14;

/// The voxel grid of one cloud and the buffers that build it; reused from frame to frame.
#[derive(Debug, Default)]
pub(crate) struct VoxelGrid {
    /// Open-addressing hash table: (voxel index, voxel) pairs, `EMPTY_KEY` where free.
    table: Vec<(u64, u32)>,
    /// Each cloud point's voxel.
    slot_of: Vec<u32>,
    /// Each voxel's nearest point to its centroid so far: (squared distance, point).
    best: Vec<(f32, u32)>,
    /// Each voxel's centroid.
    points: Vec<Point3<f32>>,
    /// Each voxel's representative pixel.
    pixels: Vec<(u16, u16)>,
    /// Each voxel's number of points.
    counts: Vec<u32>,
}

impl VoxelGrid {
    /// The voxel centroids (mm).
    pub fn points(&self) -> &[Point3<f32>] {
        &self.points
    }

    /// For each voxel, the pixel whose point is nearest its centroid.
    pub fn pixels(&self) -> &[(u16, u16)] {
        &self.pixels
    }

    /// For each voxel, how many points fell into it.
    pub fn counts(&self) -> &[u32] {
        &self.counts
    }

    /// Empties the grid (keeping its buffers).
    pub fn clear(&mut self) {
        self.points.clear();
        self.pixels.clear();
        self.counts.clear();
    }

    /// Voxelises `cloud` (whose points are at `cloud_pixels`) into `voxel_mm` cubes over the
    /// box of half-size `radius` about `centre`: an open-addressing table from voxel index to
    /// voxel, so each point costs a hash and usually one probe. Voxels come out in the order
    /// of their first point (raster order for the extractor's cloud), and each centroid sums
    /// its points in cloud order.
    pub fn voxelise(
        &mut self,
        cloud: &[Point3<f32>],
        cloud_pixels: &[(u16, u16)],
        centre: &Point3<f32>,
        radius: f32,
        voxel_mm: f32,
    ) {
        let origin = centre - Vector3::repeat(radius);
        let inv = 1.0 / voxel_mm;
        let max = (1u64 << AXIS_BITS) - 1;
        // Voxels are a third of the points or fewer, so this keeps the table at most a third
        // full: short probe runs, and half the clearing of a 2× table.
        let cap = cloud.len().next_power_of_two().max(16);
        let bits = cap.trailing_zeros();
        self.table.clear();
        self.table.resize(cap, (EMPTY_KEY, 0));
        self.slot_of.clear();
        self.clear();
        for q in cloud {
            let v = (q - origin) * inv;
            // Through i32: one conversion instruction, where f32 → u64 takes a dozen.
            let c = |t: f32| (t as i32).clamp(0, max as i32) as u64;
            let key = (c(v.y) << (2 * AXIS_BITS)) | (c(v.x) << AXIS_BITS) | c(v.z);
            let mut h = (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - bits)) as usize;
            let slot = loop {
                let (k, s) = self.table[h];
                if k == key {
                    self.points[s as usize] += q.coords;
                    self.counts[s as usize] += 1;
                    break s;
                }
                if k == EMPTY_KEY {
                    let s = self.points.len() as u32;
                    self.table[h] = (key, s);
                    self.points.push(*q);
                    self.counts.push(1);
                    break s;
                }
                h = (h + 1) & (cap - 1);
            };
            self.slot_of.push(slot);
        }
        self.best.clear();
        for (p, &c) in self.points.iter_mut().zip(&self.counts) {
            *p = Point3::from(p.coords / c as f32);
            self.best.push((f32::INFINITY, 0));
        }
        for (n, (q, &s)) in cloud.iter().zip(&self.slot_of).enumerate() {
            let d = (q - self.points[s as usize]).norm_squared();
            let b = &mut self.best[s as usize];
            if d < b.0 {
                *b = (d, n as u32);
            }
        }
        for &(_, n) in &self.best {
            self.pixels.push(cloud_pixels[n as usize]);
        }
    }
}
