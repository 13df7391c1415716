//! Self-collision: the bones of neighbouring digits must not pass into each other.
//!
//! The data terms alone let two fingers share one finger's points (a forest that calls the
//! middle finger's pixels "ring" pulls the ring finger into the middle one), and nothing in
//! the priors keeps them apart. After htrack (Tagliasacchi et al. 2015), each digit bone is
//! a capsule inside its hull (the segment along its long axis, the radius of its thinner
//! side), and a pair of neighbouring digits' capsules that overlap gets a residual of half the
//! overlap on each bone, pushing them apart along the line between their nearest axis points.

use super::dofs::{DofLayout, MAX_DOFS};
use super::jacobian::Kinematics;
use super::normal_equations::NormalEquations;
use handpose_model::{Bone, Finger, HandModel};
use nalgebra::{Point3, Vector3};

/// A capsule in its bone's frame: the axis from `a` to `b` and the radius (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capsule {
    /// One end of the axis.
    pub a: Point3<f32>,
    /// The other end.
    pub b: Point3<f32>,
    /// The radius.
    pub radius: f32,
}

/// Pairs of bones that may collide: every bone of a digit with every bone of the next
/// digit (thumb and index, index and middle, middle and ring, ring and pinky).
pub fn pairs() -> Vec<(usize, usize)> {
    Finger::ALL
        .windows(2)
        .flat_map(|w| {
            let (f, g) = (w[0].bones(), w[1].bones());
            f.into_iter()
                .flat_map(move |a| g.into_iter().map(move |b| (a.index(), b.index())))
        })
        .collect()
}

/// Each digit bone's capsule (`None` for the forearm and palm): along the hull box's long
/// (z) axis through the box's centre, the radius half the box's thinner side, the ends a
/// radius in from the box's ends.
pub fn capsules(model: &HandModel) -> [Option<Capsule>; Bone::COUNT] {
    std::array::from_fn(|b| {
        if b < Bone::ThumbMetacarpal.index() {
            return None;
        }
        let hull = &model.bones[b].hull;
        let (mut lo, mut hi) = (Vector3::repeat(f32::MAX), Vector3::repeat(f32::MIN));
        for p in hull {
            lo = lo.inf(&p.coords);
            hi = hi.sup(&p.coords);
        }
        let c = (lo + hi) * 0.5;
        let radius = 0.5 * (hi.x - lo.x).min(hi.y - lo.y);
        let half = (0.5 * (hi.z - lo.z) - radius).max(0.0);
        Some(Capsule {
            a: Point3::new(c.x, c.y, c.z - half),
            b: Point3::new(c.x, c.y, c.z + half),
            radius,
        })
    })
}

/// The nearest points of segments `p0 p1` and `q0 q1` (Ericson, Real-Time Collision
/// Detection, 5.1.9).
fn nearest_points(
    p0: &Point3<f32>,
    p1: &Point3<f32>,
    q0: &Point3<f32>,
    q1: &Point3<f32>,
) -> (Point3<f32>, Point3<f32>) {
    let (d1, d2, r) = (p1 - p0, q1 - q0, p0 - q0);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    const EPS: f32 = 1e-9;
    let (s, t) = if a <= EPS && e <= EPS {
        (0.0, 0.0)
    } else if a <= EPS {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > EPS {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    (p0 + d1 * s, q0 + d2 * t)
}

/// Adds the collision residuals of the bones at `kin`'s poses to `ne` with weight `w`, for
/// every pair of `pairs` whose capsules overlap; returns their energy.
pub fn add_collisions(
    ne: &mut NormalEquations,
    kin: &Kinematics,
    layout: &DofLayout,
    capsules: &[Option<Capsule>; Bone::COUNT],
    pairs: &[(usize, usize)],
    w: f32,
) -> f64 {
    let poses = &kin.poses;
    let mut row = [0.0f64; MAX_DOFS];
    let mut energy = 0.0;
    for &(i, j) in pairs {
        let (Some(ci), Some(cj)) = (&capsules[i], &capsules[j]) else {
            continue;
        };
        let (pi0, pi1) = (poses[i] * ci.a, poses[i] * ci.b);
        let (pj0, pj1) = (poses[j] * cj.a, poses[j] * cj.b);
        let (pi, pj) = nearest_points(&pi0, &pi1, &pj0, &pj1);
        let reach = ci.radius + cj.radius;
        let gap = pj - pi;
        let dist2 = gap.norm_squared();
        if dist2 >= reach * reach || dist2 < 1e-12 {
            continue;
        }
        let dist = dist2.sqrt();
        let n = gap / dist;
        let e = 0.5 * (reach - dist);
        // Each bone's nearest axis point moves back along the line between them: i's against
        // n, j's along it.
        for (b, p, dir) in [(i, pi, n), (j, pj, -n)] {
            let moving = layout.moving(b);
            let r = &mut row[..moving.len()];
            kin.row(layout, b, &p, &dir, 0.0, r);
            ne.add(moving, r, e as f64, w as f64);
            energy += 0.5 * (w * e * e) as f64;
        }
    }
    energy
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Crossing, parallel and end-to-end segments give the nearest points a dense search
    /// over both segments finds.
    #[test]
    fn nearest_points_of_segments_are_nearest() {
        let cases = [
            (
                [0.0, 0.0, 0.0],
                [10.0, 0.0, 0.0],
                [5.0, -5.0, 3.0],
                [5.0, 5.0, 3.0],
            ),
            (
                [0.0, 0.0, 0.0],
                [10.0, 0.0, 0.0],
                [2.0, 1.0, 0.0],
                [8.0, 1.0, 0.0],
            ),
            (
                [0.0, 0.0, 0.0],
                [10.0, 0.0, 0.0],
                [12.0, 3.0, 1.0],
                [20.0, 6.0, 2.0],
            ),
            (
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0],
                [1.0, 1.0, 1.0],
                [3.0, -1.0, 1.0],
            ),
        ];
        for (a, b, c, d) in cases {
            let [p0, p1, q0, q1] = [a, b, c, d].map(|v| Point3::new(v[0], v[1], v[2]));
            let (p, q) = nearest_points(&p0, &p1, &q0, &q1);
            let mut brute = f32::INFINITY;
            for s in 0..=200 {
                for t in 0..=200 {
                    let x = p0 + (p1 - p0) * (s as f32 / 200.0);
                    let y = q0 + (q1 - q0) * (t as f32 / 200.0);
                    brute = brute.min((x - y).norm());
                }
            }
            assert!(
                ((p - q).norm() - brute).abs() < 0.05,
                "{p0} {p1} / {q0} {q1}: {} against {brute}",
                (p - q).norm()
            );
        }
    }

    /// The deepest overlap (mm) of any pair's capsules at the kinematics' poses.
    fn deepest(kin: &Kinematics, caps: &[Option<Capsule>; Bone::COUNT]) -> f32 {
        pairs()
            .into_iter()
            .map(|(i, j)| {
                let (ci, cj) = (caps[i].unwrap(), caps[j].unwrap());
                let p = &kin.poses;
                let (a, b) = nearest_points(
                    &(p[i] * ci.a),
                    &(p[i] * ci.b),
                    &(p[j] * cj.a),
                    &(p[j] * cj.b),
                );
                ci.radius + cj.radius - (a - b).norm()
            })
            .fold(f32::NEG_INFINITY, f32::max)
    }

    /// Index and middle fingers posed into each other within their limits; steps on the
    /// collision term alone part them, and the term is silent once they are apart.
    #[test]
    fn overlapping_fingers_are_pushed_apart() {
        use crate::refine::dofs::PoseParams;
        use handpose_model::{HandPose, JointAngles};
        let model = HandModel::mean();
        let layout = DofLayout::new(&model);
        let caps = capsules(&model);
        let mut kin = Kinematics::new(&layout);
        // The deepest overlap of a thousand poses of the index and middle fingers drawn
        // within their joints' limits (a fixed sequence): the limits alone do not keep
        // neighbouring fingers apart.
        let mut uniform = super::super::fixed_uniform();
        let mut overlapped = (f32::NEG_INFINITY, None);
        for _ in 0..1000 {
            let mut pose = HandPose::facing_camera(Point3::new(0.0, 0.0, 400.0));
            for j in [Finger::Index, Finger::Middle]
                .iter()
                .flat_map(|f| f.joints())
            {
                let l = &model.joints[j.index()].limits;
                let a: [f32; 3] =
                    std::array::from_fn(|k| l.min[k] + uniform() * (l.max[k] - l.min[k]));
                pose.set_joint_angles(j, JointAngles::new(a[0], a[1], a[2]));
            }
            let params = PoseParams::from_pose(&model, &pose, 1.0);
            kin.update(&model, &layout, &params);
            let d = deepest(&kin, &caps);
            if d > overlapped.0 {
                overlapped = (d, Some(params));
            }
        }
        let (before, params) = overlapped;
        let mut params = params.unwrap();
        assert!(
            before > 2.0,
            "the index overlaps the middle finger by {before} mm"
        );
        let mut depth = before;
        for _ in 0..10 {
            kin.update(&model, &layout, &params);
            let mut ne = NormalEquations::new(layout.len());
            let e = add_collisions(&mut ne, &kin, &layout, &caps, &pairs(), 1.0);
            depth = deepest(&kin, &caps);
            if depth <= 0.0 {
                assert_eq!(e, 0.0);
                break;
            }
            assert!(e > 0.0);
            let step = ne.solve(1e-3, 1e-2).expect("solves").to_vec();
            params.apply(&layout, &step, &model, (0.75, 1.3));
        }
        assert!(
            depth < 0.5,
            "still {depth} mm deep after 10 steps (from {before} mm)"
        );
    }

    /// The neighbouring digits' pairs: 4 neighbours × 9 bone pairs, none with the palm.
    #[test]
    fn pairs_are_neighbouring_digits_bones() {
        let p = pairs();
        assert_eq!(p.len(), 36);
        assert!(p.iter().all(|&(a, b)| a >= 2 && b >= 2 && a < b));
        assert!(p.contains(&(Bone::IndexProximal.index(), Bone::MiddleProximal.index())));
        assert!(!p.contains(&(Bone::IndexProximal.index(), Bone::RingProximal.index())));
    }
}
