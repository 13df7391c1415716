//! Moving the tracked hand off its track, so that an experiment can measure how many frames the
//! tracking takes to come back (`cargo xtask eval --perturb`).

use super::Tracker;
use crate::Method;
use handpose_model::Bone;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

impl Tracker {
    /// Moves the tracked hand rigidly as though the last frame had ended there: turned by
    /// `rotation` about the palm's centroid, then shifted by `translation` (mm, camera frame).
    /// The next frame tracks from the moved pose with the method's own recovery.
    ///
    /// Returns false, and moves nothing, when there is no track: before the first hand, after
    /// a lost one, or with [`Method::ForestOnly`], which keeps no pose between frames.
    pub fn perturb(&mut self, translation: Vector3<f32>, rotation: UnitQuaternion<f32>) -> bool {
        if !self.initialised {
            return false;
        }
        let palm = Bone::Palm.index();
        match self.params.method {
            Method::ForestOnly => false,
            Method::Refined => {
                let centroid = self.geo.model.bones[palm].centroid;
                let palm_of = |r: &handpose_fit::refine::Refiner| {
                    r.bone_poses()[palm] * (centroid * r.scale())
                };
                // While the size search runs, every size it tries is moved alike.
                let searching = self.size_search.iter_mut().flat_map(|s| s.refiners_mut());
                for r in std::iter::once(&mut self.refiner).chain(searching) {
                    let g = about(palm_of(r), translation, rotation);
                    let mut pose = r.pose();
                    pose.root = g * pose.root;
                    r.set_tracked_pose(&pose);
                }
                // The refined fit centres the next frame's segmentation on its palm, so a wrong
                // pose misplaces that sphere too.
                let leader = self.active_refiner();
                self.hint = Some(palm_of(leader));
                true
            }
            Method::Combined | Method::ModelOnly => {
                let c = self.fitter.world.centroid(palm);
                let g = about(c, translation, rotation);
                let poses = self.fitter.world.bone_poses().map(|p| g * p);
                self.fitter.world.set_bone_poses(&poses);
                true
            }
        }
    }
}

/// The rigid motion turning by `r` about `c`, then shifting by `t`.
fn about(c: Point3<f32>, t: Vector3<f32>, r: UnitQuaternion<f32>) -> Isometry3<f32> {
    Translation3::from(c.coords + t) * r * Translation3::from(-c.coords)
}
