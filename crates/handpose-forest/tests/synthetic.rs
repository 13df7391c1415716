//! A forest trained on `handpose-synth` frames labels frames of held-out sequences (other hand
//! shapes, backgrounds and poses) far above chance.

use handpose_depth::LabelImage;
use handpose_forest::{Forest, ForestParams, TrainingImage};
use handpose_synth::dataset::{FrameMaker, SynthParams, plan_sequence};

/// Frames of sequences `seqs`, depth masked to the hand (labels 0..=16) as the segmentation
/// would leave it.
fn frames(seqs: std::ops::Range<usize>, per_seq: usize) -> Vec<TrainingImage> {
    let config = SynthParams::icvl(11, 16, per_seq).check().unwrap();
    let mut out = Vec::new();
    for s in seqs {
        let plan = plan_sequence(&config, s).unwrap();
        let mut maker = FrameMaker::new(&config, &plan.model).unwrap();
        for f in 0..per_seq {
            let mut fr = maker.make(&plan, s, f);
            for (d, &l) in fr.depth.depth_mut().iter_mut().zip(fr.labels.labels()) {
                if l > 16 {
                    *d = 0;
                }
            }
            out.push(TrainingImage {
                depth: fr.depth,
                labels: fr.labels,
            });
        }
    }
    out
}

#[test]
fn held_out_synthetic_sequences_are_labelled_far_above_chance() {
    let train = frames(0..14, 12);
    let test = frames(14..16, 12);
    let params = ForestParams::ci().check().unwrap();
    let forest = Forest::train(&params, &train).unwrap();
    let mut conf = [[0u64; 2]; 17];
    for im in &test {
        let pred = forest.label_frame_par(&im.depth);
        for (&p, &t) in pred.labels().iter().zip(im.labels.labels()) {
            if t != LabelImage::NONE && (t as usize) < 17 {
                conf[t as usize][0] += 1;
                conf[t as usize][1] += u64::from(p == t);
            }
        }
    }
    let overall = conf.iter().map(|c| c[1]).sum::<u64>() as f64
        / conf.iter().map(|c| c[0]).sum::<u64>() as f64;
    let present: Vec<f64> = conf
        .iter()
        .filter(|c| c[0] > 0)
        .map(|c| c[1] as f64 / c[0] as f64)
        .collect();
    let mean = present.iter().sum::<f64>() / present.len() as f64;
    eprintln!("held out: overall {overall:.3}, mean over bones {mean:.3}");
    // Chance is 1/17 = 0.059 per bone. Measured (seed 11, 168 training frames, ci preset):
    // 0.348 overall, 0.123 mean over bones, twice chance; with 20-60x more frames the same code
    // reaches 0.53 / 0.32 (docs/forest.md). The bounds leave a margin for the small test set.
    assert!(overall > 0.25, "overall {overall}");
    assert!(mean > 0.09, "mean over bones {mean}");
}
