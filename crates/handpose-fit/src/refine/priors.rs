//! Prior terms: what holds the pose where the data says little.
//!
//! - Temporal: every joint angle is drawn towards the previous frame's, much harder where its
//!   bone has no labelled points (an occluded finger keeps its curl instead of relaxing to
//!   some default).
//! - Coupling: a finger's DIP flexes with its PIP (about two thirds of it, the tendon's
//!   coupling), which the fingertips of a fist need since they are rarely seen.
//! - Joint limits are not a term: every step is clamped into them.

use super::dofs::{DofLayout, PoseParams};
use super::normal_equations::NormalEquations;
use handpose_model::{Bone, Finger, Joint};

/// Weights of the prior terms (mm of residual per radian).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PriorWeights {
    /// Towards the previous frame's angle, for joints whose bone has labelled points.
    pub temporal: f32,
    /// Towards the previous frame's angle, for joints whose bone has none.
    pub temporal_hidden: f32,
    /// DIP towards `dip_pip_ratio` × PIP.
    pub coupling: f32,
    /// The DIP : PIP flexion ratio of the coupling.
    pub dip_pip_ratio: f32,
}

/// Adds the prior residuals at `params` to `ne`. `counts[b]` is the number of labelled points
/// of bone `b`; `previous` the last frame's parameters, if any.
pub fn add_priors(
    ne: &mut NormalEquations,
    layout: &DofLayout,
    params: &PoseParams,
    previous: Option<&PoseParams>,
    counts: &[usize; Bone::COUNT],
    w: &PriorWeights,
) {
    if let Some(prev) = previous {
        for (i, d) in layout.joint_dofs().iter().enumerate() {
            let child = Joint::from_index(d.joint).expect("16 joints").child();
            // The joint is seen when its child or anything beyond it is.
            let seen = seen_beyond(child, counts);
            let weight = if seen { w.temporal } else { w.temporal_hidden };
            let e = params.angles[d.joint][d.axis] - prev.angles[d.joint][d.axis];
            let k = layout.dofs_offset() + i;
            ne.add_one(k, 1.0, e as f64, (weight * weight) as f64);
        }
    }
    for finger in &Finger::ALL[1..] {
        let [_, pip, dip] = finger.joints();
        let (Some(kp), Some(kd)) = (layout.index(pip, 0), layout.index(dip, 0)) else {
            continue;
        };
        let r = w.dip_pip_ratio;
        let e = params.angles[dip.index()][0] - r * params.angles[pip.index()][0];
        let weight = (w.coupling * w.coupling) as f64;
        ne.add(&[kp, kd], &[-r as f64, 1.0], e as f64, weight);
    }
}

/// Whether `bone` or a bone further out on its digit has labelled points.
fn seen_beyond(bone: Bone, counts: &[usize; Bone::COUNT]) -> bool {
    const SEEN: usize = 3;
    match (bone.finger(), bone.segment()) {
        (Some(f), Some(s)) => f.bones()[s..].iter().any(|b| counts[b.index()] >= SEEN),
        _ => counts[bone.index()] >= SEEN,
    }
}
