//! The hand model as data: 17 convex bone shapes, 16 joints with limits, and landmarks.

use crate::hull::{self, HullFace};
use crate::{Bone, Error, Finger, Joint, Result};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Density of water in grams per cubic millimetre: the masses are hull volume × this.
pub const WATER_DENSITY: f32 = 1.0e-3;

/// One rigid body of the hand: a convex hull in the bone's own frame, and what follows from it.
///
/// Bone frames (both built-in models): origin at the joint with the parent bone (the forearm's
/// at its elbow-side end), `+z` along the bone towards the fingertip, `+y` dorsal (the nail/back
/// of the hand side), `+x` completing a right-handed frame (radial, towards the thumb, for the
/// fingers and palm of the right hand). All lengths in mm.
#[derive(Clone, Debug, PartialEq)]
pub struct BoneShape {
    /// The hull's vertices in the bone's frame (mm); the body is their convex hull.
    pub hull: Vec<Point3<f32>>,
    /// Mass in grams (hull volume × density).
    pub mass: f32,
    /// Hull volume in mm³.
    pub volume: f32,
    /// Centre of mass of the (uniform) hull in the bone's frame (mm).
    pub centroid: Point3<f32>,
    /// The hull's planar faces with outward normals (for ray casting and point-to-plane fits).
    pub faces: Vec<HullFace>,
    /// The faces as counter-clockwise (seen from outside) triangles, indices into `hull`.
    pub triangles: Vec<[u16; 3]>,
}

impl BoneShape {
    /// Builds a shape from hull vertices; `bone` only names it in errors.
    pub fn new(bone: usize, hull: Vec<Point3<f32>>, density: f32) -> Result<BoneShape> {
        let info = hull::analyse(&hull).map_err(|reason| Error::DegenerateHull { bone, reason })?;
        Ok(BoneShape {
            hull,
            mass: (info.volume * density as f64) as f32,
            volume: info.volume as f32,
            centroid: info.centroid.cast::<f32>(),
            faces: info.faces,
            triangles: info.triangles,
        })
    }
}

impl BoneShape {
    /// The vertices strictly inside the hull (on none of its faces), with how deep (mm).
    pub(crate) fn inner_vertices(&self) -> impl Iterator<Item = (usize, f32)> + '_ {
        let (lo, hi) = self.hull.iter().fold(
            (Vector3::repeat(f32::MAX), Vector3::repeat(f32::MIN)),
            |(lo, hi), p| (lo.inf(&p.coords), hi.sup(&p.coords)),
        );
        // Well above the hull analysis's 1e-5 plane tolerance: a vertex on a face (a mid-edge
        // point, say) is never taken as inside.
        let tolerance = 1e-3 * (hi - lo).norm();
        self.hull.iter().enumerate().filter_map(move |(i, p)| {
            let depth = self
                .faces
                .iter()
                .map(|f| f.offset - f.normal.dot(&p.coords))
                .fold(f32::INFINITY, f32::min);
            (depth > tolerance).then_some((i, depth))
        })
    }
}

/// Angle limits of one joint in radians, per axis of the joint frame: `[flexion (x), abduction
/// (y), twist (z)]`. An axis with `min == max == 0` is locked.
///
/// An angle about axis `a` is measured as `2·atan2(q_a, q_w)` of the joint's rotation `q`
/// (with `q_w >= 0`), the measure rapier's per-axis limits use; see [`crate::JointAngles`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Lower limits (rad).
    pub min: [f32; 3],
    /// Upper limits (rad).
    pub max: [f32; 3],
}

impl JointLimits {
    /// Limits given in degrees: `(min, max)` for flexion, abduction and twist.
    pub fn degrees(flex: (f32, f32), abd: (f32, f32), twist: (f32, f32)) -> JointLimits {
        let r = f32::to_radians;
        JointLimits {
            min: [r(flex.0), r(abd.0), r(twist.0)],
            max: [r(flex.1), r(abd.1), r(twist.1)],
        }
    }
}

/// One articulation: which bones it connects, where, in which frame, and how far it may turn.
///
/// With the joint rotation `q` (in the joint frame), the child's pose is
/// `parent_pose · T(anchor_parent) · R(frame) · R(q) · T(−anchor_child)`: the two anchors
/// coincide, and at `q = 1` the child is oriented as `frame` in the parent's frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointSpec {
    /// The parent bone's label (0..17).
    pub parent: usize,
    /// The child bone's label (0..17).
    pub child: usize,
    /// The joint centre in the parent's frame (mm).
    pub anchor_parent: Point3<f32>,
    /// The joint centre in the child's frame (mm).
    pub anchor_child: Point3<f32>,
    /// The joint frame relative to the parent bone: its x axis is the flexion axis, y the
    /// abduction axis, z the twist axis (along the child bone at rest).
    pub frame: UnitQuaternion<f32>,
    /// Angle limits about the frame's axes.
    pub limits: JointLimits,
}

impl JointSpec {
    /// The child's pose in the parent's frame for joint rotation `q`.
    pub fn child_in_parent(&self, q: &UnitQuaternion<f32>) -> Isometry3<f32> {
        Isometry3::from_parts(
            Translation3::from(self.anchor_parent.coords),
            self.frame * q,
        ) * Translation3::from(-self.anchor_child.coords)
    }
}

/// Points of the hand that are not joint centres, each in the frame of the bone it rides on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Landmarks {
    /// The centre of the palm (palm frame): halfway from the wrist to the knuckles.
    pub palm_centre: Point3<f32>,
    /// ICVL's "palm" joint (palm frame): the middle of the knuckle line.
    pub icvl_palm: Point3<f32>,
    /// NYU's palm point PALM_3 (palm frame): four fifths of the way to the knuckles.
    pub palm_distal: Point3<f32>,
    /// Radial (thumb) side of the wrist (palm frame), NYU's PALM_2.
    pub wrist_radial: Point3<f32>,
    /// Ulnar (little-finger) side of the wrist (palm frame), NYU's PALM_1.
    pub wrist_ulnar: Point3<f32>,
    /// The fingertips, thumb first, each in its digit's distal bone frame.
    pub tips: [Point3<f32>; 5],
}

/// The 17-body hand: bone shapes, joints and landmarks, checked to form the hand's tree.
///
/// Build one with [`HandModel::mean`], [`HandModel::from_dimensions`], [`HandModel::new`],
/// [`HandModel::from_intel_json`] or load one saved with [`HandModel::save`]. The fields are
/// public for reading; after changing them call [`HandModel::rebuild`] to re-check the model and
/// recompute masses and faces.
#[derive(Clone, Debug, PartialEq)]
pub struct HandModel {
    /// A name for people (e.g. "mean adult right hand").
    pub name: String,
    /// Density used for the masses (g/mm³).
    pub density: f32,
    /// One shape per bone, in label order.
    pub bones: Vec<BoneShape>,
    /// One spec per joint, in [`Joint`] order (joint `j` moves bone `j + 1`).
    pub joints: Vec<JointSpec>,
    /// Landmarks for the benchmarks' joint sets.
    pub landmarks: Landmarks,
}

impl HandModel {
    /// Checks the parts and builds the model (masses from hull volumes at `density`, g/mm³).
    pub fn new(
        name: impl Into<String>,
        hulls: Vec<Vec<Point3<f32>>>,
        joints: Vec<JointSpec>,
        landmarks: Landmarks,
        density: f32,
    ) -> Result<HandModel> {
        if !(density.is_finite() && density > 0.0) {
            return Err(Error::value(
                "density",
                format!("{density} is not a positive number"),
            ));
        }
        if hulls.len() != Bone::COUNT {
            return Err(Error::Count {
                what: "bones",
                expected: Bone::COUNT,
                found: hulls.len(),
            });
        }
        if joints.len() != Joint::COUNT {
            return Err(Error::Count {
                what: "joints",
                expected: Joint::COUNT,
                found: joints.len(),
            });
        }
        let bones = hulls
            .into_iter()
            .enumerate()
            .map(|(i, h)| BoneShape::new(i, h, density))
            .collect::<Result<Vec<_>>>()?;
        check_joints(&joints)?;
        check_landmarks(&landmarks)?;
        Ok(HandModel {
            name: name.into(),
            density,
            bones,
            joints,
            landmarks,
        })
    }

    /// Errors if a bone has a vertex strictly inside its hull (a non-convex shape, filled in by
    /// the hull). Our model files are checked, as a file may describe any shape (and
    /// [`ModelFile`](crate::ModelFile) writes only surface vertices); Intel's control cages are
    /// not, as they have inner vertices by design and its engine takes their hulls too.
    pub fn check_convex(&self) -> Result<()> {
        for (bone, shape) in self.bones.iter().enumerate() {
            if let Some((vertex, depth_mm)) = shape.inner_vertices().next() {
                return Err(Error::NonConvexBone {
                    bone,
                    vertex,
                    depth_mm,
                });
            }
        }
        Ok(())
    }

    /// Re-checks a model whose public fields were edited and recomputes the derived values.
    pub fn rebuild(self) -> Result<HandModel> {
        let hulls = self.bones.into_iter().map(|b| b.hull).collect();
        HandModel::new(self.name, hulls, self.joints, self.landmarks, self.density)
    }

    /// The spec of joint `j`.
    pub fn joint(&self, j: Joint) -> &JointSpec {
        &self.joints[j.index()]
    }

    /// The shape of bone `b`.
    pub fn bone(&self, b: Bone) -> &BoneShape {
        &self.bones[b.index()]
    }

    /// Total mass in grams.
    pub fn total_mass(&self) -> f32 {
        self.bones.iter().map(|b| b.mass).sum()
    }

    /// Scales bone `b`'s frame by `s` per axis: its hull, the anchors in its frame, its
    /// landmarks. The caller rebuilds the model afterwards.
    pub(crate) fn scale_bone_raw(&mut self, b: Bone, s: Vector3<f32>) {
        let sc = |p: &mut Point3<f32>| p.coords.component_mul_assign(&s);
        self.bones[b.index()].hull.iter_mut().for_each(sc);
        for j in &mut self.joints {
            if j.parent == b.index() {
                sc(&mut j.anchor_parent);
            }
            if j.child == b.index() {
                sc(&mut j.anchor_child);
            }
        }
        let l = &mut self.landmarks;
        if b == Bone::Palm {
            for p in [
                &mut l.palm_centre,
                &mut l.icvl_palm,
                &mut l.palm_distal,
                &mut l.wrist_radial,
                &mut l.wrist_ulnar,
            ] {
                sc(p);
            }
        }
        if let Some(f) = b.finger().filter(|f| f.distal_bone() == b) {
            sc(&mut l.tips[f.index()]);
        }
    }

    /// The same hand scaled: bone lengths (each bone's z) by `length_scale`, widths and
    /// thicknesses (x and y) by `breadth_scale`.
    pub fn scaled(&self, length_scale: f32, breadth_scale: f32) -> Result<HandModel> {
        check_scale("length_scale", length_scale)?;
        check_scale("breadth_scale", breadth_scale)?;
        let mut m = self.clone();
        let s = Vector3::new(breadth_scale, breadth_scale, length_scale);
        for b in Bone::ALL {
            m.scale_bone_raw(b, s);
        }
        m.rebuild()
    }

    /// The same hand with each digit's bones lengthened by its factor (thumb first; 1 = as is).
    /// Widths are kept. The palm is not changed.
    pub fn with_finger_lengths(&self, factors: [f32; 5]) -> Result<HandModel> {
        let mut m = self.clone();
        for f in Finger::ALL {
            check_scale("finger length factor", factors[f.index()])?;
            for b in f.bones() {
                m.scale_bone_raw(b, Vector3::new(1.0, 1.0, factors[f.index()]));
            }
        }
        m.rebuild()
    }
}

fn check_scale(what: &str, s: f32) -> Result<()> {
    if s.is_finite() && s > 0.0 {
        Ok(())
    } else {
        Err(Error::value(what, format!("{s} is not a positive number")))
    }
}

fn finite_point(p: &Point3<f32>) -> bool {
    p.coords.iter().all(|c| c.is_finite())
}

/// Checks bone references, limits, numbers, then that the joints form the hand's tree.
fn check_joints(joints: &[JointSpec]) -> Result<()> {
    for (j, s) in joints.iter().enumerate() {
        for (which, bone) in [("parent", s.parent), ("child", s.child)] {
            if bone >= Bone::COUNT {
                return Err(Error::MissingBone {
                    joint: j,
                    which,
                    bone,
                });
            }
        }
        if !finite_point(&s.anchor_parent) || !finite_point(&s.anchor_child) {
            return Err(Error::value(
                format!("joint {j} anchor"),
                "not finite".to_string(),
            ));
        }
        if !s.frame.coords.iter().all(|c| c.is_finite()) {
            return Err(Error::value(
                format!("joint {j} frame"),
                "not finite".to_string(),
            ));
        }
        for axis in 0..3 {
            let (min, max) = (s.limits.min[axis], s.limits.max[axis]);
            let reason = if !(min.is_finite() && max.is_finite()) {
                Some("not finite")
            } else if min > max {
                Some("min > max")
            } else if min < -std::f32::consts::PI || max > std::f32::consts::PI {
                Some("beyond ±π")
            } else {
                None
            };
            if let Some(reason) = reason {
                return Err(Error::Limits {
                    joint: j,
                    axis,
                    min,
                    max,
                    reason,
                });
            }
        }
    }
    // Each bone but the forearm must be the child of exactly one joint.
    let mut parent_of = [None::<usize>; Bone::COUNT];
    for (j, s) in joints.iter().enumerate() {
        if s.child == Bone::Forearm.index() {
            return Err(Error::Topology {
                joint: j,
                message: "the forearm is the tree's root and cannot be a child".into(),
            });
        }
        if s.parent == s.child {
            return Err(Error::Cycle {
                bones: vec![s.child],
            });
        }
        if parent_of[s.child].is_some() {
            return Err(Error::Topology {
                joint: j,
                message: format!("bone {} is the child of two joints", s.child),
            });
        }
        parent_of[s.child] = Some(s.parent);
    }
    // Following parents from every bone must reach the forearm without revisiting a bone.
    for start in 0..Bone::COUNT {
        let mut seen = vec![start];
        let mut b = start;
        while let Some(p) = parent_of[b] {
            if seen.contains(&p) {
                let from = seen.iter().position(|&x| x == p).unwrap_or(0);
                return Err(Error::Cycle {
                    bones: seen[from..].to_vec(),
                });
            }
            seen.push(p);
            b = p;
        }
    }
    // Every bone reaches the forearm, so the tree is connected; the enums also fix which joint
    // is which.
    for (j, s) in joints.iter().enumerate() {
        let want = Joint::ALL[j];
        if s.child != want.child().index() || s.parent != want.parent().index() {
            return Err(Error::Topology {
                joint: j,
                message: format!(
                    "connects bone {} to {}, but joint {j} ({want}) must connect {} to {}",
                    s.parent,
                    s.child,
                    want.parent().index(),
                    want.child().index()
                ),
            });
        }
    }
    Ok(())
}

fn check_landmarks(l: &Landmarks) -> Result<()> {
    let mut named = vec![
        ("palm_centre", l.palm_centre),
        ("icvl_palm", l.icvl_palm),
        ("palm_distal", l.palm_distal),
        ("wrist_radial", l.wrist_radial),
        ("wrist_ulnar", l.wrist_ulnar),
    ];
    named.extend(Finger::ALL.iter().map(|f| (f.name(), l.tips[f.index()])));
    for (what, p) in named {
        if !finite_point(&p) {
            return Err(Error::value(format!("landmark {what}"), "not finite"));
        }
    }
    Ok(())
}
