//! `Pipeline::builder()` without a forest gets the default one from the cache: the first build
//! trains it (here a small recipe in a temporary cache), later builds load it, and with
//! training off a missing forest is a typed error, never a panic or a training.

use handpose::cache::{DefaultForest, Error as CacheError, Event, ForestCache, Recipe, Training};
use handpose::synth::dataset::{FrameMaker, SynthParams, plan_sequence};
use handpose::{Error, Pipeline};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

fn tiny() -> Recipe {
    Recipe::tiny()
}

/// The default forest from `cache` by the small recipe, counting the trainings it starts.
fn counted(cache: &ForestCache, trainings: &Arc<AtomicUsize>) -> DefaultForest {
    let trainings = trainings.clone();
    DefaultForest::new()
        .cache(cache.clone())
        .recipe(tiny())
        .report_to(move |e| {
            if matches!(e, Event::Training { .. }) {
                trainings.fetch_add(1, Ordering::SeqCst);
            }
        })
}

#[test]
fn a_pipeline_without_a_forest_trains_the_default_once_then_loads_it() {
    let dir = tempfile::tempdir().unwrap();
    let cache = ForestCache::at(dir.path());
    let trainings = Arc::new(AtomicUsize::new(0));

    let config = SynthParams::icvl(99, 1, 1).check().unwrap();
    let plan = plan_sequence(&config, 0).unwrap();
    let frame = FrameMaker::new(&config, &plan.model)
        .unwrap()
        .make(&plan, 0, 0)
        .depth;

    let mut first = Pipeline::builder()
        .default_forest(counted(&cache, &trainings))
        .build()
        .unwrap();
    assert_eq!(trainings.load(Ordering::SeqCst), 1);
    let a = first.track(&frame).unwrap();
    let path = cache.paths(&tiny()).forest;
    let mtime = std::fs::metadata(&path).unwrap().modified().unwrap();

    let mut second = Pipeline::builder()
        .default_forest(counted(&cache, &trainings))
        .build()
        .unwrap();
    assert_eq!(
        trainings.load(Ordering::SeqCst),
        1,
        "the second build trained"
    );
    assert_eq!(std::fs::metadata(&path).unwrap().modified().unwrap(), mtime);
    let b = second.track(&frame).unwrap();
    assert_eq!(
        a.joints, b.joints,
        "the loaded forest tracks as the trained one"
    );
}

#[test]
fn without_training_a_missing_default_forest_is_a_typed_error() {
    let dir = tempfile::tempdir().unwrap();
    let err = match Pipeline::builder()
        .default_forest(
            DefaultForest::new()
                .cache(ForestCache::at(dir.path()))
                .recipe(tiny())
                .training(Training::Never),
        )
        .build()
    {
        Ok(_) => panic!("built a pipeline without a forest"),
        Err(e) => e,
    };
    assert!(
        matches!(err, Error::Cache(CacheError::NotCached { .. })),
        "{err:?}"
    );
    assert!(err.to_string().contains("not cached"), "{err}");
}
