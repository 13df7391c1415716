//! The largest frame a reader accepts, checked against a file's header before anything is
//! allocated for its pixels.

use crate::{Error, Result};
use std::path::Path;

/// The longest side, in pixels, of a frame any reader accepts (depth cameras are at most a
/// few thousand pixels wide; a larger header is taken as corrupt).
pub const MAX_FRAME_SIDE: u32 = 16_384;
/// The most pixels a frame may have: 2^26 (e.g. 8192 x 8192), 128 MiB of `u16`.
pub const MAX_FRAME_PIXELS: u64 = 1 << 26;

/// Errors, naming the file, unless a `width` x `height` header is a frame this crate reads:
/// both sides at least 1 and at most [`MAX_FRAME_SIDE`], at most [`MAX_FRAME_PIXELS`] in all.
/// `what` says where the size was read (e.g. "PNG header").
pub(crate) fn check_frame_size(path: &Path, what: &str, width: u64, height: u64) -> Result<()> {
    let side = u64::from(MAX_FRAME_SIDE);
    if width == 0 || height == 0 {
        return Err(Error::format(
            path,
            format!("{what} gives a {width}x{height} image: expected at least 1x1 pixels"),
        ));
    }
    if width > side || height > side || width.saturating_mul(height) > MAX_FRAME_PIXELS {
        return Err(Error::format(
            path,
            format!(
                "{what} gives a {width}x{height} image: expected sides of at most {side} and at most {MAX_FRAME_PIXELS} pixels (a larger header is taken as corrupt, not allocated)"
            ),
        ));
    }
    Ok(())
}
