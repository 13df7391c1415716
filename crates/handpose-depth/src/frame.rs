use crate::{Error, Intrinsics, Result};

/// One depth image: millimetres as `u16`, 0 where the sensor gave no reading.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthFrame {
    width: u32,
    height: u32,
    depth: Vec<u16>,
    /// Capture time in microseconds since the start of the source (or of the epoch, for cameras).
    pub timestamp_us: u64,
    /// Position of the frame in its source, from 0.
    pub index: u64,
    /// The camera that took it.
    pub intrinsics: Intrinsics,
}

impl DepthFrame {
    /// A frame from row-major depth in mm; errors if `depth.len() != width * height` or the
    /// intrinsics fail [`Intrinsics::check`] (zero, negative or NaN focal lengths).
    pub fn new(width: u32, height: u32, depth: Vec<u16>, intrinsics: Intrinsics) -> Result<Self> {
        intrinsics.check()?;
        let expected = width as usize * height as usize;
        if depth.len() != expected {
            return Err(Error::BufferSize {
                width,
                height,
                expected,
                found: depth.len(),
            });
        }
        Ok(DepthFrame {
            width,
            height,
            depth,
            timestamp_us: 0,
            index: 0,
            intrinsics,
        })
    }

    /// A frame with no readings at all.
    pub fn empty(width: u32, height: u32, intrinsics: Intrinsics) -> Self {
        let depth = vec![0; width as usize * height as usize];
        DepthFrame {
            width,
            height,
            depth,
            timestamp_us: 0,
            index: 0,
            intrinsics,
        }
    }

    /// The same frame with its timestamp and index set.
    pub fn with_time(mut self, index: u64, timestamp_us: u64) -> Self {
        self.index = index;
        self.timestamp_us = timestamp_us;
        self
    }

    /// Width in pixels.
    #[inline]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[inline]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Row-major depth in mm.
    #[inline]
    pub fn depth(&self) -> &[u16] {
        &self.depth
    }

    /// Row-major depth in mm, writable (the size cannot change).
    #[inline]
    pub fn depth_mut(&mut self) -> &mut [u16] {
        &mut self.depth
    }

    /// Takes the buffer back, e.g. to reuse it.
    pub fn into_depth(self) -> Vec<u16> {
        self.depth
    }

    /// Depth at column `x`, row `y`, or `None` off the image. 0 means no reading.
    #[inline]
    pub fn get(&self, x: i32, y: i32) -> Option<u16> {
        if x < 0 || y < 0 || x >= self.width as i32 || y >= self.height as i32 {
            return None;
        }
        Some(self.depth[y as usize * self.width as usize + x as usize])
    }

    /// Every `factor`-th pixel of every `factor`-th row, with the intrinsics scaled to match: a
    /// smaller frame of the same scene (e.g. a 640×480 camera seen at 320×240). Sub-sampling,
    /// not averaging, so that depth edges and missing readings stay as they are.
    pub fn downsampled(&self, factor: u32) -> DepthFrame {
        let factor = factor.max(1);
        let (w, h) = (self.width / factor, self.height / factor);
        let mut depth = Vec::with_capacity(w as usize * h as usize);
        for y in 0..h {
            let row = (y * factor) as usize * self.width as usize;
            depth.extend((0..w).map(|x| self.depth[row + (x * factor) as usize]));
        }
        DepthFrame {
            width: w,
            height: h,
            depth,
            timestamp_us: self.timestamp_us,
            index: self.index,
            intrinsics: self.intrinsics.scaled(1.0 / factor as f32),
        }
    }

    /// Number of pixels with a reading.
    pub fn valid_count(&self) -> usize {
        self.depth.iter().filter(|&&d| d != 0).count()
    }

    /// Smallest and largest reading in mm, or `None` if the frame has none.
    pub fn depth_range(&self) -> Option<(u16, u16)> {
        self.depth
            .iter()
            .filter(|&&d| d != 0)
            .fold(None, |acc, &d| match acc {
                None => Some((d, d)),
                Some((lo, hi)) => Some((lo.min(d), hi.max(d))),
            })
    }
}

/// A per-pixel class label image (for instance which bone of the hand each pixel shows).
///
/// Labels are small integers; [`LabelImage::NONE`] marks pixels that carry no label at all and
/// are ignored by training.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LabelImage {
    width: u32,
    height: u32,
    labels: Vec<u8>,
}

impl LabelImage {
    /// The label of pixels that have none.
    pub const NONE: u8 = u8::MAX;

    /// A label image from row-major labels; errors if the length does not match.
    pub fn new(width: u32, height: u32, labels: Vec<u8>) -> Result<Self> {
        let expected = width as usize * height as usize;
        if labels.len() != expected {
            return Err(Error::BufferSize {
                width,
                height,
                expected,
                found: labels.len(),
            });
        }
        Ok(LabelImage {
            width,
            height,
            labels,
        })
    }

    /// An image with every pixel set to `label`.
    pub fn filled(width: u32, height: u32, label: u8) -> Self {
        LabelImage {
            width,
            height,
            labels: vec![label; width as usize * height as usize],
        }
    }

    /// Width in pixels.
    #[inline]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[inline]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Row-major labels.
    #[inline]
    pub fn labels(&self) -> &[u8] {
        &self.labels
    }

    /// Row-major labels, writable.
    #[inline]
    pub fn labels_mut(&mut self) -> &mut [u8] {
        &mut self.labels
    }

    /// Label at column `x`, row `y`, or `None` off the image.
    #[inline]
    pub fn get(&self, x: i32, y: i32) -> Option<u8> {
        if x < 0 || y < 0 || x >= self.width as i32 || y >= self.height as i32 {
            return None;
        }
        Some(self.labels[y as usize * self.width as usize + x as usize])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrong_buffer_length_is_an_error_not_a_panic() {
        let e = DepthFrame::new(4, 3, vec![0; 11], Intrinsics::ICVL).unwrap_err();
        assert!(
            matches!(
                e,
                Error::BufferSize {
                    expected: 12,
                    found: 11,
                    ..
                }
            ),
            "{e}"
        );
        assert!(LabelImage::new(2, 2, vec![0; 5]).is_err());
    }

    #[test]
    fn range_and_count_ignore_missing_pixels() {
        let f = DepthFrame::new(3, 1, vec![0, 700, 450], Intrinsics::ICVL).unwrap();
        assert_eq!(f.valid_count(), 2);
        assert_eq!(f.depth_range(), Some((450, 700)));
        assert_eq!(
            DepthFrame::empty(2, 2, Intrinsics::ICVL).depth_range(),
            None
        );
        assert_eq!(f.get(-1, 0), None);
        assert_eq!(f.get(2, 0), Some(450));
    }

    #[test]
    fn downsampling_keeps_every_other_pixel_and_scales_the_camera() {
        let f = DepthFrame::new(4, 2, (1..=8).collect(), Intrinsics::NYU).unwrap();
        let h = f.downsampled(2);
        assert_eq!((h.width(), h.height()), (2, 1));
        assert_eq!(h.depth(), &[1, 3]);
        assert_eq!(h.intrinsics.fx, Intrinsics::NYU.fx / 2.0);
        assert_eq!(f.downsampled(1), f);
    }
}
