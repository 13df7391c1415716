//! `cargo xtask score`: scores benchmark prediction files against ground truth, as the public
//! evaluation scripts do, and optionally draws the paper's figures.

use anyhow::{Context, Result};
use handpose::depth::Dataset;
use handpose::eval::{FrameRange, JointFormat, PredictionSpec, ScoreRequest, Scored, score_files};
use std::path::PathBuf;

/// Arguments of `score`.
#[derive(clap::Args)]
pub struct Args {
    /// The benchmark: icvl, nyu or msra (its joint count and evaluation intrinsics).
    #[arg(long)]
    pub dataset: Dataset,
    /// The ground-truth file (one frame a line, with or without a leading image name).
    #[arg(long)]
    pub gt: PathBuf,
    /// Prediction files, each `[NAME=][uvd:|xyz:]FILE` (NAME labels tables and plots).
    #[arg(long, num_args = 1.., required = true)]
    pub pred: Vec<PredictionSpec>,
    /// Joint format of the ground truth.
    #[arg(long, default_value = "uvd")]
    pub gt_format: JointFormat,
    /// Joint format of prediction files that do not say (`xyz` = mm in the camera frame).
    #[arg(long, default_value = "uvd")]
    pub pred_format: JointFormat,
    /// Frames to score, 0-based: A..B, A..=B, A.. or ..B (e.g. ICVL sequence 1 is 0..702).
    #[arg(long)]
    pub frames: Option<FrameRange>,
    /// Print one JSON object per prediction file instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write the figures (PNG and SVG) into this folder.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// File-name prefix of the figures.
    #[arg(long, default_value = "eval-")]
    pub plot_prefix: String,
}

/// Runs `score`.
pub fn run(args: Args) -> Result<()> {
    let request = ScoreRequest {
        dataset: args.dataset,
        gt: args.gt.clone(),
        gt_format: args.gt_format,
        predictions: args.pred.clone(),
        pred_format: args.pred_format,
        frames: args.frames.unwrap_or(FrameRange::ALL),
    };
    let scored = score_files(&request).context("scoring")?;
    if args.json {
        for s in &scored {
            println!("{}", serde_json::to_string(&s.summary)?);
        }
    } else {
        print_table(&scored);
    }
    if let Some(dir) = &args.plot {
        let files =
            handpose::eval::plot::write_figures(dir, &args.plot_prefix, args.dataset, &scored)
                .context("plotting")?;
        for f in files {
            eprintln!("wrote {}", f.display());
        }
    }
    Ok(())
}

/// A markdown table, so that it can be pasted into the docs as it is.
pub fn print_table(scored: &[Scored]) {
    let w = scored
        .iter()
        .map(|s| s.summary.name.len())
        .max()
        .unwrap_or(6)
        .max(6);
    println!(
        "| {:w$} | frames | mean (mm) | worst joint ≤ 40 mm | mean ≤ 40 mm | joints ≤ 40 mm |",
        "method"
    );
    println!("|{}|---:|---:|---:|---:|---:|", "-".repeat(w + 2));
    for s in scored {
        let m = &s.summary;
        println!(
            "| {:w$} | {} | {:.3} | {:.1} % | {:.1} % | {:.1} % |",
            m.name,
            m.frames,
            m.mean_error_mm,
            100.0 * m.frames_within_40mm,
            100.0 * m.frames_mean_within_40mm,
            100.0 * m.joints_within_40mm
        );
    }
}
