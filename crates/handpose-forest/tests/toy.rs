//! Training on hand-made frames: a separable toy problem, determinism, model files.

use handpose_depth::{DepthFrame, Intrinsics, LabelImage};
use handpose_forest::{
    ClassBalance, Error, FORMAT_VERSION, Forest, ForestParams, MAGIC, TrainingImage,
};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

const W: u32 = 96;
const H: u32 = 48;

/// A frame with an 8x8 square (class 0) and a 20x20 square (class 1) at 500 mm, at random
/// non-overlapping positions, everything else empty. Every pixel's class follows from whether
/// probes 9 px to the left and right land on its square, so a forest can learn it exactly.
fn two_squares(rng: &mut impl Rng) -> TrainingImage {
    let mut depth = vec![0u16; (W * H) as usize];
    let mut labels = vec![LabelImage::NONE; (W * H) as usize];
    // Small square on the left, big one on the right, more than the probes' reach (16 px)
    // apart, so every pixel's features depend only on its position in its own square.
    let (sx, sy) = (rng.random_range(2..20u32), rng.random_range(2..38u32));
    let (bx, by) = (rng.random_range(50..74u32), rng.random_range(2..26u32));
    for (x0, y0, n, label) in [(sx, sy, 8, 0u8), (bx, by, 20, 1u8)] {
        for y in y0..y0 + n {
            for x in x0..x0 + n {
                let i = (y * W + x) as usize;
                depth[i] = 500;
                labels[i] = label;
            }
        }
    }
    TrainingImage {
        depth: DepthFrame::new(W, H, depth, Intrinsics::ICVL).unwrap(),
        labels: LabelImage::new(W, H, labels).unwrap(),
    }
}

fn toy_params() -> ForestParams {
    ForestParams {
        trees: 2,
        max_depth: 10,
        candidate_offsets: 60,
        thresholds: 8,
        radius: 8.0,
        // Every pixel: then each position in a square is seen in training.
        pixels_per_image: 1000,
        min_samples_split: 2,
        classes: 2,
        ..ForestParams::ci()
    }
}

fn frames(seed: u64, n: usize) -> Vec<TrainingImage> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    (0..n).map(|_| two_squares(&mut rng)).collect()
}

fn accuracy(forest: &Forest, images: &[TrainingImage]) -> f64 {
    let (mut right, mut all) = (0usize, 0usize);
    for im in images {
        let out = forest.label_frame(&im.depth);
        for (&p, &t) in out.labels().iter().zip(im.labels.labels()) {
            if t != LabelImage::NONE {
                all += 1;
                right += usize::from(p == t);
            }
        }
    }
    right as f64 / all as f64
}

/// `im` at twice the resolution, each pixel a 2 × 2 block, from a camera of twice the focal
/// lengths: the same scene as a 640 × 480 camera sees what a 320 × 240 one does.
fn doubled(im: &TrainingImage) -> TrainingImage {
    let (w, h) = (im.depth.width(), im.depth.height());
    let at = |x: u32, y: u32| ((y / 2) * w + x / 2) as usize;
    let (mut depth, mut labels) = (Vec::new(), Vec::new());
    for y in 0..2 * h {
        for x in 0..2 * w {
            depth.push(im.depth.depth()[at(x, y)]);
            labels.push(im.labels.labels()[at(x, y)]);
        }
    }
    TrainingImage {
        depth: DepthFrame::new(2 * w, 2 * h, depth, im.depth.intrinsics.scaled(2.0)).unwrap(),
        labels: LabelImage::new(2 * w, 2 * h, labels).unwrap(),
    }
}

#[test]
fn a_camera_of_twice_the_focal_lengths_is_labelled_as_in_training() {
    let params = toy_params().check().unwrap();
    let forest = Forest::train(&params, &frames(1, 30)).unwrap();
    let k = Intrinsics::ICVL;
    let [fx, fy] = forest
        .header
        .focal_px
        .expect("the training frames' focal lengths");
    assert!(
        (fx - k.fx).abs() < 1e-3 && (fy - k.fy).abs() < 1e-3,
        "{fx} {fy}"
    );
    assert!(
        forest.for_focal(k.fx, k.fy).is_none(),
        "the same camera needs no copy"
    );
    let held: Vec<_> = frames(2, 10).iter().map(doubled).collect();
    let as_is = accuracy(&forest, &held);
    let scaled = forest
        .for_focal(2.0 * k.fx, 2.0 * k.fy)
        .expect("other focal lengths");
    let acc = accuracy(&scaled, &held);
    println!("twice the focal lengths: {acc:.4} with the offsets rescaled, {as_is:.4} without");
    // Measured 0.980 rescaled (1.0 at the training resolution: a probe rounded to the other
    // pixel of a 2 × 2 block explains the rest) and 0.728 as is.
    assert!(acc >= 0.97 && as_is < 0.8, "{acc} rescaled, {as_is} as is");
}

#[test]
fn learns_a_separable_toy_problem_exactly_on_held_out_frames() {
    let params = toy_params().check().unwrap();
    let forest = Forest::train(&params, &frames(1, 30)).unwrap();
    assert_eq!(forest.num_classes(), 2);
    let acc = accuracy(&forest, &frames(2, 10));
    assert_eq!(acc, 1.0, "held-out accuracy {acc}");
}

#[test]
fn label_frame_marks_pixels_without_depth_none_and_par_agrees() {
    let params = toy_params().check().unwrap();
    let forest = Forest::train(&params, &frames(3, 10)).unwrap();
    let im = &frames(4, 1)[0];
    let a = forest.label_frame(&im.depth);
    let b = forest.label_frame_par(&im.depth);
    assert_eq!(a, b);
    for (&l, &d) in a.labels().iter().zip(im.depth.depth()) {
        assert_eq!(l == LabelImage::NONE, d == 0);
    }
}

#[test]
fn predictions_are_averaged_distributions_and_par_agrees() {
    let params = toy_params().check().unwrap();
    let forest = Forest::train(&params, &frames(5, 10)).unwrap();
    let im = &frames(6, 1)[0];
    let pixels: Vec<(u16, u16)> = (0..H as u16)
        .flat_map(|y| (0..W as u16).map(move |x| (x, y)))
        .chain([(W as u16 + 3, 0)])
        .collect();
    let mut a = vec![0.0; pixels.len() * 2];
    let mut b = vec![1.0; pixels.len() * 2];
    forest.predict_pixels(&im.depth, &pixels, &mut a);
    forest.predict_pixels_par(&im.depth, &pixels, &mut b);
    assert_eq!(a, b);
    for (px, d) in pixels.iter().zip(a.chunks(2)) {
        let depth = im.depth.get(px.0 as i32, px.1 as i32).unwrap_or(0);
        let sum: f32 = d.iter().sum();
        if depth == 0 {
            assert_eq!(sum, 0.0);
        } else {
            assert!((sum - 1.0).abs() < 1e-5, "{sum}");
        }
    }
}

#[test]
fn training_is_deterministic_and_independent_of_thread_count() {
    let params = ForestParams {
        balance: ClassBalance::Weighting,
        rotations: 1,
        ..toy_params()
    }
    .check()
    .unwrap();
    let data = frames(7, 12);
    let train_with = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| Forest::train(&params, &data).unwrap())
    };
    let one = train_with(1);
    let three = train_with(3);
    assert_eq!(one, three);
    let other_seed = Forest::train(
        &params.params().clone().with_seed(9).check().unwrap(),
        &data,
    )
    .unwrap();
    assert_ne!(one, other_seed);
}

#[test]
fn histogram_chunking_does_not_change_the_trees() {
    // A tiny histogram budget forces many chunks; the forest must not change.
    let data = frames(8, 12);
    let base = toy_params();
    let small = ForestParams {
        histogram_budget_bytes: base.candidate_histogram_bytes(),
        ..base.clone()
    };
    let a = Forest::train(&base.check().unwrap(), &data).unwrap();
    let b = Forest::train(&small.check().unwrap(), &data).unwrap();
    assert_eq!(a.trees, b.trees);
}

#[test]
fn save_then_load_gives_identical_predictions() {
    let params = toy_params().check().unwrap();
    let forest = Forest::train(&params, &frames(10, 10)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("toy.forest");
    forest.save(&path).unwrap();
    let back = Forest::load(&path).unwrap();
    assert_eq!(back, forest);
    for im in frames(11, 3) {
        assert_eq!(back.label_frame(&im.depth), forest.label_frame(&im.depth));
    }
    assert_eq!(back.header.params, *params.params());
}

#[test]
fn bad_model_files_get_clear_errors() {
    let params = toy_params().check().unwrap();
    let forest = Forest::train(&params, &frames(12, 5)).unwrap();
    let bytes = forest.to_bytes().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, b: &[u8]| {
        let p = dir.path().join(name);
        std::fs::write(&p, b).unwrap();
        p
    };

    let png = write("frame.png", b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR");
    let e = Forest::load(&png).unwrap_err();
    assert!(matches!(e, Error::NotAForest { .. }), "{e}");
    assert!(e.to_string().contains("frame.png"), "{e}");

    let cut = write("cut.forest", &bytes[..bytes.len() / 2]);
    let e = Forest::load(&cut).unwrap_err();
    assert!(matches!(e, Error::Truncated { .. }), "{e}");
    let e = Forest::load(write("magic.forest", &MAGIC[..5])).unwrap_err();
    assert!(matches!(e, Error::Truncated { .. }), "{e}");

    let mut v2 = bytes.clone();
    v2[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    let e = Forest::load(write("v2.forest", &v2)).unwrap_err();
    assert!(
        matches!(e, Error::UnsupportedVersion { found, .. } if found == FORMAT_VERSION + 1),
        "{e}"
    );

    // Decodes, but a child index points outside the tree.
    let mut broken = forest.clone();
    let split = broken.trees[0]
        .nodes
        .iter()
        .position(|n| n.leaf_index().is_none())
        .unwrap();
    broken.trees[0].nodes[split].next = 1_000_000;
    let e = Forest::load(write("broken.forest", &broken.to_bytes().unwrap())).unwrap_err();
    assert!(matches!(e, Error::Corrupt { .. }), "{e}");

    let e = Forest::load(dir.path().join("missing.forest")).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e}");
}

#[test]
fn frames_without_samples_are_an_error() {
    let params = toy_params().check().unwrap();
    let empty = TrainingImage {
        depth: DepthFrame::empty(8, 8, Intrinsics::ICVL),
        labels: LabelImage::filled(8, 8, 0),
    };
    let e = Forest::train(&params, &[empty]).unwrap_err();
    assert!(matches!(e, Error::NoSamples(_)), "{e}");
}

/// The vectorised walk (`predict_pixels`, `label_frame`) against the one-pixel scalar walk
/// (`label_pixel`), on a frame whose readings touch every border, including its very last
/// pixel (where a 4-byte gather of a u16 would read past the end), with holes inside.
#[test]
fn group_walk_agrees_with_single_pixel_walk_at_borders_and_holes() {
    let params = ForestParams {
        max_depth: 14,
        ..toy_params()
    }
    .check()
    .unwrap();
    let forest = Forest::train(&params, &frames(11, 20)).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(12);
    let depth: Vec<u16> = (0..W * H)
        .map(|i| {
            if rng.random::<f32>() < 0.2 {
                0
            } else {
                400 + (i % 97) as u16
            }
        })
        .collect();
    let mut depth = depth;
    *depth.last_mut().unwrap() = 450;
    let frame = DepthFrame::new(W, H, depth, Intrinsics::ICVL).unwrap();
    let pixels: Vec<(u16, u16)> = (0..H as u16)
        .flat_map(|y| (0..W as u16).map(move |x| (x, y)))
        .collect();
    let mut dist = vec![0.0; pixels.len() * 2];
    forest.predict_pixels(&frame, &pixels, &mut dist);
    let labels = forest.label_frame(&frame);
    let mut one = [0.0f32; 2];
    let mut checked = 0;
    for (&(x, y), d) in pixels.iter().zip(dist.chunks(2)) {
        let l = forest.label_pixel(&frame, x, y, &mut one);
        assert_eq!(
            labels.get(x as i32, y as i32),
            Some(l.unwrap_or(LabelImage::NONE))
        );
        if l.is_some() {
            assert_eq!(d, one, "pixel ({x}, {y})");
            checked += 1;
        }
    }
    assert!(checked > 3000, "{checked}");
}
