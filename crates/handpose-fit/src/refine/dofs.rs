//! The pose as a parameter vector: the palm's rigid motion and every joint axis the model's
//! limits leave free.

use super::label_motion::LabelMotion;
use handpose_model::{Bone, HandModel, HandPose, Joint, JointAngles};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// Parameters of the palm's rigid motion: translation x y z, then rotation about x y z.
pub const ROOT_DOFS: usize = 6;
/// At most every axis of every joint, and the hand's scale.
pub const MAX_DOFS: usize = ROOT_DOFS + 3 * Joint::COUNT + 1;
/// An axis whose range is narrower than this (rad) is locked: twist everywhere, abduction of
/// the interphalangeal joints.
const LOCKED: f32 = 1e-3;

/// One free joint axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JointDof {
    /// The joint.
    pub joint: usize,
    /// 0 flexion, 1 abduction, 2 twist.
    pub axis: usize,
}

/// Which parameters exist for a model and which of them move each bone.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DofLayout {
    joint_dofs: Vec<JointDof>,
    /// Parameter index of each joint axis, `None` when locked.
    index: [[Option<usize>; 3]; Joint::COUNT],
    /// For each bone, the parameters that move it: the root's six, then its chain's joints.
    moving: [Vec<usize>; Bone::COUNT],
}

impl DofLayout {
    /// The layout of `model`: an axis is free when its limits allow more than a milliradian.
    pub fn new(model: &HandModel) -> DofLayout {
        let mut joint_dofs = Vec::new();
        let mut index = [[None; 3]; Joint::COUNT];
        for (j, (spec, slots)) in model.joints.iter().zip(index.iter_mut()).enumerate() {
            for (axis, slot) in slots.iter_mut().enumerate() {
                if spec.limits.max[axis] - spec.limits.min[axis] > LOCKED {
                    *slot = Some(ROOT_DOFS + joint_dofs.len());
                    joint_dofs.push(JointDof { joint: j, axis });
                }
            }
        }
        // The pose's root is the palm: the forearm hangs from it through the wrist, every
        // other bone through the joints of its chain up to (not including) the wrist.
        let moving = std::array::from_fn(|b| {
            let mut v: Vec<usize> = (0..ROOT_DOFS).collect();
            let bone = Bone::from_index(b).expect("17 bones");
            if bone == Bone::Forearm {
                v.extend(index[Joint::Wrist.index()].iter().flatten());
            } else {
                let mut bone = bone;
                while let Some(j) = bone.parent_joint().filter(|&j| j != Joint::Wrist) {
                    v.extend(index[j.index()].iter().flatten());
                    bone = j.parent();
                }
            }
            v.sort_unstable();
            // Every residual depends on the scale (the last parameter).
            v.push(ROOT_DOFS + joint_dofs.len());
            v
        });
        DofLayout {
            joint_dofs,
            index,
            moving,
        }
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        ROOT_DOFS + self.joint_dofs.len() + 1
    }

    /// The parameter of the hand's log scale (the last).
    pub fn scale_index(&self) -> usize {
        ROOT_DOFS + self.joint_dofs.len()
    }

    /// Never empty: the root's six are always there.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Index of the first joint parameter (after the root's six).
    pub fn dofs_offset(&self) -> usize {
        ROOT_DOFS
    }

    /// The free joint axes, in parameter order after the root's six.
    pub fn joint_dofs(&self) -> &[JointDof] {
        &self.joint_dofs
    }

    /// The parameter of `joint`'s `axis`, if free.
    pub fn index(&self, joint: Joint, axis: usize) -> Option<usize> {
        self.index[joint.index()][axis]
    }

    /// The parameters that move `bone`, ascending; the scale's is the last.
    pub fn moving(&self, bone: usize) -> &[usize] {
        &self.moving[bone]
    }
}

/// A pose in parameter form: the palm's isometry and every joint's three angles, for the model
/// at unit scale, and the hand's scale.
///
/// The scale acts about the camera's centre: the hand of the model scaled by `s` at a pose
/// whose palm sits at `s·t` looks exactly like the unit model at `t` seen in a cloud shrunk
/// by `1/s`, and projects to the same pixels. So the model never changes; the observation is
/// divided by the scale, and the scale is one more parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseParams {
    /// The palm's pose in the shrunk (unit-model) space.
    pub root: Isometry3<f32>,
    /// `[flex, abd, twist]` per joint, radians.
    pub angles: [[f32; 3]; Joint::COUNT],
    /// Natural logarithm of the hand's scale relative to the model.
    pub log_scale: f32,
}

impl PoseParams {
    /// The parameters of `pose`, a pose of the model scaled by `scale` in the camera's space
    /// (angles read back per axis, clamped into the limits).
    pub fn from_pose(model: &HandModel, pose: &HandPose, scale: f32) -> PoseParams {
        let mut p = PoseParams {
            root: Isometry3::from_parts(
                Translation3::from(pose.root.translation.vector / scale),
                pose.root.rotation,
            ),
            log_scale: scale.ln(),
            angles: pose
                .joints
                .map(|q| JointAngles::from_rotation(&q).to_array()),
        };
        p.clamp(model);
        p
    }

    /// The hand's scale.
    pub fn scale(&self) -> f32 {
        self.log_scale.exp()
    }

    /// The pose in the shrunk space, for the unit model.
    pub fn to_pose(&self) -> HandPose {
        HandPose {
            root: self.root,
            joints: self
                .angles
                .map(|a| JointAngles::from_array(a).to_rotation()),
        }
    }

    /// These parameters with the whole hand moved by `m` (camera space, mm): world points
    /// are the scale times the unit model's, so `x ↦ R·(x − from) + to` acts on the palm's
    /// pose in the shrunk space as a turn by `R` and a shift by `(to − R·from) / scale`.
    pub fn carried(&self, m: &LabelMotion) -> PoseParams {
        let r = m.rotation;
        let t = r * self.root.translation.vector + (m.to.coords - r * m.from.coords) / self.scale();
        // The turn comes from an SVD in f32, orthonormal only to about 1e-4, and frame after
        // frame its error would build up in the palm's quaternion: it is renormalised.
        let mut rotation = UnitQuaternion::from_rotation_matrix(&r) * self.root.rotation;
        rotation.renormalize();
        PoseParams {
            root: Isometry3::from_parts(Translation3::from(t), rotation),
            ..self.clone()
        }
    }

    /// These parameters moved on by `fraction` of the motion from `before` to them (palm
    /// translation and rotation, every angle), clamped into the limits.
    pub fn extrapolated(
        &self,
        before: &PoseParams,
        fraction: f32,
        model: &HandModel,
    ) -> PoseParams {
        // The palm turns about its own origin, which moves on by its own displacement.
        let turn = self.root.rotation * before.root.rotation.inverse();
        let rotation = UnitQuaternion::identity().slerp(&turn, fraction) * self.root.rotation;
        let origin = self.root.translation.vector;
        let translation = origin + (origin - before.root.translation.vector) * fraction;
        let mut out = PoseParams {
            root: Isometry3::from_parts(Translation3::from(translation), rotation),
            log_scale: self.log_scale,
            angles: std::array::from_fn(|j| {
                std::array::from_fn(|k| {
                    self.angles[j][k] + fraction * (self.angles[j][k] - before.angles[j][k])
                })
            }),
        };
        out.clamp(model);
        out
    }

    /// Every angle into its joint's limits.
    pub fn clamp(&mut self, model: &HandModel) {
        for (a, spec) in self.angles.iter_mut().zip(&model.joints) {
            for (k, x) in a.iter_mut().enumerate() {
                *x = x.clamp(spec.limits.min[k], spec.limits.max[k]);
            }
        }
    }

    /// Applies a step `delta` (root translation, root rotation about the palm's origin as a
    /// rotation vector, the joint axes in layout order, the log scale) and clamps into the
    /// limits and into `scale_range`.
    pub fn apply(
        &mut self,
        layout: &DofLayout,
        delta: &[f64],
        model: &HandModel,
        scale_range: (f32, f32),
    ) {
        let t = Vector3::new(delta[0], delta[1], delta[2]).cast::<f32>();
        let w = Vector3::new(delta[3], delta[4], delta[5]).cast::<f32>();
        let rotation = UnitQuaternion::from_scaled_axis(w) * self.root.rotation;
        self.root = Isometry3::from_parts(
            Translation3::from(self.root.translation.vector + t),
            rotation,
        );
        for (i, d) in layout.joint_dofs().iter().enumerate() {
            self.angles[d.joint][d.axis] += delta[ROOT_DOFS + i] as f32;
        }
        let (lo, hi) = scale_range;
        self.log_scale =
            (self.log_scale + delta[layout.scale_index()] as f32).clamp(lo.ln(), hi.ln());
        self.clamp(model);
    }
}
