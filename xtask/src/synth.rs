//! `cargo xtask synth`: writes a synthetic labelled dataset in the ICVL layout.

use anyhow::{Context, Result};
use handpose::synth::dataset::{SceneParams, ShapeParams, SynthParams, write_dataset};
use handpose::synth::sensor::SensorParams;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

/// Arguments of `synth`.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder (created): `Depth/`, `Labels/`, `<seq>.txt`, `manifest.json`.
    #[arg(long)]
    pub out: PathBuf,
    /// Number of sequences (each a new hand shape and background).
    #[arg(long, default_value_t = 4)]
    pub seqs: usize,
    /// Frames per sequence (30 fps).
    #[arg(long, default_value_t = 300)]
    pub frames: usize,
    /// Random seed; the same seed writes the same bytes.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Image size WIDTHxHEIGHT; ICVL's intrinsics are scaled to the width.
    #[arg(long, default_value = "320x240")]
    pub size: String,
    /// No sensor effects (noise, quantisation, edge dropout, holes).
    #[arg(long)]
    pub no_noise: bool,
    /// No wall or table behind the hand.
    #[arg(long)]
    pub no_background: bool,
    /// The mean hand in every sequence instead of varied shapes.
    #[arg(long)]
    pub mean_hand: bool,
    /// Nearest and farthest palm depth, mm, as NEAR,FAR.
    #[arg(long, default_value = "250,450")]
    pub depth_range: String,
    /// ICVL-like poses: the palm towards the camera, pitch and yaw within 30 degrees (the
    /// experiments' test and training poses; the default range also shows the back of the
    /// hand and turns it further).
    #[arg(long)]
    pub icvl_poses: bool,
}

fn pair<T: std::str::FromStr>(s: &str, sep: char, what: &str) -> Result<(T, T)> {
    let (a, b) = s
        .split_once(sep)
        .with_context(|| format!("{what} {s:?}: expected A{sep}B"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<T>()
            .ok()
            .with_context(|| format!("{what} {s:?}: {v:?} is not a number"))
    };
    Ok((p(a)?, p(b)?))
}

/// Runs `synth`.
pub fn run(a: Args) -> Result<()> {
    let (w, h): (u32, u32) = pair(&a.size, 'x', "--size")?;
    let mut params = SynthParams::icvl(a.seed, a.seqs, a.frames).with_size(w, h);
    if a.icvl_poses {
        params.pose = handpose_experiment::icvl_like_poses();
    }
    params.pose.depth_range_mm = pair(&a.depth_range, ',', "--depth-range")?;
    if a.no_noise {
        params.sensor = SensorParams::clean();
    }
    if a.no_background {
        params.scene = SceneParams::empty();
    }
    if a.mean_hand {
        params.shape = ShapeParams::mean_only();
    }
    let config = params.check()?;
    let total = (a.seqs * a.frames) as u64;
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} frames {per_sec} eta {eta}")
            .expect("a valid template"),
    );
    let start = std::time::Instant::now();
    let manifest = write_dataset(&a.out, &config, &|| bar.inc(1))?;
    bar.finish();
    let secs = start.elapsed().as_secs_f64();
    println!(
        "wrote {} frames in {} sequences to {} ({:.0} frames/s on {} threads)",
        manifest.total_frames,
        manifest.sequences.len(),
        a.out.display(),
        manifest.total_frames as f64 / secs,
        rayon::current_num_threads()
    );
    Ok(())
}
