//! The short path: a [`Pipeline`] that loads a forest and a model with sensible defaults and
//! tracks frames from any [`DepthSource`].

use crate::Result;
use handpose_cache::DefaultForest;
use handpose_depth::{DepthFrame, DepthSource};
use handpose_forest::{ContextChain, Forest};
use handpose_model::HandModel;
use handpose_track::{Method, TrackedHand, Tracker, TrackerParams};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Builds a [`Pipeline`]. Everything has a default: the forest is the default one (below), the
/// model the mean hand ([`HandModel::mean`]), and the method the joint-space refinement
/// ([`Method::Refined`]), the best measured (docs/results.md); [`PipelineBuilder::method`]
/// picks the paper's combined forest + rigid-body fit or a baseline instead.
///
/// # The default forest, and the minutes its first use takes
///
/// Without [`forest_file`](Self::forest_file) or [`forest`](Self::forest), [`build`](Self::build)
/// gets the default forest ([`DefaultForest`]): from the user's cache folder
/// (`$HANDPOSE_CACHE`, else `$XDG_CACHE_HOME/handpose` or `~/.cache/handpose`), where the
/// first use on a machine puts it by **training it from the synthetic generator, which takes
/// minutes** (3 min 29 s measured on a busy 2-core machine, see the README), blocking `build`
/// meanwhile and telling stderr what it does and how long it took. Every later `build` loads it in well
/// under a second. To never train inside `build`, give a forest, or
/// `.default_forest(DefaultForest::new().training(Training::Never))`
/// ([`handpose_cache::Training::Never`]): a missing forest is then a typed error
/// ([`handpose_cache::Error::NotCached`]) at once.
#[derive(Clone, Debug, Default)]
pub struct PipelineBuilder {
    forest: Option<ForestChoice>,
    default_forest: DefaultForest,
    model: Option<ModelChoice>,
    params: Option<TrackerParams>,
    method: Option<Method>,
    hand_scale: Option<f32>,
    context: Option<PathBuf>,
}

#[derive(Clone, Debug)]
enum ForestChoice {
    File(PathBuf),
    Loaded(Arc<Forest>),
}

#[derive(Clone, Debug)]
enum ModelChoice {
    File(PathBuf),
    Loaded(Box<HandModel>),
}

impl PipelineBuilder {
    /// The forest file (`.forest`, written by `cargo xtask train` or [`Forest::save`]).
    pub fn forest_file(mut self, path: impl AsRef<Path>) -> Self {
        self.forest = Some(ForestChoice::File(path.as_ref().to_owned()));
        self
    }

    /// An auto-context chain (`.ctx`, written by `cargo xtask context` or
    /// [`ContextChain::save`](handpose_forest::ContextChain::save)) that relabels the forest's
    /// voxels from the labels around them before the fit (docs/forest.md, "Auto-context
    /// stages"). It must have been trained on the forest's output.
    pub fn context_file(mut self, path: impl AsRef<Path>) -> Self {
        self.context = Some(path.as_ref().to_owned());
        self
    }

    /// An already loaded or trained forest.
    pub fn forest(mut self, forest: impl Into<Arc<Forest>>) -> Self {
        self.forest = Some(ForestChoice::Loaded(forest.into()));
        self
    }

    /// How to get the forest when none is given: which cache, recipe, whether it may train and
    /// who hears of it (by default [`DefaultForest::new`]: the user's cache, the default
    /// recipe, trained if missing, told on stderr).
    pub fn default_forest(mut self, default: DefaultForest) -> Self {
        self.default_forest = default;
        self
    }

    /// A hand model file (JSON or MessagePack, see [`HandModel::load`]).
    pub fn model_file(mut self, path: impl AsRef<Path>) -> Self {
        self.model = Some(ModelChoice::File(path.as_ref().to_owned()));
        self
    }

    /// A hand model, e.g. [`HandModel::mean`] or one built for the user's hand.
    pub fn model(mut self, model: HandModel) -> Self {
        self.model = Some(ModelChoice::Loaded(Box::new(model)));
        self
    }

    /// All tracker parameters at once (the method and scale set here still apply on top).
    pub fn params(mut self, params: TrackerParams) -> Self {
        self.params = Some(params);
        self
    }

    /// The estimator: combined (default), forest only, or model only.
    pub fn method(mut self, method: Method) -> Self {
        self.method = Some(method);
        self
    }

    /// The user's hand size relative to the model (1 = the model's size); the online estimate
    /// starts from it.
    pub fn hand_scale(mut self, scale: f32) -> Self {
        self.hand_scale = Some(scale);
        self
    }

    /// Loads what was given by path (the default forest if none was given, which the first
    /// time on a machine trains it: see the type's documentation), checks the parameters and
    /// builds the tracker.
    pub fn build(self) -> Result<Pipeline> {
        let forest = match self.forest {
            Some(ForestChoice::File(p)) => Arc::new(Forest::load(p)?),
            Some(ForestChoice::Loaded(f)) => f,
            None => Arc::new(self.default_forest.get()?.forest),
        };
        let model = match self.model {
            None => HandModel::mean(),
            Some(ModelChoice::File(p)) => HandModel::load(p)?,
            Some(ModelChoice::Loaded(m)) => *m,
        };
        let mut params = self
            .params
            .unwrap_or_else(|| TrackerParams::default().with_method(Method::Refined));
        if let Some(m) = self.method {
            params.method = m;
        }
        if let Some(s) = self.hand_scale {
            params.hand_scale = s;
        }
        let mut tracker = Tracker::new(forest, model, params.check()?)?;
        if let Some(p) = self.context {
            tracker.set_context(Some(Arc::new(ContextChain::load(&p)?)));
        }
        Ok(Pipeline { tracker })
    }
}

/// Depth frames in, hand poses out: segmentation, voxels, forest, rigid-body fit.
pub struct Pipeline {
    tracker: Tracker,
}

impl Pipeline {
    /// A builder with the defaults.
    pub fn builder() -> PipelineBuilder {
        PipelineBuilder::default()
    }

    /// Tracks one frame. A frame without a hand is not an error: the result's status says so.
    pub fn track(&mut self, frame: &DepthFrame) -> Result<TrackedHand> {
        Ok(self.tracker.track(frame)?)
    }

    /// Tracks every frame of `source`, in order, yielding each frame with its result.
    pub fn run<'a, S: DepthSource + 'a>(
        &'a mut self,
        source: S,
    ) -> impl Iterator<Item = Result<(DepthFrame, TrackedHand)>> + 'a {
        source.map(move |frame| {
            let frame = frame?;
            let hand = self.tracker.track(&frame)?;
            Ok((frame, hand))
        })
    }

    /// Forgets the previous frames (the next frame initialises from the forest).
    pub fn reset(&mut self) {
        self.tracker.reset();
    }

    /// The tracker underneath, for its model, scale and last labels.
    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }

    /// The tracker underneath, writable.
    pub fn tracker_mut(&mut self) -> &mut Tracker {
        &mut self.tracker
    }
}
