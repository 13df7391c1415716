//! Planes in the camera or a body's frame: the renderer's backgrounds (wall, table) and the
//! facets of the bodies it ray-casts.

use handpose_model::HullFace;
use nalgebra::{Isometry3, Point3, Vector3};

/// A plane `normal · p = offset` with a unit normal; as a body's facet the normal points out of
/// the body, which is where `normal · p <= offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Unit normal (pointing out of the body, for a facet).
    pub normal: Vector3<f32>,
    /// Signed distance of the plane from the origin along `normal`.
    pub offset: f32,
}

impl Plane {
    /// The plane through `point` with (not necessarily unit) normal `normal`.
    pub fn through(point: &Point3<f32>, normal: &Vector3<f32>) -> Plane {
        let n = normal.normalize();
        Plane {
            normal: n,
            offset: n.dot(&point.coords),
        }
    }

    /// Signed distance of `p` from the plane (positive on the side `normal` points to).
    #[inline]
    pub fn distance(&self, p: &Point3<f32>) -> f32 {
        self.normal.dot(&p.coords) - self.offset
    }

    /// The plane moved by the rigid motion `iso`.
    pub fn transformed(&self, iso: &Isometry3<f32>) -> Plane {
        let n = iso.rotation * self.normal;
        Plane {
            normal: n,
            offset: self.offset + n.dot(&iso.translation.vector),
        }
    }
}

/// A face of a model's hull (its bone's frame) as a plane.
impl From<&HullFace> for Plane {
    fn from(face: &HullFace) -> Plane {
        Plane {
            normal: face.normal,
            offset: face.offset,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handpose_model::BoneShape;

    #[test]
    fn transformed_faces_keep_the_moved_body_inside() {
        let mut cube = Vec::new();
        for x in [0.0, 4.0] {
            for y in [0.0, 4.0] {
                for z in [0.0, 4.0] {
                    cube.push(Point3::new(x, y, z));
                }
            }
        }
        let shape = BoneShape::new(0, cube, 1.0).unwrap();
        let iso = Isometry3::new(
            Vector3::new(10.0, -3.0, 400.0),
            Vector3::new(0.3, -1.1, 0.7),
        );
        let moved: Vec<Plane> = shape
            .faces
            .iter()
            .map(|f| Plane::from(f).transformed(&iso))
            .collect();
        assert_eq!(moved.len(), 6);
        let inside = iso * Point3::new(1.0, 2.0, 3.0);
        let outside = iso * Point3::new(5.0, 2.0, 3.0);
        assert!(moved.iter().all(|p| p.distance(&inside) < 0.0));
        assert!(moved.iter().any(|p| p.distance(&outside) > 0.0));
    }
}
