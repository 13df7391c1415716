//! Readers and writers of depth and label files.
//!
//! Every reader returns depth in millimetres as `u16` (0 = no reading) and refuses input whose
//! meaning is uncertain (an 8-bit image where 16-bit depth is expected, NaN in an EXR) with an
//! [`Error`](crate::Error) naming the file and what was expected.

mod exr;
mod msra;
mod nyu;
mod png;
mod unit;

pub use self::exr::{
    EXR_UNIT_ATTRIBUTE, read_depth_exr, read_depth_exr_with, write_depth_exr, write_depth_exr_with,
};
pub use self::msra::{parse_msra_joints, read_msra_bin, read_msra_joints, write_msra_bin};
pub use self::nyu::{read_nyu_png, write_nyu_png};
pub use self::png::{
    read_depth_png, read_depth_png_with, read_label_png, write_depth_png, write_label_png,
};
pub use self::unit::DepthUnit;

#[cfg(test)]
pub(crate) mod test_util {
    /// A fresh temporary folder, removed when dropped.
    pub fn tmp() -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix("handpose-depth-")
            .tempdir()
            .unwrap()
    }
}
