//! Hand poses: a sampler over the model's joint limits with anatomical couplings, global
//! rotations and placements like ICVL's, and smooth 30 fps sequences with fast segments.
//!
//! A pose is drawn as a small set of latent controls ([`PoseLatent`]): one curl shared by the
//! four fingers with individual deviations, a spread, the thumb's opposition and curl, the wrist
//! angles, the global rotation and the palm's position. Sequences interpolate between latent
//! keyframes (smoothstep in the controls, slerp in the rotation), so every frame is as valid as a
//! keyframe, and the joint angles are derived from the controls by the same couplings (DIP ≈ 2/3
//! PIP; spread only while extended). Every angle is finally clamped to the model's limits.

use crate::{Error, Result};
use handpose_model::{Finger, HandModel, HandPose, Joint, JointAngles, JointLimits};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::f32::consts::PI;

/// Unchecked pose and sequence parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseParams {
    /// Nearest and farthest palm-centre depth (mm). ICVL's hands are at about 250–450 mm.
    pub depth_range_mm: (f32, f32),
    /// How far off the optical axis the palm centre may be, as a fraction of the half field of
    /// view (0 = always centred, 1 = up to the image border).
    pub off_centre: f32,
    /// Largest tilt of the palm away from facing the camera, about the image's x axis (degrees).
    pub max_pitch_deg: f32,
    /// Largest turn of the palm away from facing the camera, about the image's y axis (degrees).
    pub max_yaw_deg: f32,
    /// Probability that the back of the hand, not the palm, faces the camera.
    pub back_facing: f32,
    /// Spread (standard deviation) of each finger's curl about the shared curl.
    pub finger_curl_sd: f32,
    /// Probability that a keyframe is a gesture in which each finger is independently fully
    /// extended or fully curled (pointing, counting) rather than a shared curl.
    pub gesture_prob: f32,
    /// Keyframe spacing of ordinary motion, frames (min, max).
    pub key_spacing: (u32, u32),
    /// Probability that a keyframe interval is a fast segment (a fist closing or opening).
    pub fast_prob: f32,
    /// Keyframe spacing of fast segments, frames (min, max).
    pub fast_spacing: (u32, u32),
    /// Largest change of roll between keyframes (degrees).
    pub max_roll_step_deg: f32,
}

impl Default for PoseParams {
    fn default() -> Self {
        PoseParams {
            depth_range_mm: (250.0, 450.0),
            off_centre: 0.35,
            max_pitch_deg: 60.0,
            max_yaw_deg: 70.0,
            back_facing: 0.2,
            finger_curl_sd: 0.15,
            gesture_prob: 0.3,
            key_spacing: (10, 40),
            fast_prob: 0.2,
            fast_spacing: (3, 6),
            max_roll_step_deg: 90.0,
        }
    }
}

impl PoseParams {
    /// Validates every value.
    pub fn check(self) -> Result<ValidPoseParams> {
        let (near, far) = self.depth_range_mm;
        if !(near.is_finite() && far.is_finite() && near > 50.0 && far >= near) {
            return Err(Error::param(
                "depth_range_mm",
                format!("({near}, {far}) must satisfy 50 < near <= far"),
            ));
        }
        let unit = [
            ("off_centre", self.off_centre),
            ("back_facing", self.back_facing),
            ("gesture_prob", self.gesture_prob),
            ("fast_prob", self.fast_prob),
        ];
        for (name, v) in unit {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::param(name, format!("{v} must be in [0, 1]")));
            }
        }
        let angles = [
            ("max_pitch_deg", self.max_pitch_deg, 90.0),
            ("max_yaw_deg", self.max_yaw_deg, 90.0),
            ("max_roll_step_deg", self.max_roll_step_deg, 180.0),
        ];
        for (name, v, hi) in angles {
            if !(0.0..=hi).contains(&v) {
                return Err(Error::param(name, format!("{v} must be in [0, {hi}]")));
            }
        }
        if !(self.finger_curl_sd.is_finite() && (0.0..=1.0).contains(&self.finger_curl_sd)) {
            return Err(Error::param(
                "finger_curl_sd",
                format!("{} must be in [0, 1]", self.finger_curl_sd),
            ));
        }
        for (name, (a, b)) in [
            ("key_spacing", self.key_spacing),
            ("fast_spacing", self.fast_spacing),
        ] {
            if a == 0 || b < a {
                return Err(Error::param(
                    name,
                    format!("({a}, {b}) must satisfy 1 <= min <= max"),
                ));
            }
        }
        Ok(ValidPoseParams(self))
    }
}

/// Checked [`PoseParams`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ValidPoseParams(PoseParams);

impl ValidPoseParams {
    /// The parameters.
    pub fn params(&self) -> &PoseParams {
        &self.0
    }
}

/// The controls a pose is made from. Curl and spread are in [0, 1]; the thumb's and wrist's
/// controls in [0, 1] across their joints' ranges.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseLatent {
    /// Curl of index, middle, ring, pinky (0 extended, 1 a fist).
    pub curl: [f32; 4],
    /// How much of the MCP versus the PIP each finger's curl uses (1 = even; < 1 a claw
    /// bending mostly at PIP and DIP; > 1 a flat bend at the knuckles).
    pub mcp_share: f32,
    /// Finger spread (0 together, 1 spread apart).
    pub spread: f32,
    /// Thumb opposition: CMC abduction and flexion across their ranges.
    pub thumb_cmc: [f32; 2],
    /// Thumb curl (MCP and IP).
    pub thumb_curl: f32,
    /// Wrist flexion and deviation across their ranges (0.5 = neutral).
    pub wrist: [f32; 2],
    /// The palm's orientation in the camera frame.
    pub rotation: UnitQuaternion<f32>,
    /// Where the palm centre is, camera frame (mm).
    pub palm_centre: Point3<f32>,
}

fn smooth(t: f32) -> f32 {
    t * t * (3.0 - 2.0 * t)
}

fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}

impl PoseLatent {
    /// The blend of `self` and `other` at `t` in [0, 1] (smoothstep ease).
    pub fn interpolate(&self, other: &PoseLatent, t: f32) -> PoseLatent {
        let s = smooth(t.clamp(0.0, 1.0));
        let l = |a: f32, b: f32| lerp(a, b, s);
        PoseLatent {
            curl: std::array::from_fn(|i| l(self.curl[i], other.curl[i])),
            mcp_share: l(self.mcp_share, other.mcp_share),
            spread: l(self.spread, other.spread),
            thumb_cmc: std::array::from_fn(|i| l(self.thumb_cmc[i], other.thumb_cmc[i])),
            thumb_curl: l(self.thumb_curl, other.thumb_curl),
            wrist: std::array::from_fn(|i| l(self.wrist[i], other.wrist[i])),
            rotation: self.rotation.slerp(&other.rotation, s),
            palm_centre: self.palm_centre + (other.palm_centre - self.palm_centre) * s,
        }
    }

    /// The pose of `model` these controls describe; every angle within the model's limits.
    pub fn to_pose(&self, model: &HandModel) -> HandPose {
        let mut pose = HandPose::rest(Isometry3::identity());
        let lim = |j: Joint| model.joint(j).limits;
        // A flexion in [0, 1] of the joint's positive range, hyperextension below 0.
        let flex = |j: Joint, c: f32| {
            let l = lim(j);
            if c >= 0.0 {
                c * l.max[0]
            } else {
                -c * l.min[0]
            }
        };
        let across = |l: &JointLimits, axis: usize, u: f32| lerp(l.min[axis], l.max[axis], u);
        let set = |pose: &mut HandPose, j: Joint, f: f32, a: f32| {
            pose.set_joint_angles(j, JointAngles::new(f, a, 0.0).clamped(&lim(j)));
        };
        // The natural direction each finger moves when the hand spreads, as a fraction of its
        // abduction range on that side (index and pinky away from the middle finger).
        const SPREAD: [f32; 4] = [0.8, 0.1, -0.5, -0.8];
        for (k, f) in [Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky]
            .into_iter()
            .enumerate()
        {
            let [mcp, pip, dip] = f.joints();
            let c = self.curl[k].clamp(-0.05, 1.0);
            let share = self.mcp_share.clamp(0.3, 1.6);
            let c_mcp = (c * share).min(1.0);
            let c_pip = (c * (2.0 - share).max(0.5)).min(1.0);
            // Spread only while extended: abduction fades with curl.
            let l = lim(mcp);
            let side = if SPREAD[k] >= 0.0 {
                l.max[1]
            } else {
                -l.min[1]
            };
            let abd = SPREAD[k] * side * self.spread * (1.0 - c.max(0.0));
            set(&mut pose, mcp, flex(mcp, c_mcp), abd);
            let pip_angle = flex(pip, c_pip);
            set(&mut pose, pip, pip_angle, 0.0);
            // DIP follows PIP at about two thirds (the tendon coupling).
            set(&mut pose, dip, pip_angle * (2.0 / 3.0), 0.0);
        }
        let cmc = lim(Joint::ThumbCmc);
        set(
            &mut pose,
            Joint::ThumbCmc,
            across(&cmc, 0, self.thumb_cmc[1]),
            across(&cmc, 1, self.thumb_cmc[0]),
        );
        let tc = self.thumb_curl.clamp(0.0, 1.0);
        set(&mut pose, Joint::ThumbMcp, flex(Joint::ThumbMcp, tc), 0.0);
        set(&mut pose, Joint::ThumbIp, flex(Joint::ThumbIp, tc), 0.0);
        let w = lim(Joint::Wrist);
        set(
            &mut pose,
            Joint::Wrist,
            across(&w, 0, self.wrist[0]),
            across(&w, 1, self.wrist[1]),
        );
        // Place the palm so that its centre lands where the controls say.
        let centre_local = model.landmarks.palm_centre;
        let t = self.palm_centre.coords - self.rotation * centre_local.coords;
        pose.root = Isometry3::from_parts(Translation3::from(t), self.rotation);
        model.clamp_to_limits(&mut pose);
        pose
    }
}

/// Draws poses and sequences.
#[derive(Clone, Copy, Debug)]
pub struct PoseSampler {
    config: ValidPoseParams,
    /// Half field of view as tangents (x, y), for keeping the hand in the image.
    half_fov: (f32, f32),
}

impl PoseSampler {
    /// A sampler for a camera whose half field of view is `half_fov_tan` (tangent x, tangent y).
    pub fn new(config: ValidPoseParams, half_fov_tan: (f32, f32)) -> PoseSampler {
        PoseSampler {
            config,
            half_fov: half_fov_tan,
        }
    }

    /// A sampler for `width` × `height` images through `intrinsics`.
    pub fn for_camera(
        config: ValidPoseParams,
        intrinsics: &handpose_depth::Intrinsics,
        width: u32,
        height: u32,
    ) -> PoseSampler {
        let tx = (width as f32 * 0.5) / intrinsics.fx;
        let ty = (height as f32 * 0.5) / intrinsics.fy;
        PoseSampler::new(config, (tx, ty))
    }

    /// The configuration.
    pub fn config(&self) -> &ValidPoseParams {
        &self.config
    }

    /// One random keyframe for `model`; `previous` (if any) limits how far the roll moves
    /// from it. Poses whose forearm points at the camera (the elbow more than a quarter of the
    /// forearm's length nearer than the wrist, which a person facing the camera cannot do
    /// without hiding the hand) are redrawn.
    pub fn sample_latent(
        &self,
        model: &HandModel,
        rng: &mut impl Rng,
        previous: Option<&PoseLatent>,
    ) -> PoseLatent {
        let mut lat = self.draw_latent(rng, previous);
        for _ in 0..50 {
            let poses = model.bone_poses(&lat.to_pose(model));
            // The forearm's frame z axis runs from its cut end to the wrist.
            let to_elbow = -(poses[0].rotation * Vector3::z());
            if to_elbow.z >= -0.25 {
                break;
            }
            lat = self.draw_latent(rng, previous);
        }
        lat
    }

    fn draw_latent(&self, rng: &mut impl Rng, previous: Option<&PoseLatent>) -> PoseLatent {
        let p = &self.config.0;
        let u = |rng: &mut dyn rand::RngCore| rng.random::<f32>();
        let (curl, spread) = if rng.random::<f32>() < p.gesture_prob {
            // A gesture: each finger out or in, with a little slack.
            let c = std::array::from_fn(|_| {
                if rng.random::<bool>() {
                    0.9 + 0.1 * u(rng)
                } else {
                    0.1 * u(rng) - 0.05
                }
            });
            (c, u(rng))
        } else {
            // A shared curl, biased towards the ends (open hands and fists are common).
            let base = smooth(u(rng));
            let c = std::array::from_fn(|_| {
                (base + p.finger_curl_sd * (2.0 * u(rng) - 1.0) * 1.732).clamp(-0.05, 1.0)
            });
            (c, u(rng))
        };
        let mcp_share = 0.6 + 0.8 * u(rng);
        let thumb_cmc = [u(rng), u(rng)];
        let thumb_curl = u(rng);
        let wrist = [0.2 + 0.6 * u(rng), 0.2 + 0.6 * u(rng)];
        // Global rotation: start palm towards the camera, fingers up; turn about the camera's
        // x (pitch) and y (yaw) within limits, optionally show the back, then any roll about the
        // optical axis.
        let pitch = (2.0 * u(rng) - 1.0) * p.max_pitch_deg.to_radians();
        let yaw = (2.0 * u(rng) - 1.0) * p.max_yaw_deg.to_radians();
        let back = if u(rng) < p.back_facing { PI } else { 0.0 };
        let roll = match previous {
            None => (2.0 * u(rng) - 1.0) * PI,
            Some(prev) => {
                let prev_roll = roll_of(&prev.rotation);
                prev_roll + (2.0 * u(rng) - 1.0) * p.max_roll_step_deg.to_radians()
            }
        };
        let rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), roll)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), pitch)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), yaw + back)
            * HandPose::facing_camera_rotation();
        let (near, far) = p.depth_range_mm;
        let z = lerp(near, far, u(rng));
        let x = (2.0 * u(rng) - 1.0) * p.off_centre * self.half_fov.0 * z;
        let y = (2.0 * u(rng) - 1.0) * p.off_centre * self.half_fov.1 * z;
        PoseLatent {
            curl,
            mcp_share,
            spread,
            thumb_cmc,
            thumb_curl,
            wrist,
            rotation,
            palm_centre: Point3::new(x, y, z),
        }
    }

    /// One random pose of `model`.
    pub fn sample_pose(&self, model: &HandModel, rng: &mut impl Rng) -> HandPose {
        self.sample_latent(model, rng, None).to_pose(model)
    }

    /// The controls of a smooth sequence of `frames` frames: keyframes at random spacings,
    /// some intervals fast (a fist closing or opening in a few frames).
    pub fn sample_sequence(
        &self,
        model: &HandModel,
        frames: usize,
        rng: &mut impl Rng,
    ) -> Vec<PoseLatent> {
        let p = &self.config.0;
        let mut out = Vec::with_capacity(frames);
        let mut from = self.sample_latent(model, rng, None);
        while out.len() < frames {
            let fast = rng.random::<f32>() < p.fast_prob;
            let (lo, hi) = if fast { p.fast_spacing } else { p.key_spacing };
            let steps = rng.random_range(lo..=hi) as usize;
            let to = if fast {
                // The hand stays put and closes (or opens) fast.
                let mut to = from;
                let closing = from.curl.iter().sum::<f32>() < 2.0;
                let target = if closing { 0.95 } else { 0.0 };
                to.curl = std::array::from_fn(|_| target + 0.05 * rng.random::<f32>());
                to.thumb_curl = if closing { 0.8 } else { 0.1 };
                to.spread = if closing { 0.0 } else { rng.random::<f32>() };
                to
            } else {
                self.sample_latent(model, rng, Some(&from))
            };
            for s in 0..steps {
                if out.len() == frames {
                    break;
                }
                out.push(from.interpolate(&to, s as f32 / steps as f32));
            }
            from = to;
        }
        out
    }
}

/// The rotation's angle about the camera's z axis, from where it sends the palm's distal
/// (finger) direction, so that roll steps can be limited between keyframes.
fn roll_of(q: &UnitQuaternion<f32>) -> f32 {
    let up = HandPose::facing_camera_rotation() * Vector3::z();
    let d = q * Vector3::z();
    let a0 = up.y.atan2(up.x);
    let a1 = d.y.atan2(d.x);
    a1 - a0
}

#[cfg(test)]
mod tests {
    use super::*;
    use handpose_depth::Intrinsics;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    fn sampler() -> PoseSampler {
        PoseSampler::for_camera(
            PoseParams::default().check().unwrap(),
            &Intrinsics::ICVL,
            320,
            240,
        )
    }

    #[test]
    fn every_sampled_pose_is_within_the_model_limits() {
        let s = sampler();
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let models = [
            HandModel::mean(),
            HandModel::mean().scaled(0.85, 1.1).unwrap(),
            HandModel::mean()
                .with_finger_lengths([1.1, 0.9, 1.0, 1.05, 0.95])
                .unwrap(),
        ];
        for m in &models {
            for _ in 0..300 {
                let pose = s.sample_pose(m, &mut rng);
                let v = m.limit_violations(&pose, 1e-4);
                assert!(v.is_empty(), "{v:?}");
            }
            for lat in s.sample_sequence(m, 200, &mut rng) {
                assert!(m.within_limits(&lat.to_pose(m), 1e-4));
            }
        }
    }

    #[test]
    fn the_palm_centre_lands_where_asked_at_icvl_distances() {
        let s = sampler();
        let m = HandModel::mean();
        let mut rng = Pcg64Mcg::seed_from_u64(8);
        for _ in 0..200 {
            let lat = s.sample_latent(&m, &mut rng, None);
            assert!((250.0..=450.0).contains(&lat.palm_centre.z));
            let pose = lat.to_pose(&m);
            let c = pose.root * m.landmarks.palm_centre;
            assert!((c - lat.palm_centre).norm() < 1e-3);
            let uv = Intrinsics::ICVL.project(&c);
            assert!((0.0..320.0).contains(&uv.x) && (0.0..240.0).contains(&uv.y));
        }
    }

    #[test]
    fn dip_follows_two_thirds_of_pip_and_fingers_curl_together() {
        let m = HandModel::mean();
        let s = sampler();
        let mut rng = Pcg64Mcg::seed_from_u64(9);
        let mut lat = s.sample_latent(&m, &mut rng, None);
        lat.curl = [0.6, 0.62, 0.58, 0.6];
        lat.mcp_share = 1.0;
        let pose = lat.to_pose(&m);
        for f in [Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky] {
            let [_, pip, dip] = f.joints();
            let (p, d) = (pose.angles(pip).flex, pose.angles(dip).flex);
            assert!(p > 0.5, "{f:?} PIP {p}");
            assert!((d - p * 2.0 / 3.0).abs() < 1e-4, "{f:?}: {d} vs {p}");
        }
    }

    #[test]
    fn sequences_are_smooth_except_for_fast_segments_and_have_fast_fists() {
        let m = HandModel::mean();
        let params = PoseParams {
            fast_prob: 0.5,
            ..PoseParams::default()
        };
        let s = PoseSampler::for_camera(params.check().unwrap(), &Intrinsics::ICVL, 320, 240);
        let mut rng = Pcg64Mcg::seed_from_u64(10);
        let seq = s.sample_sequence(&m, 400, &mut rng);
        assert_eq!(seq.len(), 400);
        let mut biggest = 0.0f32;
        let mut fast_curls = 0;
        for w in seq.windows(2) {
            let (a, b) = (w[0].to_pose(&m), w[1].to_pose(&m));
            let moved = (a.root.translation.vector - b.root.translation.vector).norm();
            // Ordinary keyframes are at least 10 frames apart: the palm moves at most about
            // (450 - 250 + 2 * 0.35 * 320 / 241 * 450) / 10 * 1.5 (smoothstep peak) ≈ 100 mm.
            assert!(moved < 100.0, "{moved}");
            let dc = (w[0].curl[1] - w[1].curl[1]).abs();
            biggest = biggest.max(dc);
            if dc > 0.2 {
                fast_curls += 1;
            }
        }
        // A fist closing over 3-6 frames changes curl by up to 1.5 / 3 per frame.
        assert!(biggest > 0.2 && fast_curls > 0, "{biggest}");
    }

    #[test]
    fn bad_parameters_are_named() {
        let p = PoseParams {
            depth_range_mm: (400.0, 300.0),
            ..PoseParams::default()
        };
        assert!(
            p.check()
                .unwrap_err()
                .to_string()
                .contains("depth_range_mm")
        );
        let p = PoseParams {
            key_spacing: (0, 3),
            ..PoseParams::default()
        };
        assert!(p.check().is_err());
    }
}
