//! Readers and writers of depth and label files.
//!
//! Every reader returns depth in millimetres as `u16` (0 = no reading) and refuses input whose
//! meaning is uncertain (an 8-bit image where 16-bit depth is expected, NaN in an EXR) with an
//! [`Error`](crate::Error) naming the file and what was expected. No reader allocates for a
//! frame larger than [`MAX_FRAME_SIDE`] / [`MAX_FRAME_PIXELS`] that a header announces.

mod exr;
mod limits;
mod msra;
mod nyu;
mod oni;
mod png;
mod unit;

pub use self::exr::{
    EXR_UNIT_ATTRIBUTE, depth_exr_from_bytes, read_depth_exr, read_depth_exr_with, write_depth_exr,
    write_depth_exr_with,
};
pub(crate) use self::limits::check_frame_size;
pub use self::limits::{MAX_FRAME_PIXELS, MAX_FRAME_SIDE};
pub use self::msra::{
    msra_bin_from_bytes, parse_msra_joints, read_msra_bin, read_msra_joints, write_msra_bin,
};
pub use self::nyu::{nyu_png_from_bytes, read_nyu_png, write_nyu_png};
pub use self::oni::{
    ONI_NODE_DEPTH, OniFrameRecord, OniInfo, OniNode, decode_oni_depth, oni_info_from_reader,
    parse_oni_info, read_oni_info,
};
pub use self::png::{
    MAX_LABEL, depth_png_from_bytes, label_png_from_bytes, read_depth_png, read_depth_png_with,
    read_label_png, write_depth_png, write_label_png,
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

#[cfg(test)]
mod round_trip {
    use super::test_util::tmp;
    use super::*;
    use crate::{DepthFrame, Intrinsics};
    use proptest::prelude::*;

    fn arb_frame() -> impl Strategy<Value = DepthFrame> {
        (1u32..40, 1u32..30).prop_flat_map(|(w, h)| {
            proptest::collection::vec(any::<u16>(), (w * h) as usize)
                .prop_map(move |d| DepthFrame::new(w, h, d, Intrinsics::ICVL).unwrap())
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]
        /// Every writer's output reads back to the same frame, for any u16 depth.
        #[test]
        fn every_format_round_trips_exactly(f in arb_frame()) {
            let dir = tmp();
            let k = Intrinsics::ICVL;
            let p = dir.path().join("f.png");
            write_depth_png(&p, &f).unwrap();
            prop_assert_eq!(&read_depth_png(&p, &k).unwrap(), &f);
            write_nyu_png(&p, &f).unwrap();
            prop_assert_eq!(&read_nyu_png(&p, &k).unwrap(), &f);
            let e = dir.path().join("f.exr");
            for unit in [DepthUnit::MILLIMETRE, DepthUnit::METRE] {
                write_depth_exr_with(&e, &f, unit).unwrap();
                prop_assert_eq!(&read_depth_exr(&e, &k).unwrap(), &f);
            }
            let b = dir.path().join("f.bin");
            write_msra_bin(&b, &f).unwrap();
            prop_assert_eq!(&read_msra_bin(&b, &k).unwrap(), &f);
        }
    }
}
