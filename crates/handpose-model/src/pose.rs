//! A hand pose: where the palm is, and how each joint is turned; angles and their limits.

use crate::{HandModel, Joint, JointLimits};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// A joint's rotation as three angles (radians) about the joint frame's axes.
///
/// The rotation is `q ∝ (w = 1, x = tan(flex/2), y = tan(abd/2), z = tan(twist/2))`, so that the
/// angle measured about each axis as `2·atan2(q_axis, q_w)` (rapier's per-axis limit measure)
/// gives back exactly the angle that was set. A single non-zero angle is an ordinary rotation
/// about that axis. Positive flexion turns the child's `+z` towards the parent's `−y` (palmar);
/// positive abduction turns it towards `+x` (radial for the fingers of a right hand).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointAngles {
    /// Rotation about the joint frame's x axis (rad).
    pub flex: f32,
    /// Rotation about the joint frame's y axis (rad).
    pub abd: f32,
    /// Rotation about the joint frame's z axis (rad).
    pub twist: f32,
}

impl JointAngles {
    /// Angles in radians.
    pub fn new(flex: f32, abd: f32, twist: f32) -> JointAngles {
        JointAngles { flex, abd, twist }
    }

    /// Angles given in degrees.
    pub fn degrees(flex: f32, abd: f32, twist: f32) -> JointAngles {
        JointAngles::new(flex.to_radians(), abd.to_radians(), twist.to_radians())
    }

    /// `[flex, abd, twist]`.
    pub fn to_array(self) -> [f32; 3] {
        [self.flex, self.abd, self.twist]
    }

    /// From `[flex, abd, twist]`.
    pub fn from_array(a: [f32; 3]) -> JointAngles {
        JointAngles::new(a[0], a[1], a[2])
    }

    /// The rotation these angles stand for (each angle should lie in (−π, π)).
    pub fn to_rotation(self) -> UnitQuaternion<f32> {
        let t = |a: f32| (0.5 * a).tan();
        UnitQuaternion::from_quaternion(Quaternion::new(
            1.0,
            t(self.flex),
            t(self.abd),
            t(self.twist),
        ))
    }

    /// The angles of a rotation, measured per axis as `2·atan2(q_axis, q_w)` with `q_w >= 0`.
    pub fn from_rotation(q: &UnitQuaternion<f32>) -> JointAngles {
        let q = q.quaternion();
        let s = if q.w < 0.0 { -1.0 } else { 1.0 };
        let a = |c: f32| 2.0 * (s * c).atan2(s * q.w);
        JointAngles::new(a(q.i), a(q.j), a(q.k))
    }

    /// These angles clamped into `limits`.
    pub fn clamped(self, limits: &JointLimits) -> JointAngles {
        let a = self.to_array();
        JointAngles::from_array(std::array::from_fn(|k| {
            a[k].clamp(limits.min[k], limits.max[k])
        }))
    }

    /// Whether every angle lies within `limits` widened by `tol` radians.
    pub fn within(self, limits: &JointLimits, tol: f32) -> bool {
        let a = self.to_array();
        (0..3).all(|k| a[k] >= limits.min[k] - tol && a[k] <= limits.max[k] + tol)
    }
}

/// A hand pose: the palm's world pose and each joint's rotation in its joint frame.
///
/// The root is the **palm** (bone 1): its frame's origin is the wrist joint centre, `+z` points
/// from the wrist towards the middle finger's knuckle, `+y` out of the back of the hand, `+x`
/// towards the thumb side (right hand). The forearm hangs from the palm through the wrist joint,
/// so the global rotation the paper stresses is the palm's and the forearm follows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HandPose {
    /// World (camera) pose of the palm's frame, mm.
    pub root: Isometry3<f32>,
    /// Rotation of each joint in its joint frame, in [`Joint`] order.
    pub joints: [UnitQuaternion<f32>; 16],
}

impl HandPose {
    /// All joints at zero angles (a flat hand) with the palm at `root`.
    pub fn rest(root: Isometry3<f32>) -> HandPose {
        HandPose {
            root,
            joints: [UnitQuaternion::identity(); 16],
        }
    }

    /// The palm orientation that, in a camera frame with x right, y down and z forward, turns
    /// the palm towards the camera with the fingers pointing up the image (−y) and the thumb to
    /// the right (+x): a right hand held up in front of the camera.
    pub fn facing_camera_rotation() -> UnitQuaternion<f32> {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f32::consts::FRAC_PI_2)
    }

    /// A flat hand facing the camera (see [`HandPose::facing_camera_rotation`]) with the wrist
    /// joint centre at `wrist` (camera frame, mm).
    pub fn facing_camera(wrist: Point3<f32>) -> HandPose {
        HandPose::rest(Isometry3::from_parts(
            Translation3::from(wrist.coords),
            HandPose::facing_camera_rotation(),
        ))
    }

    /// The angles of joint `j`.
    pub fn angles(&self, j: Joint) -> JointAngles {
        JointAngles::from_rotation(&self.joints[j.index()])
    }

    /// Sets joint `j` from angles (radians), unclamped.
    pub fn set_angles(&mut self, j: Joint, flex: f32, abd: f32, twist: f32) {
        self.joints[j.index()] = JointAngles::new(flex, abd, twist).to_rotation();
    }

    /// Sets joint `j` from a [`JointAngles`], unclamped.
    pub fn set_joint_angles(&mut self, j: Joint, a: JointAngles) {
        self.joints[j.index()] = a.to_rotation();
    }

    /// All sixteen joints' angles.
    pub fn all_angles(&self) -> [JointAngles; 16] {
        std::array::from_fn(|j| JointAngles::from_rotation(&self.joints[j]))
    }
}

impl HandModel {
    /// Clamps every joint of `pose` into this model's limits (per axis, in place).
    pub fn clamp_to_limits(&self, pose: &mut HandPose) {
        for (q, spec) in pose.joints.iter_mut().zip(&self.joints) {
            *q = JointAngles::from_rotation(q)
                .clamped(&spec.limits)
                .to_rotation();
        }
    }

    /// Whether every joint of `pose` is within this model's limits, widened by `tol` radians
    /// (use a small tolerance such as 1e-4 for poses that went through f32 arithmetic).
    pub fn within_limits(&self, pose: &HandPose, tol: f32) -> bool {
        self.limit_violations(pose, tol).is_empty()
    }

    /// How far, at most, any joint angle of `pose` lies outside this model's limits (radians;
    /// 0 when the pose is within them).
    pub fn limit_excess(&self, pose: &HandPose) -> f32 {
        let mut worst = 0.0f32;
        for (q, spec) in pose.joints.iter().zip(&self.joints) {
            let a = JointAngles::from_rotation(q).to_array();
            for ((v, lo), hi) in a.iter().zip(spec.limits.min).zip(spec.limits.max) {
                worst = worst.max(lo - v).max(v - hi);
            }
        }
        worst
    }

    /// The joints of `pose` outside the limits (widened by `tol`), with their angles.
    pub fn limit_violations(&self, pose: &HandPose, tol: f32) -> Vec<(Joint, JointAngles)> {
        Joint::ALL
            .iter()
            .filter_map(|&j| {
                let a = pose.angles(j);
                (!a.within(&self.joint(j).limits, tol)).then_some((j, a))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_round_trip_exactly_through_the_rotation() {
        for &(f, a, t) in &[
            (0.3, -0.2, 0.0),
            (1.7, 0.3, 0.0),
            (-0.5, 0.0, 0.4),
            (3.0, -3.0, 2.0),
        ] {
            let back = JointAngles::from_rotation(&JointAngles::new(f, a, t).to_rotation());
            assert!((back.flex - f).abs() < 1e-5, "{back:?}");
            assert!((back.abd - a).abs() < 1e-5, "{back:?}");
            assert!((back.twist - t).abs() < 1e-5, "{back:?}");
        }
        // The sign of a quaternion does not change its angles.
        let q = JointAngles::new(0.4, 0.1, 0.0).to_rotation();
        let neg = UnitQuaternion::new_unchecked(-q.into_inner());
        assert!((JointAngles::from_rotation(&neg).flex - 0.4).abs() < 1e-6);
    }

    #[test]
    fn a_single_angle_is_a_plain_axis_rotation_and_flexion_goes_palmar() {
        let q = JointAngles::degrees(90.0, 0.0, 0.0).to_rotation();
        let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f32::consts::FRAC_PI_2);
        assert!(q.angle_to(&r) < 1e-6);
        // +z (along the bone) turns to -y (palmar).
        let v = q * Vector3::z();
        assert!((v - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-6);
        let v = JointAngles::degrees(0.0, 90.0, 0.0).to_rotation() * Vector3::z();
        assert!((v - Vector3::x()).norm() < 1e-6);
    }

    #[test]
    fn facing_the_camera_puts_fingers_up_palm_towards_the_camera_thumb_right() {
        let r = HandPose::facing_camera_rotation();
        assert!((r * Vector3::z() - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-6);
        // The back of the hand (+y) faces away from the camera (+z).
        assert!((r * Vector3::y() - Vector3::z()).norm() < 1e-6);
        assert!((r * Vector3::x() - Vector3::x()).norm() < 1e-6);
    }

    #[test]
    fn clamping_keeps_each_axis_within_its_limits() {
        let lim = JointLimits::degrees((-5.0, 100.0), (-10.0, 20.0), (0.0, 0.0));
        let a = JointAngles::degrees(130.0, -40.0, 15.0).clamped(&lim);
        assert!((a.flex - 100f32.to_radians()).abs() < 1e-6);
        assert!((a.abd + 10f32.to_radians()).abs() < 1e-6);
        assert_eq!(a.twist, 0.0);
        assert!(a.within(&lim, 0.0));
        assert!(!JointAngles::degrees(101.0, 0.0, 0.0).within(&lim, 1e-4));
    }
}
