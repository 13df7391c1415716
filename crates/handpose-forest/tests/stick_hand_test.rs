//! A forest trained on hand-made stick-hand frames labels held-out ones far above chance.

#[path = "../benches/stick_hand.rs"]
mod stick_hand;

use handpose_depth::LabelImage;
use handpose_forest::{Forest, ForestParams};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

#[test]
fn held_out_stick_hands_are_labelled_far_above_chance() {
    let mut rng = Pcg64Mcg::seed_from_u64(42);
    let train: Vec<_> = (0..60).map(|_| stick_hand::stick_hand(&mut rng)).collect();
    let test: Vec<_> = (0..10).map(|_| stick_hand::stick_hand(&mut rng)).collect();
    let params = ForestParams::ci().check().unwrap();
    let forest = Forest::train(&params, &train).unwrap();
    let mut conf = vec![[0u64; 2]; 17];
    for im in &test {
        let pred = forest.label_frame_par(&im.depth);
        for (&p, &t) in pred.labels().iter().zip(im.labels.labels()) {
            if t != LabelImage::NONE {
                conf[t as usize][0] += 1;
                conf[t as usize][1] += u64::from(p == t);
            }
        }
    }
    let overall = conf.iter().map(|c| c[1]).sum::<u64>() as f64
        / conf.iter().map(|c| c[0]).sum::<u64>() as f64;
    let per_bone: Vec<f64> = conf
        .iter()
        .map(|c| c[1] as f64 / c[0].max(1) as f64)
        .collect();
    let mean = per_bone.iter().sum::<f64>() / 17.0;
    eprintln!("overall {overall:.3}, mean per bone {mean:.3}, per bone {per_bone:.2?}");
    // Chance is 1/17 = 0.06 per bone. Measured with seed 42 and the ci preset: 0.878 overall,
    // 0.827 mean per bone (worst bone 0.68); the bounds leave a margin of about 0.13.
    assert!(overall > 0.75, "overall {overall}");
    assert!(mean > 0.7, "mean per bone {mean}");
    assert!(per_bone.iter().all(|&a| a > 0.4), "per bone {per_bone:?}");
}
