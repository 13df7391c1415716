//! `cargo xtask synth`: writes a synthetic labelled dataset in the ICVL layout.

use crate::cli::Camera;
use anyhow::{Context, Result, bail};
use handpose::depth::{Intrinsics, YAxis};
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
    /// The camera whose data to make: its intrinsics, sensor model and working distances.
    /// `icvl` (time of flight, 320 × 240) and `msra` (the same kind of camera, MSRA's
    /// intrinsics) render at the written size; `nyu` (a Kinect v1: structured light with the
    /// projector's shadows, disparity steps), `sr305` and `bighand` (coded light: ragged edges,
    /// holes) at 640 × 480, written at 320 × 240 as the tracker halves those cameras' frames.
    #[arg(long, value_enum, default_value = "icvl")]
    pub camera: Camera,
    /// Image size WIDTHxHEIGHT (`--camera icvl` only; ICVL's intrinsics are scaled to the
    /// width). Default 320x240.
    #[arg(long)]
    pub size: Option<String>,
    /// No sensor effects (noise, quantisation, edge dropout, holes).
    #[arg(long)]
    pub no_noise: bool,
    /// No wall or table behind the hand.
    #[arg(long)]
    pub no_background: bool,
    /// The mean hand in every sequence instead of varied shapes.
    #[arg(long)]
    pub mean_hand: bool,
    /// Nearest and farthest palm depth, mm, as NEAR,FAR (default: the camera's: ICVL and
    /// MSRA 250,450; NYU 650,1050; SR305 300,600; BigHand 450,900).
    #[arg(long)]
    pub depth_range: Option<String>,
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
    let (seed, n, f) = (a.seed, a.seqs, a.frames);
    let mut params = match (a.camera, &a.size) {
        (Camera::Icvl, size) => {
            let (w, h): (u32, u32) = pair(size.as_deref().unwrap_or("320x240"), 'x', "--size")?;
            SynthParams::icvl(seed, n, f).with_size(w, h)
        }
        (camera, Some(_)) => bail!("--size is for --camera icvl only, not {camera:?}"),
        (Camera::Msra, None) => SynthParams {
            intrinsics: Intrinsics {
                y_axis: YAxis::Down,
                ..Intrinsics::MSRA
            },
            ..SynthParams::icvl(seed, n, f)
        },
        (Camera::Nyu, None) => SynthParams::nyu(seed, n, f),
        (Camera::Sr305, None) => SynthParams::sr305(seed, n, f),
        (Camera::Bighand, None) => SynthParams::bighand(seed, n, f),
    };
    let depth_range = params.pose.depth_range_mm;
    if a.icvl_poses {
        params.pose = handpose_experiment::icvl_like_poses();
    }
    params.pose.depth_range_mm = match &a.depth_range {
        Some(r) => pair(r, ',', "--depth-range")?,
        None => depth_range,
    };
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
