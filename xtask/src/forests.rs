//! `cargo xtask forests`: what the forest cache holds (each entry, what it was trained on, by
//! which code, whether this program still uses it), and training, printing or pruning its
//! entries.

use anyhow::Result;
use handpose::cache::record::utc_time;
use handpose::cache::{Entry, ForestCache, Recipe, Status, StderrReport, Training, human_duration};
use handpose_experiment::ExperimentSpec;

/// The recipes the commands know by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RecipeArg {
    /// The default forest (`cargo xtask track` without --forest, the full demo).
    Default,
    /// The CI regression's small forest (`cargo xtask demo --quick`).
    Ci,
    /// The default forest's recipe on NYU-like data (a Kinect v1's structured light).
    Nyu,
    /// The default forest's recipe on SR305-like data (coded light).
    Sr305,
}

impl RecipeArg {
    /// The demo's forest: the default one, or with --quick the CI's.
    pub fn from_quick(quick: bool) -> RecipeArg {
        if quick {
            RecipeArg::Ci
        } else {
            RecipeArg::Default
        }
    }

    /// The recipe.
    pub fn recipe(self) -> Recipe {
        match self {
            RecipeArg::Default => Recipe::default_forest(),
            RecipeArg::Ci => ExperimentSpec::ci().recipe("ci"),
            RecipeArg::Nyu => Recipe::nyu_forest(),
            RecipeArg::Sr305 => Recipe::sr305_forest(),
        }
    }
}

/// Arguments of `forests`.
#[derive(clap::Args)]
pub struct Args {
    /// Train the recipe's forest now if it is not cached (what the first `track` would do).
    #[arg(long)]
    pub train: bool,
    /// Train it again even if it is cached.
    #[arg(long, conflicts_with = "train")]
    pub retrain: bool,
    /// Print only the recipe's cached forest file (an error if it is not cached), e.g. for
    /// `--forest "$(cargo xtask forests --path)"`.
    #[arg(long)]
    pub path: bool,
    /// Delete the stale and damaged entries.
    #[arg(long)]
    pub prune: bool,
    /// The recipe for --train, --retrain and --path.
    #[arg(long, value_enum, default_value = "default")]
    pub recipe: RecipeArg,
}

/// Runs `forests`.
pub fn run(args: Args) -> Result<()> {
    let cache = ForestCache::user()?;
    let recipe = args.recipe.recipe();
    if args.train || args.retrain {
        let training = if args.retrain {
            Training::Always
        } else {
            Training::IfMissing
        };
        let report = StderrReport::default();
        let cached = cache.get(&recipe, training, &|e| report.report(e))?;
        if !cached.trained {
            eprintln!("already cached: {}", cached.path.display());
        }
    }
    if args.path {
        let cached = cache.get(&recipe, Training::Never, &|_| {})?;
        println!("{}", cached.path.display());
        return Ok(());
    }
    let entries = cache.entries()?;
    if args.prune {
        for e in entries.iter().filter(|e| e.status != Status::Current) {
            cache.remove(e)?;
            println!("removed {}", e.paths.forest.display());
        }
        return Ok(());
    }
    print!("{}", listing(&cache, &entries, &recipe));
    let unused = entries
        .iter()
        .filter(|e| e.status != Status::Current)
        .count();
    if unused > 0 {
        println!(
            "\n{unused} entries are no longer used: `cargo xtask forests --prune` deletes them"
        );
    }
    Ok(())
}

/// The listing `forests` prints: the cache, then each entry and what it was trained on.
pub fn listing(cache: &ForestCache, entries: &[Entry], recipe: &Recipe) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "forest cache: {} ({} moves it)",
        cache.forests().display(),
        handpose::cache::CACHE_ENV
    );
    let wanted = cache.paths(recipe).forest;
    let cached = entries
        .iter()
        .any(|e| e.paths.forest == wanted && e.status == Status::Current);
    let _ = writeln!(
        s,
        "the {} forest: {}{}",
        recipe.name,
        wanted.display(),
        if cached {
            String::new()
        } else {
            format!(
                " (not cached yet: the first `cargo xtask track` without --forest, or \
                 `cargo xtask forests --train`, trains it{})",
                recipe.measured_seconds.map_or(String::new(), |t| format!(
                    ", {} on 2 cores",
                    human_duration(t)
                ))
            )
        }
    );
    if entries.is_empty() {
        let _ = writeln!(s, "no cached forests");
    }
    for e in entries {
        let name = e
            .paths
            .forest
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into_owned());
        let status = match &e.status {
            Status::Current => "current".to_string(),
            Status::Stale { current_key } => format!(
                "stale (trained by other code: this program's key for its recipe is {current_key})"
            ),
            Status::Damaged(why) => format!("damaged ({why})"),
        };
        let _ = writeln!(s, "\n{name}: {status}");
        if let Some(r) = &e.record {
            let v = &r.versions;
            let _ = writeln!(s, "  recipe {}: {}", r.recipe.name, r.recipe.summary());
            let _ = writeln!(
                s,
                "  trained {} in {} on {} threads; {} nodes, {:.1} MB",
                utc_time(r.trained_at),
                human_duration(r.training_seconds),
                r.threads,
                r.nodes.iter().sum::<usize>(),
                r.forest_bytes as f64 / 1e6
            );
            let _ = writeln!(
                s,
                "  by trainer {} (handpose-forest {}), generator {} (handpose-synth {}), \
                 training set {} (handpose-cache {}), forest format {}",
                v.trainer,
                v.handpose_forest,
                v.generator,
                v.handpose_synth,
                v.training_set,
                v.handpose_cache,
                v.forest_format
            );
        }
    }
    s
}
