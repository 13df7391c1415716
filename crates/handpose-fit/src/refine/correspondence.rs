//! Which bone a labelled point is matched to.
//!
//! The forest's arg-max alone puts many points on a neighbouring finger: its labels are
//! right on average, not point by point. So the label proposes, and the geometry of the
//! current pose decides: the runner-up label competes on distance, and with a margin set,
//! any bone whose surface lies nearer by more than the margin takes the point (articulated
//! ICP's nearest-surface correspondence, as in htrack; the margin keeps the labels' say where
//! the geometry is ambiguous, and keeps a wrongly placed finger from stealing its
//! neighbour's points one millimetre at a time).

use super::surface::{Frame, HullPlanes, Match};
use handpose_model::Bone;
use nalgebra::Point3;

/// The bone `x` is matched to and its match: `label`, or `alternative` if nearer, or with
/// `margin` any bone nearer than both by more than the margin. `None` when the label's
/// match is on an ignored face (the forearm's cut end). `last`: the bone it was matched to
/// at the last search, if any, which is measured first among the other bones: it usually
/// wins again, and the bound it sets rules most of the rest out before their planes are
/// measured (the same bone is found, but for exact ties of distance).
#[allow(clippy::too_many_arguments)]
pub fn correspond(
    planes: &HullPlanes,
    poses: &[Frame; Bone::COUNT],
    spheres: &[(Point3<f32>, f32); Bone::COUNT],
    x: &Point3<f32>,
    label: usize,
    alternative: Option<usize>,
    margin: Option<f32>,
    last: Option<usize>,
) -> Option<(usize, Match)> {
    let mut m = planes.closest(label, &poses[label], x, &x.coords)?;
    let mut b = label;
    // A bone whose bounding sphere lies `bound` or farther cannot be nearer than `bound`:
    // most competitors are ruled out so, before any transform (their boxes come next, in
    // `closest_within`).
    let beyond = |c: usize, bound: f32| {
        let (centre, radius) = &spheres[c];
        let reach = bound + radius;
        (x - centre).norm_squared() >= reach * reach
    };
    if let Some(alt) = alternative
        && !beyond(alt, m.distance.abs())
        && let Some(m2) = planes.closest_within(alt, &poses[alt], x, &x.coords, m.distance.abs())
        && m2.distance.abs() < m.distance.abs()
    {
        m = m2;
        b = alt;
    }
    let Some(margin) = margin else {
        return Some((b, m));
    };
    let mut best = m.distance.abs() - margin;
    let first = last.filter(|&c| c != label && c != b && c < Bone::COUNT);
    let rest = (0..Bone::COUNT).filter(|&c| Some(c) != first);
    for c in first.into_iter().chain(rest) {
        // `best` only falls: at zero nothing can be nearer.
        if best <= 0.0 {
            break;
        }
        if c == label || c == b || beyond(c, best) {
            continue;
        }
        if let Some(m2) = planes.closest_within(c, &poses[c], x, &x.coords, best)
            && m2.distance.abs() < best
        {
            best = m2.distance.abs();
            m = m2;
            b = c;
        }
    }
    Some((b, m))
}

#[cfg(test)]
mod tests {
    use super::*;
    use handpose_model::{HandModel, HandPose};

    type Spheres = [(Point3<f32>, f32); Bone::COUNT];

    /// The mean hand, flat and facing the camera 400 mm away: its model, planes, bone
    /// frames and bounding spheres.
    fn flat_hand() -> (HandModel, HullPlanes, [Frame; Bone::COUNT], Spheres) {
        let model = HandModel::mean();
        let planes = HullPlanes::new(&model);
        let poses = super::super::surface::frames(
            &model.bone_poses(&HandPose::facing_camera(Point3::new(0.0, 0.0, 400.0))),
        );
        let s = planes.spheres(&poses);
        (model, planes, poses, s)
    }

    /// The bone measured first changes no match: round a hand, at random, every point with
    /// every bone (and none) as its last match gets the same bone and distance.
    #[test]
    fn the_last_bone_first_finds_the_same_match() {
        let (_, planes, poses, s) = flat_hand();
        let mut uniform = super::super::fixed_uniform();
        let mut moved = 0;
        for _ in 0..3000 {
            let x = Point3::new(
                -90.0 + 180.0 * uniform(),
                -110.0 + 220.0 * uniform(),
                350.0 + 100.0 * uniform(),
            );
            let label = (uniform() * Bone::COUNT as f32) as usize % Bone::COUNT;
            let key = |r: Option<(usize, Match)>| r.map(|(b, m)| (b, m.distance));
            let plain = key(correspond(
                &planes,
                &poses,
                &s,
                &x,
                label,
                None,
                Some(5.0),
                None,
            ));
            if plain.is_some_and(|(b, _)| b != label) {
                moved += 1;
            }
            for last in 0..Bone::COUNT {
                let first = correspond(&planes, &poses, &s, &x, label, None, Some(5.0), Some(last));
                assert_eq!(key(first), plain, "{x} labelled {label}, last {last}");
            }
        }
        // Meaningful only if many points went to a bone other than their label.
        assert!(moved > 300, "{moved} points matched another bone");
    }

    /// A point on the index distal bone's surface that the forest called the ring distal bone goes to the
    /// index tip with a margin, stays with the label without one, and a point about as near
    /// to both keeps its label.
    #[test]
    fn the_geometry_overrides_a_label_only_by_more_than_the_margin() {
        let (model, planes, poses, s) = flat_hand();
        let index = Bone::IndexDistal.index();
        let ring = Bone::RingDistal.index();
        // Just outside the index distal bone's hull, towards the camera.
        let c = poses[index] * model.bones[index].centroid;
        let x = (0..200)
            .map(|k| c - nalgebra::Vector3::z() * k as f32 * 0.1)
            .find(|x| {
                planes
                    .closest(index, &poses[index], x, &x.coords)
                    .is_some_and(|m| m.distance > 0.5)
            })
            .expect("leaves the hull");
        let (b, _) = correspond(&planes, &poses, &s, &x, ring, None, None, None).unwrap();
        assert_eq!(b, ring);
        let (b, m) = correspond(&planes, &poses, &s, &x, ring, None, Some(5.0), None).unwrap();
        assert_eq!(b, index);
        assert!(m.distance.abs() < 1.0, "{}", m.distance);
        // The runner-up label competes without a margin.
        let (b, _) = correspond(&planes, &poses, &s, &x, ring, Some(index), None, None).unwrap();
        assert_eq!(b, index);
        // A margin larger than the gap between the two keeps the label.
        let gap = planes
            .closest(ring, &poses[ring], &x, &x.coords)
            .unwrap()
            .distance
            .abs();
        let (b, _) =
            correspond(&planes, &poses, &s, &x, ring, None, Some(gap + 1.0), None).unwrap();
        assert_eq!(b, ring);
    }
}
