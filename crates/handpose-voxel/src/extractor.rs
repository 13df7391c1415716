//! The per-frame stage: find the hand, cut it out, back-project, drop outliers, voxelise.

use crate::hand::{Aabb, Hand, Rejection};
use crate::outliers::OutlierTest;
use crate::raster::{MAX_PIXELS, NEIGHBOURS, Raster};
use crate::region::{PartReach, Region, Scan, Sphere};
use crate::voxel::VoxelGrid;
use crate::{Error, ExtractorParams, Result, ValidExtractorParams};
use handpose_depth::{DepthFrame, Intrinsics};
use nalgebra::{Point3, Vector3};

/// Where to look for the hand, when something already knows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hint {
    /// The hand centre found in the previous frame (mm, camera frame). The hand is looked for
    /// within `hand_radius_mm` of it (the seed) and `grow_radius_mm` (the object); its centre
    /// is then found on the object as without a hint, or round the hint where that centre
    /// lies beyond `hand_radius_mm` of it (the object's other end). Parts across a depth step
    /// may also lie within `hand_radius_mm + hint_motion_mm` of it.
    Previous(Point3<f32>),
    /// A hand centre supplied with the data as `(u, v, d)` (pixels, pixels, mm), such as ICVL's
    /// `icvl_center.txt`. It is used as the centre as is.
    CentreUvd(Point3<f32>),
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
    raster: Raster,
    width: u32,
    height: u32,
    /// Seed search, region growing and the free end, with their per-pixel buffers.
    region: Region,
    /// Hand pixels before outlier removal.
    kept: Vec<u32>,
    /// Hand pixels the outlier test drops (applied after the scan that finds them).
    outliers: Vec<u32>,
    mask: Vec<bool>,
    masked: DepthFrame,
    cloud: Vec<Point3<f32>>,
    cloud_pixels: Vec<(u16, u16)>,
    contour: Vec<(u16, u16)>,
    voxels: VoxelGrid,
    rejection: Option<Rejection>,
}

impl HandExtractor {
    /// An extractor with these parameters; buffers are sized on the first frame.
    pub fn new(params: ValidExtractorParams) -> Self {
        HandExtractor {
            params,
            raster: Raster::new(0, 0),
            width: 0,
            height: 0,
            region: Region::new(),
            kept: Vec::new(),
            outliers: Vec::new(),
            mask: Vec::new(),
            masked: DepthFrame::empty(0, 0, Intrinsics::ICVL),
            cloud: Vec::new(),
            cloud_pixels: Vec::new(),
            contour: Vec::new(),
            voxels: VoxelGrid::default(),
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
        self.region.start_frame(p.max_seed_attempts);
        let (w, h) = (self.raster.w, self.raster.h);
        let depth = frame.depth();
        let scan = Scan {
            depth,
            k: &k,
            lo,
            hi,
        };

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
        let near_hint = hint_xyz.map(|centre| Sphere {
            centre,
            radius: p.hand_radius_mm,
        });

        // Objects, nearest first (near the hint, if any): an object smaller than a speck is
        // noise and one that is not a hand (a table nearer than the hand, a wall) is passed
        // over, up to `max_objects`; the first rejection is what the frame reports.
        let mut first_rejection = None;
        let mut objects = 0;
        let mut found = None;
        for _ in 0..p.max_seed_attempts {
            let Some(seed) = self
                .region
                .nearest_seed(&scan, window, near_hint, p.max_step_mm)
            else {
                break;
            };
            let sphere = Sphere {
                centre: hint_xyz.unwrap_or_else(|| scan.point(&self.raster, seed)),
                radius: p.grow_radius_mm,
            };
            let area = self.region.grow(&scan, seed, &sphere, &p);
            if area < p.speck_area_mm2 {
                continue;
            }
            objects += 1;
            match self.evaluate(&scan, hint, hint_xyz, &p) {
                Ok(f) => {
                    found = Some(f);
                    break;
                }
                Err(why) => {
                    self.clear_object_mask();
                    self.region.release_rejected_parts();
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
                    !self.raster.inside(nx, ny) || !self.mask[ny as usize * w + nx as usize]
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
            points: self.voxels.points(),
            pixels: self.voxels.pixels(),
            counts: self.voxels.counts(),
            area_mm2: area,
            cut_mm,
        }))
    }

    /// Centre, sphere cut, outlier removal, checks and voxel grid of the object just grown.
    /// Leaves the hand's pixels in `mask`, `cloud`, `cloud_pixels` and the voxels.
    fn evaluate(
        &mut self,
        scan: &Scan,
        hint: Option<Hint>,
        hint_xyz: Option<Point3<f32>>,
        p: &ExtractorParams,
    ) -> std::result::Result<Found, Rejection> {
        let k = scan.k;
        let w = self.raster.w;
        let f_mean = (k.fx * k.fy).sqrt();
        // The hand centre.
        let r2 = p.hand_radius_mm * p.hand_radius_mm;
        // A dataset's centre is used as is; a previous frame's only says where to look (the
        // hand has moved since), so the centre is found on the object as without a hint,
        // unless that puts it beyond the hand's reach of the hint (below).
        let mut centre = match (hint, hint_xyz) {
            (Some(Hint::CentreUvd(_)), Some(c)) => c,
            _ => {
                let end = self.region.free_end(p.end_radius_mm, k);
                let xyz = self.region.xyz();
                let re2 = p.end_radius_mm * p.end_radius_mm;
                let surface_near = |e: Point3<f32>| {
                    centroid(
                        self.region
                            .object()
                            .iter()
                            .map(|&i| xyz[i as usize])
                            .filter(|q| (q - e).norm_squared() <= re2),
                    )
                };
                let e = xyz[end];
                let c = surface_near(e).expect("the object has at least its free end");
                // The hand is looked for within `hand_radius_mm` of where it was: a centre
                // found farther off is at the object's other end (an arm whose link to the
                // hand, across missing readings, the free end's hops do not cross), so the
                // hand's surface is taken round where it was instead.
                match hint {
                    Some(Hint::Previous(was)) if (c - was).norm_squared() > r2 => {
                        surface_near(was).unwrap_or(was)
                    }
                    _ => c,
                }
            }
        };
        if !matches!(hint, Some(Hint::CentreUvd(_))) {
            let (object, xyz) = (self.region.object(), self.region.xyz());
            for _ in 0..p.centre_iterations {
                let c0 = centre;
                if let Some(c) = centroid(
                    object
                        .iter()
                        .map(|&i| xyz[i as usize])
                        .filter(|q| (q - c0).norm_squared() <= r2),
                ) {
                    centre = c;
                }
            }
        }
        let hand_sphere = Sphere {
            centre,
            radius: p.hand_radius_mm,
        };
        // Fingers across an occlusion boundary join the object before the cut, also round
        // where the hand was (see `PartReach`).
        let reach = PartReach {
            hand: hand_sphere,
            was: match hint {
                Some(Hint::Previous(was)) => Some(Sphere {
                    centre: was,
                    radius: p.hand_radius_mm + p.hint_motion_mm,
                }),
                _ => None,
            },
        };
        self.region.attach_parts(scan, &reach, p);
        let (object, xyz) = (self.region.object(), self.region.xyz());

        // Cut to the sphere; measure the object's surface inside it and the cut's length.
        self.kept.clear();
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        for &i in object {
            if (xyz[i as usize] - centre).norm_squared() <= r2 {
                self.kept.push(i);
                self.mask[i as usize] = true;
                let (x, y) = self.raster.xy(i as usize);
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
        }
        let mut cut_mm = 0.0f32;
        for &i in object {
            let i = i as usize;
            if self.mask[i] {
                continue;
            }
            let (x, y) = self.raster.xy(i);
            let (x, y) = (x as i32, y as i32);
            let touches = NEIGHBOURS[..4].iter().any(|&(dx, dy)| {
                let (nx, ny) = (x + dx, y + dy);
                self.raster.inside(nx, ny) && self.mask[ny as usize * w + nx as usize]
            });
            if touches {
                cut_mm += xyz[i].z / f_mean;
            }
        }

        // Isolated outliers and the cloud in one scan of the kept pixels' box: raster order
        // (every later output is then independent of the growing order) without a sort. The
        // outlier test reads the mask before any removal; removals are applied after the scan.
        let outlier_test = OutlierTest::new(self.raster, p);
        let inv_area = 1.0 / (k.fx * k.fy);
        let mut area = 0.0f32;
        let mut lo_b = Point3::new(f32::INFINITY, f32::INFINITY, f32::INFINITY);
        let mut hi_b = Point3::new(f32::NEG_INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY);
        self.cloud.clear();
        self.cloud_pixels.clear();
        self.outliers.clear();
        let rows = if self.kept.is_empty() { 0 } else { y1 + 1 - y0 };
        for y in (0..rows).map(|r| y0 + r) {
            for x in x0..=x1 {
                let i = y * w + x;
                if !self.mask[i] {
                    continue;
                }
                let q = xyz[i];
                if !outlier_test.keeps(&self.mask, xyz, i, (x, y), &q) {
                    self.outliers.push(i as u32);
                    continue;
                }
                area += q.z * q.z * inv_area;
                lo_b = lo_b.inf(&q);
                hi_b = hi_b.sup(&q);
                self.cloud.push(q);
                self.cloud_pixels.push((x as u16, y as u16));
            }
        }
        for &i in &self.outliers {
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
        self.voxels.voxelise(
            &self.cloud,
            &self.cloud_pixels,
            &centre,
            p.hand_radius_mm,
            p.voxel_mm,
        );
        let voxels = self.voxels.points().len();
        if voxels < p.min_voxels {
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
            self.raster = Raster::new(self.width, self.height);
            self.region.resize(self.raster);
            self.mask = vec![false; n];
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
        self.voxels.clear();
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
        self.voxels.clear();
        self.rejection = Some(why);
        None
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
