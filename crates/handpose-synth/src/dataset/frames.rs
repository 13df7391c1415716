//! Rendering and degrading the frames of planned sequences.

use super::seed::mix;
use super::{SequencePlan, ValidSynthParams};
use crate::Result;
use crate::hand::HandRenderer;
use crate::sensor::Sensor;
use handpose_depth::{DepthFrame, LabelImage};
use handpose_model::HandModel;
use nalgebra::{Isometry3, Point3};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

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
