//! The joint-space refinement alone on fresh synthetic sequences with their own labels (a
//! perfect forest): mean joint error, frames within 40 mm and time per frame.
//!
//! `cargo run --release -p handpose-fit --example refine_oracle -- [SEQUENCES] [FRAMES] [SEED] [true|mean]`

use handpose_depth::Intrinsics;
use handpose_fit::refine::silhouette::Silhouette;
use handpose_fit::refine::{Observation, RefineParams, Refiner};
use handpose_model::HandModel;
use handpose_synth::dataset::{FrameMaker, SynthParams, plan_sequence};
use handpose_voxel::{ExtractorParams, HandExtractor, Hint};
use std::time::{Duration, Instant};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let sequences: usize = args.get(1).map_or(Ok(4), |s| s.parse())?;
    let frames: usize = args.get(2).map_or(Ok(60), |s| s.parse())?;
    let seed: u64 = args.get(3).map_or(Ok(90_210), |s| s.parse())?;
    let true_model = args.get(4).is_none_or(|s| s == "true");
    let mut p = SynthParams::icvl(seed, sequences, frames);
    p.pose.back_facing = 0.0;
    p.pose.max_pitch_deg = 30.0;
    p.pose.max_yaw_deg = 30.0;
    let config = p.check()?;
    let k = Intrinsics::ICVL;
    let (mut sum, mut joints, mut within, mut total) = (0.0f64, 0usize, 0usize, 0usize);
    let mut time = Duration::ZERO;
    let mut steps = 0usize;
    let mut per_seq = Vec::new();
    for s in 0..sequences {
        let plan = plan_sequence(&config, s)?;
        let mut maker = FrameMaker::new(&config, &plan.model)?;
        let model = if true_model {
            plan.model.clone()
        } else {
            HandModel::mean()
        };
        let mut rp = RefineParams::default();
        // Overrides for trade-off runs.
        let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f32>().ok());
        if let Some(v) = env("REFINE_PPB") {
            rp.points_per_bone = v as usize;
        }
        if let Some(v) = env("REFINE_ITERS") {
            rp.iterations = v as usize;
        }
        if let Some(v) = env("REFINE_INIT_ITERS") {
            rp.init_iterations = v as usize;
        }
        if let Some(v) = env("REFINE_SETTLE") {
            rp.settle = v;
        }
        if std::env::var("ESTIMATE_SCALE").is_ok() {
            rp.estimate_scale = true;
        }
        if let Some(v) = env("REFINE_RECOVER") {
            rp.recover_rms_mm = v;
        }
        let mut refiner = Refiner::new(model.clone(), rp.check()?)?;
        let ep =
            ExtractorParams::for_size(config.params().width, config.params().height).check()?;
        let mut extractor = HandExtractor::new(ep);
        let mut hint = None;
        let mut initialised = false;
        let (mut seq_sum, mut seq_n) = (0.0f64, 0usize);
        let mut labels = Vec::new();
        let mut weights = Vec::new();
        let mut silhouette = Silhouette::new();
        for f in 0..frames {
            let sf = maker.make(&plan, s, f);
            let Some(hand) = extractor.extract(&sf.depth, hint.map(Hint::Previous), None)? else {
                initialised = false;
                continue;
            };
            hint = Some(hand.centre);
            if std::env::var("ANGLES").is_ok_and(|v| v == format!("{s}:{f}")) {
                let mut in_mask = [0usize; 17];
                let mut in_depth = [0usize; 17];
                for (i, &m) in hand.mask.iter().enumerate() {
                    let l = sf.labels.labels()[i];
                    if l < 17 {
                        if m {
                            in_mask[l as usize] += 1;
                        }
                        if sf.depth.depth()[i] > 0 {
                            in_depth[l as usize] += 1;
                        }
                    }
                }
                println!(
                    "labelled pixels with depth {in_depth:?}\nlabelled pixels in the mask {in_mask:?}\ncentre {:?} cut {}",
                    hand.centre, hand.cut_mm
                );
            }
            if std::env::var("VERBOSE").is_ok() && f == 0 {
                println!("{} voxels", hand.points.len());
            }
            labels.clear();
            weights.clear();
            for &(u, v) in hand.pixels {
                let l = sf.labels.get(u as i32, v as i32).unwrap_or(255);
                labels.push(if l < 17 { l } else { 255 });
                weights.push(if l < 17 { 1.0 } else { 0.0 });
            }
            silhouette.update(hand.masked_depth);
            let obs = Observation {
                points: hand.points,
                labels: &labels,
                weights: &weights,
                alternatives: &[],
                silhouette: Some(&silhouette),
            };
            let t = Instant::now();
            let report = if initialised {
                refiner.track(&obs)
            } else {
                let Some(r) = refiner.initialise(&obs) else {
                    continue;
                };
                initialised = true;
                r
            };
            time += t.elapsed();
            steps += report.steps;
            let poses = refiner.bone_poses();
            if std::env::var("EXTRACTOR_HINT").is_err() {
                // The fitted palm is a steadier centre for next frame's hand sphere than the
                // extractor's own estimate, which walks down the forearm.
                hint = Some(poses[1] * (model.bones[1].centroid * refiner.scale()));
            }
            let pred = refiner.joints(handpose_depth::Dataset::Icvl);
            let mut worst = 0.0f32;
            let mut worst_j = 0;
            let mut fsum = 0.0f64;
            for (j, uvd) in sf.joints_uvd.iter().enumerate() {
                let gt = k.uvd_to_xyz(uvd);
                let e = (pred[j] - gt).norm();
                if e > worst {
                    worst = e;
                    worst_j = j;
                }
                fsum += e as f64;
            }
            sum += fsum;
            seq_sum += fsum / 16.0;
            seq_n += 1;
            joints += 16;
            total += 1;
            if worst <= 40.0 {
                within += 1;
            }
            if std::env::var("ANGLES").is_ok_and(|v| v == format!("{s}:{f}")) {
                let fitted = refiner.pose();
                let counts: Vec<usize> = (0..17)
                    .map(|b| labels.iter().filter(|&&l| l as usize == b).count())
                    .collect();
                println!("label counts per bone {counts:?}");
                let img: Vec<usize> = (0..19u8)
                    .map(|b| sf.labels.labels().iter().filter(|&&l| l == b).count())
                    .collect();
                println!("label image pixels per bone {img:?}");
                let mut probe = refiner.clone();
                let fitted_e = probe.evaluate(&obs);
                probe.set_pose(&plan.poses[f]);
                let truth_e = probe.evaluate(&obs);
                println!("fitted {fitted_e:?}\ntruth  {truth_e:?}");
                println!(
                    "gt uvd {:?}",
                    sf.joints_uvd
                        .iter()
                        .map(|p| (p.x as i32, p.y as i32, p.z as i32))
                        .collect::<Vec<_>>()
                );
                for j in handpose_model::Joint::ALL {
                    let g = plan.poses[f].angles(j).to_array().map(f32::to_degrees);
                    let e = fitted.angles(j).to_array().map(f32::to_degrees);
                    println!(
                        "{:>12}: truth {:6.1} {:6.1}  fitted {:6.1} {:6.1}",
                        j.name(),
                        g[0],
                        g[1],
                        e[0],
                        e[1]
                    );
                }
            }
            if std::env::var("VERBOSE").is_ok() {
                println!(
                    "seq {s} frame {f}: mean {:.1} mm worst {worst:.1} (joint {worst_j}) steps {} rms {:.2} {}",
                    fsum / 16.0,
                    report.steps,
                    report.data_rms_mm,
                    if report.initialised { "init" } else { "" }
                );
            }
        }
        per_seq.push(seq_sum / seq_n.max(1) as f64);
        if std::env::var("VERBOSE").is_ok() || std::env::var("SCALES").is_ok() {
            println!(
                "seq {s}: scale {:.3}, true {:.3}",
                refiner.scale(),
                plan.dimensions.length / handpose_model::HandDimensions::MEAN.length
            );
        }
    }
    println!(
        "{} model, {total} frames: mean {:.2} mm, worst joint within 40 mm {:.1} %, refine {:.3} ms/frame, {:.1} steps/frame; per sequence {:?}",
        if true_model { "true" } else { "mean" },
        sum / joints.max(1) as f64,
        100.0 * within as f64 / total.max(1) as f64,
        time.as_secs_f64() * 1e3 / total.max(1) as f64,
        steps as f64 / total.max(1) as f64,
        per_seq
            .iter()
            .map(|e| format!("{e:.1}"))
            .collect::<Vec<_>>()
    );
    Ok(())
}
