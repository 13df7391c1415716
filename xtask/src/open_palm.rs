//! `cargo xtask open-palm --forest FILE`: issue 12's real open-palm check. Tracks the SR305
//! open-palm sequence (or any folder of numbered depth PNGs) with a fresh tracker and prints,
//! per frame, the share of the fitted digits' visible surface inside the hand mask and each
//! digit's summed flexion, then the two criteria over the sequence.

use crate::cli::{Camera, ForestMethod};
use anyhow::{Context, Result, bail};
use handpose::depth::io::DepthUnit;
use handpose::track::Status;
use handpose_experiment::open_palm::{
    DEFAULT_SPACING_MM, GOAL_FLEXION_DEG, GOAL_INSIDE_FRACTION, GOAL_STRAIGHT_FRAMES,
    OpenPalmReport, PalmFrame, SR305_OPEN_PALM, numbered_frames, run_open_palm,
};
use std::path::PathBuf;

/// Arguments of `open-palm`.
#[derive(clap::Args)]
pub struct Args {
    /// The forest and the estimator.
    #[command(flatten)]
    pub run: ForestMethod,
    /// The frames: numbered depth PNGs (30.png, 50.png, ...), tracked in numerical order.
    #[arg(long, default_value_os_t = handpose_experiment::testdata::default_data_dir().join(SR305_OPEN_PALM))]
    pub dir: PathBuf,
    /// The frames' camera (its intrinsics; the SR305 also implies 0.125 mm per unit).
    #[arg(long, value_enum, default_value = "sr305")]
    pub camera: Camera,
    /// Millimetres per depth unit, if not the camera's.
    #[arg(long)]
    pub depth_unit: Option<f64>,
    /// Spacing of the surface points on the model (mm).
    #[arg(long, default_value_t = DEFAULT_SPACING_MM)]
    pub spacing_mm: f32,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `open-palm`.
pub fn run(args: Args) -> Result<()> {
    let (method, oracle) = args.run.method.estimator();
    if oracle {
        bail!(
            "--method {}: these frames have no label images; use refined or combined",
            args.run.method.name()
        );
    }
    let unit = match (args.depth_unit, args.camera) {
        (Some(u), _) => DepthUnit::new(u)?,
        (None, Camera::Sr305) => DepthUnit::SR305,
        (None, _) => DepthUnit::MILLIMETRE,
    };
    let frames = numbered_frames(&args.dir, &args.camera.intrinsics(), unit)
        .with_context(|| format!("reading the frames of {}", args.dir.display()))?;
    let report = run_open_palm(&args.run.setup()?, method, &frames, args.spacing_mm)?;
    if args.json {
        println!("{}", to_json(&args, &report));
    } else {
        print_table(&args, &report);
    }
    Ok(())
}

fn to_json(args: &Args, r: &OpenPalmReport) -> serde_json::Value {
    let frames: Vec<_> = r
        .frames
        .iter()
        .map(|f| {
            let fingers = f.fingers.map(|g| {
                g.iter()
                    .map(|g| {
                        serde_json::json!({
                            "finger": g.finger.name(),
                            "flexion_deg": g.flexion_deg,
                            "visible": g.visible,
                            "inside": g.inside,
                        })
                    })
                    .collect::<Vec<_>>()
            });
            serde_json::json!({
                "frame": f.name,
                "status": format!("{:?}", f.status),
                "inside_fraction": f.inside_fraction(),
                "max_flexion_deg": f.max_flexion_deg(),
                "fingers": fingers,
            })
        })
        .collect();
    serde_json::json!({
        "dir": args.dir,
        "method": args.run.method.name(),
        "spacing_mm": args.spacing_mm,
        "frames": frames,
        "inside_fraction": r.inside_fraction(),
        "straight_frames": r.straight_frames(GOAL_FLEXION_DEG),
        "goal": {
            "inside_fraction": GOAL_INSIDE_FRACTION,
            "flexion_below_deg": GOAL_FLEXION_DEG,
            "straight_frames": GOAL_STRAIGHT_FRAMES,
            "met": r.meets_goal(),
        },
    })
}

fn print_table(args: &Args, r: &OpenPalmReport) {
    println!(
        "{} ({} frames), {}: fitted digits' visible surface inside the hand mask, summed \
         flexion per digit (degrees)",
        args.dir.display(),
        r.frames.len(),
        args.run.method.name()
    );
    println!(
        "{:>6} {:>11} {:>8}  {:>6} {:>6} {:>6} {:>6} {:>6}",
        "frame", "status", "inside", "thumb", "index", "middle", "ring", "pinky"
    );
    for f in &r.frames {
        println!("{}", row(f));
    }
    let inside = r
        .inside_fraction()
        .map_or("-".into(), |x| format!("{:.1} %", 100.0 * x));
    let straight = r.straight_frames(GOAL_FLEXION_DEG);
    println!(
        "inside the mask: {inside} of the visible digit surface (goal >= {:.0} %)",
        100.0 * GOAL_INSIDE_FRACTION
    );
    println!(
        "every digit's flexion < {GOAL_FLEXION_DEG:.0} deg: {straight} of {} frames (goal >= \
         {GOAL_STRAIGHT_FRAMES})",
        r.frames.len()
    );
    println!("goal {}", if r.meets_goal() { "met" } else { "not met" });
}

fn row(f: &PalmFrame) -> String {
    let status = match f.status {
        Status::Tracked => "tracked",
        Status::Initialised => "initialised",
        Status::Recovered => "recovered",
        Status::NoHand => "no hand",
    };
    let inside = f
        .inside_fraction()
        .map_or("-".into(), |x| format!("{:.1} %", 100.0 * x));
    let flex = match f.fingers {
        Some(g) => g
            .iter()
            .map(|g| format!("{:>6.1}", g.flexion_deg))
            .collect::<Vec<_>>()
            .join(" "),
        None => "-".into(),
    };
    format!("{:>6} {status:>11} {inside:>8}  {flex}", f.name)
}
