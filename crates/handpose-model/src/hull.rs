//! Convex-hull analysis of a bone's vertex cloud: validity, faces, volume and centre of mass.
//!
//! The hulls are small (at most [`MAX_HULL_VERTICES`] points), so faces are found by brute force
//! over point triples in f64, which cannot fail on the inputs that make incremental hull
//! builders (parry's among them) panic: duplicates, coplanar quads, collinear runs.
//!
//! This is the project's only hull builder: the physics fits these bodies and the renderer
//! (`handpose-synth`) ray-casts these faces, so the rendered hand and the fitted one are the
//! same bodies.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// The most vertices a bone's hull may have (the brute-force analysis is O(n⁴)).
pub const MAX_HULL_VERTICES: usize = 64;

/// One planar face of a convex hull: points `x` inside the hull satisfy `normal · x <= offset`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HullFace {
    /// Outward unit normal (bone-local frame).
    pub normal: Vector3<f32>,
    /// Signed distance of the face's plane from the bone's origin along `normal` (mm).
    pub offset: f32,
    /// The face's corners, indices into the hull's vertices, counter-clockwise seen from outside.
    pub polygon: Vec<u16>,
}

/// What [`analyse`] finds out about a point cloud's convex hull.
#[derive(Clone, Debug)]
pub(crate) struct HullInfo {
    pub faces: Vec<HullFace>,
    pub triangles: Vec<[u16; 3]>,
    pub volume: f64,
    pub centroid: Point3<f64>,
}

/// Finds the faces, volume and centroid of the convex hull of `pts`, or says why it has none.
pub(crate) fn analyse(pts: &[Point3<f32>]) -> Result<HullInfo, String> {
    if pts.len() < 4 {
        return Err(format!("{} vertices, at least 4 needed", pts.len()));
    }
    if pts.len() > MAX_HULL_VERTICES {
        return Err(format!(
            "{} vertices, at most {MAX_HULL_VERTICES} allowed for a low-polygon hull",
            pts.len()
        ));
    }
    if let Some(i) = pts
        .iter()
        .position(|p| !p.coords.iter().all(|c| c.is_finite()))
    {
        return Err(format!("vertex {i} is not finite"));
    }
    let p: Vec<Point3<f64>> = pts.iter().map(|q| q.cast::<f64>()).collect();
    let (lo, hi) = p.iter().fold(
        (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN)),
        |(lo, hi), q| (lo.inf(&q.coords), hi.sup(&q.coords)),
    );
    let scale = (hi - lo).norm();
    if scale <= 0.0 {
        return Err("all vertices coincide".into());
    }
    // Relative tolerance: a point within eps of a plane lies on it.
    let eps = 1e-5 * scale;
    check_spans_volume(&p, eps)?;

    let n = p.len();
    let mut planes: Vec<(Vector3<f64>, f64)> = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let nrm = (p[j] - p[i]).cross(&(p[k] - p[i]));
                let len = nrm.norm();
                if len <= eps * scale {
                    continue;
                }
                let nrm = nrm / len;
                let d = nrm.dot(&p[i].coords);
                let (mut above, mut below) = (false, false);
                for q in &p {
                    let s = nrm.dot(&q.coords) - d;
                    above |= s > eps;
                    below |= s < -eps;
                    if above && below {
                        break;
                    }
                }
                let plane = match (above, below) {
                    (false, _) => (nrm, d),
                    (true, false) => (-nrm, -d),
                    (true, true) => continue,
                };
                let dup = planes
                    .iter()
                    .any(|(m, e)| m.dot(&plane.0) > 1.0 - 1e-9 && (e - plane.1).abs() <= eps);
                if !dup {
                    planes.push(plane);
                }
            }
        }
    }

    let centre = p.iter().fold(Vector3::zeros(), |a, q| a + q.coords) / n as f64;
    let mut faces = Vec::with_capacity(planes.len());
    let mut triangles = Vec::new();
    let mut volume = 0.0;
    let mut moment = Vector3::zeros();
    for (nrm, d) in planes {
        let on: Vec<usize> = (0..n)
            .filter(|&m| (nrm.dot(&p[m].coords) - d).abs() <= eps)
            .collect();
        let polygon = planar_hull(&p, &on, &nrm);
        if polygon.len() < 3 {
            continue;
        }
        for t in 1..polygon.len() - 1 {
            let (a, b, c) = (polygon[0], polygon[t], polygon[t + 1]);
            let (pa, pb, pc) = (p[a].coords, p[b].coords, p[c].coords);
            let v = (pa - centre).dot(&(pb - centre).cross(&(pc - centre))) / 6.0;
            volume += v;
            moment += v * (centre + pa + pb + pc) / 4.0;
            triangles.push([a as u16, b as u16, c as u16]);
        }
        faces.push(HullFace {
            normal: nrm.cast::<f32>(),
            offset: d as f32,
            polygon: polygon.iter().map(|&m| m as u16).collect(),
        });
    }
    if volume <= 0.0 || faces.len() < 4 {
        return Err(format!(
            "hull has {} faces and volume {volume:.3e}",
            faces.len()
        ));
    }
    Ok(HullInfo {
        faces,
        triangles,
        volume,
        centroid: Point3::from(moment / volume),
    })
}

/// Fails unless some four points span a tetrahedron thicker than `eps`.
fn check_spans_volume(p: &[Point3<f64>], eps: f64) -> Result<(), String> {
    let a = p[0];
    let b = *p
        .iter()
        .max_by(|x, y| (*x - a).norm().total_cmp(&(*y - a).norm()))
        .expect("non-empty");
    let ab = b - a;
    if ab.norm() <= eps {
        return Err("all vertices coincide".into());
    }
    let dir = ab.normalize();
    let off_line = |q: &Point3<f64>| {
        let v = q - a;
        (v - dir * v.dot(&dir)).norm()
    };
    let c = *p
        .iter()
        .max_by(|x, y| off_line(x).total_cmp(&off_line(y)))
        .expect("non-empty");
    if off_line(&c) <= eps {
        return Err("all vertices lie on one line".into());
    }
    let nrm = ab.cross(&(c - a)).normalize();
    let off_plane = |q: &Point3<f64>| nrm.dot(&(q - a)).abs();
    let far = p.iter().map(off_plane).fold(0.0, f64::max);
    if far <= eps {
        return Err("all vertices lie in one plane (fewer than 4 non-coplanar points)".into());
    }
    Ok(())
}

/// The convex polygon (counter-clockwise about `nrm`) of the points `on`, which lie in a plane.
fn planar_hull(p: &[Point3<f64>], on: &[usize], nrm: &Vector3<f64>) -> Vec<usize> {
    let u = if nrm.x.abs() < 0.9 {
        Vector3::x().cross(nrm).normalize()
    } else {
        Vector3::y().cross(nrm).normalize()
    };
    let v = nrm.cross(&u);
    let mut pts: Vec<(f64, f64, usize)> = on
        .iter()
        .map(|&m| (p[m].coords.dot(&u), p[m].coords.dot(&v), m))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12);
    if pts.len() < 3 {
        return pts.iter().map(|t| t.2).collect();
    }
    let cross = |o: &(f64, f64, usize), a: &(f64, f64, usize), b: &(f64, f64, usize)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    // Andrew's monotone chain; collinear points are dropped so corners are the only vertices.
    let mut hull: Vec<(f64, f64, usize)> = Vec::with_capacity(pts.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64, usize)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for q in iter {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], q) <= 1e-12
            {
                hull.pop();
            }
            hull.push(*q);
        }
        hull.pop();
    }
    hull.iter().map(|t| t.2).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(s: f32) -> Vec<Point3<f32>> {
        let mut v = Vec::new();
        for x in [0.0, s] {
            for y in [0.0, s] {
                for z in [0.0, s] {
                    v.push(Point3::new(x, y, z));
                }
            }
        }
        v
    }

    #[test]
    fn a_cube_has_six_square_faces_its_volume_and_its_centre() {
        let mut pts = cube(10.0);
        // Interior and mid-edge points must not change anything.
        pts.push(Point3::new(5.0, 5.0, 5.0));
        pts.push(Point3::new(5.0, 0.0, 0.0));
        let h = analyse(&pts).unwrap();
        assert_eq!(h.faces.len(), 6);
        assert!(h.faces.iter().all(|f| f.polygon.len() == 4));
        assert_eq!(h.triangles.len(), 12);
        assert!((h.volume - 1000.0).abs() < 1e-9);
        assert!((h.centroid - Point3::new(5.0, 5.0, 5.0)).norm() < 1e-9);
        for f in &h.faces {
            // Every vertex is inside every face's half-space.
            for q in &pts {
                assert!(f.normal.dot(&q.coords) <= f.offset + 1e-4);
            }
        }
        // Triangles wind counter-clockwise seen from outside.
        for t in &h.triangles {
            let (a, b, c) = (pts[t[0] as usize], pts[t[1] as usize], pts[t[2] as usize]);
            let n = (b - a).cross(&(c - a));
            assert!(n.dot(&(a - Point3::new(5.0, 5.0, 5.0))) > 0.0);
        }
    }

    #[test]
    fn a_tetrahedron_volume_is_a_sixth_of_the_box() {
        let pts = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(3.0, 0.0, 0.0),
            Point3::new(0.0, 4.0, 0.0),
            Point3::new(0.0, 0.0, 5.0),
        ];
        let h = analyse(&pts).unwrap();
        assert!((h.volume - 10.0).abs() < 1e-9);
        assert!((h.centroid - Point3::new(0.75, 1.0, 1.25)).norm() < 1e-9);
    }

    #[test]
    fn degenerate_clouds_are_refused_with_a_reason() {
        let flat: Vec<_> = (0..6)
            .map(|i| Point3::new(i as f32, (i * i) as f32, 0.0))
            .collect();
        assert!(analyse(&flat).unwrap_err().contains("one plane"));
        let line: Vec<_> = (0..5).map(|i| Point3::new(i as f32, 0.0, 0.0)).collect();
        assert!(analyse(&line).unwrap_err().contains("line"));
        assert!(analyse(&cube(1.0)[..3]).unwrap_err().contains("at least 4"));
        assert!(
            analyse(&[Point3::origin(); 5])
                .unwrap_err()
                .contains("coincide")
        );
        let mut nan = cube(1.0);
        nan[3].y = f32::NAN;
        assert!(analyse(&nan).unwrap_err().contains("not finite"));
    }
}
