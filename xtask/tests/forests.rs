//! `cargo xtask forests` lists what the cache holds: an entry trained (here by a small recipe in
//! a temporary cache that HANDPOSE_CACHE points at) appears with what it was trained on and as
//! current; one made stale appears as stale and `--prune` deletes it; `--path` of a recipe that
//! is not cached is an error, never a training.

use handpose::cache::{CACHE_ENV, ForestCache, Recipe, Training};
use std::process::{Command, Output};

fn tiny() -> Recipe {
    Recipe::tiny()
}

fn forests(cache: &ForestCache, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .arg("forests")
        .args(args)
        .env(CACHE_ENV, cache.root())
        .output()
        .expect("running xtask forests")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn forests_lists_the_cached_entries_and_what_they_were_trained_on() {
    let dir = tempfile::tempdir().unwrap();
    let cache = ForestCache::at(dir.path());

    let empty = forests(&cache, &[]);
    assert!(empty.status.success(), "{empty:?}");
    let text = stdout(&empty);
    assert!(text.contains("no cached forests"), "{text}");
    assert!(text.contains("the default forest:"), "{text}");
    assert!(text.contains("not cached yet"), "{text}");

    let cached = cache.get(&tiny(), Training::IfMissing, &|_| {}).unwrap();
    let name = cached
        .path
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    let listed = forests(&cache, &[]);
    assert!(listed.status.success(), "{listed:?}");
    let text = stdout(&listed);
    assert!(text.contains(&format!("{name}: current")), "{text}");
    assert!(
        text.contains(&format!("recipe tiny: {}", tiny().summary())),
        "{text}"
    );
    assert!(
        text.contains("6 synthetic frames (2 sequences x 3, seed 3)"),
        "{text}"
    );
    let trainer = format!(
        "by trainer {} (handpose-forest",
        handpose::forest::TRAINER_VERSION
    );
    assert!(text.contains(&trainer), "{text}");
    assert!(!text.contains("no longer used"), "{text}");

    // The default recipe is not cached here: --path says so, and trains nothing.
    let path = forests(&cache, &["--path"]);
    assert!(!path.status.success(), "{path:?}");
    assert!(
        String::from_utf8_lossy(&path.stderr).contains("not cached"),
        "{path:?}"
    );

    // Trained by an older trainer: stale, then pruned.
    let mut record = cached.record.clone();
    record.versions.trainer -= 1;
    record.key = tiny().key_with(&record.versions);
    std::fs::write(
        cache.paths(&tiny()).record,
        serde_json::to_vec(&record).unwrap(),
    )
    .unwrap();
    let text = stdout(&forests(&cache, &[]));
    assert!(text.contains(&format!("{name}: stale")), "{text}");
    assert!(text.contains("1 entries are no longer used"), "{text}");
    let pruned = forests(&cache, &["--prune"]);
    assert!(pruned.status.success(), "{pruned:?}");
    assert!(stdout(&pruned).contains(&format!("removed {}", cached.path.display())));
    assert!(stdout(&forests(&cache, &[])).contains("no cached forests"));
}
