//! The paper's labelling of annotated real frames: every hand pixel gets the bone whose centre
//! point is nearest in 3D (Krejov et al. 2015, §III-A).
//!
//! An annotation gives joints, not bone centres, so the joints are first mapped to a
//! [`Skeleton`]: for each of the 17 bones a segment between two (measured or estimated) joints
//! and its centre. Which pixels are hand comes from a given mask, or else from the annotation
//! itself: a pixel is hand when it lies within a radius of the skeleton's segments (the "depth
//! band around the joints"), which leaves out the wall, the table and the body behind the hand.

use crate::render::{BACKGROUND, NO_DEPTH};
use crate::{Error, Result};
use handpose_depth::{Dataset, DepthFrame, Intrinsics, LabelImage};
use handpose_model::{Bone, Finger, HandModel, Joint, SEGMENT_LENGTHS, icvl_bone_points};
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// The 17 bone centre points and the segments of the hand's skeleton (camera frame, mm).
///
/// Bone order is the project's: 0 forearm, 1 palm, 2–4 thumb, 5–7 index, 8–10 middle,
/// 11–13 ring, 14–16 pinky. The centres are the points the nearest-neighbour labelling uses
/// (the model's [`HandModel::bone_centre_points`] for a synthetic hand); the segments only
/// decide which pixels are hand when no mask is given.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Skeleton {
    /// The centre of each bone.
    pub centres: [Point3<f32>; 17],
    /// Line segments along the hand's bones, from the forearm to the tips.
    pub segments: Vec<(Point3<f32>, Point3<f32>)>,
}

fn lerp(a: &Point3<f32>, b: &Point3<f32>, t: f32) -> Point3<f32> {
    a + (b - a) * t
}

fn mid(a: &Point3<f32>, b: &Point3<f32>) -> Point3<f32> {
    lerp(a, b, 0.5)
}

impl Skeleton {
    /// From ICVL's 16 joints (camera frame, mm). The centres are the model crate's
    /// [`icvl_bone_points`] (ICVL's finger joints are PIP, DIP and tip; see `docs/model.md`).
    pub fn from_icvl(joints: &[Point3<f32>]) -> Result<Skeleton> {
        check_count(joints, Dataset::Icvl)?;
        let j: [Point3<f32>; 16] = std::array::from_fn(|i| joints[i]);
        let centres = icvl_bone_points(&j);
        let mut segments = vec![(centres[0], centres[1])];
        for f in 0..5 {
            let b = 2 + 3 * f;
            let (root, m, tip) = (j[1 + 3 * f], j[2 + 3 * f], j[3 + 3 * f]);
            segments.push((centres[1], centres[b]));
            segments.push((centres[b], root));
            segments.push((root, m));
            segments.push((m, tip));
        }
        Ok(Skeleton { centres, segments })
    }

    /// From NYU's 14 evaluation joints (camera frame, mm) in the benchmark's order: pinky tip,
    /// pinky PIP, ring tip, ring PIP, middle tip, middle PIP, index tip, index PIP, thumb tip,
    /// thumb IP, thumb MCP, wrist (ulnar), wrist (radial), palm (distal); the model crate's
    /// [`NYU_LANDMARKS`](handpose_model::NYU_LANDMARKS).
    ///
    /// NYU gives no finger MCPs, no DIPs and no thumb CMC. The palm is rigid, so they are placed
    /// where `model` has them in a palm frame built from the three palm points (origin at the
    /// wrist, z towards the distal palm point, x towards the radial wrist point), scaled to the
    /// observed palm's length and breadth; each DIP lies on PIP → tip at the model's
    /// middle : distal phalanx ratio. The centres then follow the model's definition
    /// ([`HandModel::bone_centre_points`]).
    pub fn from_nyu(joints: &[Point3<f32>], model: &HandModel) -> Result<Skeleton> {
        check_count(joints, Dataset::Nyu)?;
        let lm = &model.landmarks;
        let (ulnar, radial, distal) = (joints[11], joints[12], joints[13]);
        let wrist = mid(&ulnar, &radial);
        let wrist_local = mid(&lm.wrist_ulnar, &lm.wrist_radial);
        let z = (distal - wrist).try_normalize(1e-6).unwrap_or(Vector3::z());
        let across = radial - ulnar;
        let x = (across - z * across.dot(&z))
            .try_normalize(1e-6)
            .unwrap_or_else(|| z.cross(&Vector3::y()).normalize());
        let y = z.cross(&x);
        let len_scale = (distal - wrist).norm() / (lm.palm_distal - wrist_local).norm().max(1e-3);
        let breadth_scale = across.norm() / (lm.wrist_radial - lm.wrist_ulnar).norm().max(1e-3);
        let palm_point = |p: &Point3<f32>| {
            let d = p - wrist_local;
            wrist + x * (d.x * breadth_scale) + y * (d.y * breadth_scale) + z * (d.z * len_scale)
        };
        let mut centres = [wrist; 17];
        let mcp = |f: Finger| palm_point(&model.joint(f.joints()[0]).anchor_parent);
        let middle_mcp = mcp(Finger::Middle);
        centres[Bone::Palm.index()] = mid(&wrist, &middle_mcp);
        let forearm_len = model.joint(Joint::Wrist).anchor_parent.z * len_scale;
        let elbow_side = wrist - z * forearm_len;
        centres[Bone::Forearm.index()] = mid(&elbow_side, &wrist);
        let mut segments = vec![(elbow_side, wrist), (wrist, middle_mcp)];
        // Thumb: CMC from the model; MCP, IP and tip observed.
        let cmc = palm_point(&model.joint(Joint::ThumbCmc).anchor_parent);
        let (t_mcp, t_ip, t_tip) = (joints[10], joints[9], joints[8]);
        centres[2] = mid(&cmc, &t_mcp);
        centres[3] = mid(&t_mcp, &t_ip);
        centres[4] = mid(&t_ip, &t_tip);
        segments.extend([(wrist, cmc), (cmc, t_mcp), (t_mcp, t_ip), (t_ip, t_tip)]);
        // Fingers: index is NYU's F4 (joints 6, 7) … pinky F1 (joints 0, 1).
        for (f, tip_index) in [
            (Finger::Index, 6),
            (Finger::Middle, 4),
            (Finger::Ring, 2),
            (Finger::Pinky, 0),
        ] {
            let (tip, pip) = (joints[tip_index], joints[tip_index + 1]);
            let m = mcp(f);
            let seg = SEGMENT_LENGTHS[f.index()];
            let dip = lerp(&pip, &tip, seg[1] / (seg[1] + seg[2]));
            let [b0, b1, b2] = f.bones().map(|b| b.index());
            centres[b0] = mid(&m, &pip);
            centres[b1] = mid(&pip, &dip);
            centres[b2] = mid(&dip, &tip);
            segments.extend([(wrist, m), (m, pip), (pip, tip)]);
        }
        Ok(Skeleton { centres, segments })
    }

    /// From a benchmark's joints as `(u, v, d)`, back-projected with `intrinsics`; `model`
    /// supplies the palm geometry NYU's annotation lacks.
    pub fn from_uvd(
        joints_uvd: &[Point3<f32>],
        dataset: Dataset,
        intrinsics: &Intrinsics,
        model: &HandModel,
    ) -> Result<Skeleton> {
        let xyz: Vec<Point3<f32>> = joints_uvd
            .iter()
            .map(|j| intrinsics.uvd_to_xyz(j))
            .collect();
        match dataset {
            Dataset::Icvl => Skeleton::from_icvl(&xyz),
            Dataset::Nyu => Skeleton::from_nyu(&xyz, model),
            Dataset::Msra => Err(Error::param(
                "dataset",
                "MSRA annotations are not mapped to bones yet (ICVL and NYU are)",
            )),
        }
    }

    /// Distance from `p` to the nearest skeleton segment.
    pub fn distance_to_segments(&self, p: &Point3<f32>) -> f32 {
        self.segments
            .iter()
            .map(|(a, b)| segment_distance_sq(p, a, b))
            .fold(f32::INFINITY, f32::min)
            .sqrt()
    }

    /// The bone whose centre is nearest to `p`.
    pub fn nearest_bone(&self, p: &Point3<f32>) -> u8 {
        let mut best = (f32::INFINITY, 0u8);
        for (i, c) in self.centres.iter().enumerate() {
            let d = (p - c).norm_squared();
            if d < best.0 {
                best = (d, i as u8);
            }
        }
        best.1
    }
}

fn check_count(joints: &[Point3<f32>], dataset: Dataset) -> Result<()> {
    if joints.len() != dataset.joint_count() {
        return Err(Error::JointCount {
            dataset,
            expected: dataset.joint_count(),
            found: joints.len(),
        });
    }
    Ok(())
}

fn segment_distance_sq(p: &Point3<f32>, a: &Point3<f32>, b: &Point3<f32>) -> f32 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm_squared()
}

/// Unchecked parameters of the nearest-neighbour labelling.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NearestParams {
    /// Without a mask, a pixel is hand when its 3D point is within this distance (mm) of a
    /// skeleton segment. The annotated joints lie inside the hand, up to about 30 mm behind the
    /// surface the camera sees (NYU frame 1; see SOURCES.md), and the palm's surface reaches
    /// about 20 mm sideways beyond the segments to the knuckles; the background behind a hand
    /// is usually 100 mm or more away.
    pub hand_radius_mm: f32,
}

impl Default for NearestParams {
    fn default() -> Self {
        NearestParams {
            hand_radius_mm: 40.0,
        }
    }
}

impl NearestParams {
    /// Validates the values.
    pub fn check(self) -> Result<ValidNearestParams> {
        if !(self.hand_radius_mm.is_finite() && self.hand_radius_mm > 0.0) {
            return Err(Error::param(
                "hand_radius_mm",
                format!("{} must be finite and > 0", self.hand_radius_mm),
            ));
        }
        Ok(ValidNearestParams(self))
    }
}

/// Checked [`NearestParams`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValidNearestParams(NearestParams);

/// Labels `frame` by nearest bone centre: hand pixels get 0..=16, other pixels with depth
/// [`BACKGROUND`], pixels without depth [`NO_DEPTH`].
///
/// `mask` (row-major, `true` = hand), if given, decides which pixels are hand; otherwise the
/// skeleton's radius does (see [`NearestParams::hand_radius_mm`]).
pub fn label_by_nearest_bone(
    frame: &DepthFrame,
    skeleton: &Skeleton,
    mask: Option<&[bool]>,
    config: &ValidNearestParams,
) -> Result<LabelImage> {
    let (w, h) = (frame.width(), frame.height());
    if let Some(m) = mask
        && m.len() != w as usize * h as usize
    {
        return Err(Error::SizeMismatch {
            what: "hand mask",
            frame_w: w,
            frame_h: h,
            other_w: m.len() as u32,
            other_h: 1,
        });
    }
    let k = frame.intrinsics;
    let r = config.0.hand_radius_mm;
    // Without a mask only pixels whose depth lies within the skeleton's depth range widened by
    // the radius can be hand: a cheap test before the 3D one.
    let (zmin, zmax) = skeleton
        .segments
        .iter()
        .flat_map(|(a, b)| [a.z, b.z])
        .fold((f32::MAX, f32::MIN), |(lo, hi), z| (lo.min(z), hi.max(z)));
    let mut out = LabelImage::filled(w, h, NO_DEPTH);
    let labels = out.labels_mut();
    for (i, (&d, l)) in frame.depth().iter().zip(labels.iter_mut()).enumerate() {
        if d == 0 {
            continue;
        }
        let (u, v) = ((i % w as usize) as f32, (i / w as usize) as f32);
        let z = d as f32;
        let is_hand = match mask {
            Some(m) => m[i],
            None => {
                z >= zmin - r && z <= zmax + r && {
                    let p = k.back_project(u, v, z);
                    skeleton.distance_to_segments(&p) <= r
                }
            }
        };
        *l = if is_hand {
            skeleton.nearest_bone(&k.back_project(u, v, z))
        } else {
            BACKGROUND
        };
    }
    Ok(out)
}

/// The paper's labelling of an NYU frame from its 14 annotated joints `(u, v, d)`: the
/// skeleton from [`Skeleton::from_nyu`], hand pixels within the default radius of it.
pub fn label_nyu_frame(
    frame: &DepthFrame,
    joints_uvd: &[Point3<f32>],
    model: &HandModel,
) -> Result<(LabelImage, Skeleton)> {
    let s = Skeleton::from_uvd(joints_uvd, Dataset::Nyu, &frame.intrinsics, model)?;
    let cfg = NearestParams::default().check()?;
    Ok((label_by_nearest_bone(frame, &s, None, &cfg)?, s))
}

/// The same for an ICVL frame from its 16 annotated joints `(u, v, d)`.
pub fn label_icvl_frame(
    frame: &DepthFrame,
    joints_uvd: &[Point3<f32>],
) -> Result<(LabelImage, Skeleton)> {
    let s = Skeleton::from_uvd(
        joints_uvd,
        Dataset::Icvl,
        &frame.intrinsics,
        &HandModel::mean(),
    )?;
    let cfg = NearestParams::default().check()?;
    Ok((label_by_nearest_bone(frame, &s, None, &cfg)?, s))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn icvl_line_1() -> Vec<Point3<f32>> {
        // test_seq_1/image_0000.png of ICVL's test ground truth.
        let v = [
            180.210, 145.428, 368.854, 164.594, 154.940, 355.870, 146.301, 143.254, 354.851,
            133.131, 132.517, 349.555, 163.659, 112.228, 357.785, 157.962, 93.967, 347.360,
            154.044, 81.149, 343.598, 178.515, 109.906, 363.064, 180.685, 87.304, 355.291, 182.110,
            72.304, 353.120, 190.175, 116.958, 365.381, 196.774, 97.626, 359.793, 201.308, 84.257,
            357.468, 201.443, 126.596, 369.032, 211.908, 115.275, 367.942, 220.080, 106.157,
            365.125,
        ];
        v.chunks(3)
            .map(|c| Intrinsics::ICVL.back_project(c[0], c[1], c[2]))
            .collect()
    }

    #[test]
    fn icvl_joints_map_to_bone_centres_between_them() {
        let j = icvl_line_1();
        let s = Skeleton::from_icvl(&j).unwrap();
        // ICVL's finger root and mid are PIP and DIP: the middle bone is centred between them.
        assert!((s.centres[6] - mid(&j[4], &j[5])).norm() < 1e-4);
        // Thumb distal: halfway between mid and tip.
        assert!((s.centres[4] - mid(&j[2], &j[3])).norm() < 1e-4);
        // The forearm centre lies on the far side of the palm from the fingers.
        let to_fingers = j[7] - j[0];
        assert!((s.centres[0] - j[0]).dot(&to_fingers) < 0.0);
        for b in 0..17 {
            assert_eq!(s.nearest_bone(&s.centres[b]), b as u8);
        }
    }

    #[test]
    fn wrong_joint_counts_are_errors() {
        let j = icvl_line_1();
        let e = Skeleton::from_nyu(&j, &HandModel::mean()).unwrap_err();
        assert!(
            matches!(
                e,
                Error::JointCount {
                    expected: 14,
                    found: 16,
                    ..
                }
            ),
            "{e}"
        );
        assert!(Skeleton::from_icvl(&j[..15]).is_err());
    }

    /// On rendered hands, where the truth is known: the centres estimated from the model's own
    /// ICVL and NYU joints against the model's bone centres, and the labelling by nearest
    /// centre against the rendered labels.
    #[test]
    fn labelling_from_benchmark_joints_agrees_with_rendered_labels() {
        use crate::hand::HandRenderer;
        use crate::sampler::{PoseParams, PoseSampler};
        use rand::SeedableRng;
        let model = HandModel::mean();
        let k = Intrinsics::ICVL;
        let sampler = PoseSampler::for_camera(PoseParams::default().check().unwrap(), &k, 320, 240);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(4);
        let mut r = HandRenderer::new(&model, k, 320, 240).unwrap();
        let cfg = NearestParams::default().check().unwrap();
        let (mut err_icvl, mut err_nyu, mut n) = (0.0f32, 0.0f32, 0);
        let (mut agree_icvl, mut agree_nyu, mut hand) = (0usize, 0usize, 0usize);
        for _ in 0..20 {
            let pose = sampler.sample_pose(&model, &mut rng);
            let poses = model.bone_poses(&pose);
            let truth = model.bone_centre_points(&poses);
            let si = Skeleton::from_icvl(&model.icvl_joints(&poses)).unwrap();
            let sn = Skeleton::from_nyu(&model.nyu_joints(&poses), &model).unwrap();
            // Bones 2..17: the forearm's centre depends on its length, which no benchmark
            // gives, and the palm's on the knuckle line.
            for (b, t) in truth.iter().enumerate().skip(2) {
                err_icvl += (si.centres[b] - t).norm();
                err_nyu += (sn.centres[b] - t).norm();
                n += 1;
            }
            r.render_bone_poses(&poses, None, 2000.0);
            let (d, l) = r.renderer().to_images();
            let mask: Vec<bool> = l.labels().iter().map(|&x| x < BACKGROUND).collect();
            let li = label_by_nearest_bone(&d, &si, Some(&mask), &cfg).unwrap();
            let ln = label_by_nearest_bone(&d, &sn, Some(&mask), &cfg).unwrap();
            for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
                hand += 1;
                agree_icvl += (li.labels()[i] == l.labels()[i]) as usize;
                agree_nyu += (ln.labels()[i] == l.labels()[i]) as usize;
            }
        }
        let (ei, en) = (err_icvl / n as f32, err_nyu / n as f32);
        let (ai, an) = (
            agree_icvl as f32 / hand as f32,
            agree_nyu as f32 / hand as f32,
        );
        eprintln!(
            "centre error icvl {ei:.2} mm nyu {en:.2} mm; agreement icvl {ai:.3} nyu {an:.3}"
        );
        // Measured (seed 4, 20 poses): centre errors 1.34 mm (ICVL) and 2.96 mm (NYU, whose
        // MCPs and DIPs are estimated); agreement 0.752 and 0.786. Nearest-centre labels
        // differ from the bones' true extents near every joint, and most at the palm, whose
        // centre is far from its edges: that is the paper's labelling, not an error.
        assert!(ei < 2.5 && en < 4.5, "{ei} {en}");
        assert!(ai > 0.70 && an > 0.73, "{ai} {an}");
    }

    #[test]
    fn a_mask_of_the_wrong_size_is_an_error() {
        let s = Skeleton::from_icvl(&icvl_line_1()).unwrap();
        let f = DepthFrame::empty(8, 8, Intrinsics::ICVL);
        let cfg = NearestParams::default().check().unwrap();
        assert!(label_by_nearest_bone(&f, &s, Some(&[true; 10]), &cfg).is_err());
        assert!(
            NearestParams {
                hand_radius_mm: -1.0
            }
            .check()
            .is_err()
        );
    }

    /// NYU test frame 1 with its ground truth (line 1): the paper's labelling of real data.
    #[test]
    fn the_real_nyu_frame_is_labelled_finger_by_finger() {
        let data = handpose_testdata::require_data!("nyu");
        let k = Intrinsics::NYU;
        let frame =
            handpose_depth::io::read_nyu_png(data.join("frames/depth_1_0000001.png"), &k).unwrap();
        let gt = handpose_depth::labels::read_joint_file(
            data.join("groundtruth/nyu_test_groundtruth_label.txt"),
            14,
        )
        .unwrap();
        let (labels, skeleton) =
            label_nyu_frame(&frame, &gt[0].joints, &HandModel::mean()).unwrap();
        let mut count = [0usize; 256];
        for &l in labels.labels() {
            count[l as usize] += 1;
        }
        let hand: usize = count[..17].iter().sum();
        // Measured: 17766 hand pixels (hand and wrist, about 150 x 200 px at 750 mm; see
        // docs/img/synth-nyu-labels.png).
        assert!((14_000..22_000).contains(&hand), "{hand} hand pixels");
        for (b, c) in count.iter().enumerate().take(17) {
            assert!(*c > 0 || b == 0, "bone {b} has no pixel");
        }
        // Around each fingertip's pixel the labels are that digit's distal bone.
        for (tip, bone) in [(0usize, 16u8), (2, 13), (4, 10), (6, 7), (8, 4)] {
            let uv = gt[0].joints[tip];
            let (u, v) = (uv.x.round() as i32, uv.y.round() as i32);
            let mut votes = [0usize; 18];
            for dy in -3..=3 {
                for dx in -3..=3 {
                    if let Some(l) = labels.get(u + dx, v + dy)
                        && l < 18
                    {
                        votes[l as usize] += 1;
                    }
                }
            }
            let best = (0..18).max_by_key(|&l| votes[l]).unwrap();
            assert_eq!(best as u8, bone, "tip {tip}: votes {votes:?}");
        }
        // The palm centre's pixel is palm.
        let c = k.project(&skeleton.centres[1]);
        assert_eq!(labels.get(c.x.round() as i32, c.y.round() as i32), Some(1));
    }
}
