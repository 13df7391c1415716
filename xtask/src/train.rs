//! `cargo xtask train`: trains a forest on synthetic datasets in the ICVL layout
//! (`Depth/<seq>/image_NNNN.png`, `Labels/<seq>/image_NNNN.png`), holds out whole sequences,
//! and reports per-pixel accuracy on them.

use anyhow::{Context, Result, bail};
use handpose::depth::{DepthFrame, LabelImage};
use handpose::forest::{
    Checkpoint, ClassBalance, Forest, ForestParams, LocalReduce, TrainProgress, TrainRun,
    TrainStats, TrainingSet, ValidForestParams,
};
use handpose_experiment::confusion::{Confusion, PARTS, class_names};
use handpose_experiment::icvl_layout::{find_sequences, hold_out, read_masked};
use handpose_forest_timely::{Cluster, Config, Job, LevelStats, WorkerInfo, read_hosts};
use handpose_shards::{Manifest, Store, is_url, split_location};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::{Arc, RwLock};
use std::time::{Duration, Instant};

/// Training presets.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum Preset {
    /// Trains in minutes on two cores.
    Default,
    /// Section IV-A of the paper (long).
    Paper,
    /// Seconds, for CI.
    Ci,
}

/// How label frequencies are balanced.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum Balance {
    /// Uniform pixel sampling.
    Uniform,
    /// Pixels per image shared equally among labels.
    Sampling,
    /// Uniform sampling, inverse-frequency weights.
    Weighting,
}

/// Arguments of `train`.
#[derive(clap::Args)]
pub struct Args {
    /// Dataset folders (each with `Depth/<seq>/` and `Labels/<seq>/`).
    #[arg(long, num_args = 1.., required_unless_present = "manifest")]
    pub data: Vec<PathBuf>,
    /// Train on the Parquet shards of this manifest (`cargo xtask shard`) instead of
    /// `--data`: the frames, seed and background setting are the shards'; nothing is held out.
    /// A path, or a URL: `s3://bucket/run/manifest.json`, `gs://…`, `az://…` when xtask is
    /// built with `--features cloud` (credentials from the environment, as object_store reads
    /// them). Each worker reads only the shards that hold its frames when the workers divide
    /// the shards.
    #[arg(long, conflicts_with_all = ["data", "holdout", "max_frames", "background"])]
    pub manifest: Option<String>,
    /// Parameter preset.
    #[arg(long, value_enum, default_value = "default")]
    pub preset: Preset,
    /// Where to write the model.
    #[arg(long)]
    pub out: PathBuf,
    /// Rotated duplicates per training frame.
    #[arg(long)]
    pub rotations: Option<usize>,
    /// Fraction of the sequences held out for testing (whole sequences).
    #[arg(long, default_value_t = 0.2)]
    pub holdout: f64,
    /// Seed of training and of the hold-out choice.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Class balancing (default: the preset's).
    #[arg(long, value_enum)]
    pub balance: Option<Balance>,
    /// Override the preset's pixels per image.
    #[arg(long)]
    pub pixels_per_image: Option<usize>,
    /// Override the preset's maximal depth.
    #[arg(long)]
    pub max_depth: Option<usize>,
    /// Override the preset's trees.
    #[arg(long)]
    pub trees: Option<usize>,
    /// Override the preset's offset radius (pixel·metres).
    #[arg(long)]
    pub radius: Option<f32>,
    /// Use at most this many training frames (the first ones of each sequence, spread evenly).
    #[arg(long)]
    pub max_frames: Option<usize>,
    /// Also learn the background label 17 (frames then keep the background's depth).
    #[arg(long)]
    pub background: bool,
    /// Write the held-out figures as JSON here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Train on timely-dataflow with this many worker threads in this process (with
    /// `--processes`: per process). The forest is byte-identical to the single-machine one.
    #[arg(long)]
    pub workers: Option<usize>,
    /// Processes of a timely cluster (one per line of `--hosts`); needs `--process`.
    #[arg(long, requires_all = ["process", "hosts"])]
    pub processes: Option<usize>,
    /// This process's index in the cluster, 0-based; process 0 reports and writes the forest.
    #[arg(long, requires = "processes")]
    pub process: Option<usize>,
    /// The cluster's hosts file: one `host:port` per process, in process order.
    #[arg(long, requires = "processes")]
    pub hosts: Option<PathBuf>,
    /// Seconds a distributed round may wait for its peers before the run fails.
    #[arg(long, default_value_t = 600.0)]
    pub round_timeout: f64,
    /// Seconds the cluster's processes have to connect.
    #[arg(long, default_value_t = 60.0)]
    pub connect_timeout: f64,
    /// Write a checkpoint (`DIR/checkpoint.bin`) after every tree level. A folder, or a URL
    /// (`s3://bucket/run`, `gs://…`, `az://…`) when xtask is built with `--features cloud`.
    #[arg(long)]
    pub checkpoint: Option<String>,
    /// Continue from the checkpoint in `--checkpoint` (same data and options).
    #[arg(long, requires = "checkpoint")]
    pub resume: bool,
    /// Stop after this level of a tree (0 = the root's), e.g. to resume later.
    #[arg(long)]
    pub stop_after_level: Option<usize>,
    /// Train tree I only (0-based); `cargo xtask forest-join` joins such forests.
    #[arg(long)]
    pub tree: Option<usize>,
}

/// Where the training frames come from.
enum Source {
    /// Frame files in training order.
    Folders(Vec<(PathBuf, PathBuf)>),
    /// Parquet shards: the manifest's location (a path or a URL) and content.
    Shards(String, Manifest),
}

impl Source {
    fn frames(&self) -> usize {
        match self {
            Source::Folders(f) => f.len(),
            Source::Shards(_, m) => m.frames as usize,
        }
    }
}

/// The training frames of share `index` of `peers` (frame `k` when `k mod peers` is
/// `index`; `(0, 1)`: all), each pushed with its number among all.
fn load_set(
    params: &ValidForestParams,
    source: &Source,
    background: bool,
    (index, peers): (usize, usize),
) -> Result<TrainingSet> {
    let keep = |k: usize| k % peers.max(1) == index;
    let mut set = TrainingSet::new(params);
    match source {
        Source::Folders(files) => {
            let mine: Vec<usize> = (0..files.len()).filter(|&k| keep(k)).collect();
            for batch in mine.chunks(512) {
                let frames: Vec<(DepthFrame, LabelImage)> = batch
                    .par_iter()
                    .map(|&k| read_masked(&files[k].0, &files[k].1, background))
                    .collect::<Result<_, _>>()?;
                for (&k, (d, l)) in batch.iter().zip(&frames) {
                    set.push_frame(k, d, l)?;
                }
            }
        }
        Source::Shards(location, m) => {
            let store = Store::open(split_location(location).0)?;
            for row in m.read(&store, index, peers)? {
                set.push_frame(row.id as usize, &row.depth, &row.labels)?;
            }
        }
    }
    Ok(set)
}

/// The checkpoint's name in its folder.
const CHECKPOINT_NAME: &str = "checkpoint.bin";

/// Where a run's checkpoint goes.
enum CheckpointAt {
    /// A local file: written beside, flushed to disk, renamed over ([`Checkpoint::save`]).
    File(PathBuf),
    /// An object of a store: one put, which is atomic by itself.
    Object(Store),
}

impl CheckpointAt {
    /// The checkpoint in the folder or store at `location` (a local folder is created).
    fn new(location: &str) -> Result<Self> {
        Ok(if is_url(location) {
            CheckpointAt::Object(Store::open(location)?)
        } else {
            std::fs::create_dir_all(location).with_context(|| location.to_owned())?;
            CheckpointAt::File(Path::new(location).join(CHECKPOINT_NAME))
        })
    }

    fn save(&self, c: &Checkpoint) -> handpose::forest::Result<()> {
        match self {
            CheckpointAt::File(p) => c.save(p),
            CheckpointAt::Object(store) => store
                .put(CHECKPOINT_NAME, c.to_bytes()?.into())
                .map_err(|e| handpose::forest::Error::Io {
                    path: store.display(CHECKPOINT_NAME),
                    source: std::io::Error::other(e),
                }),
        }
    }

    fn load(&self) -> Result<Checkpoint> {
        Ok(match self {
            CheckpointAt::File(p) => Checkpoint::load(p)?,
            CheckpointAt::Object(store) => Checkpoint::from_bytes(
                &store.get(CHECKPOINT_NAME)?,
                &store.display(CHECKPOINT_NAME),
            )?,
        })
    }
}

/// What the run trains, resumes and checkpoints, from the arguments.
struct RunPlan {
    trees: Option<Vec<usize>>,
    resume: Option<Checkpoint>,
    checkpoint: Option<Arc<CheckpointAt>>,
    stop_after_level: Option<usize>,
}

impl RunPlan {
    fn new(a: &Args) -> Result<Self> {
        let checkpoint = match &a.checkpoint {
            Some(d) => Some(Arc::new(CheckpointAt::new(d)?)),
            None => None,
        };
        let resume = match (&checkpoint, a.resume) {
            (Some(c), true) => Some(c.load()?),
            _ => None,
        };
        Ok(RunPlan {
            trees: a.tree.map(|t| vec![t]),
            resume,
            checkpoint,
            stop_after_level: a.stop_after_level,
        })
    }

    /// Writes the checkpoint (if `write`) and says whether to go on.
    fn after_level(
        at: Option<&CheckpointAt>,
        stop: Option<usize>,
        c: &Checkpoint,
        write: bool,
    ) -> handpose::forest::Result<bool> {
        if write && let Some(at) = at {
            at.save(c)?;
        }
        let level = c.current.as_ref().map_or(0, |st| st.level);
        Ok(stop.is_none_or(|l| level <= l))
    }
}

/// The timely workers the arguments ask for, if any; a bad hosts file fails here, before any
/// data is read.
fn cluster_config(a: &Args) -> Result<Option<Config>> {
    if a.workers.is_none() && a.processes.is_none() {
        return Ok(None);
    }
    let threads = a.workers.unwrap_or(1);
    let cluster = match a.processes {
        None => Cluster::Threads(threads),
        Some(n) => {
            let path = a.hosts.as_ref().context("--processes needs --hosts")?;
            let hosts = read_hosts(path)?;
            if hosts.len() != n {
                bail!(
                    "{}: {} hosts for --processes {n}",
                    path.display(),
                    hosts.len()
                );
            }
            Cluster::Processes {
                process: a.process.context("--processes needs --process")?,
                hosts,
                threads,
            }
        }
    };
    let mut config = Config::new(cluster);
    config.round_timeout = Duration::from_secs_f64(a.round_timeout);
    config.connect_timeout = Duration::from_secs_f64(a.connect_timeout);
    Ok(Some(config))
}

/// Trains on timely-dataflow: in-process workers or one process of a cluster. Returns the
/// forest on process 0, `None` elsewhere or when stopped.
fn train_timely(
    config: Config,
    params: &ValidForestParams,
    source: Source,
    description: String,
    plan: RunPlan,
) -> Result<Option<(Forest, TrainStats)>> {
    let workers = config.workers();
    let p = params.clone();
    let background = p.params().include_background;
    let source = Arc::new(source);
    let load = Arc::new(move |w: WorkerInfo| {
        let mut set = load_set(&p, &source, background, (w.index, w.peers))
            .map_err(|e| -> Box<dyn std::error::Error + Send + Sync> { format!("{e:#}").into() })?;
        set.describe(description.clone());
        Ok(set)
    });
    let t0 = Instant::now();
    let on_level = Arc::new(move |l: &LevelStats| {
        if l.nodes == 0 {
            return;
        }
        eprintln!(
            "tree {} level {:>2}: {} nodes, {:.2} G evals, {:.2} s, {:.2} MiB exchanged ({:.1} s in all)",
            l.tree,
            l.level,
            l.nodes,
            l.evaluations as f64 / 1e9,
            l.seconds,
            l.bytes as f64 / (1 << 20) as f64,
            t0.elapsed().as_secs_f64()
        );
    });
    let RunPlan {
        trees,
        resume,
        checkpoint,
        stop_after_level,
    } = plan;
    let after_level = Arc::new(move |c: &Checkpoint, leader: bool| {
        RunPlan::after_level(checkpoint.as_deref(), stop_after_level, c, leader)
    });
    println!("training on {workers} timely workers");
    let out = handpose_forest_timely::train(
        &config,
        load,
        Job {
            trees,
            resume,
            after_level: Some(after_level),
            on_level: Some(on_level),
        },
    )?;
    if !out.leader {
        println!("process done; process 0 writes the forest");
        return Ok(None);
    }
    Ok(out.trained)
}

/// Draws the forest's training progress on stderr: a bar per tree level on a terminal, one line
/// per level in a log (where a bar would not be drawn). Shared by `train` and `demo`.
pub struct LevelBars {
    // Replaced at each level's start; the training threads only read it to count.
    bar: RwLock<ProgressBar>,
}

/// Nothing drawn until the first level starts.
impl Default for LevelBars {
    fn default() -> Self {
        LevelBars {
            bar: RwLock::new(ProgressBar::hidden()),
        }
    }
}

impl LevelBars {
    /// Shows one report of [`Forest::train_set`]; pass `&|e| bars.report(e)` to it.
    pub fn report(&self, event: TrainProgress) {
        match event {
            TrainProgress::LevelStarted(l) => {
                let bar = ProgressBar::new(l.evaluations);
                bar.set_style(
                    ProgressStyle::with_template(
                        "{prefix} [{bar:40}] {percent:>3}% {human_pos}/{human_len} evals, \
                         {per_sec}, eta {eta}",
                    )
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
                );
                bar.set_prefix(format!(
                    "tree {} level {:>2} ({} nodes)",
                    l.tree, l.level, l.scored_nodes
                ));
                *self.bar.write().unwrap_or_else(|e| e.into_inner()) = bar;
            }
            TrainProgress::Evaluated(n) => {
                self.bar.read().unwrap_or_else(|e| e.into_inner()).inc(n);
            }
            TrainProgress::LevelFinished(done) => {
                self.bar
                    .read()
                    .unwrap_or_else(|e| e.into_inner())
                    .finish_and_clear();
                if !std::io::stderr().is_terminal() {
                    eprintln!("{done}");
                }
            }
            _ => {}
        }
    }
}

/// The frames a run trains and holds out.
pub struct Selection {
    /// Training frames (depth, labels), in training order.
    pub train: Vec<(PathBuf, PathBuf)>,
    /// Each training frame's sequence.
    pub train_sequences: Vec<String>,
    /// Held-out frames.
    pub test: Vec<(PathBuf, PathBuf)>,
    /// The description the forest records.
    pub description: String,
}

/// Finds the sequences under `data`, holds out whole ones (seeded shuffle), keeps at most
/// `max_frames` training frames spread evenly, and prints what it chose.
pub fn select(
    data: &[PathBuf],
    holdout: f64,
    seed: u64,
    max_frames: Option<usize>,
) -> Result<Selection> {
    let mut seqs = Vec::new();
    for d in data {
        seqs.extend(find_sequences(d)?);
    }
    if seqs.is_empty() {
        bail!("no sequences under {data:?}");
    }
    // Hold out whole sequences, chosen by a seeded shuffle.
    let (test_idx, train_idx) = hold_out(seqs.len(), holdout, seed);
    let held = test_idx.len();
    let mut train_files: Vec<(&(PathBuf, PathBuf), &str)> = train_idx
        .iter()
        .flat_map(|&i| {
            let s = &seqs[i];
            s.frames.iter().map(move |f| (f, s.name.as_str()))
        })
        .collect();
    if let Some(m) = max_frames
        && m < train_files.len()
    {
        let step = train_files.len() as f64 / m as f64;
        train_files = (0..m)
            .map(|k| train_files[(k as f64 * step) as usize])
            .collect();
    }
    let test_files: Vec<&(PathBuf, PathBuf)> =
        test_idx.iter().flat_map(|&i| &seqs[i].frames).collect();
    println!(
        "{} sequences: {} for training ({} frames), {} held out ({} frames): {}",
        seqs.len(),
        train_idx.len(),
        train_files.len(),
        held,
        test_files.len(),
        test_idx
            .iter()
            .map(|&i| seqs[i].name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let description = format!(
        "{} frames of {} ({} sequences held out), seed {}",
        train_files.len(),
        data.iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(" "),
        held,
        seed
    );
    Ok(Selection {
        train: train_files.iter().map(|(f, _)| (*f).clone()).collect(),
        train_sequences: train_files.iter().map(|(_, n)| n.to_string()).collect(),
        test: test_files.into_iter().cloned().collect(),
        description,
    })
}

/// Runs `train`.
pub fn run(a: Args) -> Result<()> {
    let mut params = match a.preset {
        Preset::Default => ForestParams::default(),
        Preset::Paper => ForestParams::paper(),
        Preset::Ci => ForestParams::ci(),
    }
    .with_seed(a.seed);
    if let Some(r) = a.rotations {
        params.rotations = r;
    }
    if let Some(b) = a.balance {
        params.balance = match b {
            Balance::Uniform => ClassBalance::Uniform,
            Balance::Sampling => ClassBalance::Sampling,
            Balance::Weighting => ClassBalance::Weighting,
        };
    }
    if let Some(n) = a.pixels_per_image {
        params.pixels_per_image = n;
    }
    if let Some(d) = a.max_depth {
        params.max_depth = d;
    }
    if let Some(t) = a.trees {
        params.trees = t;
    }
    if let Some(r) = a.radius {
        params.radius = r;
    }
    params.include_background = a.background;
    let manifest = match &a.manifest {
        Some(p) => {
            let (dir, name) = split_location(p);
            Some((p.clone(), Manifest::load(&Store::open(dir)?, name)?))
        }
        None => None,
    };
    if let Some((_, m)) = &manifest {
        params.seed = m.seed;
        params.include_background = m.background;
    }
    let params = params.check()?;
    let cluster = cluster_config(&a)?;

    let (source, test_files, description) = match &manifest {
        Some((path, m)) => {
            println!(
                "{}: {} frames in {} shards, seed {}",
                path,
                m.frames,
                m.shards.len(),
                m.seed
            );
            (
                Source::Shards(path.clone(), m.clone()),
                Vec::new(),
                m.description.clone(),
            )
        }
        None => {
            let sel = select(&a.data, a.holdout, a.seed, a.max_frames)?;
            (Source::Folders(sel.train), sel.test, sel.description)
        }
    };
    let train_frames = source.frames();

    let plan = RunPlan::new(&a)?;
    let (trained, secs) = if let Some(config) = cluster {
        let t1 = Instant::now();
        let trained = train_timely(config, &params, source, description, plan)?;
        (trained, t1.elapsed().as_secs_f64())
    } else {
        let t0 = Instant::now();
        let mut set = load_set(&params, &source, params.params().include_background, (0, 1))?;
        set.describe(description);
        println!(
            "read {} frames ({} images with rotated copies, {:.1} MiB stored) in {:.1} s",
            set.frames(),
            set.images(),
            set.bytes() as f64 / (1 << 20) as f64,
            t0.elapsed().as_secs_f64()
        );
        let t1 = Instant::now();
        let bars = LevelBars::default();
        let mut hook = |c: &Checkpoint| {
            RunPlan::after_level(plan.checkpoint.as_deref(), plan.stop_after_level, c, true)
        };
        let checkpoints = plan.checkpoint.is_some() || plan.stop_after_level.is_some();
        let run = TrainRun {
            trees: plan.trees.clone(),
            resume: plan.resume.clone(),
            after_level: if checkpoints { Some(&mut hook) } else { None },
        };
        let trained = Forest::train_with(&set, &mut LocalReduce, run, &|e| bars.report(e))?;
        (trained, t1.elapsed().as_secs_f64())
    };
    let Some((mut forest, stats)) = trained else {
        if let Some(l) = a.stop_after_level {
            println!("stopped after level {l}");
        }
        return Ok(());
    };
    if forest.num_classes() <= class_names(usize::MAX).len() {
        forest.header.class_names = class_names(forest.num_classes());
    }
    forest.save(&a.out)?;
    let threads = rayon::current_num_threads();
    println!(
        "trained {} trees in {secs:.1} s on {threads} threads: {} nodes ({:?} per tree, {:?} leaves), \
         {} samples per tree, {:.2} G feature evaluations ({:.0} M/s per thread)",
        forest.trees.len(),
        forest.num_nodes(),
        stats.nodes,
        stats.leaves,
        stats.samples.first().copied().unwrap_or(0),
        stats.feature_evaluations as f64 / 1e9,
        stats.feature_evaluations as f64 / secs / threads as f64 / 1e6
    );
    println!("wrote {}", a.out.display());

    if test_files.is_empty() {
        println!("no held-out sequences: no accuracy");
        return Ok(());
    }
    let t2 = Instant::now();
    let n = forest.num_classes();
    let mut conf = Confusion::new(n);
    for batch in test_files.chunks(256) {
        let results: Vec<Result<(LabelImage, LabelImage)>> = batch
            .par_iter()
            .map(|(d, l)| {
                let (depth, labels) = read_masked(d, l, a.background)?;
                Ok((labels, forest.label_frame(&depth)))
            })
            .collect();
        for r in results {
            let (truth, pred) = r?;
            conf.add(&truth, &pred);
        }
    }
    let pixels = conf.pixels() as usize;
    let label_secs = t2.elapsed().as_secs_f64();
    println!(
        "held out: {} frames, {pixels} pixels labelled in {label_secs:.1} s ({:.2} µs/pixel on {threads} threads)",
        test_files.len(),
        label_secs * 1e6 / pixels.max(1) as f64
    );
    println!(
        "per-pixel accuracy: {:.1} % overall, {:.1} % mean over bones",
        100.0 * conf.overall(),
        100.0 * conf.balanced()
    );
    let names = &forest.header.class_names;
    println!("per bone (recall, share of held-out pixels):");
    for t in 0..n {
        println!(
            "  {:>2} {:<16} {:5.1} %  ({:4.1} % of pixels)",
            t,
            names.get(t).map(String::as_str).unwrap_or("?"),
            100.0 * conf.recall(t),
            100.0 * conf.row(t) as f64 / pixels.max(1) as f64
        );
    }
    // Confusion between parts (fingers): rows truth, columns prediction, % of the row.
    let parts = conf.parts();
    println!(
        "confusion between parts (% of the true part's pixels; rows truth, columns predicted):"
    );
    println!(
        "  {:<8} {}",
        "",
        PARTS.iter().map(|p| format!("{p:>8}")).collect::<String>()
    );
    for (r, name) in PARTS.iter().enumerate() {
        let total: u64 = parts[r].iter().sum();
        println!(
            "  {name:<8} {}",
            (0..PARTS.len())
                .map(|c| format!("{:>8.1}", 100.0 * parts[r][c] as f64 / total.max(1) as f64))
                .collect::<String>()
        );
    }
    let neighbours = [(2, 3), (3, 4), (4, 5), (5, 6)];
    for (x, y) in neighbours {
        let tx: u64 = parts[x].iter().sum();
        let ty: u64 = parts[y].iter().sum();
        println!(
            "  {} -> {}: {:.1} %, {} -> {}: {:.1} %",
            PARTS[x],
            PARTS[y],
            100.0 * parts[x][y] as f64 / tx.max(1) as f64,
            PARTS[y],
            PARTS[x],
            100.0 * parts[y][x] as f64 / ty.max(1) as f64
        );
    }
    if let Some(path) = &a.report {
        let report = serde_json::json!({
            "preset": format!("{:?}", a.preset),
            "params": forest.header.params,
            "train_frames": train_frames,
            "test_frames": test_files.len(),
            "train_seconds": secs,
            "threads": threads,
            "nodes": forest.num_nodes(),
            "feature_evaluations": stats.feature_evaluations,
            "overall_accuracy": conf.overall(),
            "mean_bone_accuracy": conf.balanced(),
            "per_bone_accuracy": (0..n).map(|t| conf.recall(t)).collect::<Vec<_>>(),
            "part_confusion": parts,
            "confusion": conf.counts(),
        });
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| path.display().to_string())?;
    }
    Ok(())
}
