//! Objects in the depth image: the nearest seed, region growing over depth continuity from it,
//! and the object's free end (where the hand is), with the per-pixel buffers they share.

mod parts;
pub(crate) use parts::PartReach;

use crate::ExtractorParams;
use crate::raster::{NEIGHBOURS, Raster};
use handpose_depth::Intrinsics;
use nalgebra::Point3;

/// The frame as the search reads it: its depth, its camera and the depth band (inclusive, mm)
/// outside which readings are ignored.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Scan<'a> {
    /// Row-major depth (mm, 0 = no reading).
    pub depth: &'a [u16],
    /// The camera.
    pub k: &'a Intrinsics,
    /// Nearest reading used.
    pub lo: u16,
    /// Farthest reading used.
    pub hi: u16,
}

impl Scan<'_> {
    /// The back-projection of pixel `i` (mm).
    #[inline]
    pub fn point(&self, raster: &Raster, i: usize) -> Point3<f32> {
        let (x, y) = raster.xy(i);
        self.k
            .back_project(x as f32, y as f32, self.depth[i] as f32)
    }
}

/// A ball in the camera frame (mm).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sphere {
    /// Its centre.
    pub centre: Point3<f32>,
    /// Its radius.
    pub radius: f32,
}

/// The object being grown and everything the search keeps per pixel. Sized once per frame
/// size; nothing is cleared between frames (see `generation`).
#[derive(Debug)]
pub(crate) struct Region {
    raster: Raster,
    /// Per pixel, the attempt that visited it (see `generation`).
    stamp: Vec<u32>,
    /// Increases with every region-growing attempt; stamps from earlier frames are below
    /// `frame_start`, so nothing is cleared between frames.
    generation: u32,
    frame_start: u32,
    /// Per pixel, its back-projection (valid on the current object's pixels only).
    xyz: Vec<Point3<f32>>,
    /// The current object's pixels, in the order they were reached.
    object: Vec<u32>,
    /// Object pixels where it leaves the growing sphere (where the arm goes on to the body).
    roots: Vec<u32>,
    /// Object pixels on the image border (an arm, or fingers, leaving the image).
    border_roots: Vec<u32>,
    /// Per pixel, hops from the roots (valid on the object's pixels only).
    hops: Vec<u32>,
    queue: Vec<u32>,
    /// Where growing stopped at a depth step: (object pixel, the pixel across the step).
    fronts: Vec<(u32, u32)>,
    /// The generation of the current object.
    object_generation: u32,
    /// The pixels of the parts the current object rejected, with their stamps before.
    rejected: Vec<(u32, u32)>,
    /// The stamps the pixels of the part being grown had before it.
    part_stamps: Vec<u32>,
}

impl Region {
    /// Buffers for a frame of no size; [`resize`](Self::resize) them before use.
    pub fn new() -> Self {
        Region {
            raster: Raster::new(0, 0),
            stamp: Vec::new(),
            generation: 0,
            frame_start: 0,
            xyz: Vec::new(),
            object: Vec::new(),
            roots: Vec::new(),
            border_roots: Vec::new(),
            hops: Vec::new(),
            queue: Vec::new(),
            fronts: Vec::new(),
            object_generation: 0,
            rejected: Vec::new(),
            part_stamps: Vec::new(),
        }
    }

    /// Sizes the per-pixel buffers for frames of `raster`'s size.
    pub fn resize(&mut self, raster: Raster) {
        let n = raster.w * raster.h;
        self.raster = raster;
        self.stamp = vec![0; n];
        self.generation = 0;
        self.xyz = vec![Point3::origin(); n];
        self.hops = vec![u32::MAX; n];
    }

    /// Starts a frame in which at most `attempts` objects will be grown: what earlier frames
    /// visited no longer counts as visited.
    pub fn start_frame(&mut self, attempts: u32) {
        // Room for the stamps of every attempt of this frame, and of the parts tried for each.
        let reserve = (attempts as u64 + 1) * (2 + parts::MAX_PART_ATTEMPTS as u64);
        if self.generation as u64 + reserve > u32::MAX as u64 {
            self.stamp.fill(0);
            self.generation = 0;
        }
        self.frame_start = self.generation.wrapping_add(1);
    }

    /// The current object's pixels, in the order they were reached (the seed first).
    pub fn object(&self) -> &[u32] {
        &self.object
    }

    /// Per pixel, its back-projection (mm); valid on the current object's pixels.
    pub fn xyz(&self) -> &[Point3<f32>] {
        &self.xyz
    }

    /// The nearest reading of the band not visited this frame, inside `window`
    /// `(x0, y0, x1, y1)` (end exclusive), and inside `near` when given. A seed needs three of
    /// its four neighbours within `step` mm of its depth.
    pub fn nearest_seed(
        &self,
        scan: &Scan,
        window: (usize, usize, usize, usize),
        near: Option<Sphere>,
        step: f32,
    ) -> Option<usize> {
        let (depth, mut lo, mut hi) = (scan.depth, scan.lo, scan.hi);
        if let Some(s) = near {
            // A reading's depth is its point's z, so one nearer than the sphere's front or
            // farther than its back lies outside it: the band shrinks to the sphere's depths,
            // and the chunks' minimum passes over noise in front of the hand and the
            // background behind it without a pixel's test.
            let (front, back) = (s.centre.z - s.radius, s.centre.z + s.radius);
            if !(back >= lo as f32 && front <= hi as f32) {
                return None;
            }
            lo = lo.max(front.ceil().max(0.0) as u16);
            hi = hi.min(back.floor() as u16);
        }
        let w = self.raster.w;
        let (x0, y0, x1, y1) = window;
        let mut best: Option<(u16, usize)> = None;
        // `bound` is the best depth so far (exclusive) so most pixels cost one comparison.
        let mut bound = hi as u32 + 1;
        const CHUNK: usize = 32;
        for y in y0..y1 {
            let row = y * w;
            let mut cx = x0;
            while cx < x1 {
                let cend = (cx + CHUNK).min(x1);
                // A branch-free minimum (vectorised) skips chunks with nothing nearer.
                let nearest = depth[row + cx..row + cend]
                    .iter()
                    .map(|&d| if d >= lo { d } else { u16::MAX })
                    .min()
                    .unwrap_or(u16::MAX);
                let start = cx;
                cx = cend;
                if nearest as u32 >= bound {
                    continue;
                }
                for (x, &d) in (start..cend).zip(&depth[row + start..row + cend]) {
                    if d as u32 >= bound || d < lo {
                        continue;
                    }
                    let i = row + x;
                    if self.stamp[i] >= self.frame_start {
                        continue;
                    }
                    if let Some(s) = near
                        && (scan.k.back_project(x as f32, y as f32, d as f32) - s.centre)
                            .norm_squared()
                            > s.radius * s.radius
                    {
                        continue;
                    }
                    if !supported(depth, &self.raster, (x, y), step) {
                        continue;
                    }
                    best = Some((d, i));
                    bound = d as u32;
                }
            }
        }
        best.map(|(_, i)| i)
    }

    /// Region growing from `seed` over depth continuity (`max_step_mm` and
    /// `step_per_spacing` of `p`), inside `sphere`. Fills the object and its points; returns
    /// its surface in mm².
    pub fn grow(&mut self, scan: &Scan, seed: usize, sphere: &Sphere, p: &ExtractorParams) -> f32 {
        let (depth, k) = (scan.depth, scan.k);
        self.generation += 1;
        let g = self.generation;
        let (w, h) = (self.raster.w, self.raster.h);
        let f_mean = (k.fx * k.fy).sqrt();
        let inv_area = 1.0 / (k.fx * k.fy);
        self.object_generation = g;
        self.object.clear();
        self.fronts.clear();
        self.rejected.clear();
        self.roots.clear();
        self.border_roots.clear();
        self.object.push(seed as u32);
        self.stamp[seed] = g;
        self.xyz[seed] = scan.point(&self.raster, seed);
        let offsets = self.raster.offsets();
        let mut head = 0;
        let mut area = 0.0;
        while head < self.object.len() {
            let i = self.object[head] as usize;
            head += 1;
            let d = depth[i] as f32;
            area += d * d * inv_area;
            let step = p.max_step_mm + p.step_per_spacing * d / f_mean;
            let (x, y) = self.raster.xy(i);
            let (x, y) = (x as i32, y as i32);
            if x == 0 || y == 0 || x as usize == w - 1 || y as usize == h - 1 {
                self.border_roots.push(i as u32);
            }
            let interior = x >= 2 && y >= 2 && x as usize + 2 < w && y as usize + 2 < h;
            // Four neighbours (plus the bridges): eight cost 8 % more instructions and, on NYU,
            // gained 4 of 13,353 pixels.
            for (&(dx, dy), &off) in NEIGHBOURS[..4].iter().zip(&offsets) {
                let (nx, ny) = (x + dx, y + dy);
                if !interior && !self.raster.inside(nx, ny) {
                    continue;
                }
                let j1 = (i as isize + off) as usize;
                // Already in the object: the commonest case, so tested first.
                if self.stamp[j1] == g {
                    continue;
                }
                let (n, next) =
                    continuations(&self.raster, depth, j1, (nx, ny), (dx, dy), interior);
                for &c in &next[..n] {
                    if self.stamp[c.j] != g {
                        self.offer(scan, sphere, i, c, step);
                    }
                }
            }
        }
        area
    }

    /// Takes `c`, a pixel not yet in the object that continues object pixel `i`, if its
    /// reading is in the band and within `c.reach` depth steps of `step` mm; records a front
    /// if the step is larger, a root if it is outside `sphere`.
    #[inline(always)]
    fn offer(&mut self, scan: &Scan, sphere: &Sphere, i: usize, c: Next, step: f32) {
        if c.depth < scan.lo || c.depth > scan.hi {
            return;
        }
        if (c.depth as f32 - scan.depth[i] as f32).abs() > c.reach * step {
            self.fronts.push((i as u32, c.j as u32));
            return;
        }
        let q = scan.k.back_project(c.x as f32, c.y as f32, c.depth as f32);
        if (q - sphere.centre).norm_squared() <= sphere.radius * sphere.radius {
            self.stamp[c.j] = self.generation;
            self.xyz[c.j] = q;
            self.object.push(c.j as u32);
        } else if self.roots.last() != Some(&(i as u32)) {
            self.roots.push(i as u32);
        }
    }

    /// The object's free end, where the hand is.
    ///
    /// - An object that runs out of the growing sphere (on to the body) or the image: the
    ///   pixel geodesically farthest from those roots.
    /// - An object with no root (a hand and forearm held up in the air) has two ends, the
    ///   pixel farthest from the seed and the one farthest from that (straight-line
    ///   distances: such an object is small, so no bend fools them); the one with 10 % more
    ///   surface within `radius` wins (palm and fingers against a forearm's width), else the
    ///   upper one in the image (a raised hand above its elbow).
    ///
    /// Comparing surfaces at border roots as well was tried: on `handpose-synth` frames it
    /// lost more hands (whose fingers leave the image) than it found.
    pub fn free_end(&mut self, radius: f32, k: &Intrinsics) -> usize {
        if !self.roots.is_empty() || !self.border_roots.is_empty() {
            return self.farthest_from_roots();
        }
        let a = self.farthest_from(self.object[0] as usize);
        let b = self.farthest_from(a);
        let (area_a, area_b) = (self.area_near(a, radius, k), self.area_near(b, radius, k));
        if area_a > 1.1 * area_b {
            a
        } else if area_b > 1.1 * area_a {
            b
        } else {
            a.min(b)
        }
    }

    /// Breadth-first hop counts over the object from every root; returns the last pixel
    /// reached (the farthest; among equals the one queued first, so the result is
    /// deterministic). The object must have a root.
    fn farthest_from_roots(&mut self) -> usize {
        let g = self.generation;
        let (w, h) = (self.raster.w, self.raster.h);
        for &i in &self.object {
            self.hops[i as usize] = u32::MAX;
        }
        self.queue.clear();
        for &i in self.roots.iter().chain(&self.border_roots) {
            if self.hops[i as usize] == u32::MAX {
                self.hops[i as usize] = 0;
                self.queue.push(i);
            }
        }
        let offsets = self.raster.offsets();
        let mut head = 0;
        while head < self.queue.len() {
            let i = self.queue[head] as usize;
            head += 1;
            let next = self.hops[i] + 1;
            let (x, y) = self.raster.xy(i);
            let (x, y) = (x as i32, y as i32);
            // Four neighbours: city-block hops are geodesic enough to find an end.
            let interior = x >= 1 && y >= 1 && x as usize + 1 < w && y as usize + 1 < h;
            for (&(dx, dy), &off) in NEIGHBOURS[..4].iter().zip(&offsets) {
                if !interior && !self.raster.inside(x + dx, y + dy) {
                    continue;
                }
                let j = (i as isize + off) as usize;
                if self.stamp[j] == g && self.hops[j] == u32::MAX {
                    self.hops[j] = next;
                    self.queue.push(j as u32);
                }
            }
        }
        *self.queue.last().expect("the roots are object pixels") as usize
    }

    /// The object's surface (mm²) within `radius` of pixel `i`'s point.
    fn area_near(&self, i: usize, radius: f32, k: &Intrinsics) -> f32 {
        let c = self.xyz[i];
        let r2 = radius * radius;
        let inv = 1.0 / (k.fx * k.fy);
        self.object
            .iter()
            .map(|&j| self.xyz[j as usize])
            .filter(|q| (q - c).norm_squared() <= r2)
            .map(|q| q.z * q.z * inv)
            .sum()
    }

    /// The object pixel farthest (3D) from pixel `i`'s point; the first in growing order
    /// among equals.
    fn farthest_from(&self, i: usize) -> usize {
        let c = self.xyz[i];
        let mut best = (-1.0f32, i);
        for &j in &self.object {
            let d = (self.xyz[j as usize] - c).norm_squared();
            if d > best.0 {
                best = (d, j as usize);
            }
        }
        best.1
    }
}

/// A pixel that continues another in one direction, as growing reads the image.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Next {
    /// Its index.
    pub j: usize,
    /// Its column.
    pub x: i32,
    /// Its row.
    pub y: i32,
    /// Its reading (never 0).
    pub depth: u16,
    /// How many depth steps it may differ by: 1 next door, 2 across a missing reading.
    pub reach: f32,
}

/// The pixels that continue a pixel towards its neighbour `j1` at `(nx, ny)`, direction
/// `(dx, dy)`: the neighbour itself when it has a reading, else the [`bridges`] over it.
#[inline]
pub(crate) fn continuations(
    raster: &Raster,
    depth: &[u16],
    j1: usize,
    (nx, ny): (i32, i32),
    (dx, dy): (i32, i32),
    interior: bool,
) -> (usize, [Next; 3]) {
    let d1 = depth[j1];
    if d1 == 0 {
        return bridges(raster, depth, (nx, ny), (dx, dy), interior);
    }
    let c = Next {
        j: j1,
        x: nx,
        y: ny,
        depth: d1,
        reach: 1.0,
    };
    (1, [c; 3])
}

/// Where growing goes on across the missing reading at `(nx, ny)`, reached in direction
/// `(dx, dy)` (one of the 4-neighbourhood's): the pixel beyond it and the two beside it, those
/// with a reading, each at twice the step. `interior` says that the pixel grown from is at
/// least 2 pixels inside the image.
///
/// The pixels beside the gap count as well as the one beyond because edge dropout thins a
/// finger seen beside a nearer one to a chain of pixels touching only at their corners: a
/// straight middle finger whose base shows one pixel wide between the curled ring finger and
/// the background (`handpose-synth` seed 90210, sequence 1, frame 20) was lost whole without
/// them.
#[inline]
pub(crate) fn bridges(
    raster: &Raster,
    depth: &[u16],
    (nx, ny): (i32, i32),
    (dx, dy): (i32, i32),
    interior: bool,
) -> (usize, [Next; 3]) {
    let mut out = [Next::default(); 3];
    // Perpendicular to the direction.
    let (px, py) = (dy, dx);
    let mut n = 0;
    for (cx, cy) in [(nx + dx, ny + dy), (nx + px, ny + py), (nx - px, ny - py)] {
        if !interior && !raster.inside(cx, cy) {
            continue;
        }
        let j = cy as usize * raster.w + cx as usize;
        let d = depth[j];
        if d != 0 {
            out[n] = Next {
                j,
                x: cx,
                y: cy,
                depth: d,
                reach: 2.0,
            };
            n += 1;
        }
    }
    (n, out)
}

/// Whether the reading at pixel `(x, y)` of a `raster` frame has three of its four
/// neighbours within `step` mm of it: a seed must, so that single flying pixels never become
/// seeds and cost no growing attempt.
fn supported(depth: &[u16], raster: &Raster, (x, y): (usize, usize), step: f32) -> bool {
    let d = depth[y * raster.w + x] as f32;
    NEIGHBOURS[..4]
        .iter()
        .filter(|&&(dx, dy)| {
            let (nx, ny) = (x as i32 + dx, y as i32 + dy);
            raster.inside(nx, ny)
                && (depth[ny as usize * raster.w + nx as usize] as f32 - d).abs() <= step
        })
        .count()
        >= 3
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With a sphere, the seed is the one a test of every pixel finds: the nearest reading in
    /// the band and the sphere with three of its four neighbours on its surface (the first of
    /// equals in raster order), past noise in front of the hand and a wall behind it.
    #[test]
    fn the_seed_in_a_sphere_is_the_nearest_supported_reading_in_it() {
        let (w, h) = (64usize, 48usize);
        let k = Intrinsics::ICVL;
        let mut depth = vec![900u16; w * h];
        let mut state = 7u32;
        for (i, d) in depth.iter_mut().enumerate() {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let (x, y) = (i % w, i / w);
            if (20..40).contains(&x) && (10..34).contains(&y) {
                *d = 400 + ((x + y) % 7) as u16;
            }
            match state >> 28 {
                0 => *d = 150 + (state >> 20 & 0xff) as u16,
                1 => *d = 0,
                _ => {}
            }
        }
        let mut region = Region::new();
        let raster = Raster::new(w as u32, h as u32);
        region.resize(raster);
        region.start_frame(1);
        let scan = Scan {
            depth: &depth,
            k: &k,
            lo: 100,
            hi: 2000,
        };
        let step = 10.0;
        for (centre, radius) in [
            (k.back_project(30.0, 20.0, 420.0), 60.0f32),
            (k.back_project(25.0, 30.0, 300.0), 120.0),
            (k.back_project(50.0, 5.0, 900.0), 30.0),
            (k.back_project(30.0, 20.0, 3000.0), 50.0),
        ] {
            let sphere = Sphere { centre, radius };
            let got = region.nearest_seed(&scan, (0, 0, w, h), Some(sphere), step);
            let mut best: Option<(u16, usize)> = None;
            for y in 0..h {
                for x in 0..w {
                    let i = y * w + x;
                    let d = depth[i];
                    if d < scan.lo || d > scan.hi {
                        continue;
                    }
                    let q = k.back_project(x as f32, y as f32, d as f32);
                    if (q - centre).norm_squared() > radius * radius {
                        continue;
                    }
                    if supported(&depth, &raster, (x, y), step) && best.is_none_or(|(b, _)| d < b) {
                        best = Some((d, i));
                    }
                }
            }
            assert_eq!(
                got,
                best.map(|(_, i)| i),
                "sphere at {centre:?}, radius {radius}"
            );
        }
    }
}
