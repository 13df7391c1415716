//! Training data: labelled depth frames, kept compactly (each image cropped to its readings),
//! optionally with rotated duplicates.

use crate::error::{Error, Result};
use crate::feature::DepthView;
use crate::params::ValidForestParams;
use handpose_depth::{DepthFrame, LabelImage};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// One labelled training frame. Pixels that are not hand should have depth 0 (the forest sees
/// what the segmentation leaves), unless the background class is learnt.
#[derive(Clone, Debug)]
pub struct TrainingImage {
    /// Depth in mm, 0 = no reading.
    pub depth: DepthFrame,
    /// One label per pixel: `0..classes`, the background label `classes`, or
    /// [`LabelImage::NONE`].
    pub labels: LabelImage,
}

/// A crop of one image inside the store.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StoredImage {
    pub x0: u16,
    pub y0: u16,
    pub w: u16,
    pub h: u16,
    pub start: usize,
}

/// The training images in one compact store: every image cropped to the bounding box of its
/// readings (probes outside it read the background constant either way), depth and labels in
/// two flat buffers. Labels that are not sampled are stored as [`LabelImage::NONE`].
///
/// Push frames one at a time ([`TrainingSet::push`]) so that a large dataset never needs all
/// its full-size frames in memory at once.
#[derive(Clone, Debug)]
pub struct TrainingSet {
    params: ValidForestParams,
    pub(crate) images: Vec<StoredImage>,
    /// Each stored image's number in the whole training set (a worker of a distributed run
    /// holds some frames only): per-image random choices are seeded by it.
    pub(crate) global: Vec<u32>,
    pub(crate) depth: Vec<u16>,
    pub(crate) labels: Vec<u8>,
    frames: usize,
    /// The frames' focal lengths summed, in milli-pixels, and their squares summed: (fx, fy,
    /// fx², fy²). Integers, so that workers holding parts of a set sum to what one machine
    /// holding all of it finds, in any order (the header's [`focal_px`](crate::Header)).
    pub(crate) focal_sums: [u64; 4],
    description: String,
    // Reused per push: the rotated copy's buffers.
    scratch_depth: Vec<u16>,
    scratch_labels: Vec<u8>,
}

impl TrainingSet {
    /// An empty set for these parameters (they fix the label set and the rotated copies).
    pub fn new(params: &ValidForestParams) -> Self {
        TrainingSet {
            params: params.clone(),
            images: Vec::new(),
            global: Vec::new(),
            depth: vec![0],
            labels: Vec::new(),
            frames: 0,
            focal_sums: [0; 4],
            description: String::new(),
            scratch_depth: Vec::new(),
            scratch_labels: Vec::new(),
        }
    }

    /// A set holding `images` (and their rotated copies).
    pub fn from_images(params: &ValidForestParams, images: &[TrainingImage]) -> Result<Self> {
        let mut set = TrainingSet::new(params);
        for im in images {
            set.push(&im.depth, &im.labels)?;
        }
        Ok(set)
    }

    /// Sets the free-text description of the data stored in the model file's header.
    pub fn describe(&mut self, description: impl Into<String>) {
        self.description = description.into();
    }

    /// The description given with [`TrainingSet::describe`].
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Frames pushed (without rotated copies).
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Images stored (frames plus rotated copies).
    pub fn images(&self) -> usize {
        self.images.len()
    }

    /// Bytes held by the store's buffers.
    pub fn bytes(&self) -> usize {
        self.depth.len() * 2 + self.labels.len() + self.images.len() * size_of::<StoredImage>()
    }

    /// Adds a frame (and `params.rotations` rotated copies of it) as the next frame.
    pub fn push(&mut self, depth: &DepthFrame, labels: &LabelImage) -> Result<()> {
        self.push_frame(self.frames, depth, labels)
    }

    /// Adds frame number `image` of the whole training set (and its rotated copies): its
    /// rotations and sampled pixels are drawn from that number, so a worker holding some
    /// frames of a set draws for them exactly what a single machine holding all draws.
    pub fn push_frame(
        &mut self,
        image: usize,
        depth: &DepthFrame,
        labels: &LabelImage,
    ) -> Result<()> {
        if depth.width() != labels.width() || depth.height() != labels.height() {
            return Err(Error::SizeMismatch {
                image,
                depth_w: depth.width(),
                depth_h: depth.height(),
                label_w: labels.width(),
                label_h: labels.height(),
            });
        }
        if depth.width() > u16::MAX as u32 || depth.height() > u16::MAX as u32 {
            return Err(Error::NoSamples(format!(
                "training image {image} is {}x{}, larger than 65535 pixels a side",
                depth.width(),
                depth.height()
            )));
        }
        let classes = self.params.classes;
        let w = depth.width() as usize;
        let mut sampled = self.scratch_labels_take(labels.labels().len());
        for (i, (&l, &d)) in labels.labels().iter().zip(depth.depth()).enumerate() {
            let keep = if l < classes {
                true
            } else if l == classes {
                self.params.include_background
            } else if l == LabelImage::NONE {
                false
            } else {
                return Err(Error::LabelOutOfRange {
                    image,
                    x: (i % w) as u32,
                    y: (i / w) as u32,
                    label: l,
                    classes,
                    background: self.params.background_label(),
                });
            };
            sampled[i] = if keep && d > 0 { l } else { LabelImage::NONE };
        }
        let (width, height) = (depth.width() as usize, depth.height() as usize);
        let copies = 1 + self.params.rotations;
        let first = u32::try_from(image * copies).map_err(|_| {
            Error::NoSamples(format!("training image {image}: more than 2^32 images"))
        })?;
        self.global.extend((0..copies as u32).map(|r| first + r));
        self.store(depth.depth(), &sampled, width, height);
        if self.params.rotations > 0 {
            let mut rng = Pcg64Mcg::seed_from_u64(mix(&[self.params.seed, 0x707a7e, image as u64]));
            let max = self.params.max_rotation_deg.to_radians();
            let mut rd = std::mem::take(&mut self.scratch_depth);
            for _ in 0..self.params.rotations {
                let angle = rng.random_range(-max..=max);
                let mut rl = vec![LabelImage::NONE; width * height];
                rd.clear();
                rd.resize(width * height, 0);
                rotate(
                    depth.depth(),
                    &sampled,
                    width,
                    height,
                    angle,
                    &mut rd,
                    &mut rl,
                );
                self.store(&rd, &rl, width, height);
            }
            self.scratch_depth = rd;
        }
        self.scratch_labels = sampled;
        self.frames += 1;
        let milli = |f: f32| (f as f64 * 1000.0).round().clamp(0.0, u32::MAX as f64) as u64;
        let (fx, fy) = (milli(depth.intrinsics.fx), milli(depth.intrinsics.fy));
        for (sum, v) in
            self.focal_sums
                .iter_mut()
                .zip([fx, fy, fx.saturating_mul(fx), fy.saturating_mul(fy)])
        {
            *sum = sum.saturating_add(v);
        }
        Ok(())
    }

    fn scratch_labels_take(&mut self, n: usize) -> Vec<u8> {
        let mut v = std::mem::take(&mut self.scratch_labels);
        v.clear();
        v.resize(n, LabelImage::NONE);
        v
    }

    /// Crops to the bounding box of the readings and appends.
    fn store(&mut self, depth: &[u16], labels: &[u8], width: usize, height: usize) {
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        for y in 0..height {
            let row = &depth[y * width..(y + 1) * width];
            if let Some(first) = row.iter().position(|&d| d != 0) {
                let last = row.iter().rposition(|&d| d != 0).unwrap_or(first);
                x0 = x0.min(first);
                x1 = x1.max(last + 1);
                y0 = y0.min(y);
                y1 = y + 1;
            }
        }
        // The buffer always ends in one padding 0: the vectorised feature reads 4 bytes at a
        // 2-byte index, so the last pixel's read must stay inside the allocation.
        self.depth.pop();
        let start = self.depth.len();
        if x0 == usize::MAX {
            self.depth.push(0);
            self.images.push(StoredImage {
                x0: 0,
                y0: 0,
                w: 0,
                h: 0,
                start,
            });
            return;
        }
        for y in y0..y1 {
            self.depth
                .extend_from_slice(&depth[y * width + x0..y * width + x1]);
            self.labels
                .extend_from_slice(&labels[y * width + x0..y * width + x1]);
        }
        self.depth.push(0);
        self.images.push(StoredImage {
            x0: x0 as u16,
            y0: y0 as u16,
            w: (x1 - x0) as u16,
            h: (y1 - y0) as u16,
            start,
        });
    }

    pub(crate) fn params(&self) -> &ValidForestParams {
        &self.params
    }

    /// Image `img`'s crop as the window its probes read.
    #[inline(always)]
    pub(crate) fn view(&self, img: u32) -> DepthView<'_> {
        let s = self.images[img as usize];
        DepthView {
            data: &self.depth[s.start..s.start + s.w as usize * s.h as usize],
            x0: s.x0 as i32,
            y0: s.y0 as i32,
            w: s.w as u32,
            h: s.h as u32,
        }
    }
}

/// Rotates depth and labels about the centroid of the sampled pixels (nearest neighbour); the
/// output keeps the input's size, so content turned off the image is lost as it would be by a
/// camera.
fn rotate(
    depth: &[u16],
    labels: &[u8],
    w: usize,
    h: usize,
    angle: f32,
    out_d: &mut [u16],
    out_l: &mut [u8],
) {
    let (mut sx, mut sy, mut n) = (0.0f64, 0.0f64, 0usize);
    for (i, &l) in labels.iter().enumerate() {
        if l != LabelImage::NONE {
            sx += (i % w) as f64;
            sy += (i / w) as f64;
            n += 1;
        }
    }
    if n == 0 {
        // Nothing to sample: rotate about the image centre so the copy is still well defined.
        sx = (w as f64 - 1.0) / 2.0;
        sy = (h as f64 - 1.0) / 2.0;
        n = 1;
    }
    let (cx, cy) = ((sx / n as f64) as f32, (sy / n as f64) as f32);
    // Inverse mapping: each output pixel reads the input at R(-angle) (p - c) + c.
    let (s, c) = (-angle).sin_cos();
    for y in 0..h {
        let dy = y as f32 - cy;
        for x in 0..w {
            let dx = x as f32 - cx;
            let srcx = (c * dx - s * dy + cx).round();
            let srcy = (s * dx + c * dy + cy).round();
            if srcx >= 0.0 && srcy >= 0.0 && (srcx as usize) < w && (srcy as usize) < h {
                let j = srcy as usize * w + srcx as usize;
                out_d[y * w + x] = depth[j];
                out_l[y * w + x] = labels[j];
            }
        }
    }
}

/// Independent seeds per tree, node and image.
pub(crate) use handpose_depth::seed::mix;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ForestParams;
    use handpose_depth::Intrinsics;

    fn frame(w: u32, h: u32, f: impl Fn(u32, u32) -> (u16, u8)) -> (DepthFrame, LabelImage) {
        let mut d = Vec::new();
        let mut l = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let (a, b) = f(x, y);
                d.push(a);
                l.push(b);
            }
        }
        (
            DepthFrame::new(w, h, d, Intrinsics::ICVL).unwrap(),
            LabelImage::new(w, h, l).unwrap(),
        )
    }

    #[test]
    fn crops_to_the_readings_and_drops_unsampled_labels() {
        let p = ForestParams::ci().check().unwrap();
        let (d, l) = frame(10, 8, |x, y| {
            if (2..5).contains(&x) && (3..7).contains(&y) {
                (400, if x == 2 { 17 } else { 1 })
            } else {
                (0, 255)
            }
        });
        let mut set = TrainingSet::new(&p);
        set.push(&d, &l).unwrap();
        let im = set.images[0];
        assert_eq!((im.x0, im.y0, im.w, im.h), (2, 3, 3, 4));
        assert_eq!(set.depth.len(), 12 + 1, "the crop and the padding 0");
        // Label 17 (background) is not learnt by default.
        assert_eq!(set.labels.iter().filter(|&&l| l == 1).count(), 8);
        assert_eq!(set.labels.iter().filter(|&&l| l == 255).count(), 4);
    }

    #[test]
    fn bad_labels_and_sizes_are_typed_errors() {
        let p = ForestParams::ci().check().unwrap();
        let (d, _) = frame(4, 4, |_, _| (500, 0));
        let (_, l) = frame(4, 4, |x, y| (0, if (x, y) == (3, 2) { 40 } else { 0 }));
        let e = TrainingSet::new(&p).push(&d, &l).unwrap_err();
        assert!(
            matches!(
                e,
                Error::LabelOutOfRange {
                    x: 3,
                    y: 2,
                    label: 40,
                    ..
                }
            ),
            "{e}"
        );
        let (_, small) = frame(3, 4, |_, _| (0, 0));
        let e = TrainingSet::new(&p).push(&d, &small).unwrap_err();
        assert!(matches!(e, Error::SizeMismatch { .. }), "{e}");
    }

    #[test]
    fn rotated_copies_keep_pixel_counts_roughly_and_turn_the_shape() {
        let p = ForestParams {
            rotations: 1,
            max_rotation_deg: 180.0,
            ..ForestParams::ci()
        }
        .check()
        .unwrap();
        // A horizontal bar 20x4 in a 40x40 frame.
        let (d, l) = frame(40, 40, |x, y| {
            if (10..30).contains(&x) && (18..22).contains(&y) {
                (500, 3)
            } else {
                (0, 255)
            }
        });
        let mut set = TrainingSet::new(&p);
        set.push(&d, &l).unwrap();
        assert_eq!(set.images(), 2);
        let r = set.images[1];
        let count = set.depth[r.start..r.start + r.w as usize * r.h as usize]
            .iter()
            .filter(|&&d| d > 0)
            .count();
        // Nearest-neighbour rotation keeps the area within a few pixels of 80.
        assert!((60..=100).contains(&count), "{count}");
        assert_ne!((r.w, r.h), (20, 4), "the copy is turned");
    }
}
