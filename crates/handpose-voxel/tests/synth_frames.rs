//! Segmentation quality on `handpose-synth` frames: the team's hand model in sampled poses,
//! with the synthetic walls and tables and the sensor model, the true mask from the labels.

use handpose_synth::dataset::{FrameMaker, SynthParams, plan_sequence};
use handpose_voxel::{ExtractorParams, HandExtractor};

#[test]
fn synthetic_dataset_frames_are_segmented() {
    let sequences = 12;
    let frames = 3;
    let config = SynthParams::icvl(2015, sequences, frames).check().unwrap();
    let mut ex = HandExtractor::new(ExtractorParams::qvga().check().unwrap());
    let mut maker = None::<FrameMaker>;
    let (mut found, mut total) = (0usize, 0usize);
    let (mut worst_kept, mut worst_leak) = (1.0f64, 0.0f64);
    let (mut sum_kept, mut sum_leak) = (0.0f64, 0.0f64);
    let mut good = 0usize;
    for s in 0..sequences {
        let plan = plan_sequence(&config, s).unwrap();
        let m = match maker.as_mut() {
            Some(m) => {
                m.set_model(&plan.model).unwrap();
                m
            }
            None => maker.insert(FrameMaker::new(&config, &plan.model).unwrap()),
        };
        for f in 0..frames {
            let frame = m.make(&plan, s, f);
            total += 1;
            let Some(hand) = ex.extract(&frame.depth, None, None).unwrap() else {
                println!(
                    "{} frame {f} ({}): no hand, {:?}",
                    plan.name,
                    plan.background_kind,
                    ex.last_rejection()
                );
                continue;
            };
            found += 1;
            // Hand proper (1..=16) kept; background (17) in the mask, as a share of the mask.
            let (mut n_hand, mut k_hand, mut k_bg) = (0usize, 0usize, 0usize);
            for (&l, &m) in frame.labels.labels().iter().zip(hand.mask) {
                match l {
                    1..=16 => {
                        n_hand += 1;
                        k_hand += m as usize;
                    }
                    17 => k_bg += m as usize,
                    _ => {}
                }
            }
            let kept = k_hand as f64 / n_hand.max(1) as f64;
            let leak = k_bg as f64 / hand.pixel_count().max(1) as f64;
            println!(
                "{} frame {f} ({}): kept {kept:.4}, background share of mask {leak:.4}, {} voxels",
                plan.name,
                plan.background_kind,
                hand.points.len()
            );
            worst_kept = worst_kept.min(kept);
            good += (kept > 0.95) as usize;
            worst_leak = worst_leak.max(leak);
            sum_kept += kept;
            sum_leak += leak;
        }
    }
    let n = found.max(1) as f64;
    let mean_kept = sum_kept / n;
    println!(
        "found {found}/{total}; hand kept mean {mean_kept:.4} worst {worst_kept:.4}, above 0.95 in {good}; background share mean {:.4} worst {worst_leak:.4}",
        sum_leak / n
    );
    // Measured (seed 2015, 12 × 3 frames): found 36/36; kept mean 0.9065, above 0.95 in 27
    // frames; background share 0 in every frame. The misses: synth_002, whose forearm end
    // has more surface than its curled hand (the wrong end is taken, kept 0.22), and
    // fingers split off by a depth step of more than 12 mm (synth_009, 0.82).
    assert!(found >= total - 2, "found {found}/{total}");
    assert!(mean_kept > 0.85, "mean kept {mean_kept}");
    assert!(good >= 24, "{good} frames above 0.95");
    assert!(worst_leak < 0.005, "background share {worst_leak}");
}
