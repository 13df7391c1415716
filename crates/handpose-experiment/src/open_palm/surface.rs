//! Points spread evenly over the model's hulls, and which of them the camera sees.
//!
//! The fit's own silhouette samples (`handpose_fit::refine::silhouette::bone_samples`) lie on
//! the bones' axes, three per finger bone: they say where a bone is, not how much of its
//! surface the camera would see. A measurement of the surface needs points on the surface
//! itself, each standing for the same area, so that a fraction of points is a fraction of
//! visible skin.

use handpose_model::{Bone, HandModel};
use nalgebra::{Isometry3, Point3, Vector3};

/// A point on a bone's hull (bone frame, model at scale 1) and the outward normal of its face.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SurfacePoint {
    pub(crate) point: Point3<f32>,
    pub(crate) normal: Vector3<f32>,
}

/// One face plane of a hull, bone frame at scale 1: inside is `normal · x <= offset`.
#[derive(Clone, Copy, Debug)]
struct Plane {
    normal: Vector3<f32>,
    offset: f32,
}

/// Every bone's surface points and face planes.
#[derive(Clone, Debug)]
pub(crate) struct ModelSurface {
    points: Vec<Vec<SurfacePoint>>,
    planes: Vec<Vec<Plane>>,
}

/// How much nearer another body must be before it counts as hiding a point (mm): the hulls'
/// f32 planes and the overlap of neighbouring bones at their joints should not hide a point
/// on the surface it lies on.
const OCCLUSION_MM: f32 = 0.5;

impl ModelSurface {
    /// Points about `spacing` mm apart over every face of every bone of `model`.
    pub(crate) fn new(model: &HandModel, spacing: f32) -> ModelSurface {
        let points = model
            .bones
            .iter()
            .map(|shape| {
                let (mut out, mut carry) = (Vec::new(), 0.5);
                for t in &shape.triangles {
                    let [a, b, c] = t.map(|i| shape.hull[i as usize]);
                    let n = (b - a).cross(&(c - a));
                    if n.norm() <= f32::EPSILON {
                        continue;
                    }
                    spread([a, b, c], spacing, n.normalize(), &mut carry, &mut out);
                }
                out
            })
            .collect();
        let planes = model
            .bones
            .iter()
            .map(|shape| {
                shape
                    .faces
                    .iter()
                    .map(|f| Plane {
                        normal: f.normal,
                        offset: f.offset,
                    })
                    .collect()
            })
            .collect();
        ModelSurface { points, planes }
    }

    /// The surface points of `bone`.
    pub(crate) fn points(&self, bone: Bone) -> &[SurfacePoint] {
        &self.points[bone.index()]
    }

    /// Whether the point `p` (camera frame, mm) on the surface of bone `own` is hidden from a
    /// camera at the origin by any other bone of the model placed by `poses` at `scale`.
    pub(crate) fn hidden(
        &self,
        p: &Point3<f32>,
        own: Bone,
        poses: &[Isometry3<f32>; Bone::COUNT],
        scale: f32,
    ) -> bool {
        let dist = p.coords.norm();
        if dist <= OCCLUSION_MM {
            return false;
        }
        // The ray is `t · p`; a body entered before `t_max` lies in front of the point.
        let t_max = 1.0 - OCCLUSION_MM / dist;
        (0..Bone::COUNT).any(|b| {
            b != own.index() && {
                let inv = poses[b].inverse();
                let origin = inv.translation.vector;
                let dir = inv.rotation * p.coords;
                ray_enters(&self.planes[b], scale, &origin, &dir, t_max)
            }
        })
    }
}

/// Whether the ray `origin + t · dir`, `0 < t < t_max`, passes through the convex body bounded
/// by `planes` scaled by `scale` about the bone's origin (a uniform scale moves each plane's
/// offset, not its normal).
fn ray_enters(
    planes: &[Plane],
    scale: f32,
    origin: &Vector3<f32>,
    dir: &Vector3<f32>,
    t_max: f32,
) -> bool {
    let (mut lo, mut hi) = (0.0f32, t_max);
    for pl in planes {
        let nd = pl.normal.dot(dir);
        let gap = pl.offset * scale - pl.normal.dot(origin);
        if nd.abs() <= f32::EPSILON {
            if gap < 0.0 {
                return false;
            }
            continue;
        }
        let t = gap / nd;
        if nd > 0.0 {
            hi = hi.min(t);
        } else {
            lo = lo.max(t);
        }
        if lo >= hi {
            return false;
        }
    }
    true
}

/// Points over triangle `abc`, one per `spacing²` of its area (the fractional remainder
/// carried in `carry` from triangle to triangle, so that a bone's many thin triangles get their
/// share of points without rounding each up to one), placed by the R2 low-discrepancy
/// sequence folded into the triangle: every point stands for the same area of the bone.
fn spread(
    [a, b, c]: [Point3<f32>; 3],
    spacing: f32,
    normal: Vector3<f32>,
    carry: &mut f32,
    out: &mut Vec<SurfacePoint>,
) {
    // The plastic number's R2 steps (Roberts 2018): evenly spread for any count.
    const STEP: (f32, f32) = (0.754_877_7, 0.569_840_3);
    let area = 0.5 * (b - a).cross(&(c - a)).norm();
    let want = area / (spacing * spacing) + *carry;
    let n = want.floor();
    *carry = want - n;
    let (ab, ac) = (b - a, c - a);
    for i in 0..n as usize {
        let (mut u, mut v) = (
            (0.5 + STEP.0 * (i + 1) as f32).fract(),
            (0.5 + STEP.1 * (i + 1) as f32).fract(),
        );
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        out.push(SurfacePoint {
            point: a + ab * u + ac * v,
            normal,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handpose_model::HandPose;

    #[test]
    fn a_triangle_gets_one_point_per_spacing_squared_inside_it() {
        let abc = [
            Point3::origin(),
            Point3::new(10.0, 0.0, 0.0),
            Point3::new(0.0, 10.0, 0.0),
        ];
        let (mut out, mut carry) = (Vec::new(), 0.0);
        spread(abc, 2.0, Vector3::z(), &mut carry, &mut out);
        // 50 mm² at 4 mm² a point.
        assert_eq!(out.len(), 12);
        assert!((carry - 0.5).abs() < 1e-5);
        assert!(
            out.iter()
                .all(|s| s.point.x >= 0.0 && s.point.y >= 0.0 && s.point.x + s.point.y <= 10.0)
        );
        // Spread, not bunched: both halves of the triangle get some.
        let left = out.iter().filter(|s| s.point.x < s.point.y).count();
        assert!((4..=8).contains(&left), "{left}");
    }

    #[test]
    fn a_point_behind_the_palm_is_hidden_and_one_in_front_is_not() {
        let model = HandModel::mean();
        let surface = ModelSurface::new(&model, 3.0);
        let poses = model.bone_poses(&HandPose::facing_camera(Point3::new(0.0, 0.0, 400.0)));
        let palm = poses[Bone::Palm.index()] * model.bone(Bone::Palm).centroid;
        let behind = palm + Vector3::new(0.0, 0.0, 60.0);
        let before = palm - Vector3::new(0.0, 0.0, 60.0);
        assert!(surface.hidden(&behind, Bone::IndexProximal, &poses, 1.0));
        assert!(!surface.hidden(&before, Bone::IndexProximal, &poses, 1.0));
    }
}
