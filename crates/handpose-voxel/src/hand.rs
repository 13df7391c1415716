//! What the extractor hands back: the segmented [`Hand`] (views into its buffers), its owned
//! copy [`OwnedHand`], and the [`Rejection`] when a frame has none.

use handpose_depth::DepthFrame;
use nalgebra::{Point3, Vector3};

/// Why the last frame gave no hand (see
/// [`HandExtractor::last_rejection`](crate::HandExtractor::last_rejection)).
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

/// A segmented hand: views into the [`HandExtractor`](crate::HandExtractor)'s buffers, valid
/// until its next call.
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
    /// The centre of the hand sphere (mm): pass it back as
    /// [`Hint::Previous`](crate::Hint::Previous) next frame.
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
        mask_contains(self.mask, self.width, self.height, u, v)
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
        mask_contains(&self.mask, self.width, self.height, u, v)
    }
}

/// Whether pixel `(u, v)` (rounded) is set in a row-major `width` × `height` mask.
fn mask_contains(mask: &[bool], width: u32, height: u32, u: f32, v: f32) -> bool {
    let (x, y) = (u.round(), v.round());
    if !(x >= 0.0 && y >= 0.0 && x < width as f32 && y < height as f32) {
        return false;
    }
    mask[y as usize * width as usize + x as usize]
}
