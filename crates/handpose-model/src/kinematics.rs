//! Forward kinematics (pose → bone poses → hull vertices, centroids) and its inverse.

use crate::{Bone, HandModel, HandPose, Joint};
use nalgebra::{Isometry3, Point3, UnitQuaternion};

impl HandModel {
    /// World pose of each of the 17 bones for `pose`, in label order.
    pub fn bone_poses(&self, pose: &HandPose) -> [Isometry3<f32>; 17] {
        let mut out = [Isometry3::identity(); 17];
        self.bone_poses_into(pose, &mut out);
        out
    }

    /// [`HandModel::bone_poses`] into a caller's array.
    pub fn bone_poses_into(&self, pose: &HandPose, out: &mut [Isometry3<f32>; 17]) {
        out[Bone::Palm.index()] = pose.root;
        let wrist = self.joint(Joint::Wrist);
        out[Bone::Forearm.index()] = pose.root
            * wrist
                .child_in_parent(&pose.joints[Joint::Wrist.index()])
                .inverse();
        // Joint j moves bone j + 1 and every parent has a lower label than its child, so one
        // pass in joint order sees each parent before its children.
        for j in 1..Joint::COUNT {
            let s = &self.joints[j];
            out[s.child] = out[s.parent] * s.child_in_parent(&pose.joints[j]);
        }
    }

    /// The hull vertices of `bone` at world pose `iso`.
    pub fn world_hull(&self, bone: Bone, iso: &Isometry3<f32>) -> Vec<Point3<f32>> {
        let mut out = Vec::new();
        self.world_hull_into(bone, iso, &mut out);
        out
    }

    /// [`HandModel::world_hull`] into a reused buffer (cleared first).
    pub fn world_hull_into(&self, bone: Bone, iso: &Isometry3<f32>, out: &mut Vec<Point3<f32>>) {
        out.clear();
        out.extend(self.bone(bone).hull.iter().map(|p| iso * p));
    }

    /// The centre of mass of each bone at the given bone poses: the paper's 17 output points.
    pub fn bone_centroids(&self, poses: &[Isometry3<f32>; 17]) -> [Point3<f32>; 17] {
        std::array::from_fn(|i| poses[i] * self.bones[i].centroid)
    }

    /// The joint centre of `j` at the given bone poses: the mean of where the parent and the
    /// child put it (they agree for poses from [`HandModel::bone_poses`]; a physics fit may let
    /// them drift apart).
    pub fn joint_centre(&self, j: Joint, poses: &[Isometry3<f32>; 17]) -> Point3<f32> {
        let s = self.joint(j);
        let a = poses[s.parent] * s.anchor_parent;
        let b = poses[s.child] * s.anchor_child;
        Point3::from((a.coords + b.coords) * 0.5)
    }

    /// The pose whose forward kinematics gives the orientations of `poses`: the palm's pose as
    /// the root and each joint's rotation relative to its parent, in its joint frame. The
    /// bones' positions are not used beyond the palm's (the joints keep them together).
    pub fn pose_from_bone_poses(&self, poses: &[Isometry3<f32>; 17]) -> HandPose {
        let mut joints = [UnitQuaternion::identity(); 16];
        for (j, s) in self.joints.iter().enumerate() {
            let rel = poses[s.parent].rotation.inverse() * poses[s.child].rotation;
            let mut q = s.frame.inverse() * rel;
            // One hemisphere, so that the per-axis angles read the short way round.
            if q.w < 0.0 {
                q = UnitQuaternion::new_unchecked(-q.into_inner());
            }
            joints[j] = q;
        }
        HandPose {
            root: poses[Bone::Palm.index()],
            joints,
        }
    }
}
