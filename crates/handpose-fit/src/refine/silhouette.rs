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
/// No nearest mask pixel yet (the transform's "infinity").
const NONE: (i16, i16) = (i16::MIN, i16::MIN);

/// The hand mask of one frame and, for every pixel in a box around it, the nearest mask pixel.
#[derive(Clone, Debug, Default)]
pub struct Silhouette {
    width: i32,
    height: i32,
    intrinsics: Option<Intrinsics>,
    depth: Vec<u16>,
    /// The nearest mask pixel of every pixel in `bounds` (column, row).
    nearest: Vec<(i16, i16)>,
    /// The box the transform covers: x0, y0, x1, y1 (inclusive).
    bounds: (i32, i32, i32, i32),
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
        self.nearest.resize((w * h) as usize, NONE);
        let (mut x0, mut y0, mut x1, mut y1) = (w, h, -1, -1);
        for y in 0..h {
            for x in 0..w {
                if self.depth[(y * w + x) as usize] > 0 {
                    x0 = x0.min(x);
                    y0 = y0.min(y);
                    x1 = x1.max(x);
                    y1 = y1.max(y);
                }
            }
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
        for y in b.1..=b.3 {
            for x in b.0..=b.2 {
                let i = (y * w + x) as usize;
                self.nearest[i] = if self.depth[i] > 0 {
                    (x as i16, y as i16)
                } else {
                    NONE
                };
            }
        }
        // Two raster passes propagating the nearest site from the 8-neighbours (Danielsson's
        // vector propagation): exact but for rare ties, which cost a pixel at most.
        let dist2 = |(sx, sy): (i16, i16), x: i32, y: i32| {
            if sx == NONE.0 {
                i32::MAX
            } else {
                let (dx, dy) = (sx as i32 - x, sy as i32 - y);
                dx * dx + dy * dy
            }
        };
        let mut relax = |x: i32, y: i32, offsets: &[(i32, i32)]| {
            let i = (y * w + x) as usize;
            let mut best = self.nearest[i];
            let mut bd = dist2(best, x, y);
            for &(dx, dy) in offsets {
                let (nx, ny) = (x + dx, y + dy);
                if nx < b.0 || nx > b.2 || ny < b.1 || ny > b.3 {
                    continue;
                }
                let c = self.nearest[(ny * w + nx) as usize];
                let d = dist2(c, x, y);
                if d < bd {
                    best = c;
                    bd = d;
                }
            }
            self.nearest[i] = best;
        };
        const FORWARD: [(i32, i32); 4] = [(-1, 0), (-1, -1), (0, -1), (1, -1)];
        const BACKWARD: [(i32, i32); 4] = [(1, 0), (1, 1), (0, 1), (-1, 1)];
        for y in b.1..=b.3 {
            for x in b.0..=b.2 {
                relax(x, y, &FORWARD);
            }
        }
        for y in (b.1..=b.3).rev() {
            for x in (b.0..=b.2).rev() {
                relax(x, y, &BACKWARD);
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
        let i = (cv * self.width + cu) as usize;
        if cu == u && cv == v && self.depth[i] > 0 {
            let d = self.depth[i] as f32;
            return if p.z < d {
                SampleTerm::InFront(p.z - d)
            } else {
                SampleTerm::Fine
            };
        }
        let (qx, qy) = self.nearest[i];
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
