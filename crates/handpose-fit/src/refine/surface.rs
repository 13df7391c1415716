//! Data-to-model correspondences: each labelled point against the hull of its bone.
//!
//! Outside the hull the match is the exact closest point on its surface (on a face, an edge
//! or a corner): a plane alone would call a point beside a finger's end close to it, and give
//! a wrongly bent finger a basin of its own. Inside, it is the face the point lies least deep
//! under (point-to-plane, as Melax's constraints act along the face normal), among the faces
//! that turn towards the camera: seen from the camera every point lies on such a surface.

use handpose_model::{Bone, HandModel, MAX_HULL_VERTICES};
use nalgebra::{Isometry3, IsometryMatrix3, Point3, Vector3};

/// A bone's world pose with its rotation as a matrix: a point is taken into a bone's frame
/// for every match, and a matrix does that in a third of a quaternion's work.
pub type Frame = IsometryMatrix3<f32>;

/// The frames of `poses`.
pub fn frames(poses: &[Isometry3<f32>; Bone::COUNT]) -> [Frame; Bone::COUNT] {
    poses.map(|p| Frame::from_parts(p.translation, p.rotation.to_rotation_matrix()))
}

/// At most this many faces: a convex hull of `MAX_HULL_VERTICES` points has at most
/// `2·V − 4` triangles, and its faces are coplanar unions of them (a whole number of
/// [`LANES`]).
const MAX_FACES: usize = (2 * MAX_HULL_VERTICES).div_ceil(LANES) * LANES;
/// Faces of the largest hull of the mean and Intel's models (the palm's 30).
const USUAL_FACES: usize = 32;

/// One bone's face planes in its own frame.
#[derive(Clone, Debug)]
struct BonePlanes {
    normals: Vec<Vector3<f32>>,
    /// The planes [`LANES`] at a time, components apart, so that the distance to every plane
    /// vectorises; padded to whole lanes with planes no point lies in front of (normal 0,
    /// offset +∞).
    planes: Vec<PlaneLanes>,
    /// Each face's edges, in order round the face.
    polygons: Vec<Vec<Edge>>,
    /// Faces whose points are not the model's to explain: the forearm's cut end, where the
    /// segmentation's sphere, not the arm, ends the cloud.
    ignored: Vec<bool>,
    /// The hull's corners [`LANES`] at a time, padded to whole lanes with copies of the
    /// first, for [`is_nearest`]'s test against every corner at once.
    corners: Vec<Lanes>,
}

/// [`LANES`] vectors (planes' normals, or points), the components apart: one array a
/// component, so that the loops over them compile to whole-register arithmetic with no
/// iterator to step for each.
#[derive(Clone, Copy, Debug)]
struct Lanes {
    x: [f32; LANES],
    y: [f32; LANES],
    z: [f32; LANES],
}

/// [`LANES`] planes: their normals and offsets.
#[derive(Clone, Copy, Debug)]
struct PlaneLanes {
    n: Lanes,
    d: [f32; LANES],
}

/// Lane `c` of `v` (a whole number of [`LANES`] long).
fn lane(v: &[f32], c: usize) -> [f32; LANES] {
    std::array::from_fn(|k| v[c * LANES + k])
}

/// `xs`, `ys` and `zs` (equally long, a whole number of [`LANES`]) as lanes.
fn to_lanes(xs: &[f32], ys: &[f32], zs: &[f32]) -> Vec<Lanes> {
    (0..xs.len() / LANES)
        .map(|c| Lanes {
            x: lane(xs, c),
            y: lane(ys, c),
            z: lane(zs, c),
        })
        .collect()
}

/// The larger of `a` and `b`, neither of which is NaN: a comparison and a select, where
/// `f32::max` also tests for NaN.
#[inline(always)]
fn larger(a: f32, b: f32) -> f32 {
    if b > a { b } else { a }
}

/// Planes and corners measured at a time: the width of the vector registers every x86-64
/// has, so that the compiler's vector code needs no wider ones.
const LANES: usize = 4;

/// One edge of a face, from corner `a` along `d` to the next corner, with what the nearest
/// point search needs of it precomputed.
#[derive(Clone, Copy, Debug)]
struct Edge {
    a: Point3<f32>,
    d: Vector3<f32>,
    /// `1 / |d|²`.
    inv_len2: f32,
    /// In the face's plane, perpendicular to the edge, towards the face's inside.
    inward: Vector3<f32>,
}

/// The edges of the convex polygon `corners` (counter-clockwise seen from outside) of the
/// face with normal `n`.
fn edges(corners: &[Point3<f32>], n: &Vector3<f32>) -> Vec<Edge> {
    (0..corners.len())
        .map(|i| {
            let a = corners[i];
            let d = corners[(i + 1) % corners.len()] - a;
            Edge {
                a,
                d,
                inv_len2: 1.0 / d.norm_squared().max(1e-12),
                inward: n.cross(&d),
            }
        })
        .collect()
}

/// The planes of every bone of a model.
#[derive(Clone, Debug)]
pub struct HullPlanes {
    bones: Vec<BonePlanes>,
    /// Each bone's bounding box in its own frame (lowest, highest corner): no point of the
    /// hull is nearer to a point than the box, which rules most bones out of a nearest-bone
    /// search for the cost of one transform.
    boxes: Vec<(Vector3<f32>, Vector3<f32>)>,
    /// Each box's centre (bone frame) and half diagonal: a sphere round the hull, tested
    /// before the box because it needs no rotation.
    spheres: Vec<(Point3<f32>, f32)>,
}

/// Every bone's bounding sphere at one pose (world frame), the components apart: a point's
/// distance to all of them is one vectorised pass, which rules out most bones of a
/// nearest-bone search at once.
#[derive(Clone, Copy, Debug)]
pub struct BoneSpheres {
    x: [f32; Bone::COUNT],
    y: [f32; Bone::COUNT],
    z: [f32; Bone::COUNT],
    r: [f32; Bone::COUNT],
}

impl BoneSpheres {
    /// Whether bone `c`'s sphere lies `bound` or farther from `p`: no point of the bone is
    /// nearer than `bound`.
    pub fn beyond(&self, c: usize, p: &Point3<f32>, bound: f32) -> bool {
        let (dx, dy, dz) = (p.x - self.x[c], p.y - self.y[c], p.z - self.z[c]);
        let reach = bound + self.r[c];
        dx * dx + dy * dy + dz * dz >= reach * reach
    }

    /// Each bone's distance from `p` to its sphere (negative inside): a lower bound of the
    /// distance to the bone.
    pub fn gaps(&self, p: &Point3<f32>) -> [f32; Bone::COUNT] {
        std::array::from_fn(|c| {
            let (dx, dy, dz) = (p.x - self.x[c], p.y - self.y[c], p.z - self.z[c]);
            (dx * dx + dy * dy + dz * dz).sqrt() - self.r[c]
        })
    }
}

/// A point's match on its bone.
#[derive(Clone, Copy, Debug)]
pub struct Match {
    /// Signed distance from the face's plane, positive outside (mm).
    pub distance: f32,
    /// The face's outward normal, world frame.
    pub normal: Vector3<f32>,
    /// The point's foot on the face's plane, world frame.
    pub foot: Point3<f32>,
    /// The normal in the bone's own frame.
    pub local_normal: Vector3<f32>,
    /// The foot in the bone's own frame.
    pub local_foot: Point3<f32>,
}

impl Match {
    /// The match of `x` against a foot and normal held in the bone's frame, the bone at
    /// `pose`: the correspondence of an earlier search, moved with its bone.
    pub fn held(
        pose: &Frame,
        local_foot: Point3<f32>,
        local_normal: Vector3<f32>,
        x: &Point3<f32>,
    ) -> Match {
        let foot = pose * local_foot;
        let normal = pose * local_normal;
        Match {
            distance: normal.dot(&(x - foot)),
            normal,
            foot,
            local_normal,
            local_foot,
        }
    }
}

impl HullPlanes {
    /// The planes of `model`'s hulls.
    pub fn new(model: &HandModel) -> HullPlanes {
        let bones = model
            .bones
            .iter()
            .enumerate()
            .map(|(b, shape)| {
                let normals: Vec<_> = shape.faces.iter().map(|f| f.normal).collect();
                // The forearm's frame starts at its cut (elbow-side) end, +z towards the wrist.
                let ignored = normals
                    .iter()
                    .map(|n| b == Bone::Forearm.index() && n.z < -0.9)
                    .collect();
                let corner = |k: usize| {
                    let mut v: Vec<f32> = shape.hull.iter().map(|p| p[k]).collect();
                    v.resize(shape.hull.len().div_ceil(LANES) * LANES, v[0]);
                    v
                };
                let lanes = normals.len().div_ceil(LANES) * LANES;
                let padded = |v: Vec<f32>, pad: f32| {
                    let mut v = v;
                    v.resize(lanes, pad);
                    v
                };
                let component = |k: usize| padded(normals.iter().map(|n| n[k]).collect(), 0.0);
                let offsets = padded(
                    shape.faces.iter().map(|f| f.offset).collect(),
                    f32::INFINITY,
                );
                let normals_lanes = to_lanes(&component(0), &component(1), &component(2));
                BonePlanes {
                    corners: to_lanes(&corner(0), &corner(1), &corner(2)),
                    planes: normals_lanes
                        .into_iter()
                        .enumerate()
                        .map(|(c, n)| PlaneLanes {
                            n,
                            d: lane(&offsets, c),
                        })
                        .collect(),
                    polygons: shape
                        .faces
                        .iter()
                        .map(|f| {
                            let corners: Vec<_> =
                                f.polygon.iter().map(|&i| shape.hull[i as usize]).collect();
                            edges(&corners, &f.normal)
                        })
                        .collect(),
                    normals,
                    ignored,
                }
            })
            .collect();
        let boxes: Vec<(Vector3<f32>, Vector3<f32>)> = model
            .bones
            .iter()
            .map(|shape| {
                shape.hull.iter().fold(
                    (Vector3::repeat(f32::MAX), Vector3::repeat(f32::MIN)),
                    |(lo, hi), p| (lo.inf(&p.coords), hi.sup(&p.coords)),
                )
            })
            .collect();
        let spheres = boxes
            .iter()
            .map(|(lo, hi)| (Point3::from((lo + hi) * 0.5), (hi - lo).norm() * 0.5))
            .collect();
        HullPlanes {
            bones,
            boxes,
            spheres,
        }
    }

    /// Every bone's bounding sphere at `poses`.
    pub fn spheres(&self, poses: &[Frame; Bone::COUNT]) -> BoneSpheres {
        let centres: [Point3<f32>; Bone::COUNT] =
            std::array::from_fn(|b| poses[b] * self.spheres[b].0);
        BoneSpheres {
            x: centres.map(|c| c.x),
            y: centres.map(|c| c.y),
            z: centres.map(|c| c.z),
            r: std::array::from_fn(|b| self.spheres[b].1),
        }
    }

    /// A lower bound of the distance from `local` (bone frame) to `bone`'s surface: the
    /// distance to its bounding box (0 inside).
    fn lower_bound(&self, bone: usize, local: &Point3<f32>) -> f32 {
        let (lo, hi) = &self.boxes[bone];
        let out = (lo - local.coords)
            .sup(&(local.coords - hi))
            .sup(&Vector3::zeros());
        out.norm()
    }

    /// The match of world point `x` on `bone` at world pose `pose`, seen along the camera ray
    /// `ray` (from the camera towards the point, any length); `None` when the point belongs
    /// to an ignored face.
    pub fn closest(
        &self,
        bone: usize,
        pose: &Frame,
        x: &Point3<f32>,
        ray: &Vector3<f32>,
    ) -> Option<Match> {
        self.closest_within(bone, pose, x, ray, f32::INFINITY)
    }

    /// [`HullPlanes::closest`] for a caller that only takes a match nearer than `bound`
    /// (mm): `None` also when the point lies outside at `bound` or farther. A bone that
    /// competes for a point is usually far from it, and its bounding box tells that for one
    /// transform, else its farthest plane for the cost of the planes alone, before any
    /// face's polygon is searched.
    pub fn closest_within(
        &self,
        bone: usize,
        pose: &Frame,
        x: &Point3<f32>,
        ray: &Vector3<f32>,
        bound: f32,
    ) -> Option<Match> {
        let local = pose.inverse_transform_point(x);
        if bound < f32::INFINITY && self.lower_bound(bone, &local) >= bound {
            return None;
        }
        // The signed distances' buffer is cleared on every call: one sized for the usual
        // hull, not the largest, keeps that to a few stores.
        let nf = self.bones[bone].planes.len() * LANES;
        debug_assert!(nf <= MAX_FACES && nf.is_multiple_of(LANES));
        if nf <= USUAL_FACES {
            let mut signed = [0.0f32; USUAL_FACES];
            self.closest_at(bone, pose, &local, ray, bound, &mut signed[..nf])
        } else {
            let mut signed = [0.0f32; MAX_FACES];
            self.closest_at(bone, pose, &local, ray, bound, &mut signed[..nf])
        }
    }

    /// [`HullPlanes::closest_within`] of `local` (bone frame), with a buffer for its
    /// distances from every face's plane.
    fn closest_at(
        &self,
        bone: usize,
        pose: &Frame,
        local: &Point3<f32>,
        ray: &Vector3<f32>,
        bound: f32,
        signed: &mut [f32],
    ) -> Option<Match> {
        let planes = &self.bones[bone];
        let local = *local;
        // Whole lanes at a time, so that the planes' distances and their maximum vectorise;
        // the padding's planes give −∞.
        let mut top = [f32::NEG_INFINITY; LANES];
        for (s, p) in signed.chunks_exact_mut(LANES).zip(&planes.planes) {
            for k in 0..LANES {
                s[k] = p.n.x[k] * local.x + p.n.y[k] * local.y + p.n.z[k] * local.z - p.d[k];
                top[k] = larger(top[k], s[k]);
            }
        }
        let top = top.into_iter().fold(f32::NEG_INFINITY, f32::max);
        if top > 0.0 && top >= bound {
            return None;
        }
        // The first face at the maximum, as a scan keeping the first of equals would find.
        let any = (top, signed.iter().position(|&s| s == top)?);
        if any.0 > 0.0 {
            return self.outside(bone, pose, &local, signed, any, bound * bound);
        }
        // Faces turned away from the camera cannot be where the camera saw the point.
        let local_ray = pose.inverse_transform_vector(ray);
        let limit = 0.2 * local_ray.norm();
        let mut best = (f32::NEG_INFINITY, usize::MAX);
        for (f, (n, &s)) in planes.normals.iter().zip(signed.iter()).enumerate() {
            if s > best.0 && n.dot(&local_ray) < limit {
                best = (s, f);
            }
        }
        let (distance, f) = if best.1 == usize::MAX { any } else { best };
        if planes.ignored[f] {
            return None;
        }
        let n = planes.normals[f];
        let foot = local - n * distance;
        Some(Match {
            distance,
            normal: pose * n,
            foot: pose * foot,
            local_normal: n,
            local_foot: foot,
        })
    }

    /// The exact closest surface point to `local` (bone frame), which lies outside: the
    /// nearest over the faces it lies in front of (`signed` > 0) of its foot on that face's
    /// polygon, face `top.1` the farthest (at `top.0`); `None` when it is `bound2` (squared)
    /// or farther.
    fn outside(
        &self,
        bone: usize,
        pose: &Frame,
        local: &Point3<f32>,
        signed: &[f32],
        top: (f32, usize),
        bound2: f32,
    ) -> Option<Match> {
        let planes = &self.bones[bone];
        // No point of the hull is nearer than the farthest plane the point lies in front of,
        // so when its foot on that face lies inside the face it is the answer, and no face
        // whose plane is farther than the best so far can do better.
        let (s_top, top) = top;
        let n = &planes.normals[top];
        let (q, inside) = closest_on_polygon(&planes.polygons[top], &(local - n * s_top));
        let mut best = ((local - q).norm_squared(), q, top);
        // The top face's nearest point is usually the hull's too (on an edge or corner the
        // top face shares): one test against the corners says so, for a fraction of the
        // cost of measuring every other face the point lies in front of.
        if !inside && !is_nearest(planes, local, &q) {
            for (f, (n, &s)) in planes.normals.iter().zip(signed).enumerate() {
                if s <= 0.0 || f == top || s * s >= best.0 || s * s >= bound2 {
                    continue;
                }
                let (q, _) = closest_on_polygon(&planes.polygons[f], &(local - n * s));
                let dist2 = (local - q).norm_squared();
                if dist2 < best.0 {
                    best = (dist2, q, f);
                }
            }
        }
        if best.0 >= bound2 {
            return None;
        }
        self.outside_match(bone, pose, local, best)
    }

    /// The match of the outside point `local` whose nearest surface point is `best`
    /// (squared distance, point, face).
    fn outside_match(
        &self,
        bone: usize,
        pose: &Frame,
        local: &Point3<f32>,
        best: (f32, Point3<f32>, usize),
    ) -> Option<Match> {
        let planes = &self.bones[bone];
        let (dist2, q, f) = best;
        if f == usize::MAX || planes.ignored[f] {
            return None;
        }
        let distance = dist2.sqrt();
        let n = if distance > 1e-6 {
            (local - q) / distance
        } else {
            planes.normals[f]
        };
        Some(Match {
            distance,
            normal: pose * n,
            foot: pose * q,
            local_normal: n,
            local_foot: q,
        })
    }
}

/// Whether `q`, a point of the hull of `planes`, is the hull's nearest to `x` (all bone
/// frame): the hull is convex and spanned by its corners, so `q` is nearest exactly when no
/// corner `v` lies ahead of it towards `x`, `(x − q)·(v − q) ≤ 0`. The tolerance admits only
/// points within about a micrometre of the nearest.
fn is_nearest(planes: &BonePlanes, x: &Point3<f32>, q: &Point3<f32>) -> bool {
    let d = x - q;
    let tolerance = 1e-3 * d.norm();
    let mut ahead = [f32::NEG_INFINITY; LANES];
    for v in &planes.corners {
        for (k, a) in ahead.iter_mut().enumerate() {
            let along = d.x * (v.x[k] - q.x) + d.y * (v.y[k] - q.y) + d.z * (v.z[k] - q.z);
            *a = larger(*a, along);
        }
    }
    ahead.into_iter().fold(f32::NEG_INFINITY, f32::max) <= tolerance
}

/// The point of the convex polygon with `edges` nearest to `y`, a point in its plane, and
/// whether `y` itself lies inside. Outside, the nearest point lies on an edge whose line has
/// `y` on its outer side, so only those edges are measured.
fn closest_on_polygon(edges: &[Edge], y: &Point3<f32>) -> (Point3<f32>, bool) {
    let mut inside = true;
    let mut best = (f32::INFINITY, *y);
    for e in edges {
        let ay = y - e.a;
        if ay.dot(&e.inward) >= 0.0 {
            continue;
        }
        inside = false;
        let t = (ay.dot(&e.d) * e.inv_len2).clamp(0.0, 1.0);
        let p = e.a + e.d * t;
        let d = (y - p).norm_squared();
        if d < best.0 {
            best = (d, p);
        }
    }
    if inside { (*y, true) } else { (best.1, false) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handpose_model::HandModel;

    /// The corner test's shortcut changes no match: around every bone, at random, the
    /// outside points' nearest surface points are those of measuring every face the point
    /// lies in front of (the search before the shortcut), to a micrometre.
    #[test]
    fn the_corner_test_keeps_the_exact_nearest_point() {
        let model = HandModel::mean();
        let planes = HullPlanes::new(&model);
        let pose = Frame::identity();
        // A fixed linear congruential sequence: the same points on every run.
        let mut uniform = super::super::fixed_uniform();
        let mut shortcut_taken = 0;
        for (b, bone) in planes.bones.iter().enumerate() {
            let (lo, hi) = planes.boxes[b];
            for _ in 0..2000 {
                let t = Vector3::new(uniform(), uniform(), uniform());
                let local =
                    Point3::from(lo + (hi - lo).component_mul(&(t * 1.6)) - (hi - lo) * 0.3);
                let signed: Vec<f32> = bone
                    .normals
                    .iter()
                    .enumerate()
                    .map(|(f, n)| n.dot(&local.coords) - bone.planes[f / LANES].d[f % LANES])
                    .collect();
                if signed.iter().all(|&s| s <= 0.0) {
                    continue;
                }
                let exhaustive = bone
                    .normals
                    .iter()
                    .zip(&signed)
                    .zip(&bone.polygons)
                    .filter(|((_, s), _)| **s > 0.0)
                    .map(|((n, &s), poly)| {
                        let (q, _) = closest_on_polygon(poly, &(local - n * s));
                        (local - q).norm()
                    })
                    .fold(f32::INFINITY, f32::min);
                let Some(m) = planes.closest(b, &pose, &local, &Vector3::z()) else {
                    continue;
                };
                assert!(
                    (m.distance - exhaustive).abs() < 1e-3,
                    "bone {b} at {local}: {} against {exhaustive}",
                    m.distance
                );
                let top = signed.iter().copied().fold(f32::NEG_INFINITY, f32::max);
                let f = signed.iter().position(|&s| s == top).unwrap();
                let (q, inside) =
                    closest_on_polygon(&bone.polygons[f], &(local - bone.normals[f] * top));
                if !inside && is_nearest(bone, &local, &q) {
                    shortcut_taken += 1;
                }
            }
        }
        // The test means something only if the shortcut was taken often.
        assert!(
            shortcut_taken > 1000,
            "the shortcut was taken {shortcut_taken} times"
        );
    }

    /// Outside points match the exact closest point of the hull (checked against a dense
    /// search over the hull's surface triangles' vertices and edges is overkill: against
    /// brute force over many points of every face).
    #[test]
    fn outside_matches_are_the_closest_surface_points() {
        let model = HandModel::mean();
        let planes = HullPlanes::new(&model);
        let bone = Bone::IndexMiddle.index();
        let pose = Frame::identity();
        let shape = &model.bones[bone];
        // Dense samples of the surface: each face's polygon, fanned and subdivided.
        let mut surface = Vec::new();
        for f in &shape.faces {
            let c: Vec<_> = f.polygon.iter().map(|&i| shape.hull[i as usize]).collect();
            for i in 1..c.len() - 1 {
                for a in 0..=20 {
                    for b in 0..=(20 - a) {
                        let (u, v) = (a as f32 / 20.0, b as f32 / 20.0);
                        surface.push(c[0] + (c[i] - c[0]) * u + (c[i + 1] - c[0]) * v);
                    }
                }
            }
        }
        for p in [
            Point3::new(30.0, 2.0, 5.0),
            Point3::new(0.0, 0.0, 60.0),
            Point3::new(-12.0, 14.0, -9.0),
            Point3::new(4.0, -25.0, 10.0),
        ] {
            let m = planes
                .closest(bone, &pose, &p, &Vector3::new(0.0, 0.0, 1.0))
                .expect("not an ignored face");
            let brute = surface
                .iter()
                .map(|q| (p - q).norm())
                .fold(f32::INFINITY, f32::min);
            assert!(m.distance > 0.0, "{p} is outside");
            assert!(
                (m.distance - brute).abs() < 0.5,
                "{p}: matched {} brute force {brute}",
                m.distance
            );
        }
    }
}
