//! Conversions at the physics boundary: the workspace speaks nalgebra, rapier 0.36 speaks glam.

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion};
use rapier3d::math::{Pose, Rotation, Vector};

/// A nalgebra point as a glam vector.
#[inline]
pub(crate) fn v(p: &Point3<f32>) -> Vector {
    Vector::new(p.x, p.y, p.z)
}

/// A glam vector as a nalgebra point.
#[inline]
pub(crate) fn p(v: Vector) -> Point3<f32> {
    Point3::new(v.x, v.y, v.z)
}

/// A nalgebra isometry as a rapier pose.
#[inline]
pub(crate) fn pose(iso: &Isometry3<f32>) -> Pose {
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        Vector::new(iso.translation.x, iso.translation.y, iso.translation.z),
        Rotation::from_xyzw(q.i, q.j, q.k, q.w).normalize(),
    )
}

/// A rapier pose as a nalgebra isometry.
#[inline]
pub(crate) fn iso(pose: &Pose) -> Isometry3<f32> {
    let r = pose.rotation;
    Isometry3::from_parts(
        Translation3::new(pose.translation.x, pose.translation.y, pose.translation.z),
        UnitQuaternion::from_quaternion(Quaternion::new(r.w, r.x, r.y, r.z)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn isometry_round_trips_through_pose() {
        let a = Isometry3::new(Vector3::new(1.0, -2.0, 30.0), Vector3::new(0.3, -0.2, 1.1));
        let b = iso(&pose(&a));
        let q = Point3::new(5.0, 7.0, -3.0);
        assert!((a * q - b * q).norm() < 1e-4);
        let t = pose(&a).transform_point(v(&q));
        assert!((p(t) - a * q).norm() < 1e-4);
    }
}
