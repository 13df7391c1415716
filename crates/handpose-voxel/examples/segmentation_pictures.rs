//! Writes `docs/img/segmentation-*.png`: depth in grey, the hand mask tinted, the contour in
//! yellow and the voxel points' pixels in red; prints the figures `docs/segmentation.md` quotes.
//!
//! `cargo run --release -p handpose-voxel --example segmentation_pictures`

#[path = "../tests/common/frames.rs"]
mod frames;
#[path = "../tests/common/scene.rs"]
mod scene;

use handpose_depth::DepthFrame;
use handpose_synth::dataset::{FrameMaker, SynthParams, plan_sequence};
use handpose_voxel::{ExtractorParams, HandExtractor};
use image::{Rgb, RgbImage};
use std::path::PathBuf;

fn picture(
    frame: &DepthFrame,
    name: &str,
    dir: &std::path::Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let mut ex =
        HandExtractor::new(ExtractorParams::for_size(frame.width(), frame.height()).check()?);
    let (lo, hi) = frame.depth_range().unwrap_or((0, 1));
    let (w, h) = (frame.width(), frame.height());
    let mut img = RgbImage::new(w, h);
    for (i, &d) in frame.depth().iter().enumerate() {
        let g = if d == 0 {
            0
        } else {
            (230.0 - 200.0 * (d - lo) as f32 / (hi - lo).max(1) as f32) as u8
        };
        img.put_pixel(i as u32 % w, i as u32 / w, Rgb([g, g, g]));
    }
    match ex.extract(frame, None, None)? {
        None => println!("{name}: no hand ({:?})", ex.last_rejection()),
        Some(hand) => {
            for &(x, y) in hand.cloud_pixels {
                let p = img.get_pixel_mut(x as u32, y as u32);
                *p = Rgb([
                    p[0] / 2,
                    (p[1] as u16 / 2 + 60) as u8,
                    (p[2] as u16 / 2 + 110) as u8,
                ]);
            }
            for &(x, y) in hand.contour {
                img.put_pixel(x as u32, y as u32, Rgb([255, 220, 0]));
            }
            for &(x, y) in hand.pixels {
                img.put_pixel(x as u32, y as u32, Rgb([255, 40, 40]));
            }
            let e = hand.bounds.extent();
            println!(
                "{name}: {} px, {} voxels, area {:.0} mm², cut {:.0} mm, extent {:.0}x{:.0}x{:.0} mm, centre ({:.0}, {:.0}, {:.0})",
                hand.pixel_count(),
                hand.points.len(),
                hand.area_mm2,
                hand.cut_mm,
                e.x,
                e.y,
                e.z,
                hand.centre.x,
                hand.centre.y,
                hand.centre.z
            );
        }
    }
    let out = dir.join(format!("segmentation-{name}.png"));
    std::fs::create_dir_all(dir)?;
    img.save(&out)?;
    Ok(())
}

/// With a folder as argument, also draws every SR305 frame there (for inspection).
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let docs = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/img"));
    picture(&frames::nyu(), "nyu", &docs)?;
    picture(&frames::bighand(), "bighand", &docs)?;
    let sr = frames::sr305();
    picture(&sr[0].1, "sr305", &docs)?;
    picture(&scene::icvl_with_wall(1).depth, "synthetic", &docs)?;
    if let Some(dir) = std::env::args().nth(1) {
        let config = SynthParams::icvl(2015, 12, 3).check()?;
        for s in 0..12 {
            let plan = plan_sequence(&config, s)?;
            let mut maker = FrameMaker::new(&config, &plan.model)?;
            let frame = maker.make(&plan, s, 0);
            picture(
                &frame.depth,
                &format!("synth-{s}"),
                std::path::Path::new(&dir),
            )?;
        }
        for (name, f) in &sr {
            let name = name
                .trim_start_matches("sr305_ondris/")
                .replace(['/', '.'], "_");
            picture(f, &name, std::path::Path::new(&dir))?;
        }
    }
    Ok(())
}
