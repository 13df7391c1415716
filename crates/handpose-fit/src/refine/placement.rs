//! A starting pose from the labels alone: the flat hand placed rigidly on the labels' per-bone
//! centroids (weighted Kabsch), for the first frame and after a loss.

use crate::kabsch;
use handpose_model::{Bone, Finger, HandModel, HandPose};
use nalgebra::{Isometry3, Point3, Translation3, Vector3};

/// Fewer labelled points than this and a bone's centroid is not trusted.
const MIN_POINTS: usize = 3;

/// What placement needs of the model, computed once.
#[derive(Clone, Debug)]
pub struct Placement {
    /// Hand shapes to start from (palm at the origin) and their bone centroids.
    templates: Vec<(HandPose, [Point3<f32>; Bone::COUNT])>,
    /// About a bone's half thickness: labels see the surface, the centroids lie inside.
    radius: [f32; Bone::COUNT],
}

impl Placement {
    /// The geometry of `model` in the starting shapes: flat, half closed and a fist (the
    /// three a tracker most often has to find from nothing).
    pub fn new(model: &HandModel) -> Placement {
        let radius = std::array::from_fn(|b| {
            let h = &model.bones[b].hull;
            let ext = |k: usize| {
                let (lo, hi) = h
                    .iter()
                    .fold((f32::MAX, f32::MIN), |(l, u), p| (l.min(p[k]), u.max(p[k])));
                hi - lo
            };
            0.25 * (ext(0) + ext(1)).min(60.0)
        });
        let templates = [0.0f32, 0.5, 0.9]
            .iter()
            .map(|&curl| {
                let mut pose = HandPose::rest(Isometry3::identity());
                for finger in &Finger::ALL[1..] {
                    for j in finger.joints() {
                        let l = model.joint(j).limits;
                        pose.set_angles(j, curl * l.max[0], 0.0, 0.0);
                    }
                }
                model.clamp_to_limits(&mut pose);
                let c = model.bone_centroids(&model.bone_poses(&pose));
                (pose, c)
            })
            .collect();
        Placement { templates, radius }
    }

    /// Per-bone weighted centroids of the labelled points, pushed back along the camera ray
    /// by about the bone's radius, with their weights (capped, so that the many palm points
    /// do not make the fingers irrelevant). Each point weighs its weight to `power` (0: every
    /// point of positive weight weighs 1).
    pub fn label_centroids(
        &self,
        points: &[Point3<f32>],
        labels: &[u8],
        weights: &[f32],
        power: f32,
    ) -> [Option<(Point3<f32>, f32)>; Bone::COUNT] {
        let mut acc = [(Vector3::<f32>::zeros(), 0.0f32, 0usize); Bone::COUNT];
        let weighting = ProbabilityWeight::new(power);
        for ((p, &l), &w) in points.iter().zip(labels).zip(weights) {
            if (l as usize) < Bone::COUNT && w > 0.0 {
                let w = weighting.of(w);
                let a = &mut acc[l as usize];
                a.0 += p.coords * w;
                a.1 += w;
                a.2 += 1;
            }
        }
        std::array::from_fn(|b| {
            let (s, w, n) = acc[b];
            (n >= MIN_POINTS && w > 0.0).then(|| {
                let c = Point3::from(s / w);
                let dir = c.coords / c.coords.norm().max(1e-3);
                (c + dir * self.radius[b], w.min(30.0))
            })
        })
    }

    /// About half of each bone's thickness (mm): how far its volume centroid lies behind the
    /// surface the camera sees.
    pub fn radius(&self) -> &[f32; Bone::COUNT] {
        &self.radius
    }

    /// The bone centroids of the flat rest hand with the palm at the origin.
    pub fn rest_centroids(&self) -> &[Point3<f32>; Bone::COUNT] {
        &self.templates[0].1
    }

    /// Number of starting shapes (the first is the flat rest hand).
    pub fn templates(&self) -> usize {
        self.templates.len()
    }

    /// Starting shape `template` rigidly aligned to `centroids`; `None` without any labelled
    /// bone. With fewer than three bones (no rotation to be had) the hand faces the camera.
    pub fn place(
        &self,
        centroids: &[Option<(Point3<f32>, f32)>; Bone::COUNT],
        template: usize,
    ) -> Option<HandPose> {
        let (shape, rest_centroids) = &self.templates[template];
        self.align(centroids, shape, rest_centroids)
    }

    /// The articulation of `shape` (its root ignored) rigidly aligned to `centroids`, as
    /// [`Placement::place`] aligns a template: a track whose palm slipped off the hand keeps
    /// fingers that are often right, and its own shape places better than any template.
    pub fn place_shape(
        &self,
        model: &HandModel,
        centroids: &[Option<(Point3<f32>, f32)>; Bone::COUNT],
        shape: &HandPose,
    ) -> Option<HandPose> {
        let at_origin = HandPose {
            root: Isometry3::identity(),
            joints: shape.joints,
        };
        let own = model.bone_centroids(&model.bone_poses(&at_origin));
        self.align(centroids, &at_origin, &own)
    }

    /// `shape` moved so that its bone centroids `rest_centroids` (palm at the origin) lie on
    /// `centroids` (weighted Kabsch).
    fn align(
        &self,
        centroids: &[Option<(Point3<f32>, f32)>; Bone::COUNT],
        shape: &HandPose,
        rest_centroids: &[Point3<f32>; Bone::COUNT],
    ) -> Option<HandPose> {
        // On the stack: a tracked frame's recovery places a shape too.
        let mut a = [Point3::origin(); Bone::COUNT];
        let mut b = [Point3::origin(); Bone::COUNT];
        let mut w = [0.0f32; Bone::COUNT];
        let mut n = 0;
        for (bone, c) in centroids.iter().enumerate() {
            if let Some((c, wt)) = c {
                // The palm and forearm fix the hand's frame; finger bones may be bent.
                let boost = match bone {
                    0 => 2.0,
                    1 => 4.0,
                    _ => 1.0,
                };
                (a[n], b[n], w[n]) = (rest_centroids[bone], *c, wt * boost);
                n += 1;
            }
        }
        let root = kabsch(&a[..n], &b[..n], &w[..n]).or_else(|| {
            let (c, _) =
                centroids[Bone::Palm.index()].or(centroids.iter().flatten().next().copied())?;
            let r = HandPose::facing_camera_rotation();
            let rc = rest_centroids[Bone::Palm.index()];
            Some(Isometry3::from_parts(
                Translation3::from(c.coords - r * rc.coords),
                r,
            ))
        })?;
        Some(HandPose {
            root,
            joints: shape.joints,
        })
    }
}

/// How a labelled point weighs: its label's probability to a power, decided once for a
/// loop over the points. (A function of the power branching to 1 and to the probability
/// itself was folded by the compiler into one `powf` a point, since `p⁰ = 1` and `p¹ = p`:
/// 1.4 % of the bench's instructions.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ProbabilityWeight {
    /// Power 0: every point weighs 1.
    One,
    /// Power 1: the probability itself.
    Probability,
    /// Any other power.
    Power(f32),
}

impl ProbabilityWeight {
    /// The weighting of the probability to `power`.
    pub fn new(power: f32) -> ProbabilityWeight {
        if power == 0.0 {
            ProbabilityWeight::One
        } else if power == 1.0 {
            ProbabilityWeight::Probability
        } else {
            ProbabilityWeight::Power(power)
        }
    }

    /// The weight of a point whose label has `probability`.
    #[inline(always)]
    pub fn of(self, probability: f32) -> f32 {
        match self {
            ProbabilityWeight::One => 1.0,
            ProbabilityWeight::Probability => probability,
            ProbabilityWeight::Power(q) => probability.powf(q),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    /// A bent hand's own bone centroids, moved rigidly, give back that move: the shape
    /// placed is the shape given, whatever its root was.
    #[test]
    fn a_shape_placed_on_its_own_centroids_lands_where_they_are() {
        let model = HandModel::mean();
        let mut shape = HandPose::rest(Isometry3::identity());
        for (k, finger) in Finger::ALL[1..].iter().enumerate() {
            for j in finger.joints() {
                let l = model.joint(j).limits;
                shape.set_angles(j, 0.2 * (k + 1) as f32 * l.max[0], 0.0, 0.0);
            }
        }
        let at = Isometry3::from_parts(
            Translation3::new(30.0, -20.0, 400.0),
            UnitQuaternion::from_euler_angles(0.3, -0.5, 1.1),
        );
        let moved = HandPose {
            root: at,
            ..shape.clone()
        };
        let centroids = model
            .bone_centroids(&model.bone_poses(&moved))
            .map(|c| Some((c, 1.0)));
        // The root it was given is thrown away.
        shape.root = Isometry3::translation(0.0, 0.0, 900.0);
        let placed = Placement::new(&model)
            .place_shape(&model, &centroids, &shape)
            .expect("every bone labelled");
        assert!((placed.root.translation.vector - at.translation.vector).norm() < 0.01);
        assert!(placed.root.rotation.angle_to(&at.rotation) < 1e-3);
        assert_eq!(placed.joints, shape.joints);
    }
}
