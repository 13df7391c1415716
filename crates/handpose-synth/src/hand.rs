//! Rendering a posed [`HandModel`]: the model's bone shapes through the ray-casting
//! [`Renderer`].

use crate::render::Renderer;
use crate::{Plane, Result};
use handpose_depth::{DepthFrame, Intrinsics, LabelImage};
use handpose_model::{Bone, BoneShape, HandModel, HandPose};
use nalgebra::{Isometry3, Point3, Vector3};

/// A renderer for one hand model: its 17 bone shapes plus the image buffers.
#[derive(Clone, Debug)]
pub struct HandRenderer {
    shapes: Vec<BoneShape>,
    renderer: Renderer,
    /// The rest of the arm beyond the model's forearm, and its length (mm), if drawn.
    arm: Option<(BoneShape, f32)>,
}

impl HandRenderer {
    /// A renderer of `model` into `width` × `height` images seen through `intrinsics`.
    pub fn new(model: &HandModel, intrinsics: Intrinsics, width: u32, height: u32) -> Result<Self> {
        Ok(HandRenderer {
            shapes: model.bones.clone(),
            renderer: Renderer::new(width, height, intrinsics),
            arm: None,
        })
    }

    /// Also draws the rest of the arm: the forearm's cut end continued `length_mm` towards the
    /// elbow, labelled as forearm. A real arm leaves the image (or the hand's neighbourhood)
    /// instead of ending in mid-air; without it the forearm's cut end is a second free end that
    /// a segmentation may take for the hand. 0 draws no arm.
    pub fn with_arm(mut self, model: &HandModel, length_mm: f32) -> Result<Self> {
        self.arm = arm_hull(model, length_mm)?.map(|h| (h, length_mm));
        Ok(self)
    }

    /// Switches to another model (another hand shape), keeping the buffers.
    pub fn set_model(&mut self, model: &HandModel) -> Result<()> {
        self.shapes.clone_from(&model.bones);
        if let Some((_, length)) = self.arm {
            self.arm = arm_hull(model, length)?.map(|h| (h, length));
        }
        Ok(())
    }

    /// The bone shapes drawn, in bone order.
    pub fn shapes(&self) -> &[BoneShape] {
        &self.shapes
    }

    /// The underlying renderer (buffers, size, intrinsics).
    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    /// The underlying renderer, writable (for the sensor model).
    pub fn renderer_mut(&mut self) -> &mut Renderer {
        &mut self.renderer
    }

    /// Renders the bones at `bone_poses` (bone frame → camera frame, mm) in front of
    /// `background`; the result stays in the buffers ([`Renderer::depth`], [`Renderer::labels`]).
    pub fn render_bone_poses(
        &mut self,
        bone_poses: &[Isometry3<f32>; 17],
        background: Option<&Plane>,
        max_range_mm: f32,
    ) {
        self.renderer.clear(background, max_range_mm);
        self.renderer.draw_all(&self.shapes, bone_poses);
        if let Some((arm, _)) = &self.arm {
            self.renderer.draw(
                arm,
                &bone_poses[Bone::Forearm.index()],
                Bone::Forearm.index() as u8,
            );
        }
    }

    /// Renders and copies out into `depth` and `labels` (which must have the renderer's size).
    pub fn render_into(
        &mut self,
        bone_poses: &[Isometry3<f32>; 17],
        background: Option<&Plane>,
        max_range_mm: f32,
        depth: &mut DepthFrame,
        labels: &mut LabelImage,
    ) {
        self.render_bone_poses(bone_poses, background, max_range_mm);
        self.renderer.write_to(depth, labels);
    }
}

/// The forearm's cut end (its vertices within 1 mm of the lowest z of the forearm's frame, whose
/// +z points to the wrist) extruded `length_mm` further down -z, as a shape in the forearm's
/// frame (of the model's density), or `None` for a length of 0.
pub fn arm_hull(model: &HandModel, length_mm: f32) -> Result<Option<BoneShape>> {
    if length_mm <= 0.0 || !length_mm.is_finite() {
        return Ok(None);
    }
    let hull = &model.bone(Bone::Forearm).hull;
    let z0 = hull.iter().map(|p| p.z).fold(f32::INFINITY, f32::min);
    let ring: Vec<Point3<f32>> = hull.iter().filter(|p| p.z <= z0 + 1.0).copied().collect();
    // Overlap the forearm by 1 mm so that no crack shows between the two.
    let mut points: Vec<Point3<f32>> = ring
        .iter()
        .map(|p| Point3::new(p.x, p.y, z0 + 1.0))
        .collect();
    points.extend(ring.iter().map(|p| Point3::new(p.x, p.y, z0 - length_mm)));
    Ok(Some(BoneShape::new(
        Bone::Forearm.index(),
        points,
        model.density,
    )?))
}

/// Renders `pose` of `model` without background or sensor effects: depth in mm (0 = nothing)
/// and labels (bone 0..=16, [`NO_DEPTH`](crate::NO_DEPTH) elsewhere).
///
/// Copies the bone shapes on every call; use a [`HandRenderer`] to render many frames.
pub fn render(
    model: &HandModel,
    pose: &HandPose,
    intrinsics: &Intrinsics,
    width: u32,
    height: u32,
) -> Result<(DepthFrame, LabelImage)> {
    let mut r = HandRenderer::new(model, *intrinsics, width, height)?;
    r.render_bone_poses(&model.bone_poses(pose), None, f32::INFINITY);
    Ok(r.renderer.to_images())
}

/// The smallest value of `normal · v` over every hull vertex of the posed hand: how far the
/// hand reaches along `-normal`, for placing a wall or table just beyond it.
pub fn support_min(
    shapes: &[BoneShape],
    bone_poses: &[Isometry3<f32>; 17],
    normal: &Vector3<f32>,
) -> f32 {
    shapes
        .iter()
        .zip(bone_poses)
        .flat_map(|(h, p)| h.hull.iter().map(move |v| p * v))
        .map(|v: Point3<f32>| normal.dot(&v.coords))
        .fold(f32::INFINITY, f32::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{BACKGROUND, NO_DEPTH, render_reference};

    #[test]
    fn the_mean_hand_facing_the_camera_renders_every_bone_with_the_fingers_up() {
        let model = HandModel::mean();
        let pose = HandPose::facing_camera(Point3::new(0.0, 60.0, 380.0));
        let (d, l) = render(&model, &pose, &Intrinsics::ICVL, 320, 240).unwrap();
        let mut count = [0usize; 18];
        let mut rows = [(i32::MAX, i32::MIN); 17];
        for y in 0..240 {
            for x in 0..320 {
                let lab = l.get(x, y).unwrap();
                if lab < BACKGROUND {
                    count[lab as usize] += 1;
                    let r = &mut rows[lab as usize];
                    *r = (r.0.min(y), r.1.max(y));
                    assert!(d.get(x, y).unwrap() > 300);
                } else {
                    assert_eq!(lab, NO_DEPTH);
                }
            }
        }
        for (b, c) in count.iter().take(17).enumerate() {
            assert!(*c > 10, "bone {b}: {c} pixels");
        }
        // Fingers up (image y down): the middle finger's distal bone is above its proximal
        // bone, which is above the palm, which is above the forearm.
        let top = |b: usize| rows[b].0;
        assert!(top(10) < top(8) && top(8) < top(1) && top(1) < top(0));
    }

    #[test]
    fn the_renderer_draws_the_models_own_bodies() {
        let model = HandModel::mean();
        let mut r = HandRenderer::new(&model, Intrinsics::ICVL, 64, 48).unwrap();
        assert_eq!(r.shapes(), &model.bones[..]);
        let other = HandModel::from_dimensions(&handpose_model::HandDimensions {
            length: 170.0,
            ..handpose_model::HandDimensions::MEAN
        })
        .unwrap();
        r.set_model(&other).unwrap();
        assert_eq!(r.shapes(), &other.bones[..]);
    }

    #[test]
    fn the_hand_render_matches_the_brute_force_reference() {
        let model = HandModel::mean();
        let mut pose = HandPose::facing_camera(Point3::new(10.0, 50.0, 350.0));
        pose.root = Isometry3::rotation(Vector3::new(0.3, -0.5, 0.8)) * pose.root;
        pose.root.translation.vector = Vector3::new(10.0, 50.0, 350.0);
        for j in [4usize, 5, 6, 10, 11, 12] {
            pose.set_angles(handpose_model::Joint::ALL[j], 0.9, 0.0, 0.0);
        }
        let k = Intrinsics::ICVL;
        let mut r = HandRenderer::new(&model, k, 320, 240).unwrap();
        let poses = model.bone_poses(&pose);
        r.render_bone_poses(&poses, None, 2000.0);
        let (ref_d, ref_l) = render_reference(r.shapes(), &poses, None, 2000.0, &k, 320, 240);
        let fast = r.renderer();
        let mut diff = 0;
        let mut hand = 0;
        for i in 0..ref_l.len() {
            hand += (ref_l[i] < BACKGROUND) as usize;
            if fast.labels()[i] != ref_l[i] {
                diff += 1;
            } else if ref_d[i].is_finite() {
                assert!((fast.depth()[i] - ref_d[i]).abs() < 1e-2);
            }
        }
        assert!(hand > 3000, "{hand}");
        // Exact methods: only pixel centres on a shared edge may go either way.
        assert!(diff <= 5, "{diff} of {hand} pixels differ");
    }

    /// Intel's model (an independent hand, in metres converted to mm) in the pose stored in
    /// its own file: every bone shows, at the depth of that recording (about 0.5 m).
    #[test]
    fn intels_model_renders_in_its_own_pose() {
        let dir = handpose_testdata::require_data!("models/intel_hand_tracking_samples");
        let json = dir.join("model_hand.json");
        let model = HandModel::from_intel_json(&json).unwrap();
        let poses = handpose_model::intel_json_pose(&json, &model).unwrap();
        // The recording's camera (hand_data_example.json).
        let k = Intrinsics {
            fx: 238.434,
            fy: 238.433,
            cx: 157.717,
            cy: 123.03,
            y_axis: handpose_depth::YAxis::Down,
        };
        let mut r = HandRenderer::new(&model, k, 320, 240).unwrap();
        r.render_bone_poses(&poses, None, 3000.0);
        let (d, l) = r.renderer().to_images();
        let mut count = [0usize; 17];
        for (&z, &lab) in d.depth().iter().zip(l.labels()) {
            if lab < BACKGROUND {
                count[lab as usize] += 1;
                // The stored pose puts the hand at about 0.51 m.
                assert!((350..700).contains(&z), "{z}");
            }
        }
        for (b, c) in count.iter().enumerate() {
            assert!(*c > 5, "bone {b}: {c} pixels");
        }
    }

    /// With the palm to the camera, curling must bring the fingertips towards the camera (the
    /// palm's side) and down towards the palm in the image, never behind the hand.
    #[test]
    fn curled_fingers_bend_towards_the_palm() {
        use crate::sampler::PoseLatent;
        let model = HandModel::mean();
        let lat = |curl: f32| PoseLatent {
            curl: [curl; 4],
            mcp_share: 1.0,
            spread: 0.3,
            thumb_cmc: [0.5, 0.5],
            thumb_curl: 0.2,
            wrist: [0.5, 0.5],
            rotation: HandPose::facing_camera_rotation(),
            palm_centre: Point3::new(0.0, 0.0, 380.0),
        };
        let open = model.bone_poses(&lat(0.0).to_pose(&model));
        let curled = model.bone_poses(&lat(0.8).to_pose(&model));
        let tips_open = model.icvl_joints(&open);
        let tips_curled = model.icvl_joints(&curled);
        for tip in [6, 9, 12, 15] {
            let (a, b) = (tips_open[tip], tips_curled[tip]);
            // Nearer the camera by at least 2 cm, and lower in the image (y down) by 3 cm.
            assert!(b.z < a.z - 20.0, "tip {tip}: z {} -> {}", a.z, b.z);
            assert!(b.y > a.y + 30.0, "tip {tip}: y {} -> {}", a.y, b.y);
        }
        // And the render shows them in front of the palm: the depth at a curled tip's pixel is
        // nearer than the palm centre's.
        let mut r = HandRenderer::new(&model, Intrinsics::ICVL, 320, 240).unwrap();
        r.render_bone_poses(&curled, None, 2000.0);
        let (d, _) = r.renderer().to_images();
        let palm = Intrinsics::ICVL.project(&(curled[1] * model.landmarks.palm_centre));
        let palm_z = d.get(palm.x as i32, palm.y as i32).unwrap();
        let tip = Intrinsics::ICVL.project(&tips_curled[9]);
        let tip_z = d.get(tip.x.round() as i32, tip.y.round() as i32).unwrap();
        assert!(tip_z > 0 && tip_z < palm_z, "tip {tip_z} palm {palm_z}");
    }

    #[test]
    fn the_arm_continues_the_forearm_away_from_the_wrist() {
        let model = HandModel::mean();
        let pose = HandPose::facing_camera(Point3::new(0.0, -90.0, 450.0));
        let poses = model.bone_poses(&pose);
        let k = Intrinsics::ICVL;
        let count = |arm: f32| {
            let mut r = HandRenderer::new(&model, k, 320, 240)
                .unwrap()
                .with_arm(&model, arm)
                .unwrap();
            r.render_bone_poses(&poses, None, f32::INFINITY);
            let (_, l) = r.renderer().to_images();
            let forearm = l.labels().iter().filter(|&&x| x == 0).count();
            let others = l
                .labels()
                .iter()
                .filter(|&&x| (1..=16).contains(&x))
                .count();
            (forearm, others)
        };
        let (f0, o0) = count(0.0);
        let (f1, o1) = count(250.0);
        // Fingers point up the image, so the arm runs down it and adds only forearm pixels.
        assert!(f1 > f0 + 500, "forearm pixels {f0} -> {f1}");
        assert_eq!(o0, o1, "the arm must not cover the hand");
        assert!(arm_hull(&model, 0.0).unwrap().is_none());
    }
}
