//! The cache with a small recipe in a temporary folder: the first get trains and writes the
//! forest and its record, the second loads them untouched, damaged entries are noticed (trained
//! again, or a typed error when training is off), stale ones are listed as such, two getters
//! at once train once, and the small recipe's forest is pinned to `TRAINING_SET_VERSION`.

use handpose_cache::recipe::Versions;
use handpose_cache::{
    DefaultForest, Error, Event, ForestCache, Recipe, Status, TRAINING_SET_VERSION, Training,
};
use handpose_depth::seed::hash_bytes;
use std::sync::Mutex;

fn tiny() -> Recipe {
    Recipe::tiny()
}

/// The names of the events a get reports (the trainer's levels left out).
fn events_of(
    cache: &ForestCache,
    training: Training,
) -> (handpose_cache::Result<bool>, Vec<String>) {
    let seen = Mutex::new(Vec::new());
    let got = cache.get(&tiny(), training, &|e| {
        let name = match e {
            Event::Waiting { .. } => "waiting",
            Event::Damaged { .. } => "damaged",
            Event::Training { .. } => "training",
            Event::Rendering { .. } | Event::Level(_) => return,
            Event::Trained { .. } => "trained",
            Event::Loaded { .. } => "loaded",
            _ => "other",
        };
        seen.lock().unwrap().push(name.to_string());
    });
    (got.map(|c| c.trained), seen.into_inner().unwrap())
}

#[test]
fn the_first_get_trains_and_writes_and_the_second_loads() {
    let dir = tempfile::tempdir().unwrap();
    let cache = ForestCache::at(dir.path());
    let recipe = tiny();
    let paths = cache.paths(&recipe);
    assert_eq!(
        paths.forest,
        dir.path()
            .join("forests")
            .join(format!("tiny-{}.forest", recipe.key()))
    );

    let (trained, events) = events_of(&cache, Training::IfMissing);
    assert!(trained.unwrap());
    assert_eq!(events, ["training", "trained"]);
    assert!(paths.forest.is_file() && paths.record.is_file());
    let first = cache.get(&recipe, Training::Never, &|_| {}).unwrap();
    assert!(!first.trained);
    let r = &first.record;
    assert_eq!(r.key, recipe.key());
    assert_eq!(r.recipe, recipe);
    assert_eq!(r.versions, Versions::current());
    assert_eq!(r.frames, 6);
    assert_eq!(r.nodes.len(), 1);
    let bytes = std::fs::read(&paths.forest).unwrap();
    assert_eq!(r.forest_bytes, bytes.len() as u64);
    assert_eq!(r.forest_hash, format!("{:016x}", hash_bytes(&bytes)));
    assert!(r.is_current());

    // Loading neither trains nor writes: the forest's modification time stays.
    let mtime = std::fs::metadata(&paths.forest)
        .unwrap()
        .modified()
        .unwrap();
    let (trained, events) = events_of(&cache, Training::IfMissing);
    assert!(!trained.unwrap());
    assert_eq!(events, ["loaded"]);
    assert_eq!(
        std::fs::metadata(&paths.forest)
            .unwrap()
            .modified()
            .unwrap(),
        mtime
    );
    assert_eq!(std::fs::read(&paths.forest).unwrap(), bytes);

    // Training::Always trains again, to the same bytes (the recipe is deterministic).
    let again = cache.get(&recipe, Training::Always, &|_| {}).unwrap();
    assert!(again.trained);
    assert_eq!(std::fs::read(&paths.forest).unwrap(), bytes);
    assert_eq!(again.forest, first.forest);

    let entries = cache.entries().unwrap();
    assert_eq!(entries.len(), 1);
    assert_eq!(entries[0].status, Status::Current);
    assert_eq!(entries[0].paths, paths);
}

#[test]
fn without_training_a_missing_forest_is_a_typed_error() {
    let dir = tempfile::tempdir().unwrap();
    let cache = ForestCache::at(dir.path());
    let err = cache.get(&tiny(), Training::Never, &|_| {}).unwrap_err();
    assert!(
        matches!(&err, Error::NotCached { recipe, path } if recipe == "tiny" && *path == cache.paths(&tiny()).forest),
        "{err:?}"
    );
    let err = DefaultForest::new()
        .cache(cache.clone())
        .recipe(tiny())
        .training(Training::Never)
        .get()
        .unwrap_err();
    assert!(matches!(err, Error::NotCached { .. }), "{err:?}");
    assert!(cache.entries().unwrap().is_empty());
}

#[test]
fn a_damaged_forest_is_trained_again_or_refused_without_training() {
    let dir = tempfile::tempdir().unwrap();
    let cache = ForestCache::at(dir.path());
    let paths = cache.paths(&tiny());
    cache.get(&tiny(), Training::IfMissing, &|_| {}).unwrap();
    let good = std::fs::read(&paths.forest).unwrap();

    // One flipped bit in a leaf still decodes as a forest; the record's hash notices it.
    let mut flipped = good.clone();
    let last = flipped.len() - 3;
    flipped[last] ^= 0x10;
    let truncated = good[..good.len() / 2].to_vec();
    for damage in [flipped, truncated, b"not a forest".to_vec()] {
        std::fs::write(&paths.forest, &damage).unwrap();
        let err = cache.get(&tiny(), Training::Never, &|_| {}).unwrap_err();
        assert!(
            matches!(&err, Error::Damaged { path, .. } if *path == paths.forest),
            "{err:?}"
        );
        assert!(matches!(
            cache.entries().unwrap()[0].status,
            Status::Damaged(_)
        ));
        let (trained, events) = events_of(&cache, Training::IfMissing);
        assert!(trained.unwrap());
        assert_eq!(events, ["damaged", "training", "trained"]);
        assert_eq!(std::fs::read(&paths.forest).unwrap(), good);
    }

    // A stop between the record's rename and the forest's leaves a record without a forest,
    // and perhaps a temporary file: trained again, the temporary file never listed.
    std::fs::remove_file(&paths.forest).unwrap();
    std::fs::write(paths.forest.with_file_name(".abc.tmp"), b"half a forest").unwrap();
    let (trained, events) = events_of(&cache, Training::IfMissing);
    assert!(trained.unwrap());
    assert_eq!(events, ["damaged", "training", "trained"]);
    let entries = cache.entries().unwrap();
    assert_eq!(entries.len(), 1);
    assert_eq!(entries[0].status, Status::Current);
}

#[test]
fn an_entry_trained_by_other_code_is_listed_as_stale() {
    let dir = tempfile::tempdir().unwrap();
    let cache = ForestCache::at(dir.path());
    let paths = cache.paths(&tiny());
    let cached = cache.get(&tiny(), Training::IfMissing, &|_| {}).unwrap();
    // The record of the same recipe trained by the trainer before this one.
    let mut record = cached.record.clone();
    record.versions.trainer -= 1;
    record.key = tiny().key_with(&record.versions);
    std::fs::write(&paths.record, serde_json::to_vec(&record).unwrap()).unwrap();
    let entries = cache.entries().unwrap();
    assert_eq!(
        entries[0].status,
        Status::Stale {
            current_key: tiny().key()
        }
    );
    assert_eq!(entries[0].record.as_ref(), Some(&record));
    cache.remove(&entries[0]).unwrap();
    assert!(cache.entries().unwrap().is_empty());
    assert!(!paths.forest.exists() && !paths.record.exists() && !paths.lock.exists());
}

#[test]
fn two_getters_at_once_train_once() {
    let dir = tempfile::tempdir().unwrap();
    let cache = ForestCache::at(dir.path());
    let trained: Vec<bool> = std::thread::scope(|s| {
        let getters: Vec<_> = (0..2)
            .map(|_| s.spawn(|| cache.get(&tiny(), Training::IfMissing, &|_| {}).unwrap()))
            .collect();
        getters
            .into_iter()
            .map(|g| g.join().unwrap().trained)
            .collect()
    });
    assert_eq!(trained.iter().filter(|&&t| t).count(), 1, "{trained:?}");
    assert_eq!(cache.entries().unwrap()[0].status, Status::Current);
}

/// The small recipe's forest, which every stage of training leaves its mark in: if this fails
/// while `handpose-synth`'s generator_version and `handpose-forest`'s trainer_version tests
/// pass, this crate's own part (the training set) has changed.
#[test]
fn the_training_set_is_what_its_version_stands_for() {
    let trained = tiny().train(&|_| {}).unwrap();
    let found = hash_bytes(&trained.forest.to_bytes().unwrap());
    assert_eq!(
        (TRAINING_SET_VERSION, found),
        // Trainer version 2 (its header records the focal lengths); the set is version 1's.
        (1, 0xdcec_364d_d1c5_b50b),
        "the small recipe trains another forest than version {TRAINING_SET_VERSION} did \
         (fingerprint {found:#018x}); if the generator's and the trainer's version tests pass, \
         raise handpose_cache::TRAINING_SET_VERSION and record the new pair here, otherwise \
         raise the version they name"
    );
}
