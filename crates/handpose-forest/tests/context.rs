//! The auto-context stage: it learns what the first stage's labels around a voxel say about
//! the voxel, is deterministic, and its files fail loudly.

use handpose_forest::{ContextChain, ContextForest, ContextParams, ContextSamples, Error};
use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

const PALM: u8 = 0;
const BASE: u8 = 1;
const TIP: u8 = 2;

/// A palm (a 40 × 40 mm square) with a 60 mm finger off one side, pointing `dir` (±1 along
/// x), at `(dx, dy)`. The first stage knows the palm but cannot tell the finger's base from
/// its tip: each finger voxel gets 0.45 ± 0.1 for one and the rest for the other, at random.
/// The truth: the finger's first 30 mm are its base.
fn scene(rng: &mut Pcg64Mcg, dir: f32, dx: f32, dy: f32) -> (Vec<Point3<f32>>, Vec<f32>, Vec<u8>) {
    let (mut points, mut dist, mut truth) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..20 {
        for j in 0..20 {
            let (x, y) = (-40.0 + 2.0 * i as f32, -20.0 + 2.0 * j as f32);
            points.push(Point3::new(dir * x + dx, y + dy, 500.0));
            dist.extend([0.8, 0.1, 0.1]);
            truth.push(PALM);
        }
    }
    for i in 0..30 {
        for j in 0..4 {
            let (x, y) = (1.0 + 2.0 * i as f32, -3.0 + 2.0 * j as f32);
            points.push(Point3::new(
                dir * x + dx,
                y + dy,
                500.0 + rng.random::<f32>(),
            ));
            let b = 0.45 + 0.2 * (rng.random::<f32>() - 0.5);
            dist.extend([0.1, b, 0.9 - b]);
            truth.push(if x < 30.0 { BASE } else { TIP });
        }
    }
    (points, dist, truth)
}

fn finger_accuracy(dist: &[f32], truth: &[u8]) -> f64 {
    let (mut right, mut n) = (0, 0);
    for (d, &t) in dist.chunks_exact(3).zip(truth) {
        if t == PALM {
            continue;
        }
        let best = (0..3).max_by(|&a, &b| d[a].total_cmp(&d[b])).unwrap();
        n += 1;
        right += (best == t as usize) as usize;
    }
    right as f64 / n as f64
}

fn trained(seed: u64) -> ContextForest {
    let params = ContextParams {
        max_depth: 10,
        samples_per_frame: 200,
        ..ContextParams::default()
    }
    .with_seed(seed)
    .check()
    .unwrap();
    let mut samples = ContextSamples::new(&params, 3);
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    for f in 0..60 {
        let dir = if f % 2 == 0 { 1.0 } else { -1.0 };
        let (dx, dy) = (rng.random_range(-30.0..30.0), rng.random_range(-30.0..30.0));
        let (p, d, t) = scene(&mut rng, dir, dx, dy);
        samples.add_frame(&p, &d, &t).unwrap();
    }
    assert_eq!(samples.frames(), 60);
    assert_eq!(samples.len(), 60 * 200);
    ContextForest::train(&samples, &params).unwrap()
}

#[test]
fn the_stage_tells_the_base_from_the_tip_by_where_the_palm_is() {
    let stage = trained(1);
    let mut rng = Pcg64Mcg::seed_from_u64(99);
    let mut scratch = Default::default();
    for (dir, dx, dy) in [(1.0, 11.0, -7.0), (-1.0, -23.0, 17.0)] {
        let (p, mut d, t) = scene(&mut rng, dir, dx, dy);
        let before = finger_accuracy(&d, &t);
        stage.refine(&p, &mut d, &mut scratch);
        let after = finger_accuracy(&d, &t);
        eprintln!("dir {dir}: {before:.3} -> {after:.3}");
        // The first stage is a coin toss on the finger; the palm 0-30 or 30-60 mm away tells
        // the two halves apart except within a cell of the boundary (measured: 0.48 / 0.53
        // before, 0.900 / 0.867 after, the same with float and byte leaves; bound 0.85).
        assert!(before < 0.6, "first stage {before}");
        assert!(after > 0.85, "dir {dir}: {before} -> {after}");
        // Byte leaves round each class's probability by at most 1/510.
        for dist in d.chunks_exact(3) {
            let s: f32 = dist.iter().sum();
            assert!((s - 1.0).abs() <= 3.0 / 510.0 + 1e-5, "{dist:?}");
        }
    }
}

#[test]
fn the_same_seed_trains_the_same_stage_and_a_file_round_trips() {
    let a = trained(3);
    assert_eq!(a, trained(3));
    assert_ne!(a, trained(4));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("stage.ctx");
    let chain = ContextChain {
        stages: vec![a.clone(), trained(4)],
    };
    chain.save(&path).unwrap();
    assert_eq!(ContextChain::load(&path).unwrap(), chain);
    // Two stages in turn are the second applied to the first's output.
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    let (p, d, _) = scene(&mut rng, 1.0, 0.0, 0.0);
    let (mut one, mut two) = (d.clone(), d);
    let mut scratch = Default::default();
    chain.refine(&p, &mut two, &mut scratch);
    a.refine(&p, &mut one, &mut scratch);
    chain.stages[1].refine(&p, &mut one, &mut scratch);
    assert_eq!(one, two);
}

#[test]
fn bad_files_and_frames_give_typed_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.ctx");
    std::fs::write(&path, b"HPFOREST\x01\0\0\0").unwrap();
    let e = ContextChain::load(&path).unwrap_err();
    assert!(matches!(e, Error::CorruptContext { .. }), "{e:?}");
    assert!(e.to_string().contains("bad.ctx"), "{e}");
    assert!(e.to_string().contains("HPCONTXT"), "{e}");
    let mut v3 = b"HPCONTXT".to_vec();
    v3.extend(3u32.to_le_bytes());
    std::fs::write(&path, &v3).unwrap();
    let e = ContextChain::load(&path).unwrap_err();
    assert!(e.to_string().contains("format version 3"), "{e}");
    let mut bytes = Vec::new();
    ContextChain::one(trained(1)).save(&path).unwrap();
    bytes.extend(std::fs::read(&path).unwrap());
    bytes.truncate(bytes.len() / 2);
    std::fs::write(&path, &bytes).unwrap();
    assert!(matches!(
        ContextChain::load(&path).unwrap_err(),
        Error::CorruptContext { .. }
    ));
    // A node pointing outside its tree is refused at load, not found by `refine` later.
    let mut bad = trained(1);
    let split = bad.trees[0]
        .nodes
        .iter()
        .position(|n| n.next & (1 << 31) == 0)
        .unwrap();
    bad.trees[0].nodes[split].next = 1 << 30;
    ContextChain::one(bad).save(&path).unwrap();
    let e = ContextChain::load(&path).unwrap_err();
    assert!(e.to_string().contains("points outside the tree"), "{e}");
    let e = ContextChain::load(&dir.path().join("missing.ctx")).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e:?}");

    let params = ContextParams::default().check().unwrap();
    let mut samples = ContextSamples::new(&params, 3);
    let p = [Point3::new(0.0, 0.0, 500.0)];
    let e = samples.add_frame(&p, &[1.0, 0.0], &[0]).unwrap_err();
    assert!(e.to_string().contains("auto-context frame 0"), "{e}");
    // Voxels with no true bone are context, never samples: no sample, a typed error.
    samples.add_frame(&p, &[1.0, 0.0, 0.0], &[255]).unwrap();
    let e = ContextForest::train(&samples, &params).unwrap_err();
    assert!(matches!(e, Error::NoContextSamples { frames: 1 }), "{e:?}");
}
