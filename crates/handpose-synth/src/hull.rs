//! Convex hulls as plane sets (for ray casting) and as triangles (for the reference renderer).

use crate::{Error, Result};
use nalgebra::{Isometry3, Point3, Vector3};

/// A plane `normal · p = offset` with a unit outward normal: the hull is where `normal · p <= offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Unit normal, pointing out of the hull.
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

    /// Signed distance of `p` from the plane (positive outside).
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

/// A convex polyhedron: its vertices, its facet planes and its facets as vertex loops.
///
/// Built from any point cloud (the hull's own points, possibly with interior points and
/// non-planar quads as in Intel's model): every facet is found by brute force, which is exact
/// and quick for the 8–50 points a bone hull has.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvexHull {
    vertices: Vec<Point3<f32>>,
    planes: Vec<Plane>,
    faces: Vec<Vec<u32>>,
}

impl ConvexHull {
    /// The hull of `points`; `index` only names the hull in errors.
    ///
    /// Errors if there are fewer than 4 points, a point is not finite, or the points are
    /// (nearly) coplanar.
    pub fn from_points(points: &[Point3<f32>], index: usize) -> Result<ConvexHull> {
        let bad = |message: String| Error::DegenerateHull { index, message };
        if points.len() < 4 {
            return Err(bad(format!(
                "{} points, at least 4 non-coplanar points are needed",
                points.len()
            )));
        }
        if let Some(p) = points.iter().find(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(bad(format!("non-finite point {p:?}")));
        }
        let (lo, hi) = points.iter().fold(
            (Vector3::repeat(f32::MAX), Vector3::repeat(f32::MIN)),
            |(lo, hi), p| (lo.inf(&p.coords), hi.sup(&p.coords)),
        );
        let scale = (hi - lo).norm();
        if scale <= 0.0 {
            return Err(bad("all points coincide".into()));
        }
        // Tolerance for "on the plane": relative to the hull's size, well above f32 rounding.
        let eps = 1e-4 * scale;
        let n = points.len();
        let mut planes: Vec<Plane> = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                for k in j + 1..n {
                    let (a, b, c) = (points[i], points[j], points[k]);
                    let cross = (b - a).cross(&(c - a));
                    let len = cross.norm();
                    // Skip nearly collinear triples: their normals are dominated by rounding.
                    if len < 1e-3 * scale * scale {
                        continue;
                    }
                    let normal = cross / len;
                    let offset = normal.dot(&a.coords);
                    let (mut below, mut above) = (false, false);
                    for p in points {
                        let s = normal.dot(&p.coords) - offset;
                        below |= s < -eps;
                        above |= s > eps;
                        if below && above {
                            break;
                        }
                    }
                    let plane = match (below, above) {
                        (true, false) => Plane { normal, offset },
                        (false, true) => Plane {
                            normal: -normal,
                            offset: -offset,
                        },
                        // Both sides: not a facet. Neither: every point on one plane.
                        (true, true) | (false, false) => continue,
                    };
                    let duplicate = planes.iter().any(|q| {
                        q.normal.dot(&plane.normal) > 1.0 - 1e-4
                            && (q.offset - plane.offset).abs() < eps
                    });
                    if !duplicate {
                        planes.push(plane);
                    }
                }
            }
        }
        if planes.len() < 4 {
            return Err(bad(format!(
                "the {n} points are coplanar (found {} facet planes, a solid needs at least 4)",
                planes.len()
            )));
        }
        // Keep only the points on the surface that are corners (on at least 3 facets).
        let mut vertices: Vec<Point3<f32>> = Vec::new();
        for p in points {
            let on = planes.iter().filter(|q| q.distance(p).abs() <= eps).count();
            if on >= 3 && !vertices.iter().any(|v| (v - p).norm() <= eps) {
                vertices.push(*p);
            }
        }
        let mut faces = Vec::with_capacity(planes.len());
        for plane in &planes {
            let mut loop_: Vec<u32> = (0..vertices.len() as u32)
                .filter(|&i| plane.distance(&vertices[i as usize]).abs() <= eps)
                .collect();
            let centre = loop_
                .iter()
                .fold(Vector3::zeros(), |s, &i| s + vertices[i as usize].coords)
                / loop_.len() as f32;
            // An in-plane basis; sorting by angle about the normal gives a counter-clockwise
            // loop seen from outside.
            let u = (vertices[loop_[0] as usize].coords - centre).normalize();
            let w = plane.normal.cross(&u);
            let angle = |i: u32| {
                let d = vertices[i as usize].coords - centre;
                d.dot(&w).atan2(d.dot(&u))
            };
            loop_.sort_by(|&a, &b| angle(a).total_cmp(&angle(b)));
            faces.push(loop_);
        }
        Ok(ConvexHull {
            vertices,
            planes,
            faces,
        })
    }

    /// The hull's corner points.
    pub fn vertices(&self) -> &[Point3<f32>] {
        &self.vertices
    }

    /// The facet planes, outward normals.
    pub fn planes(&self) -> &[Plane] {
        &self.planes
    }

    /// Each facet as a counter-clockwise (seen from outside) loop of indices into
    /// [`vertices`](Self::vertices).
    pub fn faces(&self) -> &[Vec<u32>] {
        &self.faces
    }

    /// The facets split into triangles (fans), counter-clockwise seen from outside.
    pub fn triangles(&self) -> Vec<[Point3<f32>; 3]> {
        let mut out = Vec::new();
        for f in &self.faces {
            for k in 1..f.len().saturating_sub(1) {
                out.push([
                    self.vertices[f[0] as usize],
                    self.vertices[f[k] as usize],
                    self.vertices[f[k + 1] as usize],
                ]);
            }
        }
        out
    }

    /// Whether `p` is inside or on the hull (within `tol` mm).
    pub fn contains(&self, p: &Point3<f32>, tol: f32) -> bool {
        self.planes.iter().all(|q| q.distance(p) <= tol)
    }

    /// The enclosed volume (mm³ for a hull in mm), from the triangles.
    pub fn volume(&self) -> f32 {
        let c = self.vertices[0];
        self.triangles()
            .iter()
            .map(|[a, b, d]| (a - c).dot(&(b - c).cross(&(d - c))) / 6.0)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(side: f32) -> Vec<Point3<f32>> {
        let mut v = Vec::new();
        for x in [0.0, side] {
            for y in [0.0, side] {
                for z in [0.0, side] {
                    v.push(Point3::new(x, y, z));
                }
            }
        }
        v
    }

    #[test]
    fn a_cube_with_an_interior_point_has_six_faces_and_eight_corners() {
        let mut pts = cube(10.0);
        pts.push(Point3::new(5.0, 5.0, 5.0));
        let h = ConvexHull::from_points(&pts, 0).unwrap();
        assert_eq!(h.planes().len(), 6);
        assert_eq!(h.vertices().len(), 8);
        assert!(h.faces().iter().all(|f| f.len() == 4));
        assert_eq!(h.triangles().len(), 12);
        assert!((h.volume() - 1000.0).abs() < 1e-2, "{}", h.volume());
        assert!(h.contains(&Point3::new(1.0, 9.0, 5.0), 0.0));
        assert!(!h.contains(&Point3::new(-0.5, 5.0, 5.0), 0.0));
    }

    #[test]
    fn triangles_wind_outwards() {
        let h = ConvexHull::from_points(&cube(2.0), 0).unwrap();
        let c = Point3::new(1.0, 1.0, 1.0);
        for [a, b, d] in h.triangles() {
            let n = (b - a).cross(&(d - a));
            assert!(n.dot(&(a - c)) > 0.0);
        }
    }

    #[test]
    fn a_tetrahedron_has_the_right_volume() {
        let pts = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(6.0, 0.0, 0.0),
            Point3::new(0.0, 6.0, 0.0),
            Point3::new(0.0, 0.0, 6.0),
        ];
        let h = ConvexHull::from_points(&pts, 3).unwrap();
        assert_eq!(h.planes().len(), 4);
        assert!((h.volume() - 36.0).abs() < 1e-3);
    }

    #[test]
    fn coplanar_too_few_and_non_finite_points_are_errors() {
        let flat: Vec<_> = (0..6)
            .map(|i| Point3::new(i as f32, (i * i) as f32, 0.0))
            .collect();
        let e = ConvexHull::from_points(&flat, 7).unwrap_err();
        assert!(matches!(e, Error::DegenerateHull { index: 7, .. }), "{e}");
        assert!(ConvexHull::from_points(&flat[..3], 0).is_err());
        let mut nan = cube(1.0);
        nan[2].x = f32::NAN;
        assert!(ConvexHull::from_points(&nan, 0).is_err());
    }

    #[test]
    fn transformed_planes_keep_the_moved_hull_inside() {
        let h = ConvexHull::from_points(&cube(4.0), 0).unwrap();
        let iso = Isometry3::new(
            Vector3::new(10.0, -3.0, 400.0),
            Vector3::new(0.3, -1.1, 0.7),
        );
        let moved: Vec<Plane> = h.planes().iter().map(|p| p.transformed(&iso)).collect();
        let inside = iso * Point3::new(1.0, 2.0, 3.0);
        let outside = iso * Point3::new(5.0, 2.0, 3.0);
        assert!(moved.iter().all(|p| p.distance(&inside) < 0.0));
        assert!(moved.iter().any(|p| p.distance(&outside) > 0.0));
    }
}
