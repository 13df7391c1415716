//! How the labelled hand moved since the last frame, read from the labels alone.
//!
//! A tracked frame starts from the last frame's pose, and the point-to-plane terms reach only
//! a few millimetres and degrees from it in a frame's steps. The held-out sequences move the
//! hand by up to 27 mm and turn it by up to 90° in 3–6 frames, so each frame first carries
//! the palm along with its labels: the bones' label centroids seen in both frames, each
//! weighted by the smaller of its two weights, give the shift (their weighted mean) and, when
//! they span enough of the hand, the turn (weighted Kabsch). A prediction from the data, where
//! momentum would be one from the noisy fits.

use handpose_model::Bone;
use nalgebra::{Matrix3, Point3, Rotation3, SymmetricEigen, Vector3};

/// One bone's label centroid and its weight; `None` for a bone without labels.
pub type Centroid = Option<(Point3<f32>, f32)>;

/// The rigid motion `x ↦ rotation · (x − from) + to` that carries the last frame's label
/// centroids onto this frame's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LabelMotion {
    /// The turn (identity when the centroids cannot tell it).
    pub rotation: Rotation3<f32>,
    /// The last frame's weighted centroid of the bones seen in both frames.
    pub from: Point3<f32>,
    /// This frame's.
    pub to: Point3<f32>,
}

impl LabelMotion {
    /// The same motion without its turn: the shift of the weighted centroid alone.
    pub fn without_turn(&self) -> LabelMotion {
        LabelMotion {
            rotation: Rotation3::identity(),
            ..*self
        }
    }
}

/// Settings of [`label_motion`]'s turn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurnLimits {
    /// Bones seen in both frames needed for a turn.
    pub min_bones: usize,
    /// The centroids' spread about their second principal axis (RMS, mm) needed for a turn:
    /// centroids along a line do not tell the turn about that line.
    pub min_spread_mm: f32,
    /// A larger turn is not taken (radians): between two frames that much says the labels
    /// changed, not the hand.
    pub max_angle: f32,
    /// Nor one that leaves the centroids farther than this (RMS, mm) from where it carries
    /// them: centroids that do not move as one body moved by bending, or by the labels. With
    /// the demo's forest they were 6 / 9 / 15 mm off at the 10th / 50th / 90th percentile on
    /// a held-out synthetic sequence, 17–27 mm on the real SR305 open palm, whose labels
    /// are poor.
    pub max_residual_mm: f32,
    /// Points per bone (an even subsample) on which the turned and the unturned start are
    /// compared: the check costs two energy evaluations a frame, and a sparser subsample
    /// tells the better start as well as the full one.
    pub check_points_per_bone: usize,
}

/// The motion from `last` to `now` (one entry per bone, the forearm left out: its labels
/// end where the segmentation cuts it, not where the arm does); `None` when no bone is seen
/// in both. `turn`: `None` for the shift alone.
pub fn label_motion(
    now: &[Centroid; Bone::COUNT],
    last: &[Centroid; Bone::COUNT],
    turn: Option<&TurnLimits>,
) -> Option<LabelMotion> {
    let pairs = || {
        now.iter()
            .zip(last)
            .enumerate()
            .filter(|(b, _)| *b != Bone::Forearm.index())
            .filter_map(|(_, (n, l))| match (n, l) {
                (Some((c, w)), Some((p, v))) => Some((*p, *c, w.min(*v))),
                _ => None,
            })
    };
    let (mut from, mut to, mut total, mut count) = (Vector3::zeros(), Vector3::zeros(), 0.0, 0);
    for (p, c, w) in pairs() {
        from += p.coords * w;
        to += c.coords * w;
        total += w;
        count += 1;
    }
    if total <= 0.0 {
        return None;
    }
    let (from, to) = (Point3::from(from / total), Point3::from(to / total));
    let rotation = turn
        .filter(|t| count >= t.min_bones)
        .and_then(|t| {
            let (mut cross, mut spread) = (Matrix3::zeros(), Matrix3::zeros());
            for (p, c, w) in pairs() {
                let (a, b) = (p - from, c - to);
                cross += b * a.transpose() * w;
                spread += a * a.transpose() * w;
            }
            let mut spreads = SymmetricEigen::new(spread / total).eigenvalues;
            spreads
                .as_mut_slice()
                .sort_unstable_by(|a, b| b.total_cmp(a));
            if spreads[1] < t.min_spread_mm * t.min_spread_mm {
                return None;
            }
            let r = nearest_rotation(&cross)?;
            let residual = pairs()
                .map(|(p, c, w)| (r * (p - from) - (c - to)).norm_squared() * w)
                .sum::<f32>()
                / total;
            if residual > t.max_residual_mm * t.max_residual_mm {
                return None;
            }
            (r.angle() <= t.max_angle).then_some(r)
        })
        .unwrap_or_else(Rotation3::identity);
    Some(LabelMotion { rotation, from, to })
}

/// The rotation nearest to `m` (Kabsch: `U·diag(1, 1, ±1)·Vᵀ` from `m`'s SVD, the sign
/// keeping it a rotation, not a reflection).
fn nearest_rotation(m: &Matrix3<f32>) -> Option<Rotation3<f32>> {
    let svd = m.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let mut d = Matrix3::identity();
    if (u * v_t).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    Some(Rotation3::from_matrix_unchecked(u * d * v_t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Unit;

    fn hand(centre: Point3<f32>, r: &Rotation3<f32>) -> [Centroid; Bone::COUNT] {
        // A palm and five digits' worth of centroids, spread as a hand's are.
        std::array::from_fn(|b| {
            let a = b as f32 * 0.7;
            let local = Vector3::new(40.0 * a.cos(), 60.0 * a.sin(), 5.0 * (b % 3) as f32);
            Some((centre + r * local, 1.0 + b as f32 * 0.1))
        })
    }

    const LIMITS: TurnLimits = TurnLimits {
        min_bones: 4,
        min_spread_mm: 10.0,
        max_angle: 1.0,
        max_residual_mm: 5.0,
        check_points_per_bone: 16,
    };

    /// A hand turned by 30° about a tilted axis and moved is followed exactly.
    #[test]
    fn a_turned_and_moved_hand_is_recovered() {
        let axis = Unit::new_normalize(Vector3::new(0.3, 1.0, 0.2));
        let turn = Rotation3::from_axis_angle(&axis, 30f32.to_radians());
        let last = hand(Point3::new(0.0, 0.0, 400.0), &Rotation3::identity());
        let now = hand(Point3::new(20.0, -5.0, 410.0), &turn);
        let m = label_motion(&now, &last, Some(&LIMITS)).unwrap();
        let off = (m.rotation.matrix() - turn.matrix()).norm();
        assert!(off < 1e-4, "{:?} against {turn:?}", m.rotation);
        for (n, l) in now.iter().zip(&last).skip(1) {
            let (n, l) = (n.unwrap().0, l.unwrap().0);
            let moved = m.rotation * (l - m.from) + m.to.coords;
            assert!((moved - n.coords).norm() < 0.05);
        }
        // Without the turn, only the shift of the weighted centroid.
        let shift = label_motion(&now, &last, None).unwrap();
        assert_eq!(shift.rotation, Rotation3::identity());
        assert_eq!((shift.from, shift.to), (m.from, m.to));
    }

    /// Too few bones, centroids along a line, a turn beyond the limit, or centroids that do not
    /// move as one body: the shift alone.
    #[test]
    fn an_untellable_turn_is_left_out() {
        let turn = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.5);
        let last = hand(Point3::new(0.0, 0.0, 400.0), &Rotation3::identity());
        let now = hand(Point3::new(0.0, 0.0, 400.0), &turn);
        let few = |c: [Centroid; Bone::COUNT]| {
            std::array::from_fn(|b| if (1..4).contains(&b) { c[b] } else { None })
        };
        let m = label_motion(&few(now), &few(last), Some(&LIMITS)).unwrap();
        assert_eq!(m.rotation, Rotation3::identity());
        let line = |r: &Rotation3<f32>| {
            std::array::from_fn(|b| {
                Some((
                    Point3::new(0.0, 0.0, 400.0) + r * Vector3::x() * b as f32 * 10.0,
                    1.0,
                ))
            })
        };
        let m = label_motion(&line(&turn), &line(&Rotation3::identity()), Some(&LIMITS));
        assert_eq!(m.unwrap().rotation, Rotation3::identity());
        let tight = TurnLimits {
            max_angle: 0.4,
            ..LIMITS
        };
        let m = label_motion(&now, &last, Some(&tight)).unwrap();
        assert_eq!(m.rotation, Rotation3::identity());
        // One digit bent on the way: the centroids no longer move as one body.
        let mut bent = now;
        for (p, _) in bent.iter_mut().skip(10).flatten() {
            p.x += 30.0;
        }
        let m = label_motion(&bent, &last, Some(&LIMITS)).unwrap();
        assert_eq!(m.rotation, Rotation3::identity());
        // No bone seen in both frames: no motion at all.
        assert_eq!(
            label_motion(&now, &[None; Bone::COUNT], Some(&LIMITS)),
            None
        );
    }
}
