//! Pictures as the paper's Fig. 3 / Fig. 8: depth | forest labels | converged model, for a few
//! synthetic held-out frames and the real NYU and BigHand frames, into `docs/img/fit-*.png`.
//!
//! `cargo run --release -p handpose-track --example fit_pictures -- [FOREST]`

use handpose_depth::io::{read_depth_png, read_nyu_png};
use handpose_depth::{DepthFrame, Intrinsics, YAxis};
use handpose_forest::Forest;
use handpose_model::HandModel;
use handpose_synth::dataset::{FrameMaker, SynthParams, plan_sequence};
use handpose_track::{Tracker, TrackerParams};
use image::{Rgb, RgbImage};
use std::sync::Arc;

/// `rel` in the data folder, as handpose-testdata finds it at run time.
fn data(rel: &str) -> std::path::PathBuf {
    handpose_testdata::default_data_dir().join(rel)
}
const OUT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/img");

fn colour(l: u8) -> Rgb<u8> {
    const P: [[u8; 3]; 17] = [
        [120, 120, 120],
        [230, 230, 230],
        [230, 25, 75],
        [245, 130, 48],
        [255, 225, 25],
        [60, 180, 75],
        [70, 240, 240],
        [0, 130, 200],
        [145, 30, 180],
        [240, 50, 230],
        [210, 245, 60],
        [250, 190, 190],
        [0, 128, 128],
        [230, 190, 255],
        [170, 110, 40],
        [128, 0, 0],
        [255, 215, 180],
    ];
    Rgb(P.get(l as usize).copied().unwrap_or([0, 0, 0]))
}

fn grey(f: &DepthFrame, img: &mut RgbImage, x0: u32) {
    let (lo, hi) = f.depth_range().unwrap_or((0, 1));
    for y in 0..f.height() {
        for x in 0..f.width() {
            let d = f.get(x as i32, y as i32).unwrap_or(0);
            let g = if d == 0 || d > lo + 400 {
                0
            } else {
                (255.0 - 200.0 * (d - lo) as f32 / (hi.min(lo + 400) - lo).max(1) as f32) as u8
            };
            img.put_pixel(x0 + x, y, Rgb([g, g, g]));
        }
    }
}

fn dot(img: &mut RgbImage, x: f32, y: f32, r: i32, c: Rgb<u8>, x0: u32, w: u32) {
    for dy in -r..=r {
        for dx in -r..=r {
            let (px, py) = (x.round() as i32 + dx, y.round() as i32 + dy);
            if px >= 0 && py >= 0 && (px as u32) < w && (py as u32) < img.height() {
                img.put_pixel(x0 + px as u32, py as u32, c);
            }
        }
    }
}

fn picture(
    t: &mut Tracker,
    f: &DepthFrame,
    frames: usize,
    name: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    t.reset();
    let mut out = t.track(f)?;
    for _ in 1..frames {
        out = t.track(f)?;
    }
    let (w, h) = (f.width(), f.height());
    let mut img = RgbImage::new(3 * w, h);
    grey(f, &mut img, 0);
    let k = f.intrinsics;
    for (p, &l) in t.last_points().iter().zip(t.last_labels()) {
        let uv = k.project(p);
        if (l as usize) < 17 {
            dot(&mut img, uv.x, uv.y, 1, colour(l), w, w);
        }
    }
    grey(f, &mut img, 2 * w);
    let model = t.model();
    for (b, pose) in out.bone_poses.iter().enumerate() {
        for v in &model.bones[b].hull {
            let uv = k.project(&(pose * v));
            dot(&mut img, uv.x, uv.y, 0, colour(b as u8), 2 * w, w);
        }
    }
    for j in &out.joints {
        let uv = k.project(j);
        dot(&mut img, uv.x, uv.y, 2, Rgb([255, 0, 0]), 2 * w, w);
    }
    let path = format!("{OUT}/fit-{name}.png");
    img.save(&path)?;
    println!(
        "{path}: {:?}, fit error {:.1} mm",
        out.status, out.residual.total
    );
    Ok(())
}

fn halve(f: &DepthFrame) -> DepthFrame {
    f.downsampled(2)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "/work/data-cache/default.forest".into());
    let forest = Arc::new(Forest::load(path)?);
    std::fs::create_dir_all(OUT)?;
    let mut t = Tracker::new(forest, HandModel::mean(), TrackerParams::default().check()?)?;
    let config = SynthParams::icvl(90_210, 3, 20).check()?;
    for s in 0..3 {
        let plan = plan_sequence(&config, s)?;
        let mut maker = FrameMaker::new(&config, &plan.model)?;
        let sf = maker.make(&plan, s, 10);
        picture(&mut t, &sf.depth, 10, &format!("synth-{s}"))?;
    }
    let down = |k: Intrinsics| Intrinsics {
        y_axis: YAxis::Down,
        ..k
    };
    let nyu = read_nyu_png(
        data("nyu/frames/depth_1_0000001.png"),
        &down(Intrinsics::NYU),
    )?;
    picture(&mut t, &halve(&nyu), 10, "nyu")?;
    let bh = read_depth_png(
        data("hands2017/image_D00000030.png"),
        &down(Intrinsics::BIGHAND),
    )?;
    picture(&mut t, &halve(&bh), 10, "bighand")?;
    Ok(())
}
