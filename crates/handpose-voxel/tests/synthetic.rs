//! Segmentation quality on synthetic frames whose true hand mask is known from the labels
//! (0..=16 hand, 17 background), and the "no hand" cases.

mod common;

use common::scene::{self, Background, Noise, Scene};
use handpose_depth::{DepthFrame, Intrinsics};
use handpose_voxel::{ExtractorParams, Hand, HandExtractor, Hint, Rejection};
use nalgebra::Point3;

const PALM: Point3<f32> = Point3::new(10.0, -10.0, 400.0);

fn noise(seed: u64) -> Option<Noise> {
    Some(Noise {
        seed,
        sigma_mm: 1.5,
        dropout: 0.02,
        specks: 20,
    })
}

fn extractor() -> HandExtractor {
    HandExtractor::new(ExtractorParams::qvga().check().unwrap())
}

/// Fractions of true hand pixels (labels 1..=16, the hand proper) kept, of forearm pixels
/// (label 0) kept, of background pixels (17) kept, and of the mask that is background.
#[derive(Debug)]
struct Quality {
    hand_kept: f64,
    forearm_kept: f64,
    background_kept: f64,
    mask_background: f64,
}

fn quality(scene: &Scene, hand: &Hand) -> Quality {
    let (mut hand_n, mut hand_k, mut arm_n, mut arm_k, mut bg_n, mut bg_k) = (0, 0, 0, 0, 0, 0);
    for (&l, &m) in scene.labels.labels().iter().zip(hand.mask) {
        match l {
            1..=16 => {
                hand_n += 1;
                hand_k += m as usize;
            }
            0 => {
                arm_n += 1;
                arm_k += m as usize;
            }
            17 => {
                bg_n += 1;
                bg_k += m as usize;
            }
            _ => assert!(!m, "a pixel without reading is in the mask"),
        }
    }
    let mask_n = hand.mask.iter().filter(|&&m| m).count();
    Quality {
        hand_kept: hand_k as f64 / hand_n as f64,
        forearm_kept: arm_k as f64 / arm_n.max(1) as f64,
        background_kept: bg_k as f64 / bg_n.max(1) as f64,
        mask_background: bg_k as f64 / mask_n as f64,
    }
}

/// Invariants every found hand satisfies.
fn check_outputs(frame: &DepthFrame, hand: &Hand, voxel_mm: f32) {
    let w = frame.width() as usize;
    let n_mask = hand.mask.iter().filter(|&&m| m).count();
    assert_eq!(n_mask, hand.cloud.len());
    assert_eq!(hand.cloud.len(), hand.cloud_pixels.len());
    for (i, (&m, (&d, &md))) in hand
        .mask
        .iter()
        .zip(frame.depth().iter().zip(hand.masked_depth.depth()))
        .enumerate()
    {
        assert_eq!(md, if m { d } else { 0 }, "masked depth at pixel {i}");
    }
    for &(x, y) in hand.contour {
        assert!(hand.mask[y as usize * w + x as usize]);
    }
    assert!(!hand.contour.is_empty() && hand.contour.len() < n_mask);
    assert_eq!(hand.points.len(), hand.pixels.len());
    assert_eq!(hand.points.len(), hand.counts.len());
    assert_eq!(
        hand.counts.iter().map(|&c| c as usize).sum::<usize>(),
        hand.cloud.len()
    );
    let all = hand.points.iter().chain(hand.cloud).chain([
        &hand.centre,
        &hand.bounds.min,
        &hand.bounds.max,
    ]);
    for p in all {
        assert!(p.coords.iter().all(|v| v.is_finite()), "{p:?}");
    }
    for (p, &(x, y)) in hand.points.iter().zip(hand.pixels) {
        assert!(hand.mask[y as usize * w + x as usize]);
        // The representative pixel's point is in the same voxel as the centroid, so within
        // a voxel diagonal of it.
        let q = frame.intrinsics.back_project(
            x as f32,
            y as f32,
            frame.depth()[y as usize * w + x as usize] as f32,
        );
        assert!(
            (q - p).norm() <= voxel_mm * 3f32.sqrt() + 1e-3,
            "{p:?} {q:?}"
        );
        assert!(p.x >= hand.bounds.min.x - 1e-3 && p.x <= hand.bounds.max.x + 1e-3);
    }
}

fn scene(bg: Background, seed: u64) -> Scene {
    scene::render(
        320,
        240,
        Intrinsics::ICVL,
        PALM,
        0.12,
        scene::ARM_BACK,
        bg,
        noise(seed),
    )
}

#[test]
fn hand_is_kept_and_background_dropped_with_and_without_backgrounds() {
    let mut ex = extractor();
    let cases = [
        ("none", Background::None),
        ("wall 650", Background::Wall(650.0)),
        ("wall 500", Background::Wall(500.0)),
        ("table 130 below", Background::Table(130.0)),
        ("table and wall", Background::TableAndWall(130.0, 700.0)),
    ];
    for (name, bg) in cases {
        for seed in 0..3 {
            let s = scene(bg, seed);
            let hand = ex
                .extract(&s.depth, None, None)
                .unwrap()
                .unwrap_or_else(|| panic!("{name}: no hand"));
            check_outputs(&s.depth, &hand, 4.0);
            let q = quality(&s, &hand);
            println!(
                "{name} seed {seed}: {q:?}, {} px, {} voxels, area {:.0}, cut {:.0}",
                hand.pixel_count(),
                hand.points.len(),
                hand.area_mm2,
                hand.cut_mm
            );
            // Measured: hand_kept 1.000 in every case (the scene's hand is convex blobs with
            // no depth steps inside), background_kept and mask_background 0 (the nearest
            // wall is 100 mm behind; the table reaches nearer to the camera than the hand at
            // the image bottom and is passed over as a surface); forearm_kept 0.96–0.98.
            assert!(q.hand_kept > 0.98, "{name} {seed}: {q:?}");
            assert!(q.mask_background < 0.005, "{name} {seed}: {q:?}");
            assert!(q.background_kept < 0.002, "{name} {seed}: {q:?}");
            // The forearm is kept up to 150 mm from the palm centre (about 50 mm past the wrist).
            assert!(q.forearm_kept > 0.3, "{name} {seed}: {q:?}");
        }
    }
}

#[test]
fn forearm_beyond_the_wrist_region_is_cut() {
    // A forearm in the image plane (fingers up, arm straight down) shows its whole length.
    let mut ex = extractor();
    let s = scene::render(
        320,
        240,
        Intrinsics::ICVL,
        Point3::new(0.0, -80.0, 500.0),
        0.1,
        scene::ARM_DOWN,
        Background::Wall(800.0),
        noise(4),
    );
    let hand = ex.extract(&s.depth, None, None).unwrap().expect("hand");
    check_outputs(&s.depth, &hand, 4.0);
    let q = quality(&s, &hand);
    println!("arm down: {q:?} cut {:.0} mm", hand.cut_mm);
    // Measured: hand kept 1.000, forearm kept 0.22 (its first 50 mm), cut 49 mm.
    assert!(q.hand_kept > 0.97, "{q:?}");
    assert!(q.forearm_kept < 0.5, "{q:?}");
    assert!(hand.cut_mm > 40.0 && hand.cut_mm < 120.0, "{}", hand.cut_mm);
    for p in hand.cloud {
        assert!((p - hand.centre).norm() <= 150.0 + 1e-3);
    }
}

/// Depth (mm) of a surface seen along the ray `(x, y, 1)`, 0 where it is not seen.
type Surface = fn(f32, f32) -> f32;

#[test]
fn empty_wall_table_and_speck_frames_have_no_hand() {
    let mut ex = extractor();
    let k = Intrinsics::ICVL;
    let empty = DepthFrame::empty(320, 240, k);
    assert!(ex.extract(&empty, None, None).unwrap().is_none());
    assert_eq!(ex.last_rejection(), Some(Rejection::Empty));

    // Only specks of noise: no object.
    let mut specks = DepthFrame::empty(320, 240, k);
    for i in 0..20 {
        specks.depth_mut()[i * 3011] = 300 + i as u16;
    }
    assert!(ex.extract(&specks, None, None).unwrap().is_none());
    assert_eq!(ex.last_rejection(), Some(Rejection::Empty));

    // A wall, frontal or slanted, with sensor noise; a table seen from above.
    let planes: [(&str, Surface); 3] = [
        ("frontal wall", |_, _| 600.0),
        ("slanted wall", |x, _| 600.0 + 0.6 * x),
        ("table", |_, y| if y > 0.05 { 150.0 / y } else { 0.0 }),
    ];
    for (name, plane) in planes {
        for (hi, w) in [(320u32, 240u32), (640, 480)] {
            let k = if hi == 320 {
                Intrinsics::ICVL
            } else {
                Intrinsics::NYU
            };
            let s = scene::render(
                hi,
                w,
                k,
                Point3::new(0.0, 0.0, 10_000.0),
                0.0,
                scene::ARM_BACK,
                Background::None,
                None,
            );
            let mut f = s.depth.clone();
            let width = f.width() as usize;
            for (i, d) in f.depth_mut().iter_mut().enumerate() {
                let (u, v) = ((i % width) as f32, (i / width) as f32);
                let (x, y) = ((u - k.cx) / k.fx, (v - k.cy) / k.fy);
                let z = plane(x, y);
                let jitter = ((i * 7919) % 5) as f32 - 2.0;
                *d = if z > 0.0 && z < 3000.0 {
                    (z + jitter) as u16
                } else {
                    0
                };
            }
            let mut ex = HandExtractor::new(ExtractorParams::for_size(hi, w).check().unwrap());
            let found = ex.extract(&f, None, None).unwrap().is_some();
            println!("{name} {hi}x{w}: {:?}", ex.last_rejection());
            assert!(!found, "{name}: a hand was found in a plane");
            assert!(
                matches!(
                    ex.last_rejection(),
                    Some(Rejection::TooLarge { .. } | Rejection::Surface { .. })
                ),
                "{name}: {:?}",
                ex.last_rejection()
            );
        }
    }

    // A ball of 15 mm radius (a pen cap, a ball) in front of a wall: too small for a hand.
    let mut ball = DepthFrame::empty(320, 240, k);
    let w = 320usize;
    for (i, d) in ball.depth_mut().iter_mut().enumerate() {
        let (u, v) = ((i % w) as f32, (i / w) as f32);
        let (x, y) = ((u - k.cx) * 400.0 / k.fx, (v - k.cy) * 400.0 / k.fy);
        let r2 = x * x + y * y;
        *d = if r2 < 15.0 * 15.0 {
            (400.0 - (225.0 - r2).sqrt()) as u16
        } else {
            0
        };
    }
    assert!(ex.extract(&ball, None, None).unwrap().is_none());
    assert!(
        matches!(ex.last_rejection(), Some(Rejection::TooSmall { .. })),
        "{:?}",
        ex.last_rejection()
    );
}

#[test]
fn hints_and_depth_bands() {
    let mut ex = extractor();
    let s = scene(Background::Wall(650.0), 9);
    let k = Intrinsics::ICVL;
    let free = ex.extract(&s.depth, None, None).unwrap().unwrap().centre;

    // A dataset centre is used as given.
    let uvd = k.xyz_to_uvd(&PALM);
    let hand = ex
        .extract(&s.depth, Some(Hint::CentreUvd(uvd)), None)
        .unwrap()
        .unwrap();
    assert!((hand.centre - PALM).norm() < 1e-3, "{:?}", hand.centre);
    assert!(quality(&s, &hand).hand_kept > 0.97);

    // The previous frame's centre, 30 mm off, is refined to the same hand.
    let prev = PALM + nalgebra::Vector3::new(30.0, 0.0, 0.0);
    let hand = ex
        .extract(&s.depth, Some(Hint::Previous(prev)), None)
        .unwrap()
        .unwrap();
    assert!(quality(&s, &hand).hand_kept > 0.97);

    // A hint far from any object gives no hand rather than the nearest object.
    let far = Point3::new(-150.0, 100.0, 300.0);
    assert!(
        ex.extract(&s.depth, Some(Hint::Previous(far)), None)
            .unwrap()
            .is_none()
    );

    // A band behind the hand leaves only the wall: no hand.
    assert!(
        ex.extract(&s.depth, None, Some((550, 900)))
            .unwrap()
            .is_none()
    );
    // A band around the hand finds it as without one.
    let hand = ex
        .extract(&s.depth, None, Some((300, 520)))
        .unwrap()
        .unwrap();
    assert!((hand.centre - free).norm() < 1e-3);

    // A bad hint is an error, not a panic.
    assert!(
        ex.extract(
            &s.depth,
            Some(Hint::Previous(Point3::new(f32::NAN, 0.0, 1.0))),
            None
        )
        .is_err()
    );
}

#[test]
fn results_are_deterministic_and_independent_of_history() {
    let a = scene(Background::Wall(650.0), 21);
    let b = scene(Background::Table(130.0), 22);
    let mut fresh = extractor();
    let want = {
        let h = fresh.extract(&a.depth, None, None).unwrap().unwrap();
        (
            h.points.to_vec(),
            h.pixels.to_vec(),
            h.mask.to_vec(),
            h.contour.to_vec(),
        )
    };
    // The same extractor after other frames (a hand, nothing, a different size) gives the
    // same answer bit for bit.
    let mut used = extractor();
    used.extract(&b.depth, None, None).unwrap();
    used.extract(&DepthFrame::empty(320, 240, Intrinsics::ICVL), None, None)
        .unwrap();
    used.extract(&DepthFrame::empty(64, 48, Intrinsics::ICVL), None, None)
        .unwrap();
    used.extract(&b.depth, None, None).unwrap();
    let h = used.extract(&a.depth, None, None).unwrap().unwrap();
    assert_eq!(h.points, &want.0[..]);
    assert_eq!(h.pixels, &want.1[..]);
    assert_eq!(h.mask, &want.2[..]);
    assert_eq!(h.contour, &want.3[..]);
    // Voxels come in the raster order of their first pixel, and each is the centroid of the
    // cloud points that share its voxel index.
    let key = |p: &Point3<f32>| {
        let v = (p - (h.centre - nalgebra::Vector3::repeat(150.0))) / 4.0;
        (v.y.floor() as i64, v.x.floor() as i64, v.z.floor() as i64)
    };
    let mut first_seen = Vec::new();
    for p in h.cloud {
        if !first_seen.contains(&key(p)) {
            first_seen.push(key(p));
        }
    }
    assert_eq!(first_seen.len(), h.points.len());
    for (k, p) in first_seen.iter().zip(h.points) {
        let members: Vec<_> = h.cloud.iter().filter(|q| key(q) == *k).collect();
        let mean = members
            .iter()
            .map(|q| q.coords)
            .sum::<nalgebra::Vector3<f32>>()
            / members.len() as f32;
        assert!((mean - p.coords).norm() < 1e-3, "{mean:?} {p:?}");
    }
    // The cloud is in raster order.
    assert!(
        h.cloud_pixels
            .windows(2)
            .all(|w| (w[0].1, w[0].0) < (w[1].1, w[1].0))
    );
}

#[test]
fn voxel_size_sets_the_point_count() {
    let s = scene(Background::Wall(650.0), 5);
    let mut counts = Vec::new();
    for voxel in [2.0, 4.0, 8.0] {
        let params = ExtractorParams {
            voxel_mm: voxel,
            min_voxels: 10,
            ..ExtractorParams::qvga()
        };
        let mut ex = HandExtractor::new(params.check().unwrap());
        let h = ex.extract(&s.depth, None, None).unwrap().unwrap();
        check_outputs(&s.depth, &h, voxel);
        counts.push(h.points.len());
    }
    println!("voxels at 2, 4, 8 mm: {counts:?}");
    assert!(counts[0] > counts[1] && counts[1] > counts[2], "{counts:?}");
}
