//! Binding the labelled points to the bodies, and this step's data pulls.

use super::Fitter;
use super::sums::{BodySums, moved};
use crate::world::{BODIES, Pull};
use handpose_depth::DepthFrame;
use nalgebra::{Isometry3, Point3, Vector3};

impl Fitter {
    /// Point `q` on body `b` as a point-to-plane residual: the surface point, its outward normal and
    /// how far along it the surface should move to reach the point (signed, mm). A point
    /// behind its body as the camera sees it binds at the ray's entry, along the face normal
    /// there (with `normal_binding`; else along the ray, the whole depth gap); any other at its
    /// closest surface point. `None` for a point on the forearm's cut end, which the
    /// segmentation places wherever its sphere ends.
    #[inline]
    fn bind(
        &self,
        q: &Point3<f32>,
        b: usize,
        poses: &[Isometry3<f32>; BODIES],
    ) -> Option<(Point3<f32>, Vector3<f32>, f32)> {
        let r = q.coords.norm();
        let mut found = None;
        if r > 1e-3 {
            let dir = q.coords / r;
            let (c, rad) = self.world.bounding_sphere(b);
            let cw = poses[b] * c;
            let t = cw.coords.dot(&dir).clamp(0.0, r);
            if (cw.coords - dir * t).norm() <= rad
                && let Some((hit, n)) = self.world.camera_ray_normal(b, &dir, r)
                && hit < r - 0.5
            {
                let s = Point3::from(dir * hit);
                found = Some(if self.params.normal_binding {
                    (s, n, n.dot(&(q - s)))
                } else {
                    (s, -dir, hit - r)
                });
            }
        }
        let (s, n, res) = found.or_else(|| {
            let (s, inside) = self.world.project(b, q);
            let d = q - s;
            let len = d.norm();
            (len > 1e-6).then(|| {
                let n = d / len;
                if inside { (s, -n, -len) } else { (s, n, len) }
            })
        })?;
        // The forearm's frame starts at its cut (elbow-side) end, +z towards the wrist.
        if b == 0 && (poses[0].rotation.inverse() * n).z < -0.9 {
            return None;
        }
        Some((s, n, res))
    }

    /// Constraint `i` bound to its labelled body, or to another body whose surface lies nearer
    /// by more than `reassign_margin_mm` (the forest's labels are right on average, not point
    /// by point: the label proposes, the geometry of the current pose decides, as in the
    /// refined fit). Returns the body with the residual of [`Fitter::bind`].
    pub(super) fn bind_reassigned(
        &self,
        i: usize,
        poses: &[Isometry3<f32>; BODIES],
        com: &[Point3<f32>; BODIES],
    ) -> Option<(usize, Point3<f32>, Vector3<f32>, f32)> {
        let q = &self.pts[i];
        let b = self.body[i] as usize;
        let own = self.bind(q, b, poses);
        // A sure label keeps its point: one of probability 1 (the oracle's) gives way only to
        // a body 20 margins nearer.
        let margin = self.params.reassign_margin_mm / (1.0 - self.weight[i]).max(0.05);
        if margin <= 0.0 {
            return own.map(|(s, n, r)| (b, s, n, r));
        }
        let own_d = own.map_or(f32::MAX, |(_, _, r)| r.abs());
        let mut best = (b, own_d - margin);
        for (c, cw) in com.iter().enumerate() {
            if c == b {
                continue;
            }
            // The bounding sphere about the centroid bounds the distance from below.
            let (_, rad) = self.world.bounding_sphere(c);
            if (q - cw).norm() - rad >= best.1 {
                continue;
            }
            let (s, inside) = self.world.project(c, q);
            let d = if inside { 0.0 } else { (q - s).norm() };
            if d < best.1 {
                best = (c, d);
            }
        }
        if best.0 == b {
            return own.map(|(s, n, r)| (b, s, n, r));
        }
        self.bind(q, best.0, poses)
            .map(|(s, n, r)| (best.0, s, n, r))
    }

    /// This step's data pulls: per body, the damped least-squares motion of its point-to-plane
    /// residuals (and, for a body without labels, the pull of its centroid behind the observed
    /// surface and into the silhouette) becomes the target of a motor spring that rapier solves
    /// with the joints. Records each point's distance.
    pub(super) fn apply_pull(&mut self, masked: Option<&DepthFrame>, radius: &[f32; BODIES]) {
        let poses = self.world.bone_poses();
        let com: [Point3<f32>; BODIES] = std::array::from_fn(|b| self.world.centroid(b));
        let mut sums = [BodySums::ZERO; BODIES];
        let p = &self.params;
        self.dist.clear();
        for i in 0..self.pts.len() {
            let bound = self.bind_reassigned(i, &poses, &com);
            let Some((b, s, n, r)) = bound else {
                self.dist.push(0.0);
                continue;
            };
            self.dist.push(r.abs());
            // Huber: beyond the cap a point pulls with a constant force.
            let robust = if r.abs() > p.point_cap_mm {
                p.point_cap_mm / r.abs()
            } else {
                1.0
            };
            let bw = if b == 0 { p.forearm_weight } else { 1.0 };
            sums[b].add_plane(&com[b], &s, &n, r, self.weight[i] * robust * bw);
        }
        if let Some(m) = masked.filter(|_| p.unseen_weight > 0.0) {
            let palm = com[1];
            for b in 0..BODIES {
                if self.counts[b] >= 3 {
                    continue;
                }
                if let Some(t) = self.unseen_target(&com[b], &palm, radius[b], m) {
                    let mut d = t - com[b];
                    let len = d.norm();
                    if len > p.point_cap_mm {
                        d *= p.point_cap_mm / len;
                    }
                    sums[b].add_shift(&d, p.unseen_weight * p.nominal_points / 3.0);
                }
            }
        }
        for (b, sum) in sums.iter().enumerate() {
            let pull = sum
                .solve(p.lm_damping, p.max_shift_mm, p.max_turn)
                .map(|(turn, shift)| {
                    let k = p.stiffness * sum.linear_weight();
                    // A finger bone turns about its joint under the pull on its centroid; a
                    // turn of its own would only wring it against the locked twist (measured:
                    // 31° past the limit on an index PIP). The palm and forearm turn.
                    let ka = if b < 2 {
                        p.stiffness * sum.angular_weight()
                    } else {
                        0.0
                    };
                    Pull {
                        target: moved(&poses[b], &com[b], &turn, &shift),
                        stiffness: k,
                        angular_stiffness: ka,
                        damping_ratio: p.damping_ratio,
                        max_force: k * p.motor_cap_mm,
                        max_torque: ka * p.motor_cap_mm / 20.0,
                    }
                });
            self.world.set_pull(b, pull.as_ref());
        }
    }

    /// Where an unseen body's centroid should go: nowhere if it projects onto the hand behind
    /// the observed surface; pushed behind the surface if it floats in front of it; pulled to
    /// the silhouette (the first hand pixel on the image line towards the palm) if it projects
    /// off the hand. The paper's precondition 4: what is not observed lies behind what is.
    fn unseen_target(
        &self,
        c: &Point3<f32>,
        palm: &Point3<f32>,
        radius: f32,
        masked: &DepthFrame,
    ) -> Option<Point3<f32>> {
        let k = masked.intrinsics;
        if c.z <= 1.0 {
            return None;
        }
        let uv = k.project(c);
        let read = |u: f32, v: f32| match masked.get(u.round() as i32, v.round() as i32) {
            Some(d) if d > 0 => Some(d as f32),
            _ => None,
        };
        if let Some(d) = read(uv.x, uv.y) {
            let behind = d + radius;
            return (c.z < behind - 2.0).then(|| {
                let p = k.back_project(uv.x, uv.y, behind);
                Point3::new(p.x, p.y, behind)
            });
        }
        let to = k.project(palm);
        let (du, dv) = (to.x - uv.x, to.y - uv.y);
        let n = du.abs().max(dv.abs()).ceil().clamp(1.0, 400.0) as usize;
        for i in 1..=n {
            let t = i as f32 / n as f32;
            let (u, v) = (uv.x + du * t, uv.y + dv * t);
            if let Some(d) = read(u, v) {
                return Some(k.back_project(u, v, d + radius));
            }
        }
        None
    }
}
