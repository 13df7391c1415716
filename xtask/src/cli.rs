//! Command-line vocabulary shared by several commands.

use handpose::depth::Intrinsics;
use handpose::forest::Forest;
use handpose::track::Method;
use handpose_experiment::TrackerSetup;
use std::path::PathBuf;

/// Camera presets for `--camera`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Camera {
    /// ICVL (240.99, 240.96, 160, 120).
    Icvl,
    /// NYU Kinect (588.04, 587.08, 320, 240), y up.
    Nyu,
    /// MSRA (241.42, 241.42, 160, 120), y up.
    Msra,
    /// BigHand / HANDS2017 (475.07, 475.07, 315.94, 245.29).
    Bighand,
    /// RealSense SR305 of the Ondris recordings (476.01, 476.01, 313.68, 242.76); implies
    /// 0.125 mm per unit unless --mm-per-unit says otherwise.
    Sr305,
}

impl Camera {
    /// The preset's intrinsics.
    pub fn intrinsics(self) -> Intrinsics {
        match self {
            Camera::Icvl => Intrinsics::ICVL,
            Camera::Nyu => Intrinsics::NYU,
            Camera::Msra => Intrinsics::MSRA,
            Camera::Bighand => Intrinsics::BIGHAND,
            Camera::Sr305 => Intrinsics::SR305,
        }
    }
}

/// Which estimator to run (the paper's, or one of its two baselines).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Forest labels guide the rigid-body fit (the paper).
    Combined,
    /// Forest only: joints from the labels' centroids.
    Forest,
    /// Model only (Melax): nearest-body binding, no forest after the start.
    Model,
    /// Forest labels guide a joint-space Levenberg–Marquardt fit (beyond the paper).
    Refined,
    /// The refined fit on the frames' own label images (`Labels/<seq>/`): a perfect forest,
    /// the fit alone.
    Oracle,
    /// The paper's rigid-body fit on the frames' own label images.
    OracleCombined,
}

impl MethodArg {
    /// The tracker's method and whether its labels come from the frames (an oracle).
    pub fn estimator(self) -> (Method, bool) {
        match self {
            MethodArg::Oracle => (Method::Refined, true),
            MethodArg::OracleCombined => (Method::Combined, true),
            m => (m.into(), false),
        }
    }

    /// The name reports and prediction files use.
    pub fn name(self) -> &'static str {
        match self {
            MethodArg::Oracle => "oracle",
            MethodArg::OracleCombined => "oracle-combined",
            m => Method::from(m).name(),
        }
    }
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::Combined => Method::Combined,
            MethodArg::Forest => Method::ForestOnly,
            MethodArg::Model => Method::ModelOnly,
            MethodArg::Refined => Method::Refined,
            // Oracle runs fit like their methods; the label source is `estimator`'s business.
            MethodArg::Oracle => Method::Refined,
            MethodArg::OracleCombined => Method::Combined,
        }
    }
}

/// `--forest FILE --method M [--context FILE]`: what the commands that track real frames with
/// a forest take.
#[derive(clap::Args)]
pub struct ForestMethod {
    /// The forest (from `cargo xtask train` or `cargo xtask demo`).
    #[arg(long)]
    pub forest: PathBuf,
    /// The estimator.
    #[arg(long, value_enum, default_value = "refined")]
    pub method: MethodArg,
    /// An auto-context chain (`cargo xtask context`, trained on this forest's output).
    #[arg(long)]
    pub context: Option<PathBuf>,
}

impl ForestMethod {
    /// The tracker setup: the forest and its chain, loaded.
    pub fn setup(&self) -> anyhow::Result<TrackerSetup> {
        use anyhow::Context as _;
        let forest = Forest::load(&self.forest)
            .with_context(|| format!("loading {}", self.forest.display()))?;
        let mut setup = TrackerSetup::new(forest);
        setup.context = crate::context::load_chain(self.context.as_deref())?;
        Ok(setup)
    }
}
