//! The real NYU test frame 1 (Kinect v1, 640 × 480) against its 14 annotated joints, as issue
//! 14 measures a forest on real structured-light data:
//!
//! - what the forest gives the fit, per voxel, against the paper's labelling of the frame (each
//!   hand pixel the bone nearest to it, the bones placed from the annotated joints:
//!   [`label_nyu_frame`]);
//! - the tracker's mean error over NYU's 14 joints.
//!
//! The frame is halved to 320 × 240 first, as the tracker's NYU pipeline does (the synthetic
//! NYU-like training data of `SynthParams::nyu` are halved the same way), and its camera frame
//! keeps y down, so that a right hand stays a right hand.

use crate::{Confusion, Result, TrackerSetup};
use handpose_depth::io::read_nyu_png;
use handpose_depth::labels::read_joint_file;
use handpose_depth::{Dataset, DepthFrame, Intrinsics, LabelImage, YAxis};
use handpose_model::Bone;
use handpose_synth::HandRenderer;
use handpose_synth::nearest::{NearestParams, Skeleton, label_by_nearest_bone, label_nyu_frame};
use handpose_synth::sensor::{Sensor, SensorParams};
use handpose_track::{Method, Status};
use nalgebra::Point3;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::path::Path;

/// The frame, in the data folder.
pub const NYU_FRAME: &str = "nyu/frames/depth_1_0000001.png";
/// Its ground truth: line 1 of NYU's test annotations (14 joints, `u v d`).
pub const NYU_TRUTH: &str = "nyu/groundtruth/nyu_test_groundtruth_label.txt";
/// Issue 14's aims on this frame: per-voxel accuracy and mean joint error (mm).
pub const GOAL_ACCURACY: f64 = 0.5;
/// See [`GOAL_ACCURACY`].
pub const GOAL_JOINT_ERROR_MM: f32 = 25.0;

/// The real frame, halved, with its nearest-bone labels and its joints (camera frame, y down).
#[derive(Clone, Debug)]
pub struct NyuFrame {
    /// Depth, 320 × 240.
    pub depth: DepthFrame,
    /// The paper's labelling at the same pixels.
    pub labels: LabelImage,
    /// NYU's 14 evaluation joints, mm.
    pub joints: Vec<Point3<f32>>,
}

impl NyuFrame {
    /// Reads the frame and its first ground-truth line from `data` (the data folder).
    pub fn load(data: &Path) -> Result<NyuFrame> {
        // The annotation's (u, v, d) are NYU's own, y up; the labelling works in them.
        let k = Intrinsics::NYU;
        let full = read_nyu_png(data.join(NYU_FRAME), &k)?;
        let truth_path = data.join(NYU_TRUTH);
        let first = read_joint_file(&truth_path, 14)?
            .into_iter()
            .next()
            .ok_or_else(|| crate::Error::Dataset {
                path: truth_path,
                message: "no ground-truth line".into(),
            })?;
        let (labels, _) =
            label_nyu_frame(&full, &first.joints, &handpose_model::HandModel::mean())?;
        let down = Intrinsics {
            y_axis: YAxis::Down,
            ..k
        };
        let joints = first.joints.iter().map(|j| down.uvd_to_xyz(j)).collect();
        let mut depth = full.downsampled(2);
        depth.intrinsics = down.scaled(0.5);
        Ok(NyuFrame {
            depth,
            labels: decimate(&labels, 2),
            joints,
        })
    }
}

/// Every `f`-th label of every `f`-th row: the pixels `DepthFrame::downsampled` keeps.
fn decimate(l: &LabelImage, f: u32) -> LabelImage {
    let (w, h) = (l.width() / f, l.height() / f);
    let mut out = LabelImage::filled(w, h, LabelImage::NONE);
    for y in 0..h {
        for x in 0..w {
            let v = l
                .get((x * f) as i32, (y * f) as i32)
                .unwrap_or(LabelImage::NONE);
            out.labels_mut()[(y * w + x) as usize] = v;
        }
    }
    out
}

impl NyuFrame {
    /// The frame's synthetic twin: `model` at `bone_poses` (camera frame, y down) rendered
    /// through NYU's camera at 640 × 480 with the Kinect v1 model
    /// ([`SensorParams::kinect_v1`], no background), halved, with its rendered labels and
    /// `model`'s NYU joints. It has the real frame's pose and hand; what differs is only how
    /// a rendered hand looks, so a forest that labels the twin much better than the real frame
    /// fails on appearance, not on the pose.
    pub fn synthetic_twin(
        &self,
        model: &handpose_model::HandModel,
        bone_poses: &[nalgebra::Isometry3<f32>; 17],
        seed: u64,
    ) -> Result<NyuFrame> {
        let k = self.depth.intrinsics.scaled(2.0);
        let (w, h) = (self.depth.width() * 2, self.depth.height() * 2);
        let mut r = HandRenderer::new(model, k, w, h)?.with_arm(model, 200.0)?;
        let sensor = SensorParams::kinect_v1();
        r.render_bone_poses(bone_poses, None, sensor.max_range_mm * 1.1);
        let mut s = Sensor::new(sensor.check()?);
        let (d, l, width) = r.renderer_mut().buffers_mut();
        s.apply(d, l, width, k.fx, &mut Pcg64Mcg::seed_from_u64(seed));
        let mut depth = DepthFrame::empty(self.depth.width(), self.depth.height(), k);
        let mut labels =
            LabelImage::filled(self.depth.width(), self.depth.height(), LabelImage::NONE);
        r.renderer().write_decimated_to(&mut depth, &mut labels, 2);
        depth.intrinsics = self.depth.intrinsics;
        Ok(NyuFrame {
            depth,
            labels,
            joints: model.benchmark_joints(bone_poses, Dataset::Nyu),
        })
    }
}

/// What one run on the frame measured.
#[derive(Clone, Debug)]
pub struct NyuFrameReport {
    /// The estimator.
    pub method: Method,
    /// The forest's label of each voxel the fit was given against the labelling at its pixel
    /// (18 classes: the bones, then anything else).
    pub voxels: Confusion,
    /// Distance of each of NYU's 14 joints from the truth, mm, or `None` if no hand was found.
    pub joint_errors_mm: Option<Vec<f32>>,
    /// The same voxels labelled by the fitted hand instead of the forest: the bone nearest to
    /// each, the bones placed from the fit's own 14 NYU joints as the truth's are from the
    /// annotation. It says how much of the forest's shortfall the labelling's convention (not
    /// the forest) explains: a forest as good as the fit's geometry would score this.
    pub fitted: Confusion,
    /// The forest's label of each voxel at the pixel it projects to (for pictures; the frame's
    /// size, [`LabelImage::NONE`] elsewhere).
    pub voxel_labels: LabelImage,
    /// The fitted hand and its bone poses (camera frame), if a hand was found.
    pub fitted_hand: Option<(handpose_model::HandModel, [nalgebra::Isometry3<f32>; 17])>,
}

impl NyuFrameReport {
    /// The mean joint error, mm.
    pub fn mean_joint_error_mm(&self) -> Option<f32> {
        self.joint_errors_mm
            .as_ref()
            .map(|e| e.iter().sum::<f32>() / e.len().max(1) as f32)
    }

    /// Whether both of issue 14's aims are met.
    pub fn meets_goal(&self) -> bool {
        self.voxels.overall() >= GOAL_ACCURACY
            && self
                .mean_joint_error_mm()
                .is_some_and(|e| e <= GOAL_JOINT_ERROR_MM)
    }
}

/// Tracks the still frame `frames` times with a fresh tracker of `setup` running `method` (a
/// still frame lets the fit settle as it would over a steady hand) and measures the last.
pub fn run_nyu_frame(
    setup: &TrackerSetup,
    method: Method,
    frame: &NyuFrame,
    frames: usize,
) -> Result<NyuFrameReport> {
    if setup.oracle {
        return Err(crate::Error::NoLabels);
    }
    let mut tracker = setup.tracker(method)?;
    let mut hand = tracker.track(&frame.depth)?;
    for _ in 1..frames {
        hand = tracker.track(&frame.depth)?;
    }
    let mut voxels = Confusion::new(Bone::COUNT + 1);
    let mut fitted = Confusion::new(Bone::COUNT + 1);
    let k = &frame.depth.intrinsics;
    let mut voxel_labels =
        LabelImage::filled(frame.depth.width(), frame.depth.height(), LabelImage::NONE);
    let joints = (hand.status != Status::NoHand).then(|| {
        let w = voxel_labels.width() as i32;
        for (p, &l) in tracker.last_points().iter().zip(tracker.last_labels()) {
            let uv = k.project(p);
            let (x, y) = (uv.x.round() as i32, uv.y.round() as i32);
            if voxel_labels.get(x, y).is_some() {
                voxel_labels.labels_mut()[(y * w + x) as usize] = l;
            }
        }
        voxels.add_voxels(
            tracker.last_points(),
            tracker.last_labels(),
            &frame.labels,
            &frame.depth.intrinsics,
        );
        tracker
            .model()
            .benchmark_joints(&hand.bone_poses, Dataset::Nyu)
    });
    if let Some(joints) = &joints {
        let skeleton = Skeleton::from_nyu(joints, tracker.model())?;
        let cfg = NearestParams::default().check()?;
        let own = label_by_nearest_bone(&frame.depth, &skeleton, None, &cfg)?;
        let labels: Vec<u8> = tracker
            .last_points()
            .iter()
            .map(|p| {
                let uv = k.project(p);
                own.get(uv.x.round() as i32, uv.y.round() as i32)
                    .unwrap_or(LabelImage::NONE)
            })
            .collect();
        fitted.add_voxels(tracker.last_points(), &labels, &frame.labels, k);
    }
    let joint_errors_mm = joints.map(|j| {
        j.iter()
            .zip(&frame.joints)
            .map(|(a, b)| (a - b).norm())
            .collect()
    });
    Ok(NyuFrameReport {
        method,
        voxels,
        fitted,
        joint_errors_mm,
        voxel_labels,
        fitted_hand: (hand.status != Status::NoHand)
            .then(|| (tracker.model().clone(), hand.bone_poses)),
    })
}
