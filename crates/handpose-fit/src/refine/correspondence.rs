//! Which bone a labelled point is matched to.
//!
//! The forest's arg-max alone puts many points on a neighbouring finger: its labels are
//! right on average, not point by point. So the label proposes, and the geometry of the
//! current pose decides: the runner-up label competes on distance, and with a margin set,
//! any bone whose surface lies nearer by more than the margin takes the point (articulated
//! ICP's nearest-surface correspondence, as in htrack; the margin keeps the labels' say where
//! the geometry is ambiguous, and keeps a wrongly placed finger from stealing its
//! neighbour's points one millimetre at a time).

use super::surface::{BoneSpheres, Frame, HullPlanes, Match};
use handpose_model::Bone;
use nalgebra::Point3;

/// The bone `x` is matched to and its match: `label`, or `alternative` if nearer, or with
/// `margin` any bone nearer than both by more than the margin. `None` when the label's
/// match is on an ignored face (the forearm's cut end). `last`: the bone it was matched to
/// at the last search, if any, which is measured first: it usually wins again, and the bound
/// it sets rules most of the rest out before their planes are measured (the same bone is
/// found, but for exact ties of distance).
#[allow(clippy::too_many_arguments)]
pub fn correspond(
    planes: &HullPlanes,
    poses: &[Frame; Bone::COUNT],
    spheres: &BoneSpheres,
    x: &Point3<f32>,
    label: usize,
    alternative: Option<usize>,
    margin: Option<f32>,
    last: Option<usize>,
) -> Option<(usize, Match)> {
    let search = Search {
        planes,
        poses,
        spheres,
        x,
    };
    // A point the last search gave to another bone was usually mislabelled, and its label's
    // bone is then far: measured only up to where it could still keep the point, it is
    // mostly ruled out by its box or its farthest plane, without the exact search of its
    // surface. The forearm's label is measured in full: only its exact match tells an
    // ignored face (no match at all) from a far one.
    let forearm = Bone::Forearm.index();
    if let Some(margin) = margin
        && let Some(c) = last.filter(|&c| c != label && Some(c) != alternative && c < Bone::COUNT)
        && label != forearm
        && let Some(on_last) = planes.closest(c, &poses[c], x, &x.coords)
    {
        return Some(search.after_last(label, alternative, margin, (c, on_last)));
    }
    let mut m = planes.closest(label, &poses[label], x, &x.coords)?;
    let mut b = label;
    if let Some(alt) = alternative
        && let Some(m2) = search.nearer(alt, m.distance.abs())
    {
        m = m2;
        b = alt;
    }
    let Some(margin) = margin else {
        return Some((b, m));
    };
    let first = last.filter(|&c| c != label && c != b && c < Bone::COUNT);
    let bound = m.distance.abs() - margin;
    Some(search.nearest_other((b, m), bound, [Some(label), Some(b), None], first))
}

/// One point's search against the bones at their poses.
struct Search<'a> {
    planes: &'a HullPlanes,
    poses: &'a [Frame; Bone::COUNT],
    spheres: &'a BoneSpheres,
    x: &'a Point3<f32>,
}

impl Search<'_> {
    /// Bone `c`'s match if it lies nearer than `bound`. Its bounding sphere rules it out
    /// before any transform (its box comes next, in `closest_within`).
    fn nearer(&self, c: usize, bound: f32) -> Option<Match> {
        if self.spheres.beyond(c, self.x, bound) {
            return None;
        }
        self.measured(c, bound)
    }

    /// [`Search::nearer`] of a bone whose sphere is known to lie within `bound`.
    fn measured(&self, c: usize, bound: f32) -> Option<Match> {
        self.planes
            .closest_within(c, &self.poses[c], self.x, &self.x.coords, bound)
            .filter(|m| m.distance.abs() < bound)
    }

    /// The nearest of the bones nearer than `bound`, else `kept`: `skip`'s bones are not
    /// measured, `first` (if any) is measured first.
    fn nearest_other(
        &self,
        kept: (usize, Match),
        bound: f32,
        skip: [Option<usize>; 3],
        first: Option<usize>,
    ) -> (usize, Match) {
        let (mut b, mut m) = kept;
        let mut best = bound;
        if best <= 0.0 {
            return (b, m);
        }
        // Every sphere's distance at once; a bone whose sphere is no nearer than the best so
        // far is never measured, and `best` only falls.
        let gaps = self.spheres.gaps(self.x);
        let mut open: u32 = 0;
        for (c, g) in gaps.iter().enumerate() {
            open |= u32::from(*g < best) << c;
        }
        for c in skip.into_iter().flatten().chain([b]) {
            open &= !(1u32 << c);
        }
        if let Some(c) = first.filter(|&c| open & (1 << c) != 0) {
            open &= !(1u32 << c);
            if let Some(m2) = self.measured(c, best) {
                best = m2.distance.abs();
                (b, m) = (c, m2);
            }
        }
        while open != 0 && best > 0.0 {
            let c = open.trailing_zeros() as usize;
            open &= open - 1;
            if gaps[c] >= best {
                continue;
            }
            if let Some(m2) = self.measured(c, best) {
                best = m2.distance.abs();
                (b, m) = (c, m2);
            }
        }
        (b, m)
    }

    /// [`correspond`] with a margin for a point last matched to bone `c` (neither its label
    /// nor its alternative), whose match there is `on_last`. The label keeps the point only if
    /// it lies within `on_last`'s distance plus the margin; the alternative, only if it does
    /// too, or if nearer than a label that does; else `c` takes it, and the rest compete
    /// with `c` without a margin, as in the search from the label.
    fn after_last(
        &self,
        label: usize,
        alternative: Option<usize>,
        margin: f32,
        (c, on_last): (usize, Match),
    ) -> (usize, Match) {
        let reach = on_last.distance.abs() + margin;
        let labelled = self.nearer(label, reach);
        // Where the label is out of reach its distance is not known, only that it is at
        // least `reach`: an alternative within `reach` is nearer than it for sure, and one
        // beyond `reach` loses to `c` whichever of the two it is compared with.
        let alt_bound = labelled.as_ref().map_or(reach, |m| m.distance.abs());
        let alt = alternative.and_then(|a| self.nearer(a, alt_bound).map(|m| (a, m)));
        let Some((b, m)) = alt.or(labelled.map(|m| (label, m))) else {
            let skip = [Some(label), alternative, Some(c)];
            return self.nearest_other((c, on_last), on_last.distance.abs(), skip, None);
        };
        let bound = m.distance.abs() - margin;
        let skip = [Some(label), Some(b), Some(c)];
        if on_last.distance.abs() < bound {
            self.nearest_other((c, on_last), on_last.distance.abs(), skip, None)
        } else {
            self.nearest_other((b, m), bound, skip, None)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handpose_model::{HandModel, HandPose};

    type Spheres = BoneSpheres;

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

    /// What [`correspond`] must find, measured by brute force: every bone's exact match;
    /// the label's, or the alternative's if nearer; or, of the other bones nearer than that
    /// by more than `margin`, the nearest.
    fn by_every_bone(
        planes: &HullPlanes,
        poses: &[Frame; Bone::COUNT],
        x: &Point3<f32>,
        label: usize,
        alternative: Option<usize>,
        margin: f32,
    ) -> Option<(usize, f32)> {
        let at = |c: usize| {
            planes
                .closest(c, &poses[c], x, &x.coords)
                .map(|m| m.distance)
        };
        let mut kept = (label, at(label)?);
        if let Some(a) = alternative
            && let Some(d) = at(a)
            && d.abs() < kept.1.abs()
        {
            kept = (a, d);
        }
        let bound = kept.1.abs() - margin;
        let other = (0..Bone::COUNT)
            .filter(|&c| c != label && c != kept.0)
            .filter_map(|c| at(c).map(|d| (c, d)))
            .filter(|(_, d)| d.abs() < bound)
            .min_by(|p, q| p.1.abs().total_cmp(&q.1.abs()));
        Some(other.unwrap_or(kept))
    }

    /// The search finds the brute force's match, whichever bone (and none) was the point's
    /// last, with and without an alternative label: the bone measured first and the label
    /// measured only up to where it could keep the point change no match. Round a hand,
    /// at random.
    #[test]
    fn the_last_bone_first_finds_the_same_match() {
        let (_, planes, poses, s) = flat_hand();
        let mut uniform = super::super::fixed_uniform();
        let (mut moved, mut to_alternative) = (0, 0);
        for _ in 0..3000 {
            let x = Point3::new(
                -90.0 + 180.0 * uniform(),
                -110.0 + 220.0 * uniform(),
                350.0 + 100.0 * uniform(),
            );
            let mut bone = || (uniform() * Bone::COUNT as f32) as usize % Bone::COUNT;
            let label = bone();
            let alternative = Some(bone()).filter(|&a| a != label && a % 2 == 0);
            let truth = by_every_bone(&planes, &poses, &x, label, alternative, 5.0);
            match truth {
                Some((b, _)) if Some(b) == alternative => to_alternative += 1,
                Some((b, _)) if b != label => moved += 1,
                _ => {}
            }
            let lasts = (0..Bone::COUNT).map(Some).chain([None]);
            for last in lasts {
                let found =
                    correspond(&planes, &poses, &s, &x, label, alternative, Some(5.0), last);
                assert_eq!(
                    found.map(|(b, m)| (b, m.distance)),
                    truth,
                    "{x} labelled {label} (alternative {alternative:?}), last {last:?}"
                );
            }
        }
        // Meaningful only if many points went to a bone other than their label.
        assert!(moved > 300, "{moved} points matched another bone");
        assert!(
            to_alternative > 30,
            "{to_alternative} points matched their alternative"
        );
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
