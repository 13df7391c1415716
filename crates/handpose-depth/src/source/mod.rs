//! Where frames come from: file replay, the benchmarks' sequences, our own recordings and (behind
//! features) cameras; [`Watchdog`] puts a live one under a timeout.
//!
//! A [`DepthSource`] is an iterator of `Result<DepthFrame>` that knows its camera. Sequences with
//! ground truth ([`IcvlSequence`], [`NyuSequence`], [`MsraSequence`]) yield [`LabelledFrame`]s;
//! [`LabelledSource::depth_only`] turns any of them into a plain depth source.

mod files;
mod oni_file;
#[cfg(feature = "openni2")]
pub mod openni;
mod recording;
mod sequences;
#[cfg(feature = "v4l2")]
pub mod v4l2;
mod watchdog;

pub use files::{FrameFiles, FrameFormat};
pub use oni_file::{OniDepthStream, OniFile};
pub use recording::{
    Manifest, ManifestFrame, RECORDING_FORMAT, RECORDING_VERSION, Recorder, Recording,
    parse_journal,
};
pub use sequences::{ICVL_NO_READING, IcvlSequence, MsraSequence, NyuSequence};
pub use watchdog::Watchdog;

use crate::{DepthFrame, Error, Intrinsics, LabelImage, Result};
use nalgebra::Point3;
use std::path::Path;

/// A stream of depth frames from one camera.
///
/// Frames of one source all have the same size; a frame of another size is an
/// [`Error::SizeChanged`].
pub trait DepthSource: Iterator<Item = Result<DepthFrame>> {
    /// The camera the frames come from.
    fn intrinsics(&self) -> Intrinsics;
}

impl<S: DepthSource + ?Sized> DepthSource for Box<S> {
    fn intrinsics(&self) -> Intrinsics {
        (**self).intrinsics()
    }
}

/// A depth frame with its ground truth.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelledFrame {
    /// The depth frame.
    pub frame: DepthFrame,
    /// Ground-truth joints as `(u, v, d)`: pixels, pixels, mm, in the dataset's joint order.
    pub joints: Vec<Point3<f32>>,
    /// The per-pixel bone labels, where the dataset has them (our synthetic sets do).
    pub labels: Option<LabelImage>,
}

/// A stream of depth frames with ground truth.
pub trait LabelledSource: Iterator<Item = Result<LabelledFrame>> {
    /// The camera the frames come from.
    fn intrinsics(&self) -> Intrinsics;

    /// The frames alone, as a [`DepthSource`].
    fn depth_only(self) -> DepthOnly<Self>
    where
        Self: Sized,
    {
        DepthOnly(self)
    }
}

/// A [`LabelledSource`] seen as a [`DepthSource`] (the ground truth is dropped).
#[derive(Debug)]
pub struct DepthOnly<S>(pub S);

impl<S: LabelledSource> Iterator for DepthOnly<S> {
    type Item = Result<DepthFrame>;
    fn next(&mut self) -> Option<Self::Item> {
        self.0.next().map(|r| r.map(|l| l.frame))
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        self.0.size_hint()
    }
}

impl<S: LabelledSource> DepthSource for DepthOnly<S> {
    fn intrinsics(&self) -> Intrinsics {
        self.0.intrinsics()
    }
}

/// Remembers the first frame's size and refuses frames of any other.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SizeCheck(Option<(u32, u32)>);

impl SizeCheck {
    pub(crate) fn check(&mut self, path: &Path, width: u32, height: u32) -> Result<()> {
        match self.0 {
            None => {
                self.0 = Some((width, height));
                Ok(())
            }
            Some((w, h)) if (w, h) == (width, height) => Ok(()),
            Some((w, h)) => Err(Error::SizeChanged {
                path: path.to_path_buf(),
                width: w,
                height: h,
                found_width: width,
                found_height: height,
            }),
        }
    }
}

/// Orders file names as people do: `image_2` before `image_10`.
pub(crate) fn natural_cmp(a: &str, b: &str) -> std::cmp::Ordering {
    use std::cmp::Ordering;
    let (mut a, mut b) = (a.as_bytes(), b.as_bytes());
    loop {
        match (a.first(), b.first()) {
            (None, None) => return Ordering::Equal,
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some(x), Some(y)) if x.is_ascii_digit() && y.is_ascii_digit() => {
                let na = a.iter().take_while(|c| c.is_ascii_digit()).count();
                let nb = b.iter().take_while(|c| c.is_ascii_digit()).count();
                let (da, db) = (&a[..na], &b[..nb]);
                // Compare the numbers without parsing (any length): strip leading zeros, then
                // the longer is larger, then lexicographic; ties broken by the zero count.
                let ta = &da[da.iter().take_while(|&&c| c == b'0').count()..];
                let tb = &db[db.iter().take_while(|&&c| c == b'0').count()..];
                let ord = ta
                    .len()
                    .cmp(&tb.len())
                    .then_with(|| ta.cmp(tb))
                    .then_with(|| na.cmp(&nb));
                if ord != Ordering::Equal {
                    return ord;
                }
                (a, b) = (&a[na..], &b[nb..]);
            }
            (Some(x), Some(y)) => {
                if x != y {
                    return x.cmp(y);
                }
                (a, b) = (&a[1..], &b[1..]);
            }
        }
    }
}

/// Microseconds between frames at `fps` frames a second (0 if `fps` is not positive).
pub(crate) fn period_us(fps: f64) -> u64 {
    if fps > 0.0 && fps.is_finite() {
        (1e6 / fps).round() as u64
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order_puts_2_before_10() {
        let mut v = vec![
            "image_10.png",
            "image_2.png",
            "image_0001.png",
            "a.png",
            "image_1.png",
        ];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(
            v,
            [
                "a.png",
                "image_1.png",
                "image_0001.png",
                "image_2.png",
                "image_10.png"
            ]
        );
    }

    #[test]
    fn size_check_names_both_sizes() {
        let mut c = SizeCheck::default();
        c.check(Path::new("a.png"), 320, 240).unwrap();
        c.check(Path::new("b.png"), 320, 240).unwrap();
        let e = c.check(Path::new("c.png"), 640, 480).unwrap_err();
        assert!(
            e.to_string()
                .contains("c.png: frame is 640x480 but the sequence is 320x240"),
            "{e}"
        );
    }
}
