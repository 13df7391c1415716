//! Rendering and degrading the frames of planned sequences.

use super::seed::mix;
use super::{SequencePlan, ValidSynthParams};
use crate::Result;
use crate::hand::HandRenderer;
use crate::sensor::Sensor;
use handpose_depth::{DepthFrame, Intrinsics, LabelImage};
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
    render_scale: u32,
    /// The written frames' size and camera.
    out: (u32, u32, Intrinsics),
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
        let s = p.render_scale;
        Ok(FrameMaker {
            renderer: HandRenderer::new(
                model,
                p.intrinsics.scaled(s as f32),
                p.width * s,
                p.height * s,
            )?
            .with_arm(model, p.scene.arm_mm)?,
            sensor: Sensor::new(config.sensor.clone()),
            seed: p.seed,
            max_range_mm: p.sensor.max_range_mm,
            render_scale: s,
            out: (p.width, p.height, p.intrinsics),
        })
    }

    /// Renders frame `frame` of sequence `seq_index` (whose plan is `plan`, and whose model
    /// this maker must have been given with [`set_model`](Self::set_model)).
    pub fn make(&mut self, plan: &SequencePlan, seq_index: usize, frame: usize) -> SynthFrame {
        let (w, h, k) = self.out;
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
        let k = self.out.2;
        let focal_px = self.renderer.renderer().intrinsics().fx;
        self.renderer.render_bone_poses(
            &bone_poses,
            plan.background.as_ref(),
            self.max_range_mm * 1.1,
        );
        let mut rng = Pcg64Mcg::seed_from_u64(mix(self.seed, seq_index as u64, frame as u64));
        let (d, l, width) = self.renderer.renderer_mut().buffers_mut();
        self.sensor.apply(d, l, width, focal_px, &mut rng);
        self.renderer
            .renderer()
            .write_decimated_to(depth, labels, self.render_scale);
        depth.intrinsics = k;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{SynthParams, plan_sequence};
    use crate::sensor::SensorParams;
    use crate::{BACKGROUND, NO_DEPTH};

    /// Frame 0 of an NYU-like sequence with a wall behind the hand and no random effects,
    /// with the Kinect's shadow or without it.
    fn nyu_frame(shadow: bool) -> SynthFrame {
        let mut p = SynthParams::nyu(3, 1, 1);
        p.scene.wall_prob = 1.0;
        p.sensor = SensorParams {
            shadow: if shadow {
                SensorParams::kinect_v1().shadow
            } else {
                None
            },
            ..SensorParams::clean()
        };
        let config = p.check().unwrap();
        let plan = plan_sequence(&config, 0).unwrap();
        FrameMaker::new(&config, &plan.model)
            .unwrap()
            .make(&plan, 0, 0)
    }

    #[test]
    fn an_nyu_frame_is_halved_and_its_shadows_lie_right_of_the_hand() {
        let (lit, dark) = (nyu_frame(false), nyu_frame(true));
        let (w, h) = (lit.depth.width() as usize, lit.depth.height() as usize);
        assert_eq!((w, h), (320, 240));
        assert!((lit.depth.intrinsics.fx - Intrinsics::NYU.fx / 2.0).abs() < 1e-3);
        // Pixels the shadow took: each should have a nearer surface a few pixels to its left
        // (the projector's side is the right, so nearer objects' shadows fall right of them).
        let (mut taken, mut nearer_left, mut nearer_right) = (0, 0, 0);
        let near = |row: usize, xs: &mut dyn Iterator<Item = usize>, z: u16| {
            xs.take(12).any(|x| {
                let n = lit.depth.depth()[row * w + x];
                n != 0 && n + 50 < z
            })
        };
        for y in 0..h {
            for x in 0..w {
                let (zl, zd) = (lit.depth.depth()[y * w + x], dark.depth.depth()[y * w + x]);
                if zl != 0 && zd == 0 {
                    taken += 1;
                    assert_eq!(dark.labels.labels()[y * w + x], NO_DEPTH);
                    nearer_left += near(y, &mut (0..x).rev(), zl) as usize;
                    nearer_right += near(y, &mut (x + 1..w), zl) as usize;
                }
                // The shadow only removes readings.
                assert!(zd == 0 || zd == zl);
            }
        }
        let hand = lit
            .labels
            .labels()
            .iter()
            .filter(|&&l| l < BACKGROUND)
            .count();
        assert!(taken > 50, "{taken} pixels shadowed of {hand} hand pixels");
        assert!(
            nearer_left as f64 > 0.9 * taken as f64 && (nearer_right as f64) < 0.2 * taken as f64,
            "{taken} shadowed: a nearer surface on the left for {nearer_left}, right {nearer_right}"
        );
    }
}
