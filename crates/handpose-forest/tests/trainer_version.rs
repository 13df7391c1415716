//! The forest that `TRAINER_VERSION` stands for. Cached forests are keyed by the version, not
//! by the code, so a change that trains another forest from the same set and parameters must
//! raise it; this test notices such a change by hashing the model file of a small fixed forest.

use handpose_depth::seed::hash_bytes;
use handpose_depth::{DepthFrame, Intrinsics, LabelImage};
use handpose_forest::{Forest, ForestParams, TRAINER_VERSION, TrainingImage};

const W: u32 = 64;
const H: u32 = 48;

/// Frame `i`: a slanted surface whose four quadrants are four classes and whose depth changes
/// at their borders, shifted with `i`; made by integer arithmetic alone, so that only the
/// trainer can change the result.
fn frame(i: u32) -> TrainingImage {
    let mut depth = Vec::with_capacity((W * H) as usize);
    let mut labels = Vec::with_capacity((W * H) as usize);
    for y in 0..H {
        for x in 0..W {
            let (qx, qy) = (u32::from(x + i >= W / 2), u32::from(y + i / 2 >= H / 2));
            let class = (qy * 2 + qx) as u8;
            let hole = (x * 7 + y * 3 + i).is_multiple_of(23);
            depth.push(if hole {
                0
            } else {
                (400 + 30 * u32::from(class) + x + 2 * y + i) as u16
            });
            labels.push(if hole { LabelImage::NONE } else { class });
        }
    }
    TrainingImage {
        depth: DepthFrame::new(W, H, depth, Intrinsics::ICVL).unwrap(),
        labels: LabelImage::new(W, H, labels).unwrap(),
    }
}

#[test]
fn the_trainer_trains_what_its_version_stands_for() {
    let params = ForestParams {
        trees: 2,
        max_depth: 6,
        candidate_offsets: 40,
        thresholds: 8,
        pixels_per_image: 300,
        classes: 4,
        ..ForestParams::ci()
    }
    .with_seed(5)
    .check()
    .unwrap();
    let images: Vec<TrainingImage> = (0..6).map(frame).collect();
    let forest = Forest::train(&params, &images).unwrap();
    let found = hash_bytes(&forest.to_bytes().unwrap());
    assert_eq!(
        (TRAINER_VERSION, found),
        (2, 0xd27e_2585_e8a4_0702),
        "the trainer trains another forest than version {TRAINER_VERSION} did (fingerprint \
         {found:#018x}): raise handpose_forest::TRAINER_VERSION, so that cached forests are \
         trained again, and record the new pair here"
    );
}
