//! Model-to-data terms: the model must lie inside the hand's silhouette and not in front of
//! the observed surface (Tagliasacchi et al. 2015's silhouette and free-space terms).
//!
//! Data-to-model terms say nothing about model parts the camera does not see; these do. Each
//! bone carries a few sample points on its axis; a sample that projects outside the hand mask
//! is pulled sideways to the nearest mask pixel (a 2-D nearest-pixel transform built once per
//! frame); one that projects inside but in front of the observed depth is pushed back.

use handpose_depth::{DepthFrame, Intrinsics};
use handpose_model::{Bone, HandModel};
use nalgebra::{Point3, Vector3};

/// Margin (px) kept around the mask's box so that samples just outside find their way back.
const MARGIN: i32 = 24;
/// The transform works on cells of this many pixels square: a pull towards the silhouette
/// needs its direction, not the last pixel, and a 2×2 cell costs a quarter.
const CELL: i32 = 2;
/// No nearest mask pixel yet (the transform's "infinity"): coordinates so far off any frame
/// that every mask pixel is nearer.
const NONE: (i16, i16) = (-20_000, -20_000);

/// The hand mask of one frame and, for every pixel in a box around it, the nearest mask pixel.
#[derive(Clone, Debug, Default)]
pub struct Silhouette {
    width: i32,
    height: i32,
    intrinsics: Option<Intrinsics>,
    depth: Vec<u16>,
    /// The nearest mask pixel (column, row) of every `CELL`×`CELL` cell of `bounds`, the
    /// cells in rows of `grid.0 + 2` with a border of empty cells round them.
    nearest: Vec<(i16, i16)>,
    /// The box the transform covers: x0, y0, x1, y1 (inclusive).
    bounds: (i32, i32, i32, i32),
    /// Cells across and down the box.
    grid: (i32, i32),
}

/// What a sample point should do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SampleTerm {
    /// Inside the silhouette, at or behind the surface: nothing.
    Fine,
    /// In front of the observed surface by this much (mm, negative): push back along z.
    InFront(f32),
    /// Outside the silhouette: the direction (z = 1) of the ray through the nearest mask pixel.
    Outside(Vector3<f32>),
}

impl Silhouette {
    /// An empty silhouette (no frame yet).
    pub fn new() -> Silhouette {
        Silhouette::default()
    }

    /// Builds the mask (non-zero pixels of `masked`) and its nearest-pixel transform.
    pub fn update(&mut self, masked: &DepthFrame) {
        let (w, h) = (masked.width() as i32, masked.height() as i32);
        self.width = w;
        self.height = h;
        self.intrinsics = Some(masked.intrinsics);
        self.depth.clear();
        self.depth.extend_from_slice(masked.depth());
        let (mut x0, mut y0, mut x1, mut y1) = (w, h, -1, -1);
        for (y, row) in self.depth.chunks_exact(w as usize).enumerate() {
            let Some(first) = row.iter().position(|&d| d > 0) else {
                continue;
            };
            let last = row.iter().rposition(|&d| d > 0).unwrap_or(first);
            x0 = x0.min(first as i32);
            x1 = x1.max(last as i32);
            y0 = y0.min(y as i32);
            y1 = y1.max(y as i32);
        }
        if x1 < 0 {
            self.bounds = (0, 0, -1, -1);
            return;
        }
        let b = (
            (x0 - MARGIN).max(0),
            (y0 - MARGIN).max(0),
            (x1 + MARGIN).min(w - 1),
            (y1 + MARGIN).min(h - 1),
        );
        self.bounds = b;
        let (gw, gh) = ((b.2 - b.0) / CELL + 1, (b.3 - b.1) / CELL + 1);
        self.grid = (gw, gh);
        // The cells with a border of empty ones round them, so that every cell has its eight
        // neighbours and the passes below test none of them for the grid's edge.
        let pw = (gw + 2) as usize;
        let at = |cx: i32, cy: i32| (cy as usize + 1) * pw + cx as usize + 1;
        self.nearest.clear();
        self.nearest.resize(pw * (gh + 2) as usize, NONE);
        // Each cell's site: one of its mask pixels, if any.
        for y in b.1..=b.3 {
            for x in b.0..=b.2 {
                if self.depth[(y * w + x) as usize] > 0 {
                    let c = at((x - b.0) / CELL, (y - b.1) / CELL);
                    if self.nearest[c] == NONE {
                        self.nearest[c] = (x as i16, y as i16);
                    }
                }
            }
        }
        // Two raster passes over the cells propagating the nearest site from the
        // 8-neighbours (Danielsson's vector propagation), distances from each cell's centre.
        // No site is NONE's coordinates: far beyond the frame, it is never the nearer.
        let dist2 = |(sx, sy): (i16, i16), x: i32, y: i32| {
            let (dx, dy) = ((sx as i32 - x) as i64, (sy as i32 - y) as i64);
            dx * dx + dy * dy
        };
        let nearest = &mut self.nearest;
        let relax = |nearest: &mut [(i16, i16)], i: usize, x: i32, y: i32, offsets: [usize; 4]| {
            let mut best = nearest[i];
            let mut bd = dist2(best, x, y);
            for o in offsets {
                let c = nearest[o];
                let d = dist2(c, x, y);
                if d < bd {
                    best = c;
                    bd = d;
                }
            }
            nearest[i] = best;
        };
        let centre = |cx: i32, cy: i32| (b.0 + cx * CELL + CELL / 2, b.1 + cy * CELL + CELL / 2);
        for cy in 0..gh {
            for cx in 0..gw {
                let i = at(cx, cy);
                let (x, y) = centre(cx, cy);
                relax(nearest, i, x, y, [i - 1, i - pw - 1, i - pw, i - pw + 1]);
            }
        }
        for cy in (0..gh).rev() {
            for cx in (0..gw).rev() {
                let i = at(cx, cy);
                let (x, y) = centre(cx, cy);
                relax(nearest, i, x, y, [i + 1, i + pw + 1, i + pw, i + pw - 1]);
            }
        }
    }

    /// Whether a frame with a hand has been given.
    pub fn is_ready(&self) -> bool {
        self.intrinsics.is_some() && self.bounds.2 >= self.bounds.0
    }

    /// What sample point `p` (camera frame, mm) should do.
    pub fn term(&self, p: &Point3<f32>) -> SampleTerm {
        let Some(k) = self.intrinsics.filter(|_| self.is_ready()) else {
            return SampleTerm::Fine;
        };
        if p.z < 1.0 {
            return SampleTerm::Fine;
        }
        let uv = k.project(p);
        let (u, v) = (uv.x.round() as i32, uv.y.round() as i32);
        // Beyond the image the camera says nothing.
        if u < 0 || v < 0 || u >= self.width || v >= self.height {
            return SampleTerm::Fine;
        }
        let b = self.bounds;
        let (cu, cv) = (u.clamp(b.0, b.2), v.clamp(b.1, b.3));
        if cu == u && cv == v {
            let d = self.depth[(v * self.width + u) as usize];
            if d > 0 {
                let d = d as f32;
                return if p.z < d {
                    SampleTerm::InFront(p.z - d)
                } else {
                    SampleTerm::Fine
                };
            }
        }
        let cell = ((cv - b.1) / CELL + 1) * (self.grid.0 + 2) + (cu - b.0) / CELL + 1;
        let (qx, qy) = self.nearest[cell as usize];
        if qx == NONE.0 {
            return SampleTerm::Fine;
        }
        let dir = k.back_project(qx as f32, qy as f32, 1.0).coords;
        SampleTerm::Outside(dir)
    }
}

/// A few points on each bone's axis (bone frame), where the model-to-data terms look.
pub fn bone_samples(model: &HandModel) -> Vec<Vec<Point3<f32>>> {
    model
        .bones
        .iter()
        .enumerate()
        .map(|(b, shape)| {
            let (mut lo, mut hi) = (Vector3::repeat(f32::MAX), Vector3::repeat(f32::MIN));
            for p in &shape.hull {
                lo = lo.inf(&p.coords);
                hi = hi.sup(&p.coords);
            }
            let c = shape.centroid;
            let at = |fx: f32, fz: f32| {
                Point3::new(lo.x + fx * (hi.x - lo.x), c.y, lo.z + fz * (hi.z - lo.z))
            };
            match Bone::from_index(b).expect("17 bones") {
                // The segmentation cuts the forearm wherever its sphere ends.
                Bone::Forearm => Vec::new(),
                Bone::Palm => [(0.5, 0.5), (0.2, 0.3), (0.8, 0.3), (0.2, 0.8), (0.8, 0.8)]
                    .map(|(x, z)| at(x, z))
                    .to_vec(),
                _ => [0.3, 0.6, 0.85].map(|z| at(0.5, z)).to_vec(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Outside a mask of two blobs (a ring and a bar), every pixel's pull points to a mask
    /// pixel within a cell's diagonal of the nearest one (brute force over the mask): the
    /// propagation from cells' sites is exact up to the cell's size.
    #[test]
    fn the_pull_points_at_about_the_nearest_mask_pixel() {
        let (w, h) = (120u32, 90u32);
        let k = Intrinsics::ICVL;
        let mut depth = vec![0u16; (w * h) as usize];
        let mut mask = Vec::new();
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                let r2 = (x - 40) * (x - 40) + (y - 45) * (y - 45);
                let ring = (100..=400).contains(&r2);
                let bar = (75..85).contains(&x) && (20..70).contains(&y);
                if ring || bar {
                    depth[(y * w as i32 + x) as usize] = 500;
                    mask.push((x, y));
                }
            }
        }
        let frame = DepthFrame::new(w, h, depth.clone(), k).unwrap();
        let mut s = Silhouette::new();
        s.update(&frame);
        let mut outside = 0;
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                if depth[(y * w as i32 + x) as usize] > 0 {
                    continue;
                }
                let p = k.back_project(x as f32, y as f32, 450.0);
                let SampleTerm::Outside(dir) = s.term(&p) else {
                    continue;
                };
                outside += 1;
                let q = k.project(&Point3::from(dir * 500.0));
                let found = ((q.x - x as f32).powi(2) + (q.y - y as f32).powi(2)).sqrt();
                let nearest = mask
                    .iter()
                    .map(|&(u, v)| (((u - x) * (u - x) + (v - y) * (v - y)) as f32).sqrt())
                    .fold(f32::INFINITY, f32::min);
                assert!(
                    found <= nearest + 2.0 * CELL as f32,
                    "({x}, {y}): pulled {found} px away, the nearest mask pixel is {nearest}"
                );
            }
        }
        // The ring's hole and the margins round both blobs: a real share of the frame.
        assert!(outside > 2000, "{outside} pixels outside");
    }
}
