//! Synthetic sequences and their writing in the ICVL layout.
//!
//! A dataset is planned sequence by sequence (a hand shape, a background and a smooth pose
//! sequence, each from the sequence's own random stream), then every frame is rendered and
//! degraded independently from its own stream, so frames can be made in parallel and the bytes
//! written do not depend on the number of threads.
//!
//! Layout under `DIR`:
//! - `Depth/<seq>/image_NNNN.png`: 16-bit depth in mm (0 = no reading);
//! - `Labels/<seq>/image_NNNN.png`: 8-bit labels (bones 0..=16, 17 background, 255 no depth);
//! - `<seq>.txt`: one line a frame, `<seq>/image_NNNN.png` then ICVL's 16 joints as `u v d`;
//! - `manifest.json`: the parameters, intrinsics, frame counts and each sequence's hand.

use crate::hand::{HandRenderer, support_min};
use crate::sampler::{PoseLatent, PoseParams, PoseSampler, ValidPoseParams};
use crate::sensor::{Sensor, SensorParams, ValidSensorParams};
use crate::{Error, Plane, Result};
use handpose_depth::labels::{JointFrame, write_joint_file};
use handpose_depth::{DepthFrame, Intrinsics, LabelImage};
use handpose_model::{HandDimensions, HandModel, HandPose};
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How hand shapes vary between sequences.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShapeParams {
    /// Hand length range, mm (wrist crease to middle fingertip; adults about 165–215).
    pub length_mm: (f32, f32),
    /// Breadth as a fraction of length (the mean hand: 84 / 189 = 0.44).
    pub breadth_ratio: (f32, f32),
    /// Each digit's length factor is drawn uniformly within 1 ± this.
    pub finger_length_var: f32,
    /// Visible forearm length range, mm.
    pub forearm_mm: (f32, f32),
}

impl Default for ShapeParams {
    fn default() -> Self {
        ShapeParams {
            length_mm: (165.0, 210.0),
            breadth_ratio: (0.40, 0.48),
            finger_length_var: 0.06,
            forearm_mm: (120.0, 220.0),
        }
    }
}

impl ShapeParams {
    /// A hand the same for every sequence: the model's mean.
    pub fn mean_only() -> Self {
        let m = HandDimensions::MEAN;
        ShapeParams {
            length_mm: (m.length, m.length),
            breadth_ratio: (m.breadth / m.length, m.breadth / m.length),
            finger_length_var: 0.0,
            forearm_mm: (m.forearm_length, m.forearm_length),
        }
    }

    fn check(&self) -> Result<()> {
        for (name, (a, b), lo) in [
            ("shape.length_mm", self.length_mm, 50.0),
            ("shape.breadth_ratio", self.breadth_ratio, 0.1),
            ("shape.forearm_mm", self.forearm_mm, 10.0),
        ] {
            if !(a.is_finite() && b.is_finite() && a >= lo && b >= a) {
                return Err(Error::param(
                    name,
                    format!("({a}, {b}) must satisfy {lo} <= min <= max"),
                ));
            }
        }
        if !(0.0..0.5).contains(&self.finger_length_var) {
            return Err(Error::param(
                "shape.finger_length_var",
                format!("{} must be in [0, 0.5)", self.finger_length_var),
            ));
        }
        Ok(())
    }

    /// Draws one hand's dimensions.
    pub fn sample(&self, rng: &mut impl Rng) -> HandDimensions {
        let u = |rng: &mut Pcg64Mcg, (a, b): (f32, f32)| a + (b - a) * rng.random::<f32>();
        let mut r = Pcg64Mcg::seed_from_u64(rng.random());
        let length = u(&mut r, self.length_mm);
        let breadth = length * u(&mut r, self.breadth_ratio);
        let v = self.finger_length_var;
        let finger_lengths = std::array::from_fn(|_| u(&mut r, (1.0 - v, 1.0 + v)));
        HandDimensions {
            length,
            breadth,
            finger_lengths,
            forearm_length: u(&mut r, self.forearm_mm),
        }
    }
}

/// What is behind the hand, drawn per sequence.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneParams {
    /// How far the arm continues beyond the model's forearm, mm (0 = the forearm ends in
    /// mid-air). Real arms leave the hand's neighbourhood; see [`HandRenderer::with_arm`].
    #[serde(default = "default_arm_mm")]
    pub arm_mm: f32,
    /// Probability of a wall behind the hand.
    pub wall_prob: f32,
    /// Probability of a table under the hand (if there is no wall).
    pub table_prob: f32,
    /// Gap between the hand's farthest point over the sequence and the wall, mm.
    pub wall_gap_mm: (f32, f32),
    /// Largest tilt of the wall from facing the camera, degrees.
    pub wall_tilt_deg: f32,
    /// Gap between the hand's lowest point over the sequence and the table, mm.
    pub table_gap_mm: (f32, f32),
    /// Angle between the table's surface and the optical axis, degrees (0 = seen edge-on).
    pub table_slant_deg: (f32, f32),
}

fn default_arm_mm() -> f32 {
    250.0
}

impl Default for SceneParams {
    fn default() -> Self {
        SceneParams {
            arm_mm: default_arm_mm(),
            wall_prob: 0.45,
            table_prob: 0.35,
            wall_gap_mm: (80.0, 600.0),
            wall_tilt_deg: 30.0,
            table_gap_mm: (20.0, 150.0),
            table_slant_deg: (15.0, 60.0),
        }
    }
}

impl SceneParams {
    /// No background at all: only the hand has depth.
    pub fn empty() -> Self {
        SceneParams {
            wall_prob: 0.0,
            table_prob: 0.0,
            ..SceneParams::default()
        }
    }

    fn check(&self) -> Result<()> {
        if !(self.arm_mm.is_finite() && (0.0..=1000.0).contains(&self.arm_mm)) {
            return Err(Error::param(
                "scene.arm_mm",
                format!("{} must be in [0, 1000]", self.arm_mm),
            ));
        }
        for (name, v) in [
            ("scene.wall_prob", self.wall_prob),
            ("scene.table_prob", self.table_prob),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::param(name, format!("{v} must be in [0, 1]")));
            }
        }
        for (name, (a, b)) in [
            ("scene.wall_gap_mm", self.wall_gap_mm),
            ("scene.table_gap_mm", self.table_gap_mm),
        ] {
            if !(a.is_finite() && b.is_finite() && a >= 0.0 && b >= a) {
                return Err(Error::param(
                    name,
                    format!("({a}, {b}) must satisfy 0 <= min <= max"),
                ));
            }
        }
        let (s0, s1) = self.table_slant_deg;
        if !(0.0..=90.0).contains(&s0) || !(s0..=90.0).contains(&s1) {
            return Err(Error::param(
                "scene.table_slant_deg",
                format!("({s0}, {s1}) must satisfy 0 <= min <= max <= 90"),
            ));
        }
        if !(0.0..=80.0).contains(&self.wall_tilt_deg) {
            return Err(Error::param(
                "scene.wall_tilt_deg",
                format!("{} must be in [0, 80]", self.wall_tilt_deg),
            ));
        }
        Ok(())
    }
}

/// Unchecked parameters of a synthetic dataset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SynthParams {
    /// The seed everything is drawn from.
    pub seed: u64,
    /// Number of sequences.
    pub sequences: usize,
    /// Frames per sequence.
    pub frames: usize,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// The camera.
    pub intrinsics: Intrinsics,
    /// Poses and motion.
    pub pose: PoseParams,
    /// Hand shapes.
    pub shape: ShapeParams,
    /// Backgrounds.
    pub scene: SceneParams,
    /// Sensor realism.
    pub sensor: SensorParams,
}

impl SynthParams {
    /// ICVL-like data: 320×240 through ICVL's intrinsics, default poses, shapes, scenes and
    /// sensor.
    pub fn icvl(seed: u64, sequences: usize, frames: usize) -> Self {
        SynthParams {
            seed,
            sequences,
            frames,
            width: 320,
            height: 240,
            intrinsics: Intrinsics::ICVL,
            pose: PoseParams::default(),
            shape: ShapeParams::default(),
            scene: SceneParams::default(),
            sensor: SensorParams::default(),
        }
    }

    /// The same at another image size, with ICVL's intrinsics scaled to it (by width).
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.intrinsics = Intrinsics::ICVL.scaled(width as f32 / 320.0);
        self.intrinsics.cy = height as f32 * 0.5;
        self.width = width;
        self.height = height;
        self
    }

    /// Validates every value.
    pub fn check(self) -> Result<ValidSynthParams> {
        if self.sequences == 0 || self.frames == 0 {
            return Err(Error::param(
                "sequences/frames",
                format!(
                    "{} x {} frames: both must be >= 1",
                    self.sequences, self.frames
                ),
            ));
        }
        if self.frames > 9999 {
            return Err(Error::param(
                "frames",
                format!(
                    "{} frames: image_NNNN names allow at most 9999",
                    self.frames
                ),
            ));
        }
        if !(16..=4096).contains(&self.width) || !(16..=4096).contains(&self.height) {
            return Err(Error::param(
                "width/height",
                format!("{}x{} must be within 16..=4096", self.width, self.height),
            ));
        }
        let k = &self.intrinsics;
        if ![k.fx, k.fy, k.cx, k.cy].iter().all(|v| v.is_finite()) || k.fx <= 0.0 || k.fy <= 0.0 {
            return Err(Error::param("intrinsics", format!("{k:?} is not a camera")));
        }
        let pose = self.pose.check()?;
        self.shape.check()?;
        self.scene.check()?;
        let sensor = self.sensor.check()?;
        Ok(ValidSynthParams {
            params: self,
            pose,
            sensor,
        })
    }
}

/// Checked [`SynthParams`].
#[derive(Clone, Debug)]
pub struct ValidSynthParams {
    params: SynthParams,
    pose: ValidPoseParams,
    sensor: ValidSensorParams,
}

impl ValidSynthParams {
    /// The parameters.
    pub fn params(&self) -> &SynthParams {
        &self.params
    }
}

/// A seed per (seed, sequence, frame) triple. The triple's combination is older than
/// [`handpose_depth::seed::mix`] and stays as it is: every synthetic frame depends on it.
fn mix(seed: u64, a: u64, b: u64) -> u64 {
    handpose_depth::seed::finalise(
        seed ^ a.wrapping_mul(handpose_depth::seed::GOLDEN)
            ^ b.wrapping_mul(0xC2B2_AE3D_27D4_EB4F).rotate_left(29),
    )
}

/// One planned sequence: its hand, its background and its poses.
#[derive(Clone, Debug)]
pub struct SequencePlan {
    /// Name, also its folder: `synth_NNN`.
    pub name: String,
    /// The hand's dimensions.
    pub dimensions: HandDimensions,
    /// The hand model built from them.
    pub model: HandModel,
    /// The plane behind or under the hand (camera frame), if any.
    pub background: Option<Plane>,
    /// What the background is: "wall", "table" or "none".
    pub background_kind: &'static str,
    /// The pose of every frame.
    pub poses: Vec<HandPose>,
}

/// Plans sequence `index` of the dataset (deterministic for the seed).
pub fn plan_sequence(config: &ValidSynthParams, index: usize) -> Result<SequencePlan> {
    let p = &config.params;
    let mut rng = Pcg64Mcg::seed_from_u64(mix(p.seed, index as u64, u64::MAX));
    let dimensions = p.shape.sample(&mut rng);
    let model = HandModel::from_dimensions(&dimensions)?;
    let sampler = PoseSampler::for_camera(config.pose, &p.intrinsics, p.width, p.height);
    let latents: Vec<PoseLatent> = sampler.sample_sequence(&model, p.frames, &mut rng);
    let poses: Vec<HandPose> = latents.iter().map(|l| l.to_pose(&model)).collect();
    let arm = crate::hand::arm_hull(&model, p.scene.arm_mm)?;
    let bone_poses: Vec<[Isometry3<f32>; 17]> = poses.iter().map(|q| model.bone_poses(q)).collect();
    // The wall or table goes beyond the whole arm, not only the hand, so that it never cuts it.
    let reach = |n: &Vector3<f32>| {
        bone_poses
            .iter()
            .map(|bp| {
                let arm_min = arm.as_ref().map_or(f32::INFINITY, |a| {
                    support_min(std::slice::from_ref(a), bp, n)
                });
                support_min(&model.bones, bp, n).min(arm_min)
            })
            .fold(f32::INFINITY, f32::min)
    };
    let u = |rng: &mut Pcg64Mcg, (a, b): (f32, f32)| a + (b - a) * rng.random::<f32>();
    let draw = rng.random::<f32>();
    let s = &p.scene;
    let (background, background_kind) = if draw < s.wall_prob {
        // A wall facing the camera, tilted; `n` points from the wall towards the camera, and
        // the wall sits `gap` beyond the hand's farthest point along `-n`.
        let tilt = UnitQuaternion::from_euler_angles(
            (2.0 * rng.random::<f32>() - 1.0) * s.wall_tilt_deg.to_radians(),
            (2.0 * rng.random::<f32>() - 1.0) * s.wall_tilt_deg.to_radians(),
            0.0,
        );
        let n = tilt * Vector3::new(0.0, 0.0, -1.0);
        let gap = u(&mut rng, s.wall_gap_mm);
        let offset = reach(&n) - gap;
        (Some(Plane { normal: n, offset }), "wall")
    } else if draw < s.wall_prob + s.table_prob {
        // A table below the hand (image y points down), its surface slanted towards the
        // camera; `n` points up from the table (towards -y) and back towards the camera.
        let slant = u(&mut rng, s.table_slant_deg).to_radians();
        let n = Vector3::new(0.0, -slant.cos(), -slant.sin());
        let gap = u(&mut rng, s.table_gap_mm);
        let offset = reach(&n) - gap;
        (Some(Plane { normal: n, offset }), "table")
    } else {
        (None, "none")
    };
    Ok(SequencePlan {
        name: format!("synth_{index:03}"),
        dimensions,
        model,
        background,
        background_kind,
        poses,
    })
}

/// Renders frames of planned sequences with the sensor model, reusing its buffers.
#[derive(Clone, Debug)]
pub struct FrameMaker {
    renderer: HandRenderer,
    sensor: Sensor,
    seed: u64,
    max_range_mm: f32,
}

/// One synthetic frame.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthFrame {
    /// Depth in mm.
    pub depth: DepthFrame,
    /// Bone labels.
    pub labels: LabelImage,
    /// ICVL's 16 joints as `(u, v, d)`.
    pub joints_uvd: Vec<Point3<f32>>,
    /// The 17 bone poses (camera frame, mm).
    pub bone_poses: [Isometry3<f32>; 17],
}

impl FrameMaker {
    /// A frame maker for `config`, starting with `model`'s bone shapes.
    pub fn new(config: &ValidSynthParams, model: &HandModel) -> Result<FrameMaker> {
        let p = &config.params;
        Ok(FrameMaker {
            renderer: HandRenderer::new(model, p.intrinsics, p.width, p.height)?
                .with_arm(model, p.scene.arm_mm)?,
            sensor: Sensor::new(config.sensor.clone()),
            seed: p.seed,
            max_range_mm: p.sensor.max_range_mm,
        })
    }

    /// Renders frame `frame` of sequence `seq_index` (whose plan is `plan`, and whose model
    /// this maker must have been given with [`set_model`](Self::set_model)).
    pub fn make(&mut self, plan: &SequencePlan, seq_index: usize, frame: usize) -> SynthFrame {
        let r = self.renderer.renderer();
        let (w, h, k) = (r.width(), r.height(), *r.intrinsics());
        let mut depth = DepthFrame::empty(w, h, k);
        let mut labels = LabelImage::filled(w, h, crate::NO_DEPTH);
        let mut joints_uvd = Vec::with_capacity(16);
        let bone_poses = self.make_into(
            plan,
            seq_index,
            frame,
            &mut depth,
            &mut labels,
            &mut joints_uvd,
        );
        SynthFrame {
            depth,
            labels,
            joints_uvd,
            bone_poses,
        }
    }

    /// Like [`make`](Self::make) but writes depth and labels into caller-owned images (of the
    /// configured size) and the ICVL joints into `joints_uvd`, allocating nothing once they
    /// have their capacity; returns the bone poses.
    pub fn make_into(
        &mut self,
        plan: &SequencePlan,
        seq_index: usize,
        frame: usize,
        depth: &mut DepthFrame,
        labels: &mut LabelImage,
        joints_uvd: &mut Vec<Point3<f32>>,
    ) -> [Isometry3<f32>; 17] {
        let model = &plan.model;
        let bone_poses = model.bone_poses(&plan.poses[frame]);
        let k = *self.renderer.renderer().intrinsics();
        self.renderer.render_bone_poses(
            &bone_poses,
            plan.background.as_ref(),
            self.max_range_mm * 1.1,
        );
        let mut rng = Pcg64Mcg::seed_from_u64(mix(self.seed, seq_index as u64, frame as u64));
        let (d, l, width) = self.renderer.renderer_mut().buffers_mut();
        self.sensor.apply(d, l, width, &mut rng);
        self.renderer.renderer().write_to(depth, labels);
        depth.index = frame as u64;
        depth.timestamp_us = (frame as u64 * 1_000_000) / 30;
        joints_uvd.clear();
        joints_uvd.extend(
            model
                .icvl_joints(&bone_poses)
                .iter()
                .map(|j| k.xyz_to_uvd(j)),
        );
        bone_poses
    }

    /// Switches to another sequence's hand.
    pub fn set_model(&mut self, model: &HandModel) -> Result<()> {
        self.renderer.set_model(model)
    }
}

/// What `manifest.json` records about one sequence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SequenceRecord {
    /// Name and folder.
    pub name: String,
    /// Number of frames.
    pub frames: usize,
    /// The hand's dimensions.
    pub hand: HandDimensions,
    /// "wall", "table" or "none".
    pub background: String,
    /// The background plane `normal · p = offset` (camera frame, mm), if any.
    pub background_plane: Option<[f32; 4]>,
}

/// `manifest.json`: everything needed to know what a dataset is and to make it again.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// What wrote it.
    pub generator: String,
    /// The seed.
    pub seed: u64,
    /// All parameters.
    pub params: SynthParams,
    /// The camera (also inside `params`).
    pub intrinsics: Intrinsics,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Total frames.
    pub total_frames: usize,
    /// Label meanings: 0..=16 bones (project order), 17 background, 255 no depth.
    pub labels: Vec<String>,
    /// The joint files' format.
    pub joints: String,
    /// Each sequence.
    pub sequences: Vec<SequenceRecord>,
}

/// Writes the dataset of `config` under `dir` (see the module docs for the layout) and returns
/// its manifest. `progress` is called once per finished frame, from any thread.
pub fn write_dataset(
    dir: &Path,
    config: &ValidSynthParams,
    progress: &(dyn Fn() + Sync),
) -> Result<Manifest> {
    let p = &config.params;
    let mkdir = |d: &PathBuf| std::fs::create_dir_all(d).map_err(|e| Error::io(d, e));
    let mut records = Vec::with_capacity(p.sequences);
    for s in 0..p.sequences {
        let plan = plan_sequence(config, s)?;
        let depth_dir = dir.join("Depth").join(&plan.name);
        let label_dir = dir.join("Labels").join(&plan.name);
        mkdir(&depth_dir)?;
        mkdir(&label_dir)?;
        let joints: Vec<JointFrame> = (0..p.frames)
            .into_par_iter()
            .map_init(
                || FrameMaker::new(config, &plan.model),
                |maker, f| -> Result<JointFrame> {
                    let maker = maker
                        .as_mut()
                        .map_err(|e| Error::param("model", e.to_string()))?;
                    let fr = maker.make(&plan, s, f);
                    let file = format!("image_{f:04}.png");
                    handpose_depth::io::write_depth_png(depth_dir.join(&file), &fr.depth)?;
                    handpose_depth::io::write_label_png(label_dir.join(&file), &fr.labels)?;
                    progress();
                    Ok(JointFrame {
                        name: Some(format!("{}/{file}", plan.name)),
                        joints: fr.joints_uvd,
                    })
                },
            )
            .collect::<Result<Vec<_>>>()?;
        write_joint_file(dir.join(format!("{}.txt", plan.name)), &joints)?;
        records.push(SequenceRecord {
            name: plan.name.clone(),
            frames: p.frames,
            hand: plan.dimensions.clone(),
            background: plan.background_kind.to_string(),
            background_plane: plan
                .background
                .map(|b| [b.normal.x, b.normal.y, b.normal.z, b.offset]),
        });
    }
    let mut labels: Vec<String> = handpose_model::Bone::ALL
        .iter()
        .map(|b| format!("{}: {}", b.index(), b.name()))
        .collect();
    labels.push("17: background (wall, table)".into());
    labels.push("255: no depth".into());
    let manifest = Manifest {
        generator: format!("handpose-synth {}", env!("CARGO_PKG_VERSION")),
        seed: p.seed,
        params: p.clone(),
        intrinsics: p.intrinsics,
        width: p.width,
        height: p.height,
        total_frames: p.sequences * p.frames,
        labels,
        joints: "ICVL: <seq>/image_NNNN.png then 16 joints x (u v d), px px mm; palm; thumb \
                 root mid tip; index, middle, ring, pinky root mid tip"
            .into(),
        sequences: records,
    };
    let path = dir.join("manifest.json");
    let text = serde_json::to_string_pretty(&manifest).map_err(|error| Error::Json {
        path: path.clone(),
        error,
    })?;
    std::fs::write(&path, text).map_err(|e| Error::io(&path, e))?;
    Ok(manifest)
}

#[cfg(test)]
mod tests {
    use super::*;
    use handpose_depth::labels::read_joint_file;

    fn small(seed: u64) -> ValidSynthParams {
        SynthParams::icvl(seed, 2, 4)
            .with_size(160, 120)
            .check()
            .unwrap()
    }

    fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
        let mut out = Vec::new();
        let mut stack = vec![dir.to_path_buf()];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else {
                    out.push((
                        p.strip_prefix(dir).unwrap().to_path_buf(),
                        std::fs::read(&p).unwrap(),
                    ));
                }
            }
        }
        out.sort();
        out
    }

    #[test]
    fn the_same_seed_writes_identical_bytes_whatever_the_thread_count() {
        let a = tempfile::tempdir().unwrap();
        let b = tempfile::tempdir().unwrap();
        let c = tempfile::tempdir().unwrap();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        one.install(|| write_dataset(a.path(), &small(5), &|| {}))
            .unwrap();
        let three = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        three
            .install(|| write_dataset(b.path(), &small(5), &|| {}))
            .unwrap();
        write_dataset(c.path(), &small(6), &|| {}).unwrap();
        let (fa, fb, fc) = (files(a.path()), files(b.path()), files(c.path()));
        assert_eq!(fa.len(), 2 * 4 * 2 + 2 + 1);
        assert!(fa == fb, "thread count changed the output");
        assert!(fa != fc, "another seed gave the same dataset");
    }

    #[test]
    fn a_written_dataset_reads_back_through_handpose_depth() {
        let dir = tempfile::tempdir().unwrap();
        let cfg = small(11);
        let count = std::sync::atomic::AtomicUsize::new(0);
        let m = write_dataset(dir.path(), &cfg, &|| {
            count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
        assert_eq!(count.into_inner(), 8);
        assert_eq!(m.total_frames, 8);
        let k = cfg.params().intrinsics;
        for s in &m.sequences {
            let lines = read_joint_file(dir.path().join(format!("{}.txt", s.name)), 16).unwrap();
            assert_eq!(lines.len(), 4);
            for (f, line) in lines.iter().enumerate() {
                let name = line.name.as_deref().unwrap();
                assert_eq!(name, format!("{}/image_{f:04}.png", s.name));
                let d = handpose_depth::io::read_depth_png(dir.path().join("Depth").join(name), &k)
                    .unwrap();
                let l = handpose_depth::io::read_label_png(dir.path().join("Labels").join(name))
                    .unwrap();
                assert_eq!((d.width(), d.height()), (160, 120));
                // Labels agree with depth: no depth where 255, depth wherever a bone is.
                let mut hand = 0;
                for (&z, &lab) in d.depth().iter().zip(l.labels()) {
                    assert_eq!(z == 0, lab == crate::NO_DEPTH);
                    hand += (lab < crate::BACKGROUND) as usize;
                }
                assert!(hand > 100, "{name}: {hand} hand pixels");
                // The palm joint projects onto the image at a hand-like depth.
                let palm = line.joints[0];
                assert!((250.0 - 60.0..450.0 + 60.0).contains(&palm.z), "{palm:?}");
            }
        }
        let text = std::fs::read_to_string(dir.path().join("manifest.json")).unwrap();
        let back: Manifest = serde_json::from_str(&text).unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn the_background_never_cuts_through_the_hand() {
        let cfg = SynthParams::icvl(3, 12, 30).check().unwrap();
        for s in 0..12 {
            let plan = plan_sequence(&cfg, s).unwrap();
            let Some(bg) = plan.background else { continue };
            for pose in &plan.poses {
                let reach =
                    support_min(&plan.model.bones, &plan.model.bone_poses(pose), &bg.normal);
                assert!(reach > bg.offset, "{}: {reach} <= {}", plan.name, bg.offset);
            }
        }
    }

    #[test]
    fn bad_sizes_and_counts_are_errors() {
        assert!(SynthParams::icvl(0, 0, 5).check().is_err());
        assert!(SynthParams::icvl(0, 1, 5).with_size(8, 8).check().is_err());
        assert!(SynthParams::icvl(0, 1, 10_000).check().is_err());
    }
}
