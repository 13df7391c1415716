//! Draws the model pictures of `docs/model.md`: the rest-pose hand's hulls projected
//! orthographically with each benchmark's joints marked and numbered, the 17 bone labels, and a
//! side view of a curled hand.
//!
//! `cargo run --release -p handpose-model --example model_sheet -- docs/img`

use handpose_depth::Dataset;
use handpose_model::{Bone, Finger, HandModel, HandPose, Joint, JointAngles};
use image::{Rgb, RgbImage};
use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector3};

/// Distinct colours for the 17 bone labels (forearm grey, palm sand, then per digit a hue
/// getting darker towards the tip).
const COLOURS: [[u8; 3]; 17] = [
    [170, 170, 170],
    [222, 196, 150],
    [230, 120, 120],
    [205, 80, 80],
    [165, 45, 45],
    [120, 190, 120],
    [80, 160, 80],
    [40, 120, 40],
    [120, 160, 230],
    [80, 120, 205],
    [45, 80, 170],
    [220, 190, 90],
    [195, 160, 50],
    [160, 125, 20],
    [190, 130, 210],
    [160, 95, 185],
    [120, 60, 150],
];

/// 3x5 bitmap digits, one row a nibble (bit 2 = left column).
const DIGITS: [[u8; 5]; 10] = [
    [7, 5, 5, 5, 7],
    [2, 6, 2, 2, 7],
    [7, 1, 7, 4, 7],
    [7, 1, 7, 1, 7],
    [5, 5, 7, 1, 1],
    [7, 4, 7, 1, 7],
    [7, 4, 7, 5, 7],
    [7, 1, 1, 1, 1],
    [7, 5, 7, 5, 7],
    [7, 5, 7, 1, 7],
];

struct View {
    /// World point → (pixel x, pixel y, depth for painter's order: larger = farther).
    project: Box<dyn Fn(Point3<f32>) -> (f32, f32, f32)>,
    width: u32,
    height: u32,
}

fn front_view(scale: f32, x0: f32, y0: f32, width: u32, height: u32) -> View {
    View {
        project: Box::new(move |p| ((p.x - x0) * scale, (p.y - y0) * scale, p.z)),
        width,
        height,
    }
}

/// Looking along −x (from the thumb side of a camera-facing hand): image right = camera −z
/// (towards the camera), image down = camera +y.
fn side_view(scale: f32, z0: f32, y0: f32, width: u32, height: u32) -> View {
    View {
        project: Box::new(move |p| ((z0 - p.z) * scale, (p.y - y0) * scale, -p.x)),
        width,
        height,
    }
}

fn convex_hull_2d(mut pts: Vec<Point2<f32>>) -> Vec<Point2<f32>> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: &Point2<f32>, a: &Point2<f32>, b: &Point2<f32>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let mut hull: Vec<Point2<f32>> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let seq: Vec<Point2<f32>> = if pass == 0 {
            pts.clone()
        } else {
            pts.iter().rev().copied().collect()
        };
        for p in seq {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], &p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

fn fill_convex(img: &mut RgbImage, poly: &[Point2<f32>], c: [u8; 3]) {
    if poly.len() < 3 {
        return;
    }
    let (w, h) = img.dimensions();
    let x0 = poly.iter().map(|p| p.x).fold(f32::MAX, f32::min).max(0.0) as u32;
    let x1 = (poly
        .iter()
        .map(|p| p.x)
        .fold(f32::MIN, f32::max)
        .min(w as f32 - 1.0)) as u32;
    let y0 = poly.iter().map(|p| p.y).fold(f32::MAX, f32::min).max(0.0) as u32;
    let y1 = (poly
        .iter()
        .map(|p| p.y)
        .fold(f32::MIN, f32::max)
        .min(h as f32 - 1.0)) as u32;
    for y in y0..=y1 {
        for x in x0..=x1 {
            let q = Point2::new(x as f32 + 0.5, y as f32 + 0.5);
            let inside = (0..poly.len()).all(|i| {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                (b.x - a.x) * (q.y - a.y) - (b.y - a.y) * (q.x - a.x) >= 0.0
            });
            if inside {
                img.put_pixel(x, y, Rgb(c));
            }
        }
    }
}

fn line(img: &mut RgbImage, a: Point2<f32>, b: Point2<f32>, c: [u8; 3]) {
    let n = ((b - a).norm().ceil() as usize).max(1);
    for i in 0..=n {
        let p = a + (b - a) * (i as f32 / n as f32);
        put(img, p.x as i64, p.y as i64, c);
    }
}

fn put(img: &mut RgbImage, x: i64, y: i64, c: [u8; 3]) {
    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, Rgb(c));
    }
}

fn disc(img: &mut RgbImage, p: Point2<f32>, r: f32, fill: [u8; 3], edge: [u8; 3]) {
    let ri = r.ceil() as i64 + 1;
    for dy in -ri..=ri {
        for dx in -ri..=ri {
            let d = ((dx * dx + dy * dy) as f32).sqrt();
            if d <= r {
                let c = if d > r - 1.2 { edge } else { fill };
                put(img, p.x as i64 + dx, p.y as i64 + dy, c);
            }
        }
    }
}

/// Writes `n` with its top-left corner at (x, y), `s` pixels a font pixel, on a white box.
fn number(img: &mut RgbImage, n: usize, x: i64, y: i64, s: i64) {
    let text = n.to_string();
    let w = text.len() as i64 * 4 * s + s;
    for dy in -s..6 * s {
        for dx in -s..w {
            put(img, x + dx, y + dy, [255, 255, 255]);
        }
    }
    for (k, ch) in text.bytes().enumerate() {
        let g = DIGITS[(ch - b'0') as usize];
        for (row, bits) in g.iter().enumerate() {
            for col in 0..3 {
                if bits & (4 >> col) != 0 {
                    for py in 0..s {
                        for px in 0..s {
                            put(
                                img,
                                x + k as i64 * 4 * s + col * s + px,
                                y + row as i64 * s + py,
                                [0, 0, 0],
                            );
                        }
                    }
                }
            }
        }
    }
}

/// Draws every bone's projected hull, farthest first.
fn draw_hand(img: &mut RgbImage, m: &HandModel, poses: &[Isometry3<f32>; 17], v: &View) {
    let mut order: Vec<(f32, usize)> = (0..17)
        .map(|i| ((v.project)(poses[i] * m.bones[i].centroid).2, i))
        .collect();
    order.sort_by(|a, b| b.0.total_cmp(&a.0));
    for &(_, i) in &order {
        let pts: Vec<Point2<f32>> = m
            .world_hull(Bone::ALL[i], &poses[i])
            .into_iter()
            .map(|p| {
                let (x, y, _) = (v.project)(p);
                Point2::new(x, y)
            })
            .collect();
        let poly = convex_hull_2d(pts);
        fill_convex(img, &poly, COLOURS[i]);
        let edge = COLOURS[i].map(|c| (c as f32 * 0.55) as u8);
        for k in 0..poly.len() {
            line(img, poly[k], poly[(k + 1) % poly.len()], edge);
        }
    }
}

fn mark_points(img: &mut RgbImage, pts: &[Point3<f32>], v: &View, first: usize) {
    for (k, p) in pts.iter().enumerate() {
        let (x, y, _) = (v.project)(*p);
        disc(img, Point2::new(x, y), 4.5, [255, 255, 255], [0, 0, 0]);
        number(img, k + first, x as i64 + 7, y as i64 - 5, 2);
    }
}

fn blank(v: &View) -> RgbImage {
    RgbImage::from_pixel(v.width, v.height, Rgb([250, 250, 250]))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "docs/img".to_string());
    std::fs::create_dir_all(&out)?;
    let m = HandModel::mean();
    // The camera-facing rest pose (x right, y down): wrist at the origin.
    let rest = m.bone_poses(&HandPose::facing_camera(Point3::origin()));
    let front = || front_view(2.4, -75.0, -200.0, 400, 640);

    for (d, name) in [
        (Dataset::Icvl, "icvl"),
        (Dataset::Nyu, "nyu"),
        (Dataset::Msra, "msra"),
    ] {
        let v = front();
        let mut img = blank(&v);
        draw_hand(&mut img, &m, &rest, &v);
        mark_points(&mut img, &m.benchmark_joints(&rest, d), &v, 0);
        let path = format!("{out}/model-{name}.png");
        img.save(&path)?;
        println!("wrote {path}");
    }

    // Bone labels at the centroids, plus the joint centres as small dots.
    let v = front();
    let mut img = blank(&v);
    draw_hand(&mut img, &m, &rest, &v);
    for j in Joint::ALL {
        let (x, y, _) = (v.project)(m.joint_centre(j, &rest));
        disc(&mut img, Point2::new(x, y), 2.5, [0, 0, 0], [0, 0, 0]);
    }
    let c = m.bone_centroids(&rest);
    for (i, p) in c.iter().enumerate() {
        let (x, y, _) = (v.project)(*p);
        number(&mut img, i, x as i64 - 4, y as i64 - 5, 2);
    }
    img.save(format!("{out}/model-bones.png"))?;
    println!("wrote {out}/model-bones.png");

    // Side view of a curled hand: MCP 60°, PIP 80°, DIP 40°, thumb flexed across the palm.
    let mut pose = HandPose::facing_camera(Point3::origin());
    for f in [Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky] {
        let [a, b, c] = f.joints();
        pose.set_joint_angles(a, JointAngles::degrees(60.0, 0.0, 0.0));
        pose.set_joint_angles(b, JointAngles::degrees(80.0, 0.0, 0.0));
        pose.set_joint_angles(c, JointAngles::degrees(40.0, 0.0, 0.0));
    }
    pose.set_joint_angles(Joint::ThumbCmc, JointAngles::degrees(20.0, 20.0, 0.0));
    pose.set_joint_angles(Joint::ThumbMcp, JointAngles::degrees(40.0, 0.0, 0.0));
    pose.set_joint_angles(Joint::ThumbIp, JointAngles::degrees(50.0, 0.0, 0.0));
    pose.set_joint_angles(Joint::Wrist, JointAngles::degrees(20.0, 0.0, 0.0));
    let curled = m.bone_poses(&pose);
    let v = side_view(2.4, 60.0, -200.0, 400, 640);
    let mut img = blank(&v);
    draw_hand(&mut img, &m, &curled, &v);
    // The camera is to the right of this view; an arrow marks its viewing direction.
    let tip = Point2::new(390.0, 600.0);
    line(&mut img, tip, Point2::new(330.0, 600.0), [0, 0, 0]);
    line(
        &mut img,
        Point2::new(330.0, 600.0),
        Point2::new(340.0, 594.0),
        [0, 0, 0],
    );
    line(
        &mut img,
        Point2::new(330.0, 600.0),
        Point2::new(340.0, 606.0),
        [0, 0, 0],
    );
    img.save(format!("{out}/model-side-curled.png"))?;
    println!("wrote {out}/model-side-curled.png");

    // The Intel model in its own stored pose, seen from its camera, for comparison.
    let ipath = handpose_testdata::default_data_dir()
        .join("models/intel_hand_tracking_samples/model_hand.json");
    if let Ok(intel) = HandModel::from_intel_json(&ipath) {
        let poses = handpose_model::intel_json_pose(&ipath, &intel)?;
        // Re-centre on its palm, keeping the camera's orientation.
        let palm = poses[1].translation.vector;
        let shift = Isometry3::from_parts(
            Translation3::from(-palm + Vector3::new(15.0, 10.0, 0.0)),
            UnitQuaternion::identity(),
        );
        let poses: [Isometry3<f32>; 17] = std::array::from_fn(|i| shift * poses[i]);
        let v = front();
        let mut img = blank(&v);
        draw_hand(&mut img, &intel, &poses, &v);
        mark_points(
            &mut img,
            &intel.benchmark_joints(&poses, Dataset::Icvl),
            &v,
            0,
        );
        img.save(format!("{out}/model-intel-icvl.png"))?;
        println!("wrote {out}/model-intel-icvl.png");
    }
    Ok(())
}
