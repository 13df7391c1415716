//! Readers for the real frames in `shared/data` (decoded with `image` until
//! `handpose_depth::io` has them).
#![allow(dead_code)]

use handpose_depth::{DepthFrame, Intrinsics};
use std::path::PathBuf;

/// The data folder as handpose-testdata finds it; a test checks first with `require_data!` that
/// what it reads is there.
pub fn data_dir() -> PathBuf {
    handpose_testdata::default_data_dir()
}

/// NYU's RGB-packed depth: depth in mm = (G << 8) | B.
pub fn nyu() -> DepthFrame {
    let path = data_dir().join("nyu/frames/depth_1_0000001.png");
    let img = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    let (w, h) = img.dimensions();
    let depth = img
        .pixels()
        .map(|p| ((p[1] as u16) << 8) | p[2] as u16)
        .collect();
    DepthFrame::new(w, h, depth, Intrinsics::NYU).unwrap()
}

/// A 16-bit grey PNG, each value times `scale` giving mm.
pub fn grey16(rel: &str, k: Intrinsics, scale: f32) -> DepthFrame {
    let path = data_dir().join(rel);
    let img = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_luma16();
    let (w, h) = img.dimensions();
    let depth = img
        .pixels()
        .map(|p| (p[0] as f32 * scale).round().min(65535.0) as u16)
        .collect();
    DepthFrame::new(w, h, depth, k).unwrap()
}

/// BigHand / HANDS2017 frame 30, mm.
pub fn bighand() -> DepthFrame {
    grey16("hands2017/image_D00000030.png", Intrinsics::BIGHAND, 1.0)
}

/// The 20 SR305 frames (0.125 mm units converted to mm), with their relative paths.
pub fn sr305() -> Vec<(String, DepthFrame)> {
    // Read the folders rather than list names: SOURCES.md lists 12 frames for 231615 but 11 are stored.
    let mut names = Vec::new();
    for seq in ["20210326-230536", "20210326-231615"] {
        let dir = data_dir().join("sr305_ondris").join(seq);
        let mut in_seq: Vec<u32> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .filter_map(|e| {
                e.ok()?
                    .file_name()
                    .to_str()?
                    .strip_suffix(".png")?
                    .parse()
                    .ok()
            })
            .collect();
        in_seq.sort_unstable();
        names.extend(
            in_seq
                .into_iter()
                .map(|n| format!("sr305_ondris/{seq}/{n}.png")),
        );
    }
    names
        .into_iter()
        .map(|n| {
            let f = grey16(&n, Intrinsics::SR305, 0.125);
            (n, f)
        })
        .collect()
}
