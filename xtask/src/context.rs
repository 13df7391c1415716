//! `cargo xtask context`: trains the auto-context stage for a forest on frames it was not
//! trained on (the default forest's kind of data, another seed).

use anyhow::{Context, Result, bail};
use handpose::cache::Recipe;
use handpose::forest::{ContextChain, ContextParams, Forest};
use handpose_experiment::TrackerSetup;
use handpose_experiment::context_stage::train_synthetic_chain;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// Arguments of `context`.
#[derive(clap::Args)]
pub struct Args {
    /// The first-stage forest whose output the stage learns to relabel.
    #[arg(long)]
    pub forest: PathBuf,
    /// Where to write the chain: the `--after` chain's stages, then the new ones.
    #[arg(long)]
    pub out: PathBuf,
    /// Stages to train, each on the output of the forest and the stages before it (Tu's
    /// iterations), stage `i` on frames of data seed `--data-seed + i`. 4 by default: each
    /// stage after the fourth gained under 1.3 points over bones and costs about 2 ms a frame
    /// (docs/forest.md, "Auto-context stages").
    #[arg(long, default_value_t = 4)]
    pub stages: usize,
    /// A chain to extend: its stages run first and the new ones learn to relabel their output.
    #[arg(long)]
    pub after: Option<PathBuf>,
    /// Seed of the rendered training frames: use one the forest was not trained on (the
    /// default forest's is 1), or the stage learns the forest's confidence on frames it knows.
    #[arg(long, default_value_t = 2)]
    pub data_seed: u64,
    /// Rendered sequences (each a new hand, scene and motion), as the default forest's.
    #[arg(long, default_value_t = 200)]
    pub seqs: usize,
    /// Frames per sequence.
    #[arg(long, default_value_t = 30)]
    pub frames: usize,
    /// Trees of the stage.
    #[arg(long, default_value_t = ContextParams::default().trees)]
    pub trees: usize,
    /// The stage's deepest split.
    #[arg(long, default_value_t = ContextParams::default().max_depth)]
    pub max_depth: usize,
    /// Probe offsets drawn for the stage.
    #[arg(long, default_value_t = ContextParams::default().offsets)]
    pub offsets: usize,
    /// Radius (mm) of the ball the offsets are drawn in.
    #[arg(long, default_value_t = ContextParams::default().radius_mm)]
    pub radius: f32,
    /// Cells (mm) the forest's labels are pooled into.
    #[arg(long, default_value_t = ContextParams::default().cell_mm)]
    pub cell: f32,
    /// (offset, channel) pairs tried at each split.
    #[arg(long, default_value_t = ContextParams::default().candidates)]
    pub candidates: usize,
    /// Voxels drawn from each frame.
    #[arg(long, default_value_t = ContextParams::default().samples_per_frame)]
    pub samples_per_frame: usize,
    /// Count every voxel alike instead of balancing the bones.
    #[arg(long)]
    pub no_balance: bool,
    /// Offsets fixed in the camera's frame instead of turned with the hand's in-plane axis.
    #[arg(long)]
    pub no_orient: bool,
    /// The stage's own seed (offsets, samples, candidates).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Loads an auto-context chain, if a file is given.
pub fn load_chain(path: Option<&Path>) -> Result<Option<Arc<ContextChain>>> {
    path.map(|p| {
        Ok(Arc::new(
            ContextChain::load(p).with_context(|| format!("loading {}", p.display()))?,
        ))
    })
    .transpose()
}

/// Runs `context`.
pub fn run(a: Args) -> Result<()> {
    if a.stages == 0 {
        bail!("--stages 0: nothing to train (at least 1)");
    }
    let forest =
        Forest::load(&a.forest).with_context(|| format!("loading {}", a.forest.display()))?;
    let params = ContextParams {
        trees: a.trees,
        max_depth: a.max_depth,
        offsets: a.offsets,
        radius_mm: a.radius,
        cell_mm: a.cell,
        candidates: a.candidates,
        samples_per_frame: a.samples_per_frame,
        min_samples_leaf: ContextParams::default().min_samples_leaf,
        balance: !a.no_balance,
        orient: !a.no_orient,
        seed: a.seed,
    }
    .check()?;
    let mut synth = Recipe::default_forest().synth;
    synth.seed = a.data_seed;
    synth.sequences = a.seqs;
    synth.frames = a.frames;
    let synth = synth.check()?;
    let mut setup = TrackerSetup::new(forest);
    setup.context = load_chain(a.after.as_deref())?;
    let before = setup.context.as_ref().map_or(0, |c| c.len());
    let start = Instant::now();
    // One line a stage when stderr is a log file, a counter when it is a terminal.
    let tty = std::io::stderr().is_terminal();
    let chain = train_synthetic_chain(&setup, &synth, &params, a.stages, &mut |i, done, n| {
        if tty {
            eprint!("\rstage {}: sequences {done}/{n}", before + i + 1);
        }
        if done == n {
            if tty {
                eprintln!();
            } else {
                eprintln!("stage {}: {n} sequences tracked", before + i + 1);
            }
        }
    })?;
    chain
        .save(&a.out)
        .with_context(|| format!("writing {}", a.out.display()))?;
    for (i, stage) in chain.stages.iter().enumerate().skip(before) {
        println!(
            "stage {}: {} voxels of {} frames, {} trees, {} nodes",
            i + 1,
            stage.samples,
            stage.frames,
            stage.trees.len(),
            stage.num_nodes()
        );
    }
    println!(
        "trained {} auto-context stage(s) in {:.1} s; wrote {} ({} stages)",
        a.stages,
        start.elapsed().as_secs_f64(),
        a.out.display(),
        chain.len()
    );
    Ok(())
}
