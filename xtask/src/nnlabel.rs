//! `cargo xtask nnlabel --labels FILE`: the paper's labelling of annotated real depth. Every hand
//! pixel of every frame of an ICVL-layout sequence gets the bone whose centre (placed from the
//! annotated joints) is nearest in 3D; the label PNGs go to `Labels/<name>` beside `Depth/`, where
//! `cargo xtask train --data DIR` finds them.

use anyhow::{Context, Result};
use handpose::depth::io::write_label_png;
use handpose::depth::{Dataset, IcvlSequence};
use handpose::model::HandModel;
use handpose::synth::nearest::{NearestParams, Skeleton, label_by_nearest_bone};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::path::PathBuf;

/// Arguments of `nnlabel`.
#[derive(clap::Args)]
pub struct Args {
    /// An ICVL-layout labels file (`name u v d x 16` a line; names resolved against its folder
    /// and its `Depth/` subfolder), e.g. ICVL's `Training/labels.txt`.
    #[arg(long)]
    pub labels: PathBuf,
    /// Pixels within this distance (mm) of the annotated skeleton are hand.
    #[arg(long, default_value_t = 40.0)]
    pub hand_radius_mm: f32,
}

/// Runs `nnlabel`.
pub fn run(args: Args) -> Result<()> {
    let seq = IcvlSequence::open(&args.labels)
        .with_context(|| format!("opening {}", args.labels.display()))?;
    let root = args.labels.parent().map(PathBuf::from).unwrap_or_default();
    let config = NearestParams {
        hand_radius_mm: args.hand_radius_mm,
    }
    .check()?;
    let model = HandModel::mean();
    let bar = ProgressBar::new(seq.len() as u64);
    bar.set_style(ProgressStyle::with_template(
        "labelling {bar:30} {pos}/{len} frames {eta}",
    )?);
    (0..seq.len())
        .into_par_iter()
        .try_for_each(|i| -> Result<()> {
            let frame = seq.load(i)?;
            let skeleton = Skeleton::from_uvd(
                &frame.joints,
                Dataset::Icvl,
                &frame.frame.intrinsics,
                &model,
            )?;
            let labels = label_by_nearest_bone(&frame.frame, &skeleton, None, &config)?;
            let name = seq.entries()[i]
                .name
                .clone()
                .unwrap_or_else(|| format!("image_{i:04}.png"));
            let out = root.join("Labels").join(&name);
            if let Some(dir) = out.parent() {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("creating {}", dir.display()))?;
            }
            write_label_png(&out, &labels)?;
            bar.inc(1);
            Ok(())
        })?;
    bar.finish_and_clear();
    eprintln!(
        "{} label images written under {}",
        seq.len(),
        root.join("Labels").display()
    );
    Ok(())
}
