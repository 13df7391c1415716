//! Analytic derivatives of the forward kinematics: how a point riding on a bone moves when one
//! parameter changes.
//!
//! Every joint parameter turns the bones it moves about one world axis through one world point
//! (the joint centre), so `dp/dθ = axis × (p − centre)`; the root's translation moves every
//! point by the unit vector, its rotation turns it about the palm's origin.

use super::dofs::{DofLayout, PoseParams, ROOT_DOFS};
use super::surface::{Frame, frames};
use handpose_model::{Bone, HandModel, Joint};
use nalgebra::{Isometry3, Point3, Quaternion, Vector3};

/// The bone poses of the current parameters and each parameter's world axis and centre.
#[derive(Clone, Debug)]
pub struct Kinematics {
    /// World pose of each bone.
    pub poses: [Isometry3<f32>; Bone::COUNT],
    /// The same with rotation matrices, for the surface matches.
    pub frames: [Frame; Bone::COUNT],
    /// World rotation axis of each joint parameter (zero for the root's six).
    axis: Vec<Vector3<f32>>,
    /// World point each joint parameter turns about.
    centre: Vec<Point3<f32>>,
}

impl Kinematics {
    /// Room for `layout`'s parameters.
    pub fn new(layout: &DofLayout) -> Kinematics {
        Kinematics {
            poses: [Isometry3::identity(); Bone::COUNT],
            frames: [Frame::identity(); Bone::COUNT],
            axis: vec![Vector3::zeros(); layout.len()],
            centre: vec![Point3::origin(); layout.len()],
        }
    }

    /// Forward kinematics of `params` and the derivative axes at that pose.
    pub fn update(&mut self, model: &HandModel, layout: &DofLayout, params: &PoseParams) {
        let pose = params.to_pose();
        model.bone_poses_into(&pose, &mut self.poses);
        self.frames = frames(&self.poses);
        for (i, d) in layout.joint_dofs().iter().enumerate() {
            let spec = &model.joints[d.joint];
            let omega = angular_rate(params.angles[d.joint], d.axis);
            let (axis, centre) = if d.joint == Joint::Wrist.index() {
                // The forearm hangs from the palm through the inverse of the wrist's rotation:
                // turning the wrist turns the forearm the other way, about the wrist centre.
                let palm = &self.poses[Bone::Palm.index()];
                let q = pose.joints[d.joint];
                (
                    palm.rotation * (q.inverse() * -omega),
                    palm * spec.anchor_child,
                )
            } else {
                let parent = &self.poses[spec.parent];
                (
                    parent.rotation * (spec.frame * omega),
                    parent * spec.anchor_parent,
                )
            };
            self.axis[ROOT_DOFS + i] = axis;
            self.centre[ROOT_DOFS + i] = centre;
        }
    }

    /// The palm frame's origin, about which the root's rotation parameters turn.
    pub fn root_origin(&self) -> Point3<f32> {
        Point3::from(self.poses[Bone::Palm.index()].translation.vector)
    }

    /// Parameter `k`'s twist `(a, c × a, s)`: its world axis `a` through centre `c` (a
    /// translation's `a` is 0 and its direction takes the second place), `s` 1 for the scale
    /// and 0 otherwise; `n · dp/dθ` is its dot product with `(p × n, n, rate)`.
    pub fn twist(&self, layout: &DofLayout, k: usize) -> [f64; 7] {
        let (a, c, s) = match k {
            _ if k == layout.scale_index() => (Vector3::zeros(), Vector3::zeros(), 1.0),
            0..=2 => {
                let mut t = [0.0; 7];
                t[3 + k] = 1.0;
                return t;
            }
            3..=5 => (Vector3::ith(k - 3, 1.0), self.root_origin().coords, 0.0),
            _ => (self.axis[k], self.centre[k].coords, 0.0),
        };
        // In f64: the centres lie 400 mm from the camera, and the moments' digits cancel
        // against the points' in the products.
        let (a, c) = (a.cast::<f64>(), c.cast::<f64>());
        let m = c.cross(&a);
        [a.x, a.y, a.z, m.x, m.y, m.z, s]
    }

    /// `n · dp/dθ` for every parameter that moves `bone`, for a point `p` on it, written into
    /// `row` in the order of `layout.moving(bone)`; the scale's slot (the last) gets
    /// `scale_rate`, the residual's derivative by the log scale, which the caller knows (the
    /// model does not move with the scale, the shrunk observation does).
    pub fn row(
        &self,
        layout: &DofLayout,
        bone: usize,
        p: &Point3<f32>,
        n: &Vector3<f32>,
        scale_rate: f32,
        row: &mut [f64],
    ) {
        let scale = layout.scale_index();
        let arm = p - self.root_origin();
        for (slot, &k) in row.iter_mut().zip(layout.moving(bone)) {
            let v = match k {
                _ if k == scale => scale_rate,
                0..=2 => n[k],
                3..=5 => {
                    let mut e = Vector3::zeros();
                    e[k - 3] = 1.0;
                    n.dot(&e.cross(&arm))
                }
                _ => n.dot(&self.axis[k].cross(&(p - self.centre[k]))),
            };
            *slot = v as f64;
        }
    }
}

/// The angular velocity, in the joint frame, of `JointAngles::to_rotation` as angle `axis`
/// changes: `2·vec(q̇ q*)` for `q = Q/|Q|`, `Q = (1, tan(a₀/2), tan(a₁/2), tan(a₂/2))`.
fn angular_rate(angles: [f32; 3], axis: usize) -> Vector3<f32> {
    let t = angles.map(|a| (0.5 * a as f64).tan());
    let big_q = Quaternion::new(1.0, t[0], t[1], t[2]);
    let mut dq = [0.0f64; 3];
    dq[axis] = 0.5 * (1.0 + t[axis] * t[axis]);
    let big_dq = Quaternion::new(0.0, dq[0], dq[1], dq[2]);
    let norm = big_q.norm();
    let q = big_q / norm;
    let q_dot = big_dq / norm - big_q * (big_q.dot(&big_dq) / (norm * norm * norm));
    let w = (q_dot * q.conjugate()) * 2.0;
    Vector3::new(w.i, w.j, w.k).cast::<f32>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::refine::dofs::MAX_DOFS;
    use handpose_model::{HandPose, JointAngles};

    /// The analytic rows agree with finite differences of the forward kinematics for every
    /// parameter, at a bent pose (so the two-axis joints are off their zero).
    #[test]
    fn rows_match_finite_differences() {
        let model = HandModel::mean();
        let layout = DofLayout::new(&model);
        let mut pose = HandPose::facing_camera(Point3::new(10.0, -20.0, 400.0));
        for j in Joint::ALL {
            let l = model.joint(j).limits;
            let mid = |k: usize| 0.3 * l.min[k] + 0.7 * l.max[k];
            pose.set_joint_angles(j, JointAngles::new(mid(0), mid(1), 0.0));
        }
        let params = PoseParams::from_pose(&model, &pose, 1.0);
        let mut kin = Kinematics::new(&layout);
        kin.update(&model, &layout, &params);
        let local = Point3::new(2.0, 3.0, 10.0);
        let n = Vector3::new(0.3, -0.5, 0.81).normalize();
        let eps = 1e-3f64;
        for bone in 0..Bone::COUNT {
            let p = kin.poses[bone] * local;
            let moving = layout.moving(bone);
            let mut row = [0.0f64; MAX_DOFS];
            kin.row(&layout, bone, &p, &n, 0.0, &mut row[..moving.len()]);
            for k in 0..layout.len() {
                let mut delta = vec![0.0f64; layout.len()];
                delta[k] = eps;
                let mut plus = params.clone();
                plus.apply(&layout, &delta, &model, (0.5, 2.0));
                delta[k] = -eps;
                let mut minus = params.clone();
                minus.apply(&layout, &delta, &model, (0.5, 2.0));
                let pp = model.bone_poses(&plus.to_pose())[bone] * local;
                let pm = model.bone_poses(&minus.to_pose())[bone] * local;
                let numeric = n.dot(&(pp - pm)) as f64 / (2.0 * eps);
                let analytic = moving.iter().position(|&m| m == k).map_or(0.0, |s| row[s]);
                assert!(
                    (numeric - analytic).abs() < 2e-2 * (1.0 + numeric.abs()),
                    "bone {bone} parameter {k}: numeric {numeric} analytic {analytic}"
                );
            }
        }
    }
}
