//! The fuzz smoke run of CI: every target on its committed corpus (`fuzz/corpus/<target>/`),
//! its minimised crash inputs (`fixtures/fuzz/<target>/`) and its generated seeds, without a
//! fuzzer. An input that makes a target panic fails the test; needs no data.

use handpose_fuzz::{TARGETS, generated_seeds};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The files directly in `dir`, sorted (none if it does not exist).
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file())
                .collect()
        })
        .unwrap_or_default();
    out.sort();
    out
}

#[test]
fn every_target_has_a_committed_corpus_and_survives_it() {
    let mut total = 0;
    for t in TARGETS {
        let dir = root().join("fuzz/corpus").join(t.name);
        let inputs = files(&dir);
        assert!(
            !inputs.is_empty(),
            "{}: no corpus in {}",
            t.name,
            dir.display()
        );
        let mut accepted = 0;
        for p in &inputs {
            let data = std::fs::read(p).unwrap();
            accepted += usize::from((t.run)(&data));
        }
        // A corpus of refusals only would mean the target never reaches past the first check.
        assert!(
            accepted > 0,
            "{}: no input of {} is accepted",
            t.name,
            dir.display()
        );
        println!("{}: {} inputs, {accepted} accepted", t.name, inputs.len());
        total += inputs.len();
    }
    println!("{total} corpus inputs replayed");
}

#[test]
fn crash_fixtures_replay_without_panicking() {
    let fixtures = root().join("fixtures/fuzz");
    for t in TARGETS {
        for p in files(&fixtures.join(t.name)) {
            let data = std::fs::read(&p).unwrap();
            (t.run)(&data);
        }
    }
    // A fixture folder must be named after a target, or it is never replayed.
    for dir in std::fs::read_dir(&fixtures).into_iter().flatten().flatten() {
        let name = dir.file_name().to_string_lossy().into_owned();
        assert!(
            TARGETS.iter().any(|t| t.name == name),
            "fixtures/fuzz/{name} names no target"
        );
    }
}

#[test]
fn generated_seeds_are_accepted() {
    for t in TARGETS {
        for (name, data) in generated_seeds(t.name) {
            let expected = match (t.name, name.as_str()) {
                // The PNG targets share their seeds: each accepts its own kind only.
                ("depth_png", n) => n.starts_with("depth_"),
                ("label_png", n) => n.starts_with("labels_"),
                ("nyu_png", n) => n.starts_with("nyu_"),
                // A unit stated as a number, not as text, is refused (it is there to be).
                ("exr", "unit_number.exr") => false,
                _ => true,
            };
            assert_eq!((t.run)(&data), expected, "{} on its seed {name}", t.name);
        }
    }
}

#[test]
fn shared_seeds_are_accepted_where_the_data_is() {
    let model =
        handpose_testdata::require_data!("models/intel_hand_tracking_samples/model_hand.json");
    let data = model.ancestors().nth(3).unwrap().to_path_buf();
    let mut n = 0;
    for t in TARGETS {
        for (name, bytes) in handpose_fuzz::shared_seeds(t.name, &data) {
            n += 1;
            let accepted = (t.run)(&bytes);
            // Cut files (the first bytes of a PNG) and a recording without depth are refused;
            // crops and heads are whole.
            let whole = !name.contains("first_") && !name.contains("image_only");
            assert_eq!(accepted, whole, "{} on {name}", t.name);
        }
    }
    assert!(n > 0, "no seed from the data folder {}", data.display());
}
