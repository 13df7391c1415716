//! Pictures of a tracked frame, as the paper's Fig. 8: the depth, the forest's labels of the
//! voxels, and the fitted model's projection, side by side.

use crate::Result;
use handpose_depth::{DepthFrame, LabelImage};
use handpose_model::Bone;
use handpose_synth::HandRenderer;
use handpose_synth::vis::{depth_to_rgb, grid, label_colour, labels_to_rgb};
use handpose_track::{Status, TrackedHand, Tracker};
use image::RgbImage;

/// Draws overlays; owns the renderer of the model so that frames reuse its buffers.
pub struct Overlay {
    renderer: Option<HandRenderer>,
    scale: f32,
}

impl Default for Overlay {
    fn default() -> Self {
        Overlay::new()
    }
}

impl Overlay {
    /// An overlay drawer; the renderer is made on the first frame, at its size.
    pub fn new() -> Overlay {
        Overlay {
            renderer: None,
            scale: f32::NAN,
        }
    }

    /// `[depth | voxel labels | fitted model]` for `frame`, tracked by `tracker` as `hand`.
    pub fn draw(
        &mut self,
        frame: &DepthFrame,
        hand: &TrackedHand,
        tracker: &Tracker,
    ) -> Result<RgbImage> {
        let (near, far) = depth_window(frame, hand);
        let depth = depth_to_rgb(frame, near, far);
        let mut labels = depth.clone();
        let k = frame.intrinsics;
        for (p, &l) in tracker.last_points().iter().zip(tracker.last_labels()) {
            if p.z <= 0.0 {
                continue;
            }
            let uv = k.project(p);
            let (u, v) = (uv.x.round() as i64, uv.y.round() as i64);
            for dv in -1..=1 {
                for du in -1..=1 {
                    let (x, y) = (u + du, v + dv);
                    if x >= 0
                        && y >= 0
                        && (x as u32) < labels.width()
                        && (y as u32) < labels.height()
                    {
                        labels.put_pixel(x as u32, y as u32, image::Rgb(label_colour(l)));
                    }
                }
            }
        }
        let model = if hand.status == Status::NoHand {
            depth.clone()
        } else {
            self.model_picture(frame, hand, tracker, near, far)?
        };
        Ok(grid(&[depth, labels, model], 3))
    }

    fn model_picture(
        &mut self,
        frame: &DepthFrame,
        hand: &TrackedHand,
        tracker: &Tracker,
        near: f32,
        far: f32,
    ) -> Result<RgbImage> {
        let (w, h) = (frame.width(), frame.height());
        let stale = match &self.renderer {
            Some(r) => {
                r.renderer().width() != w
                    || r.renderer().height() != h
                    || *r.renderer().intrinsics() != frame.intrinsics
            }
            None => true,
        };
        if stale {
            self.renderer = Some(HandRenderer::new(tracker.model(), frame.intrinsics, w, h)?);
            self.scale = tracker.scale();
        }
        let Some(renderer) = self.renderer.as_mut() else {
            return Ok(depth_to_rgb(frame, near, far));
        };
        if self.scale != tracker.scale() {
            renderer.set_model(tracker.model())?;
            self.scale = tracker.scale();
        }
        renderer.render_bone_poses(&hand.bone_poses, None, far * 2.0);
        let (rendered, labels): (DepthFrame, LabelImage) = renderer.renderer().to_images();
        // The model over the observed depth: model pixels in bone colours, the rest in grey.
        let mut out = labels_to_rgb(&labels, Some((&rendered, near, far)));
        let backdrop = depth_to_rgb(frame, near, far);
        for (x, y, px) in out.enumerate_pixels_mut() {
            if labels
                .get(x as i32, y as i32)
                .is_none_or(|l| l as usize >= Bone::COUNT)
            {
                *px = *backdrop.get_pixel(x, y);
            }
        }
        Ok(out)
    }
}

/// A depth window around the hand (its voxels' depth range), or the frame's range.
fn depth_window(frame: &DepthFrame, hand: &TrackedHand) -> (f32, f32) {
    if hand.status != Status::NoHand {
        let (lo, hi) = hand
            .centroids
            .iter()
            .fold((f32::MAX, f32::MIN), |(lo, hi), c| {
                (lo.min(c.z), hi.max(c.z))
            });
        if lo.is_finite() && hi > lo {
            return (lo - 80.0, hi + 80.0);
        }
    }
    match frame.depth_range() {
        Some((lo, hi)) if hi > lo => (lo as f32, hi as f32),
        _ => (0.0, 1000.0),
    }
}
