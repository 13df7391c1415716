//! `cargo xtask nyu-frame --forest FILE`: issue 14's check on the real NYU frame (Kinect v1):
//! the forest's labels of the voxels the fit is given against the nearest-bone labelling of the
//! frame's 14 annotated joints, per bone and between parts, and the tracker's mean joint error.

use crate::cli::ForestMethod;
use anyhow::{Context, Result, bail};
use handpose::synth::vis::{depth_to_rgb, hand_depth_range, labels_to_rgb};
use handpose_experiment::Confusion;
use handpose_experiment::confusion::{PARTS, class_names};
use handpose_experiment::nyu_frame::{
    GOAL_ACCURACY, GOAL_JOINT_ERROR_MM, NyuFrame, NyuFrameReport, run_nyu_frame,
};
use image::RgbImage;
use std::path::PathBuf;

/// Arguments of `nyu-frame`.
#[derive(clap::Args)]
pub struct Args {
    /// The forest and the estimator.
    #[command(flatten)]
    pub run: ForestMethod,
    /// Frames the still frame is tracked for before it is measured.
    #[arg(long, default_value_t = 10)]
    pub frames: usize,
    /// The shared data folder (holds nyu/frames and nyu/groundtruth); by default
    /// `HANDPOSE_DATA`, else `shared/data` beside the checkout.
    #[arg(long, default_value_os_t = handpose_experiment::testdata::default_data_dir())]
    pub data: PathBuf,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also track the frame's synthetic twin (the fitted hand at the fitted pose, rendered
    /// through the Kinect v1 model) and score the forest on it the same way: a forest that
    /// labels the twin well and the real frame badly fails on appearance, not on the pose.
    #[arg(long)]
    pub twin: bool,
    /// Also draw the hand here (PNG, enlarged 3x): depth | the forest's labels of the fit's
    /// voxels | the nearest-bone labelling they are scored against; with `--twin`, the twin's
    /// beside it (`NAME.twin.png`, its rendered labels on the right).
    #[arg(long)]
    pub picture: Option<PathBuf>,
}

/// Runs `nyu-frame`.
pub fn run(args: Args) -> Result<()> {
    let (method, oracle) = args.run.method.estimator();
    if oracle || args.frames == 0 {
        bail!(
            "--method {} --frames {}: the real frame has no label image, so refined, combined or \
             forest, for at least one frame",
            args.run.method.name(),
            args.frames
        );
    }
    let frame = NyuFrame::load(&args.data)
        .with_context(|| format!("reading the NYU frame in {}", args.data.display()))?;
    let setup = args.run.setup()?;
    let r = run_nyu_frame(&setup, method, &frame, args.frames)?;
    if args.twin {
        let Some((model, poses)) = &r.fitted_hand else {
            bail!("no hand was found in the real frame, so it has no twin");
        };
        let twin = frame.synthetic_twin(model, poses, 1)?;
        let t = run_nyu_frame(&setup, method, &twin, args.frames)?;
        println!(
            "synthetic twin: {:.1} % of {} voxels right, mean over bones {:.1} %, mean joint \
             error {:.1} mm (against the twin's own joints)",
            100.0 * t.voxels.overall(),
            t.voxels.pixels(),
            100.0 * t.voxels.mean_recall(0..17).unwrap_or(0.0),
            t.mean_joint_error_mm().unwrap_or(f32::NAN)
        );
        if let Some(path) = &args.picture {
            let twin_path = path.with_extension("twin.png");
            picture(&twin, &t)
                .save(&twin_path)
                .with_context(|| format!("writing {}", twin_path.display()))?;
        }
    }
    if let Some(path) = &args.picture {
        picture(&frame, &r)
            .save(path)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if args.json {
        println!("{}", to_json(&args, &r));
    } else {
        print_report(&args, &r);
    }
    Ok(())
}

/// The three panels, cropped to the labelled hand with a margin.
fn picture(f: &NyuFrame, r: &NyuFrameReport) -> RgbImage {
    let (w, h) = (f.labels.width(), f.labels.height());
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for (i, _) in f
        .labels
        .labels()
        .iter()
        .enumerate()
        .filter(|(_, l)| **l < 17)
    {
        let (x, y) = (i as u32 % w, i as u32 / w);
        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
    }
    let m = 8;
    let (x0, y0) = (x0.saturating_sub(m), y0.saturating_sub(m));
    let (cw, ch) = (
        ((x1 + m).min(w - 1) - x0).max(1),
        ((y1 + m).min(h - 1) - y0).max(1),
    );
    let (near, far) = hand_depth_range(&f.depth, &f.labels).unwrap_or((600.0, 1000.0));
    let panels = [
        depth_to_rgb(&f.depth, near, far),
        labels_to_rgb(&r.voxel_labels, None),
        labels_to_rgb(&f.labels, None),
    ];
    let s = 3;
    let mut out = RgbImage::new(3 * cw * s + 2 * s, ch * s);
    for (k, p) in panels.iter().enumerate() {
        let c = image::imageops::crop_imm(p, x0, y0, cw, ch).to_image();
        let c = image::imageops::resize(&c, cw * s, ch * s, image::imageops::FilterType::Nearest);
        image::imageops::replace(&mut out, &c, (k as u32 * (cw * s + s)) as i64, 0);
    }
    out
}

fn per_bone(c: &Confusion) -> serde_json::Map<String, serde_json::Value> {
    let names = class_names(c.classes());
    (0..c.classes().min(17))
        .filter(|&b| c.row(b) > 0)
        .map(|b| (names[b].clone(), c.recall(b).into()))
        .collect()
}

fn to_json(args: &Args, r: &NyuFrameReport) -> serde_json::Value {
    let parts = r.voxels.parts();
    serde_json::json!({
        "forest": args.run.forest,
        "method": args.run.method.name(),
        "frames": args.frames,
        "voxels": r.voxels.pixels(),
        "voxel_accuracy": r.voxels.overall(),
        "voxel_mean_bone_accuracy": r.voxels.mean_recall(0..17),
        "voxel_per_bone_accuracy": per_bone(&r.voxels),
        "fitted_accuracy": r.fitted.overall(),
        "fitted_mean_bone_accuracy": r.fitted.mean_recall(0..17),
        "part_confusion": {
            "parts": PARTS,
            "counts": parts.iter().take(PARTS.len()).map(|row| row.to_vec()).collect::<Vec<_>>(),
        },
        "mean_joint_error_mm": r.mean_joint_error_mm(),
        "joint_errors_mm": r.joint_errors_mm,
        "goal": {
            "voxel_accuracy": GOAL_ACCURACY,
            "mean_joint_error_mm": GOAL_JOINT_ERROR_MM,
            "met": r.meets_goal(),
        },
    })
}

fn print_report(args: &Args, r: &NyuFrameReport) {
    let c = &r.voxels;
    println!(
        "NYU frame 1 (halved to 320 x 240), {} after {} frames, forest {}",
        args.run.method.name(),
        args.frames,
        args.run.forest.display()
    );
    println!(
        "voxels right: {:.1} % of {} (goal >= {:.0} %), mean over bones {:.1} %",
        100.0 * c.overall(),
        c.pixels(),
        100.0 * GOAL_ACCURACY,
        100.0 * c.mean_recall(0..17).unwrap_or(0.0)
    );
    println!(
        "the same voxels labelled by the fitted hand's nearest bone: {:.1} % right, mean over \
         bones {:.1} % (what a forest as good as the fit's geometry would score)",
        100.0 * r.fitted.overall(),
        100.0 * r.fitted.mean_recall(0..17).unwrap_or(0.0)
    );
    let names = class_names(c.classes());
    let bones: Vec<String> = (0..c.classes().min(17))
        .filter(|&b| c.row(b) > 0)
        .map(|b| format!("{} {:.0}", names[b], 100.0 * c.recall(b)))
        .collect();
    println!("per bone (%): {}", bones.join(", "));
    let parts = c.parts();
    print!("{:>8}", "");
    for p in PARTS {
        print!(" {p:>7}");
    }
    println!("   (% of the true part's voxels)");
    for (t, row) in parts.iter().take(PARTS.len()).enumerate() {
        let n: u64 = row.iter().sum();
        if n == 0 {
            continue;
        }
        print!("{:>8}", PARTS[t]);
        for v in row.iter().take(PARTS.len()) {
            print!(" {:>7.1}", 100.0 * *v as f64 / n as f64);
        }
        println!();
    }
    match &r.joint_errors_mm {
        None => println!("no hand found"),
        Some(e) => println!(
            "mean joint error {:.1} mm over {} joints (goal <= {GOAL_JOINT_ERROR_MM:.0}), worst {:.1}",
            r.mean_joint_error_mm().unwrap_or(f32::NAN),
            e.len(),
            e.iter().cloned().fold(0.0, f32::max)
        ),
    }
}
