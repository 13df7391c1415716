//! What the tracker derives from the hand model at one scale: the rest pose, the bones'
//! thickness and the ICVL joints as interpolations between bone centroids.

use crate::Result;
use handpose_fit::BODIES;
use handpose_fit::refine::placement::Placement;
use handpose_model::{HandModel, HandPose};
use nalgebra::Isometry3;

/// Geometry derived from the model at one scale.
pub(crate) struct ModelGeometry {
    pub(crate) model: HandModel,
    /// The labels' centroids and the rest hand placed on them (shared with the refinement).
    pub(crate) placement: Placement,
    pub(crate) rest: [Isometry3<f32>; BODIES],
    /// About half a bone's thickness: how far a volume centroid lies behind its visible surface.
    pub(crate) radius: [f32; BODIES],
    /// Each ICVL joint as `c_a + t·(c_b − c_a)` of two bone centroids, at rest.
    pub(crate) icvl_pairs: [(usize, usize, f32); 16],
}

impl ModelGeometry {
    pub(crate) fn new(model: HandModel) -> ModelGeometry {
        let rest = model.bone_poses(&HandPose::rest(Isometry3::identity()));
        let placement = Placement::new(&model);
        let rest_centroids = *placement.rest_centroids();
        let radius = *placement.radius();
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
            placement,
            rest,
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
