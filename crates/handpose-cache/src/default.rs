//! [`DefaultForest`]: the forest a program gets without asking for one, and how (which cache,
//! which recipe, whether it may train, who hears of it).

use crate::{Cached, Event, ForestCache, Recipe, Result, StderrReport, Training};
use std::fmt;
use std::sync::Arc;

/// Who hears of a training.
#[derive(Clone, Default)]
enum Reporter {
    #[default]
    Stderr,
    Quiet,
    Custom(Arc<dyn Fn(&Event) + Send + Sync>),
}

impl fmt::Debug for Reporter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Reporter::Stderr => "Stderr",
            Reporter::Quiet => "Quiet",
            Reporter::Custom(_) => "Custom",
        })
    }
}

/// How to get the default forest: from the user's cache ([`ForestCache::user`]), by
/// [`Recipe::default_forest`], trained on first use with notices and progress on stderr
/// ([`StderrReport`]). Each part can be changed; [`DefaultForest::get`] does the work.
///
/// The first use on a machine trains the forest, which takes minutes (the README gives the
/// measured figure); every later use loads it in well under a second. To never train, use
/// [`Training::Never`] (then a missing forest is [`Error::NotCached`](crate::Error::NotCached))
/// or give a forest file instead.
#[derive(Clone, Debug, Default)]
pub struct DefaultForest {
    cache: Option<ForestCache>,
    recipe: Option<Recipe>,
    training: Training,
    reporter: Reporter,
}

impl DefaultForest {
    /// The defaults: the user's cache, the default recipe, trained if missing, told on stderr.
    pub fn new() -> DefaultForest {
        DefaultForest::default()
    }

    /// Another cache folder than the user's.
    pub fn cache(mut self, cache: ForestCache) -> DefaultForest {
        self.cache = Some(cache);
        self
    }

    /// Another recipe than [`Recipe::default_forest`] (e.g. a small one for tests).
    pub fn recipe(mut self, recipe: Recipe) -> DefaultForest {
        self.recipe = Some(recipe);
        self
    }

    /// Whether a missing forest may be trained.
    pub fn training(mut self, training: Training) -> DefaultForest {
        self.training = training;
        self
    }

    /// Nothing on stderr.
    pub fn quiet(mut self) -> DefaultForest {
        self.reporter = Reporter::Quiet;
        self
    }

    /// Events to `report` instead of stderr (it is called from training threads too).
    pub fn report_to(mut self, report: impl Fn(&Event) + Send + Sync + 'static) -> DefaultForest {
        self.reporter = Reporter::Custom(Arc::new(report));
        self
    }

    /// The recipe this will get.
    pub fn recipe_in_use(&self) -> Recipe {
        self.recipe.clone().unwrap_or_else(Recipe::default_forest)
    }

    /// The cache this will look in.
    pub fn cache_in_use(&self) -> Result<ForestCache> {
        match &self.cache {
            Some(c) => Ok(c.clone()),
            None => ForestCache::user(),
        }
    }

    /// The forest: loaded from the cache, or trained and cached as allowed
    /// ([`ForestCache::get`]).
    pub fn get(&self) -> Result<Cached> {
        let cache = self.cache_in_use()?;
        let recipe = self.recipe_in_use();
        match &self.reporter {
            Reporter::Stderr => {
                let stderr = StderrReport::default();
                cache.get(&recipe, self.training, &|e| stderr.report(e))
            }
            Reporter::Quiet => cache.get(&recipe, self.training, &|_| {}),
            Reporter::Custom(f) => cache.get(&recipe, self.training, &|e| f(e)),
        }
    }
}
