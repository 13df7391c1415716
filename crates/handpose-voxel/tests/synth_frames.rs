//! Segmentation quality on `handpose-synth` frames: the team's hand model in sampled poses,
//! with the synthetic walls and tables and the sensor model, the true mask from the labels.

use handpose_synth::dataset::{FrameMaker, SynthParams, plan_sequence};
use handpose_voxel::{ExtractorParams, HandExtractor, Hint};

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
    // Measured (seed 2015, 12 × 3 frames): found 36/36; kept mean 0.9967, worst 0.956
    // (synth_007 frame 0), above 0.95 in all 36; background share 0 in every frame. Before
    // parts across depth steps were joined: mean 0.9557, worst 0.790, above 0.95 in 27.
    assert!(found >= total - 1, "found {found}/{total}");
    assert!(mean_kept > 0.98, "mean kept {mean_kept}");
    assert!(good >= 33, "{good} frames above 0.95");
    assert!(worst_leak < 0.005, "background share {worst_leak}");
}

/// The measured failure behind `Region::attach_parts` and the diagonal bridges: in this
/// sequence the middle finger is straight while the ring and little fingers are curled at
/// 100° in front of its base. From frame 20 on, its base shows as a one-pixel strip broken by
/// edge dropout, or not at all (hidden behind the curled ring finger, 60 mm nearer), so depth
/// continuity never reaches it. Before the parts were joined, frames 20–46 kept under 30 % of
/// the finger in 20 of those 27 frames (none of it in 17, frame 20 among them). Tracked as a
/// tracker runs the extractor, the previous centre as the hint.
#[test]
fn straight_finger_beside_curled_ones_is_kept() {
    let mut params = SynthParams::icvl(90210, 2, 60);
    params.pose.back_facing = 0.0;
    params.pose.max_pitch_deg = 30.0;
    params.pose.max_yaw_deg = 30.0;
    let config = params.check().unwrap();
    let plan = plan_sequence(&config, 1).unwrap();
    let mut maker = FrameMaker::new(&config, &plan.model).unwrap();
    let mut ex = HandExtractor::new(ExtractorParams::for_size(320, 240).check().unwrap());
    let mut hint = None;
    let (mut worst, mut worst_frame) = (1.0f64, 0);
    let mut frame_20 = 0.0;
    for f in 0..60 {
        let frame = maker.make(&plan, 1, f);
        let found = ex.extract(&frame.depth, hint.map(Hint::Previous), None);
        let Some(hand) = found.unwrap() else {
            panic!("frame {f}: no hand, {:?}", ex.last_rejection());
        };
        hint = Some(hand.centre);
        // The middle finger's three bones (labels 8, 9, 10) with a reading.
        let (mut seen, mut kept) = (0usize, 0usize);
        for ((&l, &d), &m) in frame
            .labels
            .labels()
            .iter()
            .zip(frame.depth.depth())
            .zip(hand.mask)
        {
            if (8..=10).contains(&l) && d > 0 {
                seen += 1;
                kept += m as usize;
            }
        }
        if seen < 60 {
            continue;
        }
        let fraction = kept as f64 / seen as f64;
        println!("frame {f}: middle finger {kept}/{seen} pixels kept ({fraction:.3})");
        if f == 20 {
            frame_20 = fraction;
        }
        if fraction < worst {
            (worst, worst_frame) = (fraction, f);
        }
    }
    println!("worst: frame {worst_frame}, {worst:.3}");
    // Measured: frame 20 keeps 288 of 289 pixels (0.997), the worst frame (24) 0.981.
    assert!(
        frame_20 > 0.95,
        "frame 20 keeps {frame_20:.3} of the middle finger"
    );
    assert!(
        worst > 0.9,
        "frame {worst_frame} keeps {worst:.3} of the middle finger"
    );
}
