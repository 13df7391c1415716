//! Hand-made "stick hand" frames for tests and benches: a forearm, a palm and five three-bone
//! fingers drawn as rounded bars with a z-buffer, labelled with the 17 bone labels, at random
//! in-plane rotation, spread, flexion and distance. Everything that is not hand is 0, as the
//! forest expects.

use handpose_depth::{DepthFrame, Intrinsics, LabelImage};
use handpose_forest::TrainingImage;
use rand::Rng;

/// Frame size (ICVL's).
pub const W: u32 = 320;
/// Frame height.
pub const H: u32 = 240;

/// A bar from `a` to `b` (mm, in the hand's plane), `r` mm thick, depths `za`, `zb` (mm).
struct Bar {
    a: [f32; 2],
    b: [f32; 2],
    r: f32,
    za: f32,
    zb: f32,
    label: u8,
}

/// One random stick-hand frame.
pub fn stick_hand(rng: &mut impl Rng) -> TrainingImage {
    let k = Intrinsics::ICVL;
    let dist = rng.random_range(300.0..500.0f32);
    let roll = rng.random_range(-0.5..0.5f32);
    let mut bars = vec![
        Bar {
            a: [0.0, 60.0],
            b: [0.0, 150.0],
            r: 28.0,
            za: 0.0,
            zb: 10.0,
            label: 0,
        },
        Bar {
            a: [0.0, -30.0],
            b: [0.0, 40.0],
            r: 40.0,
            za: 0.0,
            zb: 0.0,
            label: 1,
        },
    ];
    // Fingers: base position on the palm, base angle, bone lengths.
    let fingers: [([f32; 2], f32, [f32; 3]); 5] = [
        ([-42.0, 25.0], -1.0, [40.0, 32.0, 28.0]),
        ([-28.0, -40.0], -0.15, [42.0, 26.0, 20.0]),
        ([-8.0, -45.0], 0.0, [46.0, 30.0, 22.0]),
        ([12.0, -42.0], 0.12, [42.0, 28.0, 21.0]),
        ([30.0, -35.0], 0.3, [34.0, 22.0, 19.0]),
    ];
    for (f, (base, angle, lengths)) in fingers.iter().enumerate() {
        let spread = angle + rng.random_range(-0.25..0.25f32);
        let mut p = *base;
        let mut z = 0.0;
        // Flexion shortens a bone in the image and brings its end nearer the camera.
        let flex = rng.random_range(0.0..1.2f32);
        for (j, &len) in lengths.iter().enumerate() {
            let bend = flex * (j as f32 + 1.0) / 3.0;
            let l = len * bend.cos();
            let dz = -len * bend.sin();
            let q = [p[0] + l * spread.sin(), p[1] - l * spread.cos()];
            bars.push(Bar {
                a: p,
                b: q,
                r: 9.0 - j as f32,
                za: z,
                zb: z + dz,
                label: (2 + f * 3 + j) as u8,
            });
            p = q;
            z += dz;
        }
    }
    let (s, c) = roll.sin_cos();
    let centre = [
        k.cx + rng.random_range(-30.0..30.0f32),
        k.cy + rng.random_range(-20.0..20.0f32),
    ];
    let mm_to_px = k.fx / dist;
    let mut depth = vec![f32::INFINITY; (W * H) as usize];
    let mut labels = vec![LabelImage::NONE; (W * H) as usize];
    for bar in &bars {
        // Rotate into the image and rasterise the bar's bounding box.
        let to_px = |p: [f32; 2]| {
            [
                centre[0] + (c * p[0] - s * p[1]) * mm_to_px,
                centre[1] + (s * p[0] + c * p[1]) * mm_to_px,
            ]
        };
        let (a, b) = (to_px(bar.a), to_px(bar.b));
        let r = bar.r * mm_to_px;
        let x0 = (a[0].min(b[0]) - r).floor().max(0.0) as u32;
        let x1 = ((a[0].max(b[0]) + r).ceil() as u32).min(W - 1);
        let y0 = (a[1].min(b[1]) - r).floor().max(0.0) as u32;
        let y1 = ((a[1].max(b[1]) + r).ceil() as u32).min(H - 1);
        let d = [b[0] - a[0], b[1] - a[1]];
        let len2 = (d[0] * d[0] + d[1] * d[1]).max(1e-6);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let v = [x as f32 - a[0], y as f32 - a[1]];
                let t = ((v[0] * d[0] + v[1] * d[1]) / len2).clamp(0.0, 1.0);
                let e = [v[0] - t * d[0], v[1] - t * d[1]];
                let dd = (e[0] * e[0] + e[1] * e[1]).sqrt();
                if dd <= r {
                    let bulge = (r * r - dd * dd).sqrt() / mm_to_px;
                    let z = dist + bar.za + t * (bar.zb - bar.za) - bulge
                        + rng.random_range(-1.0..1.0f32);
                    let i = (y * W + x) as usize;
                    if z < depth[i] {
                        depth[i] = z;
                        labels[i] = bar.label;
                    }
                }
            }
        }
    }
    let depth: Vec<u16> = depth
        .iter()
        .map(|&z| if z.is_finite() { z.round() as u16 } else { 0 })
        .collect();
    TrainingImage {
        depth: DepthFrame::new(W, H, depth, k).expect("size"),
        labels: LabelImage::new(W, H, labels).expect("size"),
    }
}

/// `n` labelled pixels of `image` (every second one, repeated if there are fewer): the pixel
/// list of a frame's hand, as the tracker hands the forest its voxels' pixels.
#[allow(dead_code)] // shared by several targets; the tests do not time inference
pub fn hand_pixels(image: &TrainingImage, n: usize) -> Vec<(u16, u16)> {
    let w = image.depth.width() as usize;
    image
        .labels
        .labels()
        .iter()
        .enumerate()
        .filter(|&(_, &l)| l != LabelImage::NONE)
        .map(|(i, _)| ((i % w) as u16, (i / w) as u16))
        .step_by(2)
        .cycle()
        .take(n)
        .collect()
}
