//! How much of the hand the extractor keeps when it tracks `handpose-synth` sequences, and how
//! often it drops a whole finger bone.
//!
//! The configuration is the one where a straight finger beside curled ones was measured to
//! vanish from the mask: ICVL-like sequences, palm towards the camera, pitch and yaw within
//! ±30°. Each sequence is segmented as a tracker does it: every frame in order, the previous
//! frame's centre as the hint (none after a frame without a hand).
//!
//! Figures, per seed and overall:
//! - hand kept: of the labelled hand pixels with a reading (bones 1..=16; the forearm, 0, is
//!   left out because the hand sphere is meant to cut it), the fraction in the mask; pooled over
//!   all frames (a frame without a hand keeps none) and as the mean over frames;
//! - finger drops: frames where a finger bone (2..=16) with at least 20 labelled pixels has
//!   none in the mask, each listed with the bones it lost;
//! - background share: the worst fraction of a mask that is background (label 17).
//!
//! `cargo run --release -p handpose-voxel --example synth_finger_recall -- [seeds] [sequences]
//! [frames] [max_part_step_mm]` with seeds comma-separated; the defaults, `90210,4711 4 60` and
//! the preset's step, give the figures `docs/segmentation.md` quotes (a step of 0 joins no
//! parts across depth steps).

use handpose_synth::dataset::{FrameMaker, SynthParams, plan_sequence};
use handpose_voxel::{ExtractorParams, HandExtractor, Hint};

/// A finger bone with fewer labelled pixels than this is too little seen to count as dropped.
const MIN_BONE_PIXELS: usize = 20;

#[derive(Default)]
struct Tally {
    frames: usize,
    no_hand: usize,
    labelled: usize,
    kept: usize,
    kept_fraction_sum: f64,
    finger_drops: usize,
    worst_background: f64,
}

impl Tally {
    fn add(&mut self, o: &Tally) {
        self.frames += o.frames;
        self.no_hand += o.no_hand;
        self.labelled += o.labelled;
        self.kept += o.kept;
        self.kept_fraction_sum += o.kept_fraction_sum;
        self.finger_drops += o.finger_drops;
        self.worst_background = self.worst_background.max(o.worst_background);
    }

    fn print(&self, what: &str) {
        println!(
            "{what}: {} frames, no hand in {}; hand kept {:.4} pooled, {:.4} mean over frames; \
             frames dropping a finger bone: {}; worst background share {:.4}",
            self.frames,
            self.no_hand,
            self.kept as f64 / self.labelled.max(1) as f64,
            self.kept_fraction_sum / self.frames.max(1) as f64,
            self.finger_drops,
            self.worst_background,
        );
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let seeds: Vec<u64> = args
        .next()
        .unwrap_or_else(|| "90210,4711".into())
        .split(',')
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    let sequences: usize = args.next().map_or(Ok(4), |a| a.parse())?;
    let frames: usize = args.next().map_or(Ok(60), |a| a.parse())?;
    let mut extractor_params = ExtractorParams::for_size(320, 240);
    if let Some(step) = args.next() {
        extractor_params.max_part_step_mm = step.parse()?;
    }

    let mut total = Tally::default();
    for &seed in &seeds {
        let mut params = SynthParams::icvl(seed, sequences, frames);
        params.pose.back_facing = 0.0;
        params.pose.max_pitch_deg = 30.0;
        params.pose.max_yaw_deg = 30.0;
        let config = params.clone().check()?;
        let mut ex = HandExtractor::new(extractor_params.check()?);
        let radius = ex.params().hand_radius_mm;
        let (k, w) = (params.intrinsics, params.width as usize);
        let mut maker = None::<FrameMaker>;
        let mut tally = Tally::default();
        for s in 0..sequences {
            let plan = plan_sequence(&config, s)?;
            let maker = match maker.as_mut() {
                Some(m) => {
                    m.set_model(&plan.model)?;
                    m
                }
                None => maker.insert(FrameMaker::new(&config, &plan.model)?),
            };
            let mut hint = None;
            for f in 0..frames {
                let frame = maker.make(&plan, s, f);
                let depth = frame.depth.depth();
                let labels = frame.labels.labels();
                tally.frames += 1;
                let mut labelled = [0usize; 17];
                for (&l, &d) in labels.iter().zip(depth) {
                    if l <= 16 && d > 0 {
                        labelled[l as usize] += 1;
                    }
                }
                let hand_pixels: usize = labelled[1..].iter().sum();
                tally.labelled += hand_pixels;
                let Some(hand) = ex.extract(&frame.depth, hint.map(Hint::Previous), None)? else {
                    println!(
                        "seed {seed} {} frame {f}: no hand ({:?})",
                        plan.name,
                        ex.last_rejection()
                    );
                    tally.no_hand += 1;
                    hint = None;
                    continue;
                };
                hint = Some(hand.centre);
                let mut kept = [0usize; 17];
                // Per bone, labelled pixels inside the hand sphere: a dropped bone with none
                // there was cut by the sphere, one with many there was lost before the cut.
                let mut in_sphere = [0usize; 17];
                let mut background = 0usize;
                for (i, ((&l, &d), &m)) in labels.iter().zip(depth).zip(hand.mask).enumerate() {
                    if l <= 16 && d > 0 {
                        let q = k.back_project((i % w) as f32, (i / w) as f32, d as f32);
                        if (q - hand.centre).norm() <= radius {
                            in_sphere[l as usize] += 1;
                        }
                    }
                    if !m {
                        continue;
                    }
                    match l {
                        0..=16 if d > 0 => kept[l as usize] += 1,
                        17 => background += 1,
                        _ => {}
                    }
                }
                let hand_kept: usize = kept[1..].iter().sum();
                tally.kept += hand_kept;
                tally.kept_fraction_sum += hand_kept as f64 / hand_pixels.max(1) as f64;
                tally.worst_background = tally
                    .worst_background
                    .max(background as f64 / hand.pixel_count().max(1) as f64);
                let dropped: Vec<String> = (2..17)
                    .filter(|&b| labelled[b] >= MIN_BONE_PIXELS && kept[b] == 0)
                    .map(|b| format!("{b} ({} px, {} in sphere)", labelled[b], in_sphere[b]))
                    .collect();
                if !dropped.is_empty() {
                    tally.finger_drops += 1;
                    println!(
                        "seed {seed} {} frame {f}: dropped bones {}; centre {:.1?}, cut {:.1} mm",
                        plan.name,
                        dropped.join(", "),
                        hand.centre.coords.as_slice(),
                        hand.cut_mm
                    );
                }
            }
        }
        tally.print(&format!(
            "seed {seed}, {sequences} sequences x {frames} frames"
        ));
        total.add(&tally);
    }
    total.print("all");
    Ok(())
}
