//! The per-frame stage: find the hand, cut it out, back-project, drop outliers, voxelise.

use crate::{Error, ExtractorParams, Result, ValidExtractorParams};
use handpose_depth::{DepthFrame, Intrinsics};
use nalgebra::{Point3, Vector3};

/// Where to look for the hand, when something already knows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hint {
    /// The hand centre found in the previous frame (mm, camera frame). The hand is looked for
    /// within `hand_radius_mm` of it (the seed) and `grow_radius_mm` (the object); its centre
    /// is then found on the object as without a hint.
    Previous(Point3<f32>),
    /// A hand centre supplied with the data as `(u, v, d)` (pixels, pixels, mm), such as ICVL's
    /// `icvl_center.txt`. It is used as the centre as is.
    CentreUvd(Point3<f32>),
}

/// Why the last frame gave no hand (see [`HandExtractor::last_rejection`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rejection {
    /// No reading in the depth band (or near the hint) other than noise specks.
    Empty,
    /// The nearest object is smaller than `min_area_mm2`.
    TooSmall {
        /// Its surface in mm² inside the hand sphere.
        area_mm2: f32,
    },
    /// The nearest object fills more of the hand sphere than a hand can (`max_area_mm2`):
    /// a wall, a table, a body.
    TooLarge {
        /// Its surface in mm² inside the hand sphere.
        area_mm2: f32,
    },
    /// The nearest object continues beyond the hand sphere along more than `max_cut_mm`: a
    /// surface larger than a hand, not a hand and forearm.
    Surface {
        /// Length of the cut in mm.
        cut_mm: f32,
    },
    /// The kept points span less than `min_extent_mm`.
    SmallExtent {
        /// Diagonal of their bounding box, mm.
        extent_mm: f32,
    },
    /// Fewer than `min_voxels` voxels.
    FewVoxels {
        /// The number of occupied voxels.
        voxels: usize,
    },
}

/// An axis-aligned box in the camera frame (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest x, y, z.
    pub min: Point3<f32>,
    /// Largest x, y, z.
    pub max: Point3<f32>,
}

impl Aabb {
    /// Size along x, y and z.
    pub fn extent(&self) -> Vector3<f32> {
        self.max - self.min
    }
}

/// A segmented hand: views into the [`HandExtractor`]'s buffers, valid until its next call.
///
/// Image coordinates are `(column, row)`. Clone what you need to keep (`points.to_vec()`).
#[derive(Clone, Copy, Debug)]
pub struct Hand<'a> {
    /// Frame width.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// Row-major, `true` on hand pixels.
    pub mask: &'a [bool],
    /// The mask's boundary pixels (hand pixels with a 4-neighbour that is not hand, or on the
    /// image border), in raster order. Holes in the mask have their boundary here too.
    pub contour: &'a [(u16, u16)],
    /// The input frame with every non-hand pixel set to 0: what the forest reads.
    pub masked_depth: &'a DepthFrame,
    /// The centre of the hand sphere (mm): pass it back as [`Hint::Previous`] next frame.
    pub centre: Point3<f32>,
    /// The box around every kept point.
    pub bounds: Aabb,
    /// Every hand pixel back-projected (mm), in raster order.
    pub cloud: &'a [Point3<f32>],
    /// The pixel of each `cloud` point.
    pub cloud_pixels: &'a [(u16, u16)],
    /// The voxel grid: one point per occupied voxel, the centroid of its points, in the
    /// raster order of each voxel's first pixel.
    pub points: &'a [Point3<f32>],
    /// For each voxel, the hand pixel whose point is nearest its centroid.
    pub pixels: &'a [(u16, u16)],
    /// For each voxel, how many hand pixels fell into it.
    pub counts: &'a [u32],
    /// The hand's surface as the camera sees it (mm²).
    pub area_mm2: f32,
    /// Length (mm) of the cut where the object went on beyond the hand sphere (the forearm).
    pub cut_mm: f32,
}

impl Hand<'_> {
    /// Whether pixel `(u, v)` (rounded to the nearest pixel) is a hand pixel; `false` off the image.
    pub fn contains(&self, u: f32, v: f32) -> bool {
        let (x, y) = (u.round(), v.round());
        if !(x >= 0.0 && y >= 0.0 && x < self.width as f32 && y < self.height as f32) {
            return false;
        }
        self.mask[y as usize * self.width as usize + x as usize]
    }

    /// Number of hand pixels.
    pub fn pixel_count(&self) -> usize {
        self.cloud.len()
    }

    /// A copy that outlives the extractor's next call (allocates; the per-frame path does not
    /// need it).
    pub fn to_owned_hand(&self) -> OwnedHand {
        OwnedHand {
            width: self.width,
            height: self.height,
            mask: self.mask.to_vec(),
            contour: self.contour.to_vec(),
            masked_depth: self.masked_depth.clone(),
            centre: self.centre,
            bounds: self.bounds,
            cloud: self.cloud.to_vec(),
            cloud_pixels: self.cloud_pixels.to_vec(),
            points: self.points.to_vec(),
            pixels: self.pixels.to_vec(),
            counts: self.counts.to_vec(),
            area_mm2: self.area_mm2,
            cut_mm: self.cut_mm,
        }
    }
}

/// A [`Hand`] that owns its data (from [`Hand::to_owned_hand`]); the fields mean the same.
#[derive(Clone, Debug, PartialEq)]
pub struct OwnedHand {
    /// Frame width.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// Row-major, `true` on hand pixels.
    pub mask: Vec<bool>,
    /// The mask's boundary pixels, raster order.
    pub contour: Vec<(u16, u16)>,
    /// The input frame with every non-hand pixel set to 0.
    pub masked_depth: DepthFrame,
    /// The centre of the hand sphere (mm).
    pub centre: Point3<f32>,
    /// The box around every kept point.
    pub bounds: Aabb,
    /// Every hand pixel back-projected (mm), raster order.
    pub cloud: Vec<Point3<f32>>,
    /// The pixel of each `cloud` point.
    pub cloud_pixels: Vec<(u16, u16)>,
    /// The voxel centroids (mm).
    pub points: Vec<Point3<f32>>,
    /// Each voxel's representative pixel.
    pub pixels: Vec<(u16, u16)>,
    /// Each voxel's pixel count.
    pub counts: Vec<u32>,
    /// The hand's visible surface (mm²).
    pub area_mm2: f32,
    /// Length of the cut beyond the hand sphere (mm).
    pub cut_mm: f32,
}

impl OwnedHand {
    /// Whether pixel `(u, v)` (rounded) is a hand pixel; `false` off the image.
    pub fn contains(&self, u: f32, v: f32) -> bool {
        let (x, y) = (u.round(), v.round());
        if !(x >= 0.0 && y >= 0.0 && x < self.width as f32 && y < self.height as f32) {
            return false;
        }
        self.mask[y as usize * self.width as usize + x as usize]
    }
}

/// Finds the hand in depth frames. Owns every buffer, so once it has seen a frame of a given
/// size it does not allocate again.
///
/// ```
/// use handpose_depth::{DepthFrame, Intrinsics};
/// use handpose_voxel::{ExtractorParams, HandExtractor};
/// let mut ex = HandExtractor::new(ExtractorParams::qvga().check()?);
/// let empty = DepthFrame::empty(320, 240, Intrinsics::ICVL);
/// assert!(ex.extract(&empty, None, None)?.is_none());
/// # Ok::<(), handpose_voxel::Error>(())
/// ```
#[derive(Debug)]
pub struct HandExtractor {
    params: ValidExtractorParams,
    /// Pixel index to (column, row) without a hardware division in the hot loops.
    div: RowDiv,
    width: u32,
    height: u32,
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
    /// Hand pixels before outlier removal.
    kept: Vec<u32>,
    mask: Vec<bool>,
    masked: DepthFrame,
    cloud: Vec<Point3<f32>>,
    cloud_pixels: Vec<(u16, u16)>,
    contour: Vec<(u16, u16)>,
    /// Voxel hash table: (voxel index, voxel) pairs, `EMPTY_KEY` where free.
    table: Vec<(u64, u32)>,
    /// Each cloud point's voxel.
    slot_of: Vec<u32>,
    /// Each voxel's nearest point to its centroid so far: (squared distance, point).
    best: Vec<(f32, u32)>,
    points: Vec<Point3<f32>>,
    pixels: Vec<(u16, u16)>,
    counts: Vec<u32>,
    rejection: Option<Rejection>,
}

/// The largest frame, in pixels (see [`RowDiv`]).
const MAX_PIXELS: usize = 1 << 22;

/// A free slot of the voxel table (voxel indices use 42 bits).
const EMPTY_KEY: u64 = u64::MAX;

/// The 8 neighbour offsets (dx, dy).
const NEIGHBOURS: [(i32, i32); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (-1, -1),
    (1, -1),
    (-1, 1),
];

impl HandExtractor {
    /// An extractor with these parameters; buffers are sized on the first frame.
    pub fn new(params: ValidExtractorParams) -> Self {
        HandExtractor {
            params,
            div: RowDiv::new(1),
            width: 0,
            height: 0,
            stamp: Vec::new(),
            generation: 0,
            frame_start: 0,
            xyz: Vec::new(),
            object: Vec::new(),
            roots: Vec::new(),
            border_roots: Vec::new(),
            hops: Vec::new(),
            queue: Vec::new(),
            kept: Vec::new(),
            mask: Vec::new(),
            masked: DepthFrame::empty(0, 0, Intrinsics::ICVL),
            cloud: Vec::new(),
            cloud_pixels: Vec::new(),
            contour: Vec::new(),
            table: Vec::new(),
            slot_of: Vec::new(),
            best: Vec::new(),
            points: Vec::new(),
            pixels: Vec::new(),
            counts: Vec::new(),
            rejection: None,
        }
    }

    /// The parameters in use.
    pub fn params(&self) -> &ValidExtractorParams {
        &self.params
    }

    /// Why the last call returned `Ok(None)`; `None` after a call that found a hand.
    pub fn last_rejection(&self) -> Option<Rejection> {
        self.rejection
    }

    /// Segments one frame. `hint` says where the hand was or is; `band` (inclusive, mm)
    /// replaces the parameters' depth range for this frame. `Ok(None)` means no hand (see
    /// [`last_rejection`](Self::last_rejection)); errors are for frames that cannot be read
    /// (a side over 65,535 pixels or over 2²² pixels in all, intrinsics that are not finite and positive).
    pub fn extract(
        &mut self,
        frame: &DepthFrame,
        hint: Option<Hint>,
        band: Option<(u16, u16)>,
    ) -> Result<Option<Hand<'_>>> {
        let k = frame.intrinsics;
        self.prepare(frame)?;
        let p = *self.params.get();
        let (lo, hi) = band.unwrap_or((p.min_depth_mm, p.max_depth_mm));
        let lo = lo.max(1);
        self.rejection = None;
        self.frame_start = self.generation.wrapping_add(1);
        let (w, h) = (self.width as usize, self.height as usize);
        let depth = frame.depth();

        let hint_xyz = match hint {
            Some(Hint::Previous(c)) => Some(c),
            Some(Hint::CentreUvd(c)) => Some(k.uvd_to_xyz(&c)),
            None => None,
        };
        if let Some(c) = hint_xyz
            && !(c.coords.iter().all(|v| v.is_finite()) && c.z > 0.0)
        {
            return Err(self.frame_error(
                frame,
                format!("hint {c:?} is not a point in front of the camera"),
            ));
        }
        // The pixel window in which hint-guided seeds are searched.
        let window = match hint_xyz {
            Some(c) => sphere_window(&k, &c, p.hand_radius_mm, w, h),
            None => (0, 0, w, h),
        };

        // Objects, nearest first (near the hint, if any): an object smaller than a speck is
        // noise and one that is not a hand (a table nearer than the hand, a wall) is passed
        // over, up to `max_objects`; the first rejection is what the frame reports.
        let mut first_rejection = None;
        let mut objects = 0;
        let mut found = None;
        for _ in 0..p.max_seed_attempts {
            let Some(seed) = self.nearest_seed(
                depth,
                lo,
                hi,
                window,
                hint_xyz,
                &k,
                p.hand_radius_mm,
                p.max_step_mm,
            ) else {
                break;
            };
            let centre = hint_xyz.unwrap_or_else(|| self.xyz_of(depth, &k, seed));
            let area = self.grow(depth, &k, seed, lo, hi, &centre, p.grow_radius_mm, &p);
            if area < p.speck_area_mm2 {
                continue;
            }
            objects += 1;
            match self.evaluate(&k, hint, hint_xyz, &p) {
                Ok(f) => {
                    found = Some(f);
                    break;
                }
                Err(why) => {
                    self.clear_object_mask();
                    first_rejection.get_or_insert(why);
                    if objects >= p.max_objects {
                        break;
                    }
                }
            }
        }
        let Some(Found {
            centre,
            bounds,
            area,
            cut_mm,
        }) = found
        else {
            return Ok(self.reject(first_rejection.unwrap_or(Rejection::Empty)));
        };

        // Contour and masked depth.
        self.contour.clear();
        {
            let masked = self.masked.depth_mut();
            for &(x, y) in &self.cloud_pixels {
                let (xi, yi) = (x as i32, y as i32);
                let i = y as usize * w + x as usize;
                masked[i] = depth[i];
                let edge = NEIGHBOURS[..4].iter().any(|&(dx, dy)| {
                    let (nx, ny) = (xi + dx, yi + dy);
                    nx < 0
                        || ny < 0
                        || nx as usize >= w
                        || ny as usize >= h
                        || !self.mask[ny as usize * w + nx as usize]
                });
                if edge {
                    self.contour.push((x, y));
                }
            }
        }
        self.masked.intrinsics = k;
        self.masked.index = frame.index;
        self.masked.timestamp_us = frame.timestamp_us;

        Ok(Some(Hand {
            width: self.width,
            height: self.height,
            mask: &self.mask,
            contour: &self.contour,
            masked_depth: &self.masked,
            centre,
            bounds,
            cloud: &self.cloud,
            cloud_pixels: &self.cloud_pixels,
            points: &self.points,
            pixels: &self.pixels,
            counts: &self.counts,
            area_mm2: area,
            cut_mm,
        }))
    }

    /// Centre, sphere cut, outlier removal, checks and voxel grid of the object just grown.
    /// Leaves the hand's pixels in `mask`, `cloud`, `cloud_pixels` and the voxels.
    fn evaluate(
        &mut self,
        k: &Intrinsics,
        hint: Option<Hint>,
        hint_xyz: Option<Point3<f32>>,
        p: &ExtractorParams,
    ) -> std::result::Result<Found, Rejection> {
        let (w, h) = (self.width as usize, self.height as usize);
        let f_mean = (k.fx * k.fy).sqrt();
        // The hand centre.
        let r2 = p.hand_radius_mm * p.hand_radius_mm;
        // A dataset's centre is used as is; a previous frame's only says where to look (the
        // hand has moved since), so the centre is found on the object as without a hint.
        let mut centre = match (hint, hint_xyz) {
            (Some(Hint::CentreUvd(_)), Some(c)) => c,
            _ => {
                let end = self.free_end(p.end_radius_mm, k);
                let e = self.xyz[end];
                let re2 = p.end_radius_mm * p.end_radius_mm;
                centroid(
                    self.object
                        .iter()
                        .map(|&i| self.xyz[i as usize])
                        .filter(|q| (q - e).norm_squared() <= re2),
                )
                .expect("the object has at least its free end")
            }
        };
        if !matches!(hint, Some(Hint::CentreUvd(_))) {
            for _ in 0..p.centre_iterations {
                let c0 = centre;
                if let Some(c) = centroid(
                    self.object
                        .iter()
                        .map(|&i| self.xyz[i as usize])
                        .filter(|q| (q - c0).norm_squared() <= r2),
                ) {
                    centre = c;
                }
            }
        }

        // Cut to the sphere; measure the object's surface inside it and the cut's length.
        self.kept.clear();
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        for &i in &self.object {
            if (self.xyz[i as usize] - centre).norm_squared() <= r2 {
                self.kept.push(i);
                self.mask[i as usize] = true;
                let (x, y) = self.div.xy(i as usize);
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
        }
        let mut cut_mm = 0.0f32;
        for &i in &self.object {
            let i = i as usize;
            if self.mask[i] {
                continue;
            }
            let (x, y) = self.div.xy(i);
            let (x, y) = (x as i32, y as i32);
            let touches = NEIGHBOURS[..4].iter().any(|&(dx, dy)| {
                let (nx, ny) = (x + dx, y + dy);
                nx >= 0
                    && ny >= 0
                    && (nx as usize) < w
                    && (ny as usize) < h
                    && self.mask[ny as usize * w + nx as usize]
            });
            if touches {
                cut_mm += self.xyz[i].z / f_mean;
            }
        }

        // Isolated outliers and the cloud in one scan of the kept pixels' box: raster order
        // (every later output is then independent of the growing order) without a sort. The
        // outlier test reads the mask before any removal; removals are applied after the scan.
        let rad2 = p.outlier_radius_mm * p.outlier_radius_mm;
        let inv_area = 1.0 / (k.fx * k.fy);
        let mut area = 0.0f32;
        let mut lo_b = Point3::new(f32::INFINITY, f32::INFINITY, f32::INFINITY);
        let mut hi_b = Point3::new(f32::NEG_INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY);
        self.cloud.clear();
        self.cloud_pixels.clear();
        self.queue.clear();
        let ring = NEIGHBOURS.map(|(dx, dy)| dy as isize * w as isize + dx as isize);
        let rows = if self.kept.is_empty() { 0 } else { y1 + 1 - y0 };
        for y in (0..rows).map(|r| y0 + r) {
            for x in x0..=x1 {
                let i = y * w + x;
                if !self.mask[i] {
                    continue;
                }
                let q = self.xyz[i];
                if !self.has_neighbours(i, x, y, &q, rad2, p, &ring) {
                    self.queue.push(i as u32);
                    continue;
                }
                area += q.z * q.z * inv_area;
                lo_b = lo_b.inf(&q);
                hi_b = hi_b.sup(&q);
                self.cloud.push(q);
                self.cloud_pixels.push((x as u16, y as u16));
            }
        }
        for &i in &self.queue {
            self.mask[i as usize] = false;
        }

        if area < p.min_area_mm2 {
            return Err(Rejection::TooSmall { area_mm2: area });
        }
        if area > p.max_area_mm2 {
            return Err(Rejection::TooLarge { area_mm2: area });
        }
        if cut_mm > p.max_cut_mm {
            return Err(Rejection::Surface { cut_mm });
        }
        let extent = (hi_b - lo_b).norm();
        if extent < p.min_extent_mm {
            return Err(Rejection::SmallExtent { extent_mm: extent });
        }
        self.voxelise(&centre, p.hand_radius_mm, p.voxel_mm);
        if self.points.len() < p.min_voxels {
            let voxels = self.points.len();
            return Err(Rejection::FewVoxels { voxels });
        }

        Ok(Found {
            centre,
            bounds: Aabb {
                min: lo_b,
                max: hi_b,
            },
            area,
            cut_mm,
        })
    }

    /// Whether hand pixel `i` at `(x, y)` has `min_neighbours` hand points within the outlier
    /// radius in its window. The 3×3 ring is tried first: nearly every hand pixel passes there.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn has_neighbours(
        &self,
        i: usize,
        x: usize,
        y: usize,
        q: &Point3<f32>,
        rad2: f32,
        p: &ExtractorParams,
        ring: &[isize; 8],
    ) -> bool {
        let (w, h) = (self.width as usize, self.height as usize);
        let near = |j: usize| self.mask[j] && (self.xyz[j] - q).norm_squared() <= rad2;
        if x >= 1 && y >= 1 && x + 1 < w && y + 1 < h {
            let mut n = 0u32;
            for &off in ring {
                if near((i as isize + off) as usize) {
                    n += 1;
                    if n >= p.min_neighbours {
                        return true;
                    }
                }
            }
            if p.outlier_window == 1 {
                return false;
            }
        }
        let win = p.outlier_window as usize;
        let mut n = 0u32;
        for ny in y.saturating_sub(win)..=(y + win).min(h - 1) {
            for nx in x.saturating_sub(win)..=(x + win).min(w - 1) {
                let j = ny * w + nx;
                if j != i && near(j) {
                    n += 1;
                    if n >= p.min_neighbours {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// Clears the mask bits a rejected object's cut set.
    fn clear_object_mask(&mut self) {
        for &i in &self.kept {
            self.mask[i as usize] = false;
        }
        self.kept.clear();
    }

    /// Sizes the buffers for `frame` and clears what the previous frame left behind.
    fn prepare(&mut self, frame: &DepthFrame) -> Result<()> {
        let k = frame.intrinsics;
        let ok = |v: f32| v.is_finite();
        if !(ok(k.fx) && ok(k.fy) && ok(k.cx) && ok(k.cy) && k.fx > 0.0 && k.fy > 0.0) {
            return Err(self.frame_error(
                frame,
                format!("intrinsics {k:?} are not finite with positive focal lengths"),
            ));
        }
        if frame.width() > u16::MAX as u32 || frame.height() > u16::MAX as u32 {
            return Err(self.frame_error(
                frame,
                "sides above 65535 pixels do not fit the u16 pixel coordinates".into(),
            ));
        }
        let n = frame.width() as usize * frame.height() as usize;
        if n > MAX_PIXELS {
            return Err(self.frame_error(
                frame,
                format!("more than {MAX_PIXELS} pixels (the row division is exact up to 2^22)"),
            ));
        }
        if (frame.width(), frame.height()) != (self.width, self.height) {
            self.width = frame.width();
            self.height = frame.height();
            self.div = RowDiv::new(self.width);
            self.stamp = vec![0; n];
            self.generation = 0;
            self.xyz = vec![Point3::origin(); n];
            self.mask = vec![false; n];
            self.hops = vec![u32::MAX; n];
            self.masked = DepthFrame::empty(self.width, self.height, k);
        } else {
            // Only the previous hand's pixels are set: clear just those.
            for &(x, y) in &self.cloud_pixels {
                let i = y as usize * self.width as usize + x as usize;
                self.mask[i] = false;
                self.masked.depth_mut()[i] = 0;
            }
            // A rejected frame may have left mask bits of its cut set.
            for &i in &self.kept {
                self.mask[i as usize] = false;
            }
        }
        self.kept.clear();
        self.cloud.clear();
        self.cloud_pixels.clear();
        self.contour.clear();
        self.points.clear();
        self.pixels.clear();
        self.counts.clear();
        // Room for the stamps of every attempt of this frame.
        if self.generation > u32::MAX - 2 * self.params.max_seed_attempts - 2 {
            self.stamp.fill(0);
            self.generation = 0;
        }
        Ok(())
    }

    fn frame_error(&self, frame: &DepthFrame, message: String) -> Error {
        Error::Frame {
            index: frame.index,
            width: frame.width(),
            height: frame.height(),
            message,
        }
    }

    fn reject(&mut self, why: Rejection) -> Option<Hand<'_>> {
        // The cut's mask bits are cleared by the next `prepare` through `kept`; the mask the
        // caller never sees must not hold them either, so clear them now.
        for &i in &self.kept {
            self.mask[i as usize] = false;
        }
        self.cloud.clear();
        self.cloud_pixels.clear();
        self.points.clear();
        self.pixels.clear();
        self.counts.clear();
        self.rejection = Some(why);
        None
    }

    #[inline]
    fn xyz_of(&self, depth: &[u16], k: &Intrinsics, i: usize) -> Point3<f32> {
        let (x, y) = self.div.xy(i);
        k.back_project(x as f32, y as f32, depth[i] as f32)
    }

    /// The nearest reading in `[lo, hi]` not visited this frame, inside `window`, and within
    /// `radius` of the hint when there is one.
    #[allow(clippy::too_many_arguments)]
    fn nearest_seed(
        &self,
        depth: &[u16],
        lo: u16,
        hi: u16,
        window: (usize, usize, usize, usize),
        hint: Option<Point3<f32>>,
        k: &Intrinsics,
        radius: f32,
        step: f32,
    ) -> Option<usize> {
        let w = self.width as usize;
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
                    if let Some(c) = hint
                        && (k.back_project(x as f32, y as f32, d as f32) - c).norm_squared()
                            > radius * radius
                    {
                        continue;
                    }
                    // A seed needs three of its four neighbours on the same surface: single
                    // flying pixels never become seeds, so they cost no growing attempt.
                    let support = [(1i32, 0i32), (-1, 0), (0, 1), (0, -1)]
                        .iter()
                        .filter(|&&(dx, dy)| {
                            let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                            nx >= 0
                                && ny >= 0
                                && (nx as usize) < w
                                && (ny as usize) < self.height as usize
                                && (depth[ny as usize * w + nx as usize] as f32 - d as f32).abs()
                                    <= step
                        })
                        .count();
                    if support < 3 {
                        continue;
                    }
                    best = Some((d, i));
                    bound = d as u32;
                }
            }
        }
        best.map(|(_, i)| i)
    }

    /// Region growing from `seed` over depth continuity, inside the sphere `(centre, radius)`.
    /// Fills `object` and `xyz`; returns the object's surface in mm².
    #[allow(clippy::too_many_arguments)]
    fn grow(
        &mut self,
        depth: &[u16],
        k: &Intrinsics,
        seed: usize,
        lo: u16,
        hi: u16,
        centre: &Point3<f32>,
        radius: f32,
        p: &ExtractorParams,
    ) -> f32 {
        self.generation += 1;
        let g = self.generation;
        let (w, h) = (self.width as usize, self.height as usize);
        let f_mean = (k.fx * k.fy).sqrt();
        let inv_area = 1.0 / (k.fx * k.fy);
        let r2 = radius * radius;
        self.object.clear();
        self.roots.clear();
        self.border_roots.clear();
        self.object.push(seed as u32);
        self.stamp[seed] = g;
        self.xyz[seed] = self.xyz_of(depth, k, seed);
        let offsets = NEIGHBOURS.map(|(dx, dy)| dy as isize * w as isize + dx as isize);
        let mut head = 0;
        let mut area = 0.0;
        while head < self.object.len() {
            let i = self.object[head] as usize;
            head += 1;
            let d = depth[i] as f32;
            area += d * d * inv_area;
            let step = p.max_step_mm + p.step_per_spacing * d / f_mean;
            let (x, y) = self.div.xy(i);
            let (x, y) = (x as i32, y as i32);
            if x == 0 || y == 0 || x as usize == w - 1 || y as usize == h - 1 {
                self.border_roots.push(i as u32);
            }
            let interior = x >= 2 && y >= 2 && x as usize + 2 < w && y as usize + 2 < h;
            let inside =
                |nx: i32, ny: i32| nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h;
            // Four neighbours (plus the jump): eight cost 8 % more instructions and, on NYU, gained 4
            // of 13,353 pixels.
            for (&(dx, dy), &off) in NEIGHBOURS[..4].iter().zip(&offsets) {
                let (nx, ny) = (x + dx, y + dy);
                if !interior && !inside(nx, ny) {
                    continue;
                }
                let j1 = (i as isize + off) as usize;
                // Already in the object: the commonest case, so tested first.
                if self.stamp[j1] == g {
                    continue;
                }
                let d1 = depth[j1];
                // A missing reading next door is jumped once, with twice the step allowed,
                // so that a line of dropped pixels does not split a finger.
                let (ju, dj, nx, ny, tol) = if d1 != 0 {
                    (j1, d1, nx, ny, step)
                } else {
                    let (mx, my) = (nx + dx, ny + dy);
                    if !interior && !inside(mx, my) {
                        continue;
                    }
                    let j2 = (j1 as isize + off) as usize;
                    let d2 = depth[j2];
                    if d2 == 0 || self.stamp[j2] == g {
                        continue;
                    }
                    (j2, d2, mx, my, 2.0 * step)
                };
                if dj < lo || dj > hi || (dj as f32 - d).abs() > tol {
                    continue;
                }
                let q = k.back_project(nx as f32, ny as f32, dj as f32);
                if (q - centre).norm_squared() <= r2 {
                    self.stamp[ju] = g;
                    self.xyz[ju] = q;
                    self.object.push(ju as u32);
                } else if self.roots.last() != Some(&(i as u32)) {
                    self.roots.push(i as u32);
                }
            }
        }
        area
    }

    /// Breadth-first hop counts over the object from `sources`; returns the last pixel reached
    /// (the farthest; among equals the one queued first, so the result is deterministic).
    fn bfs_farthest(&mut self, sources: Sources) -> usize {
        let g = self.generation;
        let (w, h) = (self.width as usize, self.height as usize);
        for &i in &self.object {
            self.hops[i as usize] = u32::MAX;
        }
        self.queue.clear();
        match sources {
            Sources::Roots => {
                for &i in self.roots.iter().chain(&self.border_roots) {
                    if self.hops[i as usize] == u32::MAX {
                        self.hops[i as usize] = 0;
                        self.queue.push(i);
                    }
                }
            }
        }
        let offsets = NEIGHBOURS.map(|(dx, dy)| dy as isize * w as isize + dx as isize);
        let mut head = 0;
        while head < self.queue.len() {
            let i = self.queue[head] as usize;
            head += 1;
            let next = self.hops[i] + 1;
            let (x, y) = self.div.xy(i);
            let (x, y) = (x as i32, y as i32);
            // Four neighbours: city-block hops are geodesic enough to find an end.
            let interior = x >= 1 && y >= 1 && x as usize + 1 < w && y as usize + 1 < h;
            for (&(dx, dy), &off) in NEIGHBOURS[..4].iter().zip(&offsets) {
                if !interior {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx as usize >= w || ny as usize >= h {
                        continue;
                    }
                }
                let j = (i as isize + off) as usize;
                if self.stamp[j] == g && self.hops[j] == u32::MAX {
                    self.hops[j] = next;
                    self.queue.push(j as u32);
                }
            }
        }
        *self.queue.last().expect("sources are object pixels") as usize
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
    fn free_end(&mut self, radius: f32, k: &Intrinsics) -> usize {
        if !self.roots.is_empty() || !self.border_roots.is_empty() {
            return self.bfs_farthest(Sources::Roots);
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

    /// Fills `points`, `pixels` and `counts` from `cloud`: an open-addressing table from voxel
    /// index to voxel, so each point costs a hash and usually one probe; voxels come out in
    /// the raster order of their first pixel, and each centroid sums its points in raster order.
    fn voxelise(&mut self, centre: &Point3<f32>, radius: f32, voxel: f32) {
        let origin = centre - Vector3::repeat(radius);
        let inv = 1.0 / voxel;
        let max = (1u64 << 14) - 1;
        // Voxels are a third of the points or fewer, so this keeps the table at most a third
        // full: short probe runs, and half the clearing of a 2× table.
        let cap = self.cloud.len().next_power_of_two().max(16);
        let bits = cap.trailing_zeros();
        self.table.clear();
        self.table.resize(cap, (EMPTY_KEY, 0));
        self.slot_of.clear();
        self.points.clear();
        self.pixels.clear();
        self.counts.clear();
        for q in &self.cloud {
            let v = (q - origin) * inv;
            // Through i32: one conversion instruction, where f32 → u64 takes a dozen.
            let c = |t: f32| (t as i32).clamp(0, max as i32) as u64;
            let key = (c(v.y) << 28) | (c(v.x) << 14) | c(v.z);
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
        for (n, (q, &s)) in self.cloud.iter().zip(&self.slot_of).enumerate() {
            let d = (q - self.points[s as usize]).norm_squared();
            let b = &mut self.best[s as usize];
            if d < b.0 {
                *b = (d, n as u32);
            }
        }
        for &(_, n) in &self.best {
            self.pixels.push(self.cloud_pixels[n as usize]);
        }
    }
}

/// Division by the row length as a multiplication: with `m = ⌈2⁴⁰ / w⌉`, `⌊i·m / 2⁴⁰⌋ = ⌊i / w⌋`
/// exactly for every `i < 2²²` and `w < 2¹⁶` (the error `m·w − 2⁴⁰ < w ≤ 2¹⁸ = 2⁴⁰⁻²²`).
#[derive(Clone, Copy, Debug)]
struct RowDiv {
    w: u64,
    m: u64,
}

impl RowDiv {
    fn new(w: u32) -> Self {
        let w = w.max(1) as u64;
        RowDiv {
            w,
            m: (1u64 << 40).div_ceil(w),
        }
    }

    /// (column, row) of pixel index `i`.
    #[inline(always)]
    fn xy(&self, i: usize) -> (usize, usize) {
        let y = ((i as u64 * self.m) >> 40) as usize;
        (i - y * self.w as usize, y)
    }
}

/// What [`HandExtractor::evaluate`] found.
#[derive(Clone, Copy, Debug)]
struct Found {
    centre: Point3<f32>,
    bounds: Aabb,
    area: f32,
    cut_mm: f32,
}

/// Where a breadth-first sweep starts.
#[derive(Clone, Copy, Debug)]
enum Sources {
    /// From every root.
    Roots,
}

fn centroid(points: impl Iterator<Item = Point3<f32>>) -> Option<Point3<f32>> {
    let mut sum = Vector3::zeros();
    let mut n = 0usize;
    for q in points {
        sum += q.coords;
        n += 1;
    }
    (n > 0).then(|| Point3::from(sum / n as f32))
}

/// The pixel window `(x0, y0, x1, y1)` (end exclusive) that holds the projection of a sphere.
fn sphere_window(
    k: &Intrinsics,
    c: &Point3<f32>,
    r: f32,
    w: usize,
    h: usize,
) -> (usize, usize, usize, usize) {
    let z_near = c.z - r;
    if z_near <= 1.0 {
        return (0, 0, w, h);
    }
    let uv = k.project(c);
    let (ru, rv) = (k.fx * r / z_near, k.fy * r / z_near);
    let clamp = |t: f32, n: usize| t.clamp(0.0, n as f32) as usize;
    (
        clamp((uv.x - ru).floor(), w),
        clamp((uv.y - rv).floor(), h),
        clamp((uv.x + ru).ceil() + 1.0, w),
        clamp((uv.y + rv).ceil() + 1.0, h),
    )
}

#[cfg(test)]
mod tests {
    use super::RowDiv;

    #[test]
    fn row_division_is_exact_for_every_supported_size() {
        for w in [1u32, 3, 320, 640, 641, 1000, 2047, 65535] {
            let d = RowDiv::new(w);
            let n = (1usize << 22) - 1;
            for i in (0..n)
                .step_by(997)
                .chain([n, w as usize - 1, w as usize, n - 1])
            {
                assert_eq!(d.xy(i), (i % w as usize, i / w as usize), "w {w} i {i}");
            }
        }
    }
}
