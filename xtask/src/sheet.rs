//! `cargo xtask sheet`: a contact sheet of rendered depth and label images for varied poses.
//!
//! Rows alternate depth (nearer brighter) and labels (bone colours, shaded by depth). The
//! first row shows the hand facing the camera opening into a fist and the same seen from the
//! side, so that the direction in which the fingers bend can be checked by eye; the rest are
//! sampled poses with the default sensor model and backgrounds.

use anyhow::Result;
use handpose_depth::Intrinsics;
use handpose_model::{HandModel, HandPose};
use handpose_synth::dataset::{FrameMaker, SynthParams, plan_sequence};
use handpose_synth::hand::HandRenderer;
use handpose_synth::sampler::PoseLatent;
use handpose_synth::vis::{depth_to_rgb, grid, hand_depth_range, labels_to_rgb};
use image::RgbImage;
use nalgebra::{Point3, UnitQuaternion, Vector3};
use std::path::PathBuf;

/// Arguments of `sheet`.
#[derive(clap::Args)]
pub struct Args {
    /// The PNG to write.
    #[arg(long, default_value = "docs/img/synth-sheet.png")]
    pub out: PathBuf,
    /// Random seed of the sampled poses.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Number of sampled poses (after the fixed first row).
    #[arg(long, default_value_t = 16)]
    pub poses: usize,
}

fn pair(d: &handpose_depth::DepthFrame, l: &handpose_depth::LabelImage) -> [RgbImage; 2] {
    let (near, far) = hand_depth_range(d, l).unwrap_or((200.0, 700.0));
    [
        depth_to_rgb(d, near, far),
        labels_to_rgb(l, Some((d, near, far))),
    ]
}

/// Runs `sheet`.
pub fn run(a: Args) -> Result<()> {
    let k = Intrinsics::ICVL;
    let model = HandModel::mean();
    let mut r = HandRenderer::new(&model, k, 320, 240)?;
    let mut tiles: Vec<RgbImage> = Vec::new();
    // Fixed row: palm to the camera with curl 0 and 0.7, and the 0.7 curl seen from the side
    // (thumb towards the camera), where flexion must bend the fingers towards the palm.
    let base = PoseLatent {
        curl: [0.0; 4],
        mcp_share: 1.0,
        spread: 0.6,
        thumb_cmc: [0.5, 0.5],
        thumb_curl: 0.2,
        wrist: [0.5, 0.5],
        rotation: HandPose::facing_camera_rotation(),
        palm_centre: Point3::new(0.0, 0.0, 380.0),
    };
    let side = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 80f32.to_radians())
        * HandPose::facing_camera_rotation();
    for (curl, rot) in [
        (0.0, base.rotation),
        (0.7, base.rotation),
        (0.0, side),
        (0.7, side),
    ] {
        let mut lat = base;
        lat.curl = [curl; 4];
        lat.rotation = rot;
        let pose = lat.to_pose(&model);
        r.render_bone_poses(&model.bone_poses(&pose), None, 2000.0);
        let (d, l) = r.renderer().to_images();
        tiles.extend(pair(&d, &l));
    }
    // Sampled poses with sensor effects, backgrounds and varied hands: one frame from each of
    // several sequences.
    let cfg = SynthParams::icvl(a.seed, a.poses, 60).check()?;
    for s in 0..a.poses {
        let plan = plan_sequence(&cfg, s)?;
        let mut maker = FrameMaker::new(&cfg, &plan.model)?;
        let f = maker.make(&plan, s, 59);
        tiles.extend(pair(&f.depth, &f.labels));
    }
    if let Some(dir) = a.out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    grid(&tiles, 8).save(&a.out)?;
    println!("wrote {} ({} renders)", a.out.display(), tiles.len() / 2);
    Ok(())
}
