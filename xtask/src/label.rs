//! `cargo xtask label`: a colour picture of the labels a forest gives a frame.

use anyhow::{Context, Result};
use handpose::depth::io::{read_depth_png, read_label_png};
use handpose::depth::{Intrinsics, LabelImage};
use handpose::forest::Forest;
use handpose_experiment::Confusion;
use handpose_experiment::masking::mask_to_hand;
use std::path::PathBuf;

/// Arguments of `label`.
#[derive(clap::Args)]
pub struct Args {
    /// The model file.
    #[arg(long)]
    pub forest: PathBuf,
    /// A 16-bit depth PNG (mm). Non-hand pixels should be 0 unless `--truth` masks them.
    #[arg(long)]
    pub frame: PathBuf,
    /// Ground-truth labels: masks the depth to the hand (labels 0..=16) and is drawn beside.
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// The output PNG.
    #[arg(long)]
    pub out: PathBuf,
}

/// One colour per bone: forearm and palm grey-brown, then a hue per finger, lighter towards
/// the tip.
pub const PALETTE: [[u8; 3]; 18] = [
    [120, 90, 70],
    [200, 170, 140],
    [170, 20, 20],
    [230, 60, 60],
    [255, 150, 150],
    [170, 110, 0],
    [240, 170, 20],
    [255, 225, 120],
    [20, 130, 20],
    [60, 200, 60],
    [160, 255, 160],
    [20, 60, 170],
    [60, 120, 240],
    [150, 190, 255],
    [120, 20, 150],
    [180, 70, 220],
    [230, 160, 255],
    [60, 60, 60],
];

fn paint(labels: &LabelImage, img: &mut image::RgbImage, x0: u32) {
    for y in 0..labels.height() {
        for x in 0..labels.width() {
            let l = labels.labels()[(y * labels.width() + x) as usize] as usize;
            let c = PALETTE.get(l).copied().unwrap_or([0, 0, 0]);
            img.put_pixel(x0 + x, y, image::Rgb(c));
        }
    }
}

/// Runs `label`.
pub fn run(a: Args) -> Result<()> {
    let forest = Forest::load(&a.forest)?;
    let mut depth = read_depth_png(&a.frame, &Intrinsics::ICVL)?;
    let truth = match &a.truth {
        Some(p) => {
            let t = read_label_png(p)?;
            mask_to_hand(&mut depth, &t, false);
            Some(t)
        }
        None => None,
    };
    let pred = forest.label_frame(&depth);
    let (w, h) = (depth.width(), depth.height());
    let panels = if truth.is_some() { 2 } else { 1 };
    let mut img = image::RgbImage::new(w * panels, h);
    paint(&pred, &mut img, 0);
    if let Some(t) = &truth {
        let mut shown = t.clone();
        for (l, &d) in shown.labels_mut().iter_mut().zip(depth.depth()) {
            if d == 0 {
                *l = LabelImage::NONE;
            }
        }
        paint(&shown, &mut img, w);
        let mut confusion = Confusion::new(forest.num_classes());
        confusion.add(&shown, &pred);
        println!(
            "{}: {:.1} % of {} hand pixels labelled as the truth (left: forest, right: truth)",
            a.frame.display(),
            100.0 * confusion.overall(),
            confusion.pixels()
        );
    }
    img.save(&a.out)
        .with_context(|| a.out.display().to_string())?;
    println!("wrote {}", a.out.display());
    Ok(())
}
