//! The tracker on the real frames in `shared/data`: the NYU test frame 1 against its ground
//! truth (NYU's 14 joints), the 20 SR305 frames and the BigHand frame (fit error only).
//!
//! `cargo run --release -p handpose-track --example real_frames -- FOREST`
//!
//! The forest was trained on 320×240 frames through ICVL's intrinsics (f ≈ 241 px); the 640×480
//! frames are halved (f ≈ 238–294 px) so that its pixel offsets mean about the same. The
//! camera frame keeps y down (a right hand stays a right hand); distances do not depend on it.

use handpose_depth::io::{read_depth_png, read_nyu_png};
use handpose_depth::{Dataset, DepthFrame, Intrinsics, YAxis};
use handpose_forest::Forest;
use handpose_model::HandModel;
use handpose_track::{Status, Tracker, TrackerParams};
use std::sync::Arc;

/// `rel` in the data folder, as handpose-testdata finds it at run time.
fn data(rel: &str) -> std::path::PathBuf {
    handpose_testdata::default_data_dir().join(rel)
}

fn halve(f: &DepthFrame) -> DepthFrame {
    if std::env::var("FULL").is_ok() {
        return f.clone();
    }
    f.downsampled(2)
}

fn converge(t: &mut Tracker, f: &DepthFrame, frames: usize) -> handpose_track::TrackedHand {
    t.reset();
    let mut out = t.track(f).expect("readable frame");
    for _ in 1..frames {
        out = t.track(f).expect("readable frame");
    }
    out
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let forest = Arc::new(Forest::load(
        std::env::args().nth(1).ok_or("usage: real_frames FOREST")?,
    )?);
    let params = || {
        TrackerParams::default()
            .check()
            .expect("default params are valid")
    };
    let down = |k: Intrinsics| Intrinsics {
        y_axis: YAxis::Down,
        ..k
    };

    // NYU frame 1 and the first ground-truth line.
    let k = down(Intrinsics::NYU);
    let nyu = read_nyu_png(data("nyu/frames/depth_1_0000001.png"), &k)?;
    let gt_line = std::fs::read_to_string(data("nyu/groundtruth/nyu_test_groundtruth_label.txt"))?;
    let nums: Vec<f32> = gt_line
        .lines()
        .next()
        .ok_or("empty ground truth")?
        .split_whitespace()
        .map(|s| s.parse::<f32>())
        .collect::<Result<_, _>>()?;
    let gt: Vec<_> = nums
        .chunks_exact(3)
        .map(|c| k.uvd_to_xyz(&nalgebra::Point3::new(c[0], c[1], c[2])))
        .collect();
    let mut t = Tracker::new(forest.clone(), HandModel::mean(), params())?;
    let out = converge(&mut t, &halve(&nyu), 10);
    if out.status == Status::NoHand {
        println!("NYU frame 1: no hand ({:?})", out.rejection);
    } else {
        let joints = t.model().benchmark_joints(&out.bone_poses, Dataset::Nyu);
        let e: Vec<f32> = joints
            .iter()
            .zip(&gt)
            .map(|(a, b)| (a - b).norm())
            .collect();
        println!(
            "NYU frame 1: mean joint error {:.1} mm, worst {:.1} mm over {} joints; fit error {:.1} mm, scale {:.2}, {} voxels",
            e.iter().sum::<f32>() / e.len() as f32,
            e.iter().cloned().fold(0.0, f32::max),
            e.len(),
            out.residual.total,
            out.scale,
            out.voxels
        );
    }

    // The SR305 frames and the BigHand frame: no ground truth here, the fit error says how
    // well the model explains the cloud.
    let mut sr: Vec<_> = std::fs::read_dir(data("sr305_ondris"))?
        .flatten()
        .filter(|e| e.path().is_dir())
        .flat_map(|d| std::fs::read_dir(d.path()).into_iter().flatten().flatten())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    sr.sort();
    let mut errs = Vec::new();
    let mut none = 0;
    let mut why = None;
    for p in &sr {
        let f = read_depth_png(p, &down(Intrinsics::SR305))?;
        let out = converge(&mut t, &halve(&f), 10);
        if out.status == Status::NoHand {
            none += 1;
            why = why.or(out.rejection);
        } else {
            errs.push(out.residual.total);
        }
    }
    println!(
        "SR305: {} frames, {} without a hand (first reason {:?}), mean fit error {:.1} mm",
        sr.len(),
        none,
        why,
        errs.iter().sum::<f32>() / errs.len().max(1) as f32
    );
    let bh = read_depth_png(
        data("hands2017/image_D00000030.png"),
        &down(Intrinsics::BIGHAND),
    )?;
    let out = converge(&mut t, &halve(&bh), 10);
    println!(
        "BigHand frame: {:?}, fit error {:.1} mm, scale {:.2}",
        out.status, out.residual.total, out.scale
    );
    Ok(())
}
