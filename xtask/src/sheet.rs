//! `cargo xtask sheet`: a contact sheet of rendered depth and label images for varied poses.
//!
//! Rows alternate depth (nearer brighter) and labels (bone colours, shaded by depth). The
//! first row shows the hand facing the camera opening into a fist and the same seen from the
//! side, so that the direction in which the fingers bend can be checked by eye; the rest are
//! sampled poses with the default sensor model and backgrounds.

use anyhow::Result;
use handpose::depth::Intrinsics;
use handpose::model::{HandModel, HandPose};
use handpose::synth::dataset::{FrameMaker, SynthParams, plan_sequence};
use handpose::synth::hand::HandRenderer;
use handpose::synth::nearest::label_nyu_frame;
use handpose::synth::sampler::PoseLatent;
use handpose::synth::vis::{depth_to_rgb, grid, hand_depth_range, labels_to_rgb, mark};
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
    /// Also write the nearest-bone labelling of the real NYU test frame 1 here.
    #[arg(long, default_value = "docs/img/synth-nyu-labels.png")]
    pub nyu_out: PathBuf,
    /// The shared data folder (holds nyu/frames and nyu/groundtruth); by default
    /// `HANDPOSE_DATA`, else `shared/data` beside the checkout.
    #[arg(long, default_value_os_t = handpose_experiment::testdata::default_data_dir())]
    pub data: PathBuf,
}

/// The NYU frame's depth, its labelling and the labelling with the joints (white) and bone
/// centres (black) marked, cropped around the hand and enlarged 2x.
fn nyu_picture(a: &Args) -> Result<RgbImage> {
    let k = Intrinsics::NYU;
    let nyu = a.data.join("nyu");
    let frame = handpose::depth::io::read_nyu_png(nyu.join("frames/depth_1_0000001.png"), &k)?;
    let gt = handpose::depth::labels::read_joint_file(
        nyu.join("groundtruth/nyu_test_groundtruth_label.txt"),
        14,
    )?;
    let joints = &gt[0].joints;
    let (labels, skeleton) = label_nyu_frame(&frame, joints, &HandModel::mean())?;
    let (near, far) = hand_depth_range(&frame, &labels).unwrap_or((600.0, 1000.0));
    let depth = depth_to_rgb(&frame, near, far);
    let lab = labels_to_rgb(&labels, Some((&frame, near, far)));
    let mut marked = lab.clone();
    for j in joints {
        mark(&mut marked, j.x, j.y, [255, 255, 255]);
    }
    for c in &skeleton.centres {
        let uv = k.project(c);
        mark(&mut marked, uv.x, uv.y, [0, 0, 0]);
    }
    // Crop to the joints' box plus a margin.
    let (mut u0, mut u1, mut v0, mut v1) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
    for j in joints {
        u0 = u0.min(j.x);
        u1 = u1.max(j.x);
        v0 = v0.min(j.y);
        v1 = v1.max(j.y);
    }
    let m = 50.0;
    let x0 = (u0 - m).max(0.0) as u32;
    let y0 = (v0 - m).max(0.0) as u32;
    let w = ((u1 + m) as u32).min(frame.width() - 1) - x0;
    let h = ((v1 + m) as u32).min(frame.height() - 1) - y0;
    let crop = |img: &RgbImage| {
        let c = image::imageops::crop_imm(img, x0, y0, w, h).to_image();
        image::imageops::resize(&c, w * 2, h * 2, image::imageops::FilterType::Nearest)
    };
    Ok(grid(&[crop(&depth), crop(&lab), crop(&marked)], 3))
}

fn pair(d: &handpose::depth::DepthFrame, l: &handpose::depth::LabelImage) -> [RgbImage; 2] {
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
    let nyu = nyu_picture(&a)?;
    if let Some(dir) = a.nyu_out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    nyu.save(&a.nyu_out)?;
    println!("wrote {}", a.nyu_out.display());
    Ok(())
}
