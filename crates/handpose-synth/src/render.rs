//! Exact depth and label rendering of convex bodies by ray casting against their planes.
//!
//! The bodies are the hand model's [`BoneShape`]s: their faces (as the model computed them for
//! the physics) are the planes ray-cast here, so what is rendered is the body that is fitted.
//!
//! A pixel's ray `t · r` (with `r = back_project(u, v, 1)`, so `t` is the depth z in mm) is inside
//! a convex hull where it is on the inner side of every facet plane: for each plane the
//! inequality `t (n·r) <= d` bounds `t` from above or below, and the hit is the largest lower
//! bound when that is below the smallest upper bound. Only the pixels of a body's projected
//! bounding box are tried, and the current z-buffer depth seeds the upper bound so that occluded
//! bodies drop out after a plane or two.

use crate::Plane;
use handpose_depth::{DepthFrame, Intrinsics, LabelImage};
use handpose_model::BoneShape;
use nalgebra::{Isometry3, Point3};

/// The label of a pixel that shows something other than the hand (wall, table).
pub const BACKGROUND: u8 = 17;
/// The label of a pixel with no depth reading.
pub const NO_DEPTH: u8 = LabelImage::NONE;

/// Bodies closer than this to the camera plane (mm) are not culled by their projected box.
const NEAR_MM: f32 = 1.0;

/// Renders convex bodies into a reusable depth buffer (f32 mm, `f32::INFINITY` = nothing) and
/// label buffer; nothing is allocated per frame once the buffers exist.
#[derive(Clone, Debug)]
pub struct Renderer {
    width: u32,
    height: u32,
    intrinsics: Intrinsics,
    /// x of the unit-depth ray of each column, y of each row (separable for a pinhole camera).
    ray_x: Vec<f32>,
    ray_y: Vec<f32>,
    depth: Vec<f32>,
    labels: Vec<u8>,
    /// Camera-frame planes of the body being drawn, and their row-constant terms.
    planes: Vec<Plane>,
    row_terms: Vec<[f32; 3]>,
}

impl Renderer {
    /// A renderer for `width` × `height` images seen through `intrinsics`.
    pub fn new(width: u32, height: u32, intrinsics: Intrinsics) -> Renderer {
        let ray_x = (0..width)
            .map(|u| intrinsics.back_project(u as f32, intrinsics.cy, 1.0).x)
            .collect();
        let ray_y = (0..height)
            .map(|v| intrinsics.back_project(intrinsics.cx, v as f32, 1.0).y)
            .collect();
        let n = width as usize * height as usize;
        Renderer {
            width,
            height,
            intrinsics,
            ray_x,
            ray_y,
            depth: vec![f32::INFINITY; n],
            labels: vec![NO_DEPTH; n],
            planes: Vec::new(),
            row_terms: Vec::new(),
        }
    }

    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The camera.
    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intrinsics
    }

    /// Clears the buffers and draws `background` (a plane in the camera frame, up to
    /// `max_range_mm` away) with label [`BACKGROUND`]; `None` leaves every pixel without depth.
    pub fn clear(&mut self, background: Option<&Plane>, max_range_mm: f32) {
        match background {
            None => {
                self.depth.fill(f32::INFINITY);
                self.labels.fill(NO_DEPTH);
            }
            Some(p) => {
                let w = self.width as usize;
                for (y, &ry) in self.ray_y.iter().enumerate() {
                    let b = p.normal.y * ry + p.normal.z;
                    let row = y * w..(y + 1) * w;
                    for ((&rx, z), l) in self
                        .ray_x
                        .iter()
                        .zip(&mut self.depth[row.clone()])
                        .zip(&mut self.labels[row])
                    {
                        let t = p.offset / (p.normal.x * rx + b);
                        if t > 0.0 && t <= max_range_mm {
                            *z = t;
                            *l = BACKGROUND;
                        } else {
                            *z = f32::INFINITY;
                            *l = NO_DEPTH;
                        }
                    }
                }
            }
        }
    }

    /// Draws `shape` placed by `pose` (its frame → camera frame, mm) with `label`, keeping the
    /// nearer surface where it overlaps what is already drawn.
    pub fn draw(&mut self, shape: &BoneShape, pose: &Isometry3<f32>, label: u8) {
        let Some((x0, x1, y0, y1)) = self.screen_box(shape, pose) else {
            return;
        };
        self.planes.clear();
        self.planes
            .extend(shape.faces.iter().map(|f| Plane::from(f).transformed(pose)));
        let w = self.width as usize;
        for y in y0..=y1 {
            let ry = self.ray_y[y];
            self.row_terms.clear();
            self.row_terms.extend(
                self.planes
                    .iter()
                    .map(|p| [p.normal.x, p.normal.y * ry + p.normal.z, p.offset]),
            );
            let base = y * w;
            for x in x0..=x1 {
                let rx = self.ray_x[x];
                let mut t_in = 0.0f32;
                let mut t_out = self.depth[base + x];
                let mut hit = true;
                for &[nx, b, d] in &self.row_terms {
                    let den = nx * rx + b;
                    if den > 0.0 {
                        t_out = t_out.min(d / den);
                    } else if den < 0.0 {
                        t_in = t_in.max(d / den);
                    } else if d < 0.0 {
                        hit = false;
                        break;
                    }
                    if t_in >= t_out {
                        hit = false;
                        break;
                    }
                }
                if hit && t_in > 0.0 {
                    self.depth[base + x] = t_in;
                    self.labels[base + x] = label;
                }
            }
        }
    }

    /// Draws every shape with its pose; shape `i` gets label `i`.
    pub fn draw_all(&mut self, shapes: &[BoneShape], poses: &[Isometry3<f32>]) {
        for (i, (h, p)) in shapes.iter().zip(poses).enumerate() {
            self.draw(h, p, i as u8);
        }
    }

    /// The pixel box `(x0, x1, y0, y1)` (inclusive) the placed shape can cover, or `None` if it
    /// is behind the camera or off the image.
    fn screen_box(
        &self,
        shape: &BoneShape,
        pose: &Isometry3<f32>,
    ) -> Option<(usize, usize, usize, usize)> {
        let (w, h) = (self.width as f32, self.height as f32);
        if w < 1.0 || h < 1.0 {
            return None;
        }
        let (mut u0, mut u1, mut v0, mut v1) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
        let mut near = false;
        let mut any_front = false;
        // Every hull point, not only the corners: the others project inside the corners' box.
        for v in &shape.hull {
            let p = pose * v;
            if p.z <= NEAR_MM {
                near = true;
                continue;
            }
            any_front = true;
            let uv = self.intrinsics.project(&p);
            u0 = u0.min(uv.x);
            u1 = u1.max(uv.x);
            v0 = v0.min(uv.y);
            v1 = v1.max(uv.y);
        }
        if !any_front {
            return None;
        }
        if near {
            // Part of the body is at or behind the camera plane: its projection is unbounded.
            return Some((0, w as usize - 1, 0, h as usize - 1));
        }
        // Pixel centres are at integer coordinates; the +-1 guards against rounding at the rim.
        let x0 = (u0.floor() - 1.0).max(0.0);
        let x1 = (u1.ceil() + 1.0).min(w - 1.0);
        let y0 = (v0.floor() - 1.0).max(0.0);
        let y1 = (v1.ceil() + 1.0).min(h - 1.0);
        if x0 > x1 || y0 > y1 {
            return None;
        }
        Some((x0 as usize, x1 as usize, y0 as usize, y1 as usize))
    }

    /// Row-major depth in mm (`f32::INFINITY` where nothing was hit).
    pub fn depth(&self) -> &[f32] {
        &self.depth
    }

    /// Row-major labels.
    pub fn labels(&self) -> &[u8] {
        &self.labels
    }

    /// Both buffers, writable (for the sensor model), with the image width.
    pub fn buffers_mut(&mut self) -> (&mut [f32], &mut [u8], usize) {
        (&mut self.depth, &mut self.labels, self.width as usize)
    }

    /// Copies the buffers into `depth` (rounded to whole mm, 0 = no reading) and `labels`
    /// without allocating; both must have the renderer's size.
    ///
    /// # Panics
    /// If the sizes differ (a programming error, not bad input).
    pub fn write_to(&self, depth: &mut DepthFrame, labels: &mut LabelImage) {
        self.write_decimated_to(depth, labels, 1);
    }

    /// Like [`write_to`](Self::write_to), but keeps every `factor`-th pixel of every
    /// `factor`-th row, as `DepthFrame::downsampled` does, into images of the renderer's size
    /// divided by `factor`; the intrinsics are scaled to match.
    ///
    /// # Panics
    /// If the sizes differ or `factor` is 0 (programming errors, not bad input).
    pub fn write_decimated_to(&self, depth: &mut DepthFrame, labels: &mut LabelImage, factor: u32) {
        let (w, h) = (self.width / factor, self.height / factor);
        assert_eq!((depth.width(), depth.height()), (w, h));
        assert_eq!((labels.width(), labels.height()), (w, h));
        let (f, sw) = (factor as usize, self.width as usize);
        let rows = depth
            .depth_mut()
            .chunks_exact_mut(w as usize)
            .zip(labels.labels_mut().chunks_exact_mut(w as usize));
        for (y, (drow, lrow)) in rows.enumerate() {
            let src = y * f * sw;
            for (x, (o, lo)) in drow.iter_mut().zip(lrow.iter_mut()).enumerate() {
                let i = src + x * f;
                *o = depth_to_mm(self.depth[i]);
                *lo = if *o == 0 { NO_DEPTH } else { self.labels[i] };
            }
        }
        depth.intrinsics = if factor == 1 {
            self.intrinsics
        } else {
            self.intrinsics.scaled(1.0 / factor as f32)
        };
    }

    /// The buffers as a new frame and label image.
    pub fn to_images(&self) -> (DepthFrame, LabelImage) {
        let mut d = DepthFrame::empty(self.width, self.height, self.intrinsics);
        let mut l = LabelImage::filled(self.width, self.height, NO_DEPTH);
        self.write_to(&mut d, &mut l);
        (d, l)
    }
}

/// A depth in mm as the sensor's `u16`: rounded, 0 for none, saturating at `u16::MAX`.
#[inline]
pub fn depth_to_mm(z: f32) -> u16 {
    if z.is_finite() && z > 0.0 {
        (z.round() as u32).clamp(1, u16::MAX as u32) as u16
    } else {
        0
    }
}

/// Slow reference renderer: every pixel against every triangle of every shape
/// (Möller–Trumbore), no culling. Same conventions and outputs as [`Renderer`] after
/// [`Renderer::clear`] and [`Renderer::draw_all`]; for tests.
pub fn render_reference(
    shapes: &[BoneShape],
    poses: &[Isometry3<f32>],
    background: Option<&Plane>,
    max_range_mm: f32,
    intrinsics: &Intrinsics,
    width: u32,
    height: u32,
) -> (Vec<f32>, Vec<u8>) {
    let tris: Vec<(u8, [Point3<f32>; 3])> = shapes
        .iter()
        .zip(poses)
        .enumerate()
        .flat_map(|(i, (h, p))| {
            h.triangles
                .iter()
                .map(move |t| (i as u8, t.map(|v| p * h.hull[v as usize])))
        })
        .collect();
    let n = width as usize * height as usize;
    let mut depth = vec![f32::INFINITY; n];
    let mut labels = vec![NO_DEPTH; n];
    for v in 0..height {
        for u in 0..width {
            let r = intrinsics.back_project(u as f32, v as f32, 1.0).coords;
            let i = (v * width + u) as usize;
            if let Some(p) = background {
                let t = p.offset / p.normal.dot(&r);
                if t > 0.0 && t <= max_range_mm {
                    depth[i] = t;
                    labels[i] = BACKGROUND;
                }
            }
            for (label, [a, b, c]) in &tris {
                let e1 = b - a;
                let e2 = c - a;
                let pv = r.cross(&e2);
                let det = e1.dot(&pv);
                if det.abs() < 1e-12 {
                    continue;
                }
                let inv = 1.0 / det;
                let s = -a.coords;
                let bu = s.dot(&pv) * inv;
                if !(0.0..=1.0).contains(&bu) {
                    continue;
                }
                let q = s.cross(&e1);
                let bv = r.dot(&q) * inv;
                if bv < 0.0 || bu + bv > 1.0 {
                    continue;
                }
                let t = e2.dot(&q) * inv;
                if t > 0.0 && t < depth[i] {
                    depth[i] = t;
                    labels[i] = *label;
                }
            }
        }
    }
    (depth, labels)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn box_hull(sx: f32, sy: f32, sz: f32) -> BoneShape {
        let mut v = Vec::new();
        for x in [-sx / 2.0, sx / 2.0] {
            for y in [-sy / 2.0, sy / 2.0] {
                for z in [-sz / 2.0, sz / 2.0] {
                    v.push(Point3::new(x, y, z));
                }
            }
        }
        BoneShape::new(0, v, 1.0).unwrap()
    }

    #[test]
    fn a_box_facing_the_camera_renders_at_its_front_face() {
        let k = Intrinsics::ICVL;
        let mut r = Renderer::new(320, 240, k);
        let hull = box_hull(40.0, 20.0, 30.0);
        // Centre at 400 mm: the front face is at 385 mm.
        let pose = Isometry3::translation(0.0, 0.0, 400.0);
        r.clear(None, 2000.0);
        r.draw(&hull, &pose, 5);
        let (d, l) = r.to_images();
        assert_eq!(d.get(160, 120), Some(385));
        assert_eq!(l.get(160, 120), Some(5));
        // The face spans x in [-20, 20] mm at 385 mm: about +-12.5 px around the centre.
        let half = 20.0 * k.fx / 385.0;
        assert_eq!(l.get(160 + half.floor() as i32, 120), Some(5));
        assert_eq!(l.get(160 + half.ceil() as i32 + 1, 120), Some(NO_DEPTH));
        assert_eq!(d.get(0, 0), Some(0));
    }

    #[test]
    fn the_nearer_body_wins_and_the_wall_fills_the_rest() {
        let k = Intrinsics::ICVL;
        let mut r = Renderer::new(160, 120, k.scaled(0.5));
        let wall = Plane::through(&Point3::new(0.0, 0.0, 700.0), &Vector3::new(0.0, 0.0, -1.0));
        r.clear(Some(&wall), 2000.0);
        let hull = box_hull(30.0, 30.0, 30.0);
        r.draw(&hull, &Isometry3::translation(0.0, 0.0, 500.0), 3);
        r.draw(&hull, &Isometry3::translation(5.0, 0.0, 450.0), 4);
        let (d, l) = r.to_images();
        assert_eq!(l.get(80, 60), Some(4));
        assert_eq!(d.get(80, 60), Some(435));
        assert_eq!(l.get(2, 2), Some(BACKGROUND));
        // The wall is a plane z = 700 facing the camera: depth 700 everywhere.
        assert_eq!(d.get(2, 2), Some(700));
    }

    /// The fast renderer against the brute-force triangle renderer, on bodies that overlap,
    /// cross the image border and sit at oblique angles, seen through both y conventions.
    #[test]
    fn ray_casting_matches_the_brute_force_triangle_renderer() {
        let pts: Vec<Point3<f32>> = (0..14)
            .map(|i| {
                let a = i as f32 * 2.4;
                let b = i as f32 * 0.7;
                Point3::new(
                    22.0 * a.cos() * b.sin(),
                    12.0 * a.sin() * b.sin(),
                    35.0 * b.cos(),
                )
            })
            .collect();
        let blob = BoneShape::new(0, pts, 1.0).unwrap();
        let slab = box_hull(60.0, 8.0, 25.0);
        let hulls = vec![blob.clone(), slab, blob];
        let poses = vec![
            Isometry3::new(
                Vector3::new(-10.0, 5.0, 380.0),
                Vector3::new(0.4, 0.9, -0.2),
            ),
            Isometry3::new(
                Vector3::new(15.0, -8.0, 360.0),
                Vector3::new(-0.7, 0.2, 1.1),
            ),
            Isometry3::new(
                Vector3::new(-150.0, 95.0, 420.0),
                Vector3::new(1.3, -0.5, 0.3),
            ),
        ];
        let wall = Plane::through(
            &Point3::new(0.0, 0.0, 520.0),
            &Vector3::new(0.2, -0.3, -1.0),
        );
        for k in [Intrinsics::ICVL, Intrinsics::MSRA] {
            let (w, h) = (320, 240);
            let mut r = Renderer::new(w, h, k);
            r.clear(Some(&wall), 2000.0);
            r.draw_all(&hulls, &poses);
            let (ref_d, ref_l) = render_reference(&hulls, &poses, Some(&wall), 2000.0, &k, w, h);
            let mut label_diff = 0;
            let mut hand = 0;
            for i in 0..(w * h) as usize {
                if ref_l[i] < BACKGROUND {
                    hand += 1;
                }
                if r.labels()[i] != ref_l[i] {
                    label_diff += 1;
                    continue;
                }
                if ref_d[i].is_finite() {
                    assert!(
                        (r.depth()[i] - ref_d[i]).abs() < 1e-2,
                        "pixel {i}: {} vs {}",
                        r.depth()[i],
                        ref_d[i]
                    );
                }
            }
            // Measured: 1393 hand pixels for ICVL (a third of the third body is off the image).
            assert!(hand > 1000, "the bodies cover {hand} pixels");
            // Only pixels whose centre lies on an edge to within f32 rounding may differ.
            assert!(label_diff <= 3, "{label_diff} of {hand} pixels differ");
        }
    }

    #[test]
    fn bodies_behind_the_camera_or_straddling_it_are_handled() {
        let mut r = Renderer::new(64, 48, Intrinsics::ICVL.scaled(0.2));
        r.clear(None, 2000.0);
        let hull = box_hull(20.0, 20.0, 20.0);
        r.draw(&hull, &Isometry3::translation(0.0, 0.0, -100.0), 1);
        assert!(r.labels().iter().all(|&l| l == NO_DEPTH));
        // The camera sits inside this box: no surface in front of it is visible from inside,
        // so nothing is drawn (t_in stays 0).
        r.draw(&hull, &Isometry3::translation(0.0, 0.0, 5.0), 1);
        assert!(r.labels().iter().all(|&l| l == NO_DEPTH));
        // Straddling the camera plane but off to the side: no panic, some pixels drawn.
        r.draw(
            &box_hull(20.0, 20.0, 200.0),
            &Isometry3::translation(15.0, 0.0, 90.0),
            2,
        );
        assert!(r.labels().contains(&2));
    }
}
