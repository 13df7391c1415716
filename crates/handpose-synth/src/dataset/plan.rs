//! Planning a sequence: its hand, its background and its poses.

use super::ValidSynthParams;
use super::seed::mix;
use crate::hand::support_min;
use crate::sampler::{PoseLatent, PoseSampler};
use crate::{Plane, Result};
use handpose_model::{HandDimensions, HandModel, HandPose};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::SynthParams;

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
}
