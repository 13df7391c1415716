//! Parts of the hand that depth continuity does not reach: a finger seen across an occlusion
//! boundary, joined to the object it touches when it is small and lies inside the hand sphere
//! (or round where the hand was in the last frame: [`PartReach`]).
//!
//! Region growing stops at every depth step above `max_step_mm` (plus the slant allowance).
//! Inside a hand, such steps are where one part hides another: a straight finger whose base is
//! behind curled neighbours shows as an island 40–70 mm behind them; a fingertip curled
//! towards the camera hides its own middle bone and floats 30–80 mm in front of the rest. Each
//! is its own connected object, which growing alone leaves out of the mask whole. A wall or a
//! table is also across a step, but it is large and goes on beyond the hand sphere, which no
//! finger does; sensor junk at the silhouette is across a step too, but far smaller than any
//! piece of finger.

use super::{Next, Region, Scan, Sphere, continuations};
use crate::ExtractorParams;
use crate::raster::NEIGHBOURS;
use nalgebra::Point3;

/// Where a part may lie: inside the hand sphere, or (with the previous frame's hand as the
/// hint) inside a sphere round where the hand was, as large as the hand sphere plus the
/// hand's motion since. The centre is found on the object before its parts are joined, so
/// when the parts are a large share of the hand (a fist across a step from its thumb and
/// forearm) it slides down the arm, and the parts would poke out of its sphere; one frame
/// earlier the hand was round the hint.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PartReach {
    /// The hand sphere.
    pub hand: Sphere,
    /// Where the hand was, if the hint says.
    pub was: Option<Sphere>,
}

impl PartReach {
    /// Whether `q` lies inside either sphere.
    #[inline(always)]
    fn contains(&self, q: &Point3<f32>) -> bool {
        let inside = |s: &Sphere| (q - s.centre).norm_squared() <= s.radius * s.radius;
        inside(&self.hand) || self.was.as_ref().is_some_and(inside)
    }
}

/// Part growing attempts per object at most: each rejected part uses one, and the generations
/// reserved per frame must cover them.
pub(crate) const MAX_PART_ATTEMPTS: u32 = 64;

impl Region {
    /// Joins to the current object every part reached across one of its depth steps of at
    /// most `max_part_step_mm`, from an object pixel inside `hand` (the hand sphere, or the
    /// sphere round where the hand was), that stays inside `hand` and covers
    /// `min_part_area_mm2..=max_part_area_mm2`; parts reached from parts count too.
    ///
    /// A part that is joined to a rejected one by continuity is rejected with it (it is the
    /// rest of the same surface).
    pub fn attach_parts(&mut self, scan: &Scan, hand: &PartReach, p: &ExtractorParams) {
        if p.max_part_step_mm <= 0.0 {
            return;
        }
        let mut attempts = 0;
        let mut f = 0;
        while f < self.fronts.len() && attempts < MAX_PART_ATTEMPTS {
            let (i, j) = self.fronts[f];
            f += 1;
            let (i, j) = (i as usize, j as usize);
            // The object, an accepted part (restamped as the object) or a part tried already.
            if self.stamp[j] >= self.object_generation {
                continue;
            }
            let (di, dj) = (scan.depth[i] as f32, scan.depth[j] as f32);
            if (di - dj).abs() > p.max_part_step_mm || !hand.contains(&self.xyz[i]) {
                continue;
            }
            let q = scan.point(&self.raster, j);
            if !hand.contains(&q) {
                continue;
            }
            attempts += 1;
            self.grow_part(scan, j, hand, p);
        }
    }

    /// Forgets the parts the current object rejected, once the object itself is rejected:
    /// their pixels were only looked at, not taken, so they go back to what they were (free,
    /// or an earlier object's) for the seed search.
    pub fn release_rejected_parts(&mut self) {
        for &(i, before) in &self.rejected {
            self.stamp[i as usize] = before;
        }
        self.rejected.clear();
    }

    /// Grows one part from `seed` (as [`grow`](Self::grow) does, inside `hand`) and appends it
    /// to the object if it stays inside `hand`, covers `min_part_area_mm2..=max_part_area_mm2`
    /// and touches no rejected part; its own depth steps join the fronts. Returns whether it
    /// was joined.
    fn grow_part(
        &mut self,
        scan: &Scan,
        seed: usize,
        hand: &PartReach,
        p: &ExtractorParams,
    ) -> bool {
        let (depth, k) = (scan.depth, scan.k);
        self.generation += 1;
        let g = self.generation;
        let (w, h) = (self.raster.w, self.raster.h);
        let f_mean = (k.fx * k.fy).sqrt();
        let inv_area = 1.0 / (k.fx * k.fy);
        let (start, fronts_start) = (self.object.len(), self.fronts.len());
        self.part_stamps.clear();
        self.part_stamps.push(self.stamp[seed]);
        self.object.push(seed as u32);
        self.stamp[seed] = g;
        self.xyz[seed] = scan.point(&self.raster, seed);
        let offsets = self.raster.offsets();
        let mut head = start;
        let mut area = 0.0;
        let mut joined = true;
        'grow: while head < self.object.len() {
            let i = self.object[head] as usize;
            head += 1;
            let d = depth[i] as f32;
            area += d * d * inv_area;
            if area > p.max_part_area_mm2 {
                joined = false;
                break;
            }
            let step = p.max_step_mm + p.step_per_spacing * d / f_mean;
            let (x, y) = self.raster.xy(i);
            let (x, y) = (x as i32, y as i32);
            let interior = x >= 2 && y >= 2 && x as usize + 2 < w && y as usize + 2 < h;
            for (&(dx, dy), &off) in NEIGHBOURS[..4].iter().zip(&offsets) {
                let (nx, ny) = (x + dx, y + dy);
                if !interior && !self.raster.inside(nx, ny) {
                    continue;
                }
                let j1 = (i as isize + off) as usize;
                let (n, next) =
                    continuations(&self.raster, depth, j1, (nx, ny), (dx, dy), interior);
                for &c in &next[..n] {
                    if !self.offer_to_part(scan, hand, i, c, step) {
                        joined = false;
                        break 'grow;
                    }
                }
            }
        }
        // Smaller than a fingertip's sliver: sensor junk at the silhouette.
        joined &= area >= p.min_part_area_mm2;
        if joined {
            for &i in &self.object[start..] {
                self.stamp[i as usize] = self.object_generation;
            }
        } else {
            // Its pixels keep this generation: it marks them rejected for the parts still to
            // be grown.
            let stamps = self.part_stamps.iter().copied();
            self.rejected
                .extend(self.object[start..].iter().copied().zip(stamps));
            self.object.truncate(start);
            self.fronts.truncate(fronts_start);
        }
        joined
    }

    /// Takes `c`, continuing pixel `i` of the part being grown, into the part as
    /// [`offer`](Region::offer) does for an object; returns `false` if the part must be
    /// rejected: `c` is on a rejected part, or outside `hand`.
    #[inline(always)]
    fn offer_to_part(
        &mut self,
        scan: &Scan,
        hand: &PartReach,
        i: usize,
        c: Next,
        step: f32,
    ) -> bool {
        let (g, g_obj) = (self.generation, self.object_generation);
        let s = self.stamp[c.j];
        if s == g || s == g_obj || c.depth < scan.lo || c.depth > scan.hi {
            return true;
        }
        if (c.depth as f32 - scan.depth[i] as f32).abs() > c.reach * step {
            self.fronts.push((i as u32, c.j as u32));
            return true;
        }
        // Generations between the object's and this part's are rejected parts.
        if s > g_obj {
            return false;
        }
        let q = scan.k.back_project(c.x as f32, c.y as f32, c.depth as f32);
        if !hand.contains(&q) {
            return false;
        }
        self.part_stamps.push(s);
        self.stamp[c.j] = g;
        self.xyz[c.j] = q;
        self.object.push(c.j as u32);
        true
    }
}
