//! The frames that `GENERATOR_VERSION` stands for. Cached forests are keyed by the version,
//! not by the code, so a change that renders other frames for the same parameters must raise
//! it; this test notices such a change by hashing a few frames of a fixed small dataset.

use handpose_depth::seed::hash_bytes;
use handpose_synth::GENERATOR_VERSION;
use handpose_synth::dataset::{FrameMaker, SynthParams, plan_sequence};

/// Depth, labels and joints of two short sequences with noise, background and random hands:
/// every stage of the generator leaves its mark in these bytes.
fn fingerprint() -> u64 {
    let config = SynthParams::icvl(17, 2, 3).check().unwrap();
    let mut bytes = Vec::new();
    for s in 0..2 {
        let plan = plan_sequence(&config, s).unwrap();
        let mut maker = FrameMaker::new(&config, &plan.model).unwrap();
        for f in 0..3 {
            let frame = maker.make(&plan, s, f);
            bytes.extend(frame.depth.depth().iter().flat_map(|d| d.to_le_bytes()));
            bytes.extend_from_slice(frame.labels.labels());
            for j in &frame.joints_uvd {
                bytes.extend(j.coords.iter().flat_map(|c| c.to_bits().to_le_bytes()));
            }
        }
    }
    hash_bytes(&bytes)
}

#[test]
fn the_generator_renders_what_its_version_stands_for() {
    let found = fingerprint();
    assert_eq!(
        (GENERATOR_VERSION, found),
        (1, 0x3d36_8d8a_3270_b33a),
        "the generator renders other frames than version {GENERATOR_VERSION} did (fingerprint \
         {found:#018x}): raise handpose_synth::GENERATOR_VERSION, so that cached forests trained \
         on the old frames are trained again, and record the new pair here"
    );
}
