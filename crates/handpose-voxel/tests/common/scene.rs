//! A hand-made synthetic scene for the tests, the bench and the pictures: a hand of spheres
//! (palm, five three-bone fingers, forearm) in front of an optional wall or table, rendered with
//! a z-buffer, labelled with the team's bone labels (0 forearm … 16 pinky distal, 17
//! background, 255 no reading), with optional sensor noise.
//!
//! It stands in for `handpose-synth` (not yet usable) and is kept because its geometry is
//! simple to reason about: every size below is an adult hand's, in mm.
#![allow(dead_code)]

use handpose_depth::{DepthFrame, Intrinsics, LabelImage};
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// What is behind the hand.
#[derive(Clone, Copy, Debug)]
pub enum Background {
    /// Nothing: every non-hand pixel has no reading.
    None,
    /// A wall facing the camera at this depth (mm).
    Wall(f32),
    /// A horizontal table top this far below the palm centre (mm, along +y, y down).
    Table(f32),
    /// Both: a table below and a wall at this depth behind.
    TableAndWall(f32, f32),
}

/// Sensor imperfections.
#[derive(Clone, Copy, Debug)]
pub struct Noise {
    /// PCG seed.
    pub seed: u64,
    /// Standard deviation of the depth noise (mm).
    pub sigma_mm: f32,
    /// Fraction of readings dropped to 0.
    pub dropout: f32,
    /// Isolated flying pixels in front of everything.
    pub specks: usize,
}

/// The rendered frame and its labels.
pub struct Scene {
    pub depth: DepthFrame,
    pub labels: LabelImage,
}

struct Ball {
    c: Point3<f32>,
    r: f32,
    label: u8,
}

/// Balls along a segment from `a` in direction `dir` of length `len`, radius from `r0` to `r1`.
fn capsule(
    out: &mut Vec<Ball>,
    a: Point3<f32>,
    dir: Vector3<f32>,
    len: f32,
    r0: f32,
    r1: f32,
    label: u8,
) -> Point3<f32> {
    let dir = dir.normalize();
    let n = (len / 1.5).ceil() as usize;
    for s in 0..=n {
        let t = s as f32 / n as f32;
        out.push(Ball {
            c: a + dir * (len * t),
            r: r0 + (r1 - r0) * t,
            label,
        });
    }
    a + dir * len
}

/// The hand's balls, palm centre at `c`, palm facing the camera, fingers up (−y).
fn hand_balls(c: Point3<f32>, spread: f32, arm: Vector3<f32>) -> Vec<Ball> {
    let mut b = Vec::new();
    // Palm: 84 × 96 × 28 mm.
    for ix in -5..=5 {
        for iy in -6..=6 {
            b.push(Ball {
                c: c + Vector3::new(ix as f32 * 6.0, iy as f32 * 6.0, 0.0),
                r: 14.0,
                label: 1,
            });
        }
    }
    // Forearm: from the wrist down (+y) and away from the camera (+z).
    capsule(
        &mut b,
        c + Vector3::new(0.0, 48.0, 4.0),
        arm,
        250.0,
        27.0,
        33.0,
        0,
    );
    // Fingers: index, middle, ring, pinky from the thumb side (−x) outwards.
    let fingers = [
        (-27.0, [42.0, 26.0, 20.0]),
        (-9.0, [46.0, 29.0, 21.0]),
        (9.0, [43.0, 27.0, 20.0]),
        (27.0, [34.0, 21.0, 18.0]),
    ];
    for (f, (x, lens)) in fingers.iter().enumerate() {
        let angle = (f as f32 - 1.5) * spread;
        let dir = Vector3::new(angle.sin(), -angle.cos(), -0.25);
        let mut p = c + Vector3::new(*x, -48.0, 0.0);
        let radii = [9.0, 8.0, 7.0, 6.5];
        for s in 0..3 {
            p = capsule(
                &mut b,
                p,
                dir,
                lens[s],
                radii[s],
                radii[s + 1],
                5 + 3 * f as u8 + s as u8,
            );
        }
    }
    // Thumb: from the palm's lower thumb-side corner, out and up.
    let mut p = c + Vector3::new(-30.0, 25.0, -4.0);
    let dir = Vector3::new(-0.8, -0.6, -0.3);
    for (s, (len, r0, r1)) in [(35.0, 13.0, 11.0), (30.0, 10.0, 9.0), (24.0, 9.0, 7.5)]
        .into_iter()
        .enumerate()
    {
        p = capsule(&mut b, p, dir, len, r0, r1, 2 + s as u8);
    }
    b
}

/// The forearm pointing away from the camera, slightly down: mostly hidden behind the palm.
pub const ARM_BACK: Vector3<f32> = Vector3::new(0.0, 0.15, 1.0);
/// The forearm hanging down in the image, its whole length in view.
pub const ARM_DOWN: Vector3<f32> = Vector3::new(0.0, 1.0, 0.35);

/// Renders the hand with palm centre `c` (mm, y down) in a `width × height` frame, the
/// forearm along `arm`.
#[allow(clippy::too_many_arguments)]
pub fn render(
    width: u32,
    height: u32,
    k: Intrinsics,
    c: Point3<f32>,
    spread: f32,
    arm: Vector3<f32>,
    bg: Background,
    noise: Option<Noise>,
) -> Scene {
    let (w, h) = (width as usize, height as usize);
    let mut z = vec![f32::INFINITY; w * h];
    let mut lab = vec![LabelImage::NONE; w * h];
    for ball in hand_balls(c, spread, arm) {
        let s = ball.c.coords;
        let zn = s.z - ball.r;
        let (u, v) = (k.fx * s.x / s.z + k.cx, k.fy * s.y / s.z + k.cy);
        let (ru, rv) = (k.fx * ball.r / zn + 1.0, k.fy * ball.r / zn + 1.0);
        let x0 = ((u - ru).floor().max(0.0)) as usize;
        let x1 = ((u + ru).ceil().min(w as f32 - 1.0)).max(0.0) as usize;
        let y0 = ((v - rv).floor().max(0.0)) as usize;
        let y1 = ((v + rv).ceil().min(h as f32 - 1.0)).max(0.0) as usize;
        for y in y0..=y1 {
            for x in x0..=x1 {
                let d = Vector3::new((x as f32 - k.cx) / k.fx, (y as f32 - k.cy) / k.fy, 1.0);
                let a = d.norm_squared();
                let bq = -2.0 * d.dot(&s);
                let cq = s.norm_squared() - ball.r * ball.r;
                let disc = bq * bq - 4.0 * a * cq;
                if disc < 0.0 {
                    continue;
                }
                let t = (-bq - disc.sqrt()) / (2.0 * a);
                let i = y * w + x;
                if t > 0.0 && t < z[i] {
                    z[i] = t;
                    lab[i] = ball.label;
                }
            }
        }
    }
    let (wall, table) = match bg {
        Background::None => (None, None),
        Background::Wall(zw) => (Some(zw), None),
        Background::Table(dy) => (None, Some(c.y + dy)),
        Background::TableAndWall(dy, zw) => (Some(zw), Some(c.y + dy)),
    };
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let dy = (y as f32 - k.cy) / k.fy;
            let mut t_bg = f32::INFINITY;
            if let Some(zw) = wall {
                t_bg = zw;
            }
            if let Some(yt) = table
                && dy > 1e-3
            {
                let t = yt / dy;
                if t > 0.0 && t < 2500.0 {
                    t_bg = t_bg.min(t);
                }
            }
            if t_bg < z[i] {
                z[i] = t_bg;
                lab[i] = 17;
            }
        }
    }
    let mut depth: Vec<u16> = z
        .iter()
        .map(|&t| {
            if t.is_finite() {
                t.round().min(65535.0) as u16
            } else {
                0
            }
        })
        .collect();
    if let Some(n) = noise {
        let mut rng = Pcg64Mcg::seed_from_u64(n.seed);
        for (d, l) in depth.iter_mut().zip(lab.iter_mut()) {
            if *d == 0 {
                continue;
            }
            if rng.random::<f32>() < n.dropout {
                *d = 0;
                *l = LabelImage::NONE;
                continue;
            }
            // Sum of four uniforms: close enough to a Gaussian for sensor noise.
            let g: f32 = (0..4).map(|_| rng.random::<f32>() - 0.5).sum::<f32>() * (3.0f32).sqrt();
            *d = (*d as f32 + g * n.sigma_mm).round().max(1.0) as u16;
        }
        for _ in 0..n.specks {
            let i = rng.random_range(0..w * h);
            depth[i] = rng.random_range(150..(c.z as u16 - 60));
            lab[i] = 17;
        }
    }
    Scene {
        depth: DepthFrame::new(width, height, depth, k).expect("sizes match"),
        labels: LabelImage::new(width, height, lab).expect("sizes match"),
    }
}

/// The ICVL-like default scene: 320×240, palm at 400 mm, a wall at 650 mm, noise.
pub fn icvl_with_wall(seed: u64) -> Scene {
    render(
        320,
        240,
        Intrinsics::ICVL,
        Point3::new(10.0, -10.0, 400.0),
        0.12,
        ARM_BACK,
        Background::Wall(650.0),
        Some(Noise {
            seed,
            sigma_mm: 1.5,
            dropout: 0.02,
            specks: 20,
        }),
    )
}
