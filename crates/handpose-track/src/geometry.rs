//! What the tracker derives from the hand model at one scale: the rest pose, the bones'
//! thickness and the ICVL joints as interpolations between bone centroids.

use crate::Result;
use handpose_fit::BODIES;
use handpose_model::{HandModel, HandPose};
use nalgebra::{Isometry3, Point3};

/// Geometry derived from the model at one scale.
pub(crate) struct ModelGeometry {
    pub(crate) model: HandModel,
    pub(crate) rest: [Isometry3<f32>; BODIES],
    pub(crate) rest_centroids: [Point3<f32>; BODIES],
    /// About half a bone's thickness: how far a volume centroid lies behind its visible surface.
    pub(crate) radius: [f32; BODIES],
    /// Each ICVL joint as `c_a + t·(c_b − c_a)` of two bone centroids, at rest.
    pub(crate) icvl_pairs: [(usize, usize, f32); 16],
}

impl ModelGeometry {
    pub(crate) fn new(model: HandModel) -> ModelGeometry {
        let rest = model.bone_poses(&HandPose::rest(Isometry3::identity()));
        let rest_centroids = model.bone_centroids(&rest);
        let radius = std::array::from_fn(|b| {
            let h = &model.bones[b].hull;
            let ext = |k: usize| {
                let (lo, hi) = h
                    .iter()
                    .fold((f32::MAX, f32::MIN), |(l, u), p| (l.min(p[k]), u.max(p[k])));
                hi - lo
            };
            0.25 * (ext(0) + ext(1)).min(60.0)
        });
        let joints = model.icvl_joints(&rest);
        let pair = |j: usize| -> (usize, usize) {
            match j {
                0 => (1, 8),
                1 => (2, 3),
                2 | 3 => (3, 4),
                _ => {
                    let f = (j - 1) / 3; // finger 1..=4
                    let b = 2 + 3 * f;
                    if (j - 1).is_multiple_of(3) {
                        (b, b + 1)
                    } else {
                        (b + 1, b + 2)
                    }
                }
            }
        };
        let icvl_pairs = std::array::from_fn(|j| {
            let (a, b) = pair(j);
            let (ca, cb) = (rest_centroids[a], rest_centroids[b]);
            let d = cb - ca;
            let t = (joints[j] - ca).dot(&d) / d.norm_squared().max(1e-6);
            (a, b, t)
        });
        ModelGeometry {
            model,
            rest,
            rest_centroids,
            radius,
            icvl_pairs,
        }
    }
}

/// `model` scaled by `s` along and across its bones (the model itself at 1).
pub(crate) fn scaled_model(model: &HandModel, s: f32) -> Result<HandModel> {
    if (s - 1.0).abs() < 1e-6 {
        return Ok(model.clone());
    }
    Ok(model.scaled(s, s)?)
}
