//! Pictures of depth and label images: colour maps, joint marks and contact sheets.

use crate::render::{BACKGROUND, NO_DEPTH};
use handpose_depth::{DepthFrame, LabelImage};
use image::{Rgb, RgbImage};

/// One colour per bone label (0..=16), grouped by digit: forearm brown, palm grey-blue, then
/// thumb reds, index oranges, middle greens, ring blues, pinky purples, light to dark towards
/// the tip.
pub const BONE_COLOURS: [[u8; 3]; 17] = [
    [140, 90, 50],
    [90, 120, 160],
    [255, 170, 170],
    [230, 80, 80],
    [150, 20, 20],
    [255, 210, 130],
    [245, 150, 30],
    [170, 90, 0],
    [170, 240, 150],
    [60, 190, 60],
    [10, 110, 20],
    [160, 210, 255],
    [50, 130, 240],
    [10, 50, 160],
    [230, 170, 255],
    [170, 80, 220],
    [100, 20, 140],
];

/// The colour of a label: bones as [`BONE_COLOURS`], background mid grey, no depth black.
pub fn label_colour(label: u8) -> [u8; 3] {
    match label {
        l if (l as usize) < BONE_COLOURS.len() => BONE_COLOURS[l as usize],
        BACKGROUND => [70, 70, 70],
        NO_DEPTH => [0, 0, 0],
        _ => [255, 0, 255],
    }
}

/// Depth as grey, nearer brighter, over `[near, far]` mm; no reading is dark blue.
pub fn depth_to_rgb(frame: &DepthFrame, near: f32, far: f32) -> RgbImage {
    let mut img = RgbImage::new(frame.width(), frame.height());
    let span = (far - near).max(1.0);
    for (p, &d) in img.pixels_mut().zip(frame.depth()) {
        *p = if d == 0 {
            Rgb([0, 0, 60])
        } else {
            let t = ((far - d as f32) / span).clamp(0.0, 1.0);
            let g = (30.0 + 225.0 * t) as u8;
            Rgb([g, g, g])
        };
    }
    img
}

/// Labels in [`label_colour`]s, shaded by depth (when given) so that the surface reads.
pub fn labels_to_rgb(labels: &LabelImage, depth: Option<(&DepthFrame, f32, f32)>) -> RgbImage {
    let mut img = RgbImage::new(labels.width(), labels.height());
    for (i, (p, &l)) in img.pixels_mut().zip(labels.labels()).enumerate() {
        let c = label_colour(l);
        let shade = match depth {
            Some((f, near, far)) if f.depth()[i] != 0 => {
                let t = ((far - f.depth()[i] as f32) / (far - near).max(1.0)).clamp(0.0, 1.0);
                0.55 + 0.45 * t
            }
            _ => 1.0,
        };
        *p = Rgb(c.map(|v| (v as f32 * shade) as u8));
    }
    img
}

/// The nearest and farthest hand depth (labels 0..=16), widened a little, for colour maps.
pub fn hand_depth_range(depth: &DepthFrame, labels: &LabelImage) -> Option<(f32, f32)> {
    let mut r: Option<(u16, u16)> = None;
    for (&d, &l) in depth.depth().iter().zip(labels.labels()) {
        if d != 0 && l < BACKGROUND {
            r = Some(match r {
                None => (d, d),
                Some((a, b)) => (a.min(d), b.max(d)),
            });
        }
    }
    r.map(|(a, b)| (a as f32 - 10.0, b as f32 + 40.0))
}

/// Marks pixel `(u, v)` with a small cross of `colour` (clipped to the image).
pub fn mark(img: &mut RgbImage, u: f32, v: f32, colour: [u8; 3]) {
    let (cx, cy) = (u.round() as i64, v.round() as i64);
    for d in -2i64..=2 {
        for (x, y) in [(cx + d, cy), (cx, cy + d)] {
            if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
                img.put_pixel(x as u32, y as u32, Rgb(colour));
            }
        }
    }
}

/// Tiles images of equal size into a grid `cols` wide with a 2-pixel white gutter.
pub fn grid(tiles: &[RgbImage], cols: usize) -> RgbImage {
    let Some(first) = tiles.first() else {
        return RgbImage::new(1, 1);
    };
    let (w, h) = (first.width(), first.height());
    let cols = cols.max(1);
    let rows = tiles.len().div_ceil(cols);
    let g = 2;
    let mut out = RgbImage::from_pixel(
        cols as u32 * (w + g) + g,
        rows as u32 * (h + g) + g,
        Rgb([255, 255, 255]),
    );
    for (i, t) in tiles.iter().enumerate() {
        let (c, r) = ((i % cols) as u32, (i / cols) as u32);
        image::imageops::replace(
            &mut out,
            t,
            (g + c * (w + g)) as i64,
            (g + r * (h + g)) as i64,
        );
    }
    out
}
