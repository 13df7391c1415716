//! `cargo xtask eval`: runs the tracker over a labelled ICVL-layout sequence, writes its
//! predictions in the benchmark's format and scores them as `score` does; optionally writes a
//! markdown report with the figures, our methods beside the published ICVL results.

use crate::cli::MethodArg;
use anyhow::{Context, Result, bail};
use handpose::experiment::RunStats;
use handpose_depth::labels::{JointFrame, write_joint_file};
use handpose_depth::{Dataset, IcvlSequence, Intrinsics};
use handpose_eval::{FrameRange, JointFormat, JointSequence, Scored, plot, score_sequences};
use handpose_forest::Forest;
use handpose_model::HandModel;
use handpose_synth::dataset::Manifest;
use handpose_track::{Method, Tracker, TrackerParams};
use indicatif::{ProgressBar, ProgressStyle};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// Arguments of `eval`.
#[derive(clap::Args)]
pub struct Args {
    /// The benchmark whose joints the tracker reports (ICVL's 16 for now).
    #[arg(long, default_value = "icvl")]
    pub dataset: Dataset,
    /// The labels file (`name u v d x16` a line); names resolve against its folder or `Depth/`.
    #[arg(long)]
    pub labels: PathBuf,
    /// The trained forest (`cargo xtask train`).
    #[arg(long)]
    pub forest: PathBuf,
    /// The estimators to run, each over the whole sequence.
    #[arg(long, value_enum, num_args = 1.., default_value = "combined")]
    pub method: Vec<MethodArg>,
    /// Frames to run, 0-based: A..B, A..=B, A.. or ..B.
    #[arg(long)]
    pub frames: Option<FrameRange>,
    /// Camera intrinsics as `fx,fy,cx,cy` (default: the dataset's; synthetic sets read
    /// `manifest.json` beside the labels file when it exists).
    #[arg(long)]
    pub intrinsics: Option<String>,
    /// Print one JSON object per method (the `score` keys plus fps and tracker counts).
    #[arg(long)]
    pub json: bool,
    /// Write a markdown report with figures into this folder.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Write the predictions here (benchmark format, one line per frame with its image name).
    /// With several methods, the method's name is added before the extension.
    #[arg(long)]
    pub pred_out: Option<PathBuf>,
    /// Published ICVL results to set beside ours in the report.
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/data/icvl/results"))]
    pub published: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// What the tracker did over a run.
struct Stats {
    /// Frames per second of `Tracker::track` alone (no file reading), one thread.
    fps: f64,
    /// Mean ms per frame in segmentation, forest and fit.
    ms_per_stage: [f64; 3],
    no_hand: usize,
    initialisations: usize,
    final_scale: f32,
}

/// One method's run: its score and what the tracker did.
struct Run {
    method: Method,
    scored: Scored,
    stats: Stats,
    pred_file: Option<PathBuf>,
}

/// Runs `eval`.
pub fn run(args: Args) -> Result<()> {
    if args.dataset != Dataset::Icvl {
        bail!(
            "eval: the tracker reports ICVL's 16 joints; --dataset {} is not supported yet",
            args.dataset
        );
    }
    let intrinsics = intrinsics_for(&args)?;
    let seq = IcvlSequence::open(&args.labels)
        .with_context(|| format!("opening {}", args.labels.display()))?
        .with_intrinsics(intrinsics);
    let range = args
        .frames
        .unwrap_or(FrameRange::ALL)
        .resolve(seq.len())
        .context("--frames")?;
    // Every frame must exist before minutes of tracking start: a missing one is named now.
    for i in range.clone() {
        seq.resolve(i)
            .with_context(|| format!("frame {i} of {}", args.labels.display()))?;
    }
    let forest = Arc::new(
        Forest::load(&args.forest).with_context(|| format!("loading {}", args.forest.display()))?,
    );
    let entries: Vec<JointFrame> = seq.entries()[range.clone()].to_vec();
    let gt =
        JointSequence::from_frames(&args.labels, entries.clone(), &intrinsics, JointFormat::Uvd);
    // The tracker alone is timed on one thread, as the fps asks.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let mut runs = Vec::new();
    for &m in &args.method {
        let method: Method = m.into();
        let (predictions, stats) =
            pool.install(|| track(&args, &seq, range.clone(), forest.clone(), method))?;
        let pred_file = match &args.pred_out {
            Some(p) => {
                let path = if args.method.len() > 1 {
                    with_suffix(p, method.name())
                } else {
                    p.clone()
                };
                if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
                    std::fs::create_dir_all(parent)
                        .with_context(|| format!("creating {}", parent.display()))?;
                }
                write_joint_file(&path, &predictions)
                    .with_context(|| format!("writing {}", path.display()))?;
                Some(path)
            }
            None => None,
        };
        let name = format!("ours ({})", method.name());
        let pred_path = pred_file.clone().unwrap_or_else(|| PathBuf::from(&name));
        let pred =
            JointSequence::from_frames(pred_path, predictions, &intrinsics, JointFormat::Uvd);
        let mut scored = score_sequences(args.dataset, &gt, &pred, FrameRange::ALL, &name)?;
        // Frame numbers in the summary refer to the labels file.
        scored.summary.first_frame = range.start;
        scored.summary.worst_frame.0 += range.start;
        runs.push(Run {
            method,
            scored,
            stats,
            pred_file,
        });
    }
    for r in &runs {
        let st = &r.stats;
        if args.json {
            let mut v = serde_json::to_value(&r.scored.summary)?;
            let o = v.as_object_mut().expect("a summary is an object");
            o.insert("method".into(), r.method.name().into());
            o.insert("fps".into(), st.fps.into());
            o.insert(
                "ms_per_stage".into(),
                serde_json::json!({
                    "segmentation": st.ms_per_stage[0],
                    "forest": st.ms_per_stage[1],
                    "fit": st.ms_per_stage[2],
                }),
            );
            o.insert("no_hand_frames".into(), st.no_hand.into());
            o.insert("initialisations".into(), st.initialisations.into());
            o.insert("final_scale".into(), (st.final_scale as f64).into());
            if let Some(p) = &r.pred_file {
                o.insert("predictions".into(), p.display().to_string().into());
            }
            println!("{}", serde_json::to_string(&v)?);
        } else {
            let s = &r.scored.summary;
            println!(
                "{}: {} frames, mean {:.2} mm, {:.1} % of frames with worst joint within 40 mm, \
                 {:.1} fps (one thread), {} no-hand, {} (re)initialisations",
                s.name,
                s.frames,
                s.mean_error_mm,
                100.0 * s.frames_within_40mm,
                st.fps,
                st.no_hand,
                st.initialisations
            );
        }
    }
    if let Some(dir) = &args.report {
        let file = write_report(dir, &args, &gt, range.start, &runs)?;
        eprintln!("report: {}", file.display());
    }
    Ok(())
}

/// The intrinsics: `--intrinsics`, else a synthetic set's manifest, else the dataset's.
fn intrinsics_for(args: &Args) -> Result<Intrinsics> {
    if let Some(s) = &args.intrinsics {
        let v: Vec<f32> = s
            .split(',')
            .map(|t| t.trim().parse::<f32>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("--intrinsics {s:?}: expected fx,fy,cx,cy"))?;
        let [fx, fy, cx, cy] = v[..] else {
            bail!("--intrinsics {s:?}: expected four numbers fx,fy,cx,cy");
        };
        return Ok(Intrinsics {
            fx,
            fy,
            cx,
            cy,
            ..args.dataset.intrinsics()
        });
    }
    let manifest = args
        .labels
        .parent()
        .unwrap_or(Path::new("."))
        .join("manifest.json");
    if manifest.is_file() {
        let text = std::fs::read_to_string(&manifest)
            .with_context(|| format!("reading {}", manifest.display()))?;
        let m: Manifest = serde_json::from_str(&text).with_context(|| {
            format!(
                "{} is not a synthetic dataset's manifest",
                manifest.display()
            )
        })?;
        return Ok(m.intrinsics);
    }
    Ok(args.dataset.intrinsics())
}

fn with_suffix(p: &Path, suffix: &str) -> PathBuf {
    let stem = p
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match p.extension() {
        Some(e) => format!("{stem}-{suffix}.{}", e.to_string_lossy()),
        None => format!("{stem}-{suffix}"),
    };
    p.with_file_name(name)
}

/// Tracks frames `range` with `method`; returns the predictions (named as the labels file
/// names them) and the run's counts.
fn track(
    args: &Args,
    seq: &IcvlSequence,
    range: std::ops::Range<usize>,
    forest: Arc<Forest>,
    method: Method,
) -> Result<(Vec<JointFrame>, Stats)> {
    let params = TrackerParams::default().with_method(method).check()?;
    let mut tracker = Tracker::new(forest, HandModel::mean(), params)?;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(range.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{prefix:>14} [{bar:40}] {pos}/{len} {per_sec} eta {eta}")?
            .progress_chars("=> "),
    );
    bar.set_prefix(method.name());
    let mut predictions = Vec::with_capacity(range.len());
    let mut run = RunStats::default();
    for i in range.clone() {
        let lf = seq.load(i).with_context(|| format!("frame {i}"))?;
        let t = Instant::now();
        let hand = tracker
            .track(&lf.frame)
            .with_context(|| format!("tracking frame {i}"))?;
        run.add(t.elapsed(), &hand);
        predictions.push(JointFrame {
            name: seq.entries()[i].name.clone(),
            joints: hand.joints_uvd.to_vec(),
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    let stats = Stats {
        fps: run.fps(),
        ms_per_stage: run.ms_per_stage(),
        no_hand: run.no_hand_frames(),
        initialisations: run.initialisations(),
        final_scale: tracker.scale(),
    };
    Ok((predictions, stats))
}

/// The published ICVL result files and the names the literature gives their methods.
const PUBLISHED: [(&str, &str); 17] = [
    ("LRF (CVPR14)", "CVPR14_LRF_Results.txt"),
    ("DeepPrior", "CVWW15_ICVL_Prior.txt"),
    ("DeepPrior-Refine", "CVWW15_ICVL_Prior-Refinement.txt"),
    ("DeepModel", "IJCAI16_ICVL_DeepModel.txt"),
    ("Guo baseline", "ICIP17_ICVL_Guo_Basic.txt"),
    ("REN 4x6x6", "ICIP17_ICVL_REN_4x6x6.txt"),
    ("REN 9x6x6", "JVCI18_ICVL_REN_9x6x6.txt"),
    ("DenseReg", "CVPR18_ICVL_denseReg.txt"),
    ("SHPR-Net", "Access18_ICVL_SHPR_Net.txt"),
    ("Hand PointNet", "CVPR18_ICVL_HandPointNet.txt"),
    ("Pose-REN", "NEUCOM18_ICVL_Pose_REN.txt"),
    ("CrossInfoNet", "CVPR19_ICVL_CrossInfoNet.txt"),
    ("A2J", "A2J_icvl_646_epoch12_UVD.txt"),
    ("Point-to-Point", "ECCV18_ICVL_Point-to-Point.txt"),
    ("V2V-PoseNet", "CVPR18_ICVL_V2V_PoseNet.txt"),
    ("SRNet", "TMM21_ICVL_SRNet.txt"),
    ("TriHorn-Net", "ArXiv_ICVL_TriHorn_Net.txt"),
];

/// ICVL test sequence 1 has 702 frames; the published files list sequence 2 after it.
const ICVL_SEQ1_FRAMES: usize = 702;

/// Where the labels file's frames sit in the published files (`test_seq_1/…` from 0,
/// `test_seq_2/…` from 702), or `None` if it is not an ICVL test sequence.
fn icvl_test_offset(gt: &JointSequence) -> Option<usize> {
    let first = gt.names.first()?.as_deref()?.replace('\\', "/");
    let base = |n: &str| first.contains(&format!("test_seq_{n}/"));
    if base("1") {
        Some(0)
    } else if base("2") {
        Some(ICVL_SEQ1_FRAMES)
    } else {
        None
    }
}

/// Scores the published results on the same frames as ours (those that cover them).
fn published_beside(args: &Args, gt: &JointSequence, first_frame: usize) -> Vec<Scored> {
    let Some(offset) = icvl_test_offset(gt) else {
        return Vec::new();
    };
    let start = offset + first_frame;
    let frames = FrameRange {
        start,
        end: Some(start + gt.len()),
    };
    PUBLISHED
        .iter()
        .filter_map(|(name, file)| {
            let path = args.published.join(file);
            let pred = JointSequence::read(&path, Dataset::Icvl, JointFormat::Uvd).ok()?;
            score_sequences(Dataset::Icvl, gt, &pred, frames, name).ok()
        })
        .collect()
}

/// Writes `report.md` and its figures into `dir`; returns the report's path.
fn write_report(
    dir: &Path,
    args: &Args,
    gt: &JointSequence,
    first_frame: usize,
    runs: &[Run],
) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let published = published_beside(args, gt, first_frame);
    let mut all: Vec<Scored> = runs.iter().map(|r| r.scored.clone()).collect();
    all.extend(published.iter().cloned());
    let figures = plot::write_figures(dir, "eval-", args.dataset, &all)?;
    // The per-frame figure with every published method shows only averages; ours alone keeps
    // the per-frame series (the paper's Fig. 4).
    let ours_figs = if published.is_empty() {
        Vec::new()
    } else {
        let ours_only: Vec<Scored> = runs.iter().map(|r| r.scored.clone()).collect();
        plot::write_figures(dir, "eval-ours-", args.dataset, &ours_only)?
    };
    let mut md = String::new();
    let frames = gt.len();
    writeln!(md, "# Evaluation report\n")?;
    writeln!(
        md,
        "- labels: `{}` ({frames} frames from {first_frame})",
        args.labels.display()
    )?;
    writeln!(md, "- forest: `{}`", args.forest.display())?;
    writeln!(
        md,
        "- dataset protocol: {} (joints back-projected with its intrinsics, \
        errors in mm; a frame counts within D when its worst joint is)\n",
        args.dataset
    )?;
    writeln!(
        md,
        "| method | frames | mean (mm) | worst joint ≤ 40 mm | mean ≤ 40 mm | \
        joints ≤ 40 mm | fps (1 thread) | ms seg / forest / fit | no hand | (re)inits |"
    )?;
    writeln!(md, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")?;
    let row = |md: &mut String, s: &handpose_eval::Summary, extra: &str| {
        writeln!(
            md,
            "| {} | {} | {:.2} | {:.1} % | {:.1} % | {:.1} % | {extra} |",
            s.name,
            s.frames,
            s.mean_error_mm,
            100.0 * s.frames_within_40mm,
            100.0 * s.frames_mean_within_40mm,
            100.0 * s.joints_within_40mm
        )
    };
    for r in runs {
        let st = &r.stats;
        let extra = format!(
            "{:.1} | {:.1} / {:.1} / {:.1} | {} | {}",
            st.fps,
            st.ms_per_stage[0],
            st.ms_per_stage[1],
            st.ms_per_stage[2],
            st.no_hand,
            st.initialisations
        );
        row(&mut md, &r.scored.summary, &extra)?;
    }
    for p in &published {
        row(&mut md, &p.summary, " | | | ")?;
    }
    if !published.is_empty() {
        writeln!(
            md,
            "\nPublished rows: the authors' released predictions on the same frames \
            (`{}`), scored here by the same code.",
            args.published.display()
        )?;
    }
    writeln!(md, "\n## Figures\n")?;
    let mut sections = vec![
        (
            "Fraction of frames whose worst joint is within D",
            "eval-success",
        ),
        ("Mean error per joint", "eval-joints"),
        (
            "Per-frame mean error and its cumulative moving average",
            "eval-frames",
        ),
    ];
    if !ours_figs.is_empty() {
        sections.push(("Ours alone: per-frame mean error", "eval-ours-frames"));
    }
    for (title, stem) in sections {
        writeln!(md, "### {title}\n\n![{title}]({stem}.png)\n")?;
    }
    writeln!(md, "## Per-joint mean error (mm)\n")?;
    let names = handpose_eval::joint_names(args.dataset);
    write!(md, "| joint |")?;
    for r in runs {
        write!(md, " {} |", r.scored.summary.name)?;
    }
    writeln!(md, "\n|---|{}", "---:|".repeat(runs.len()))?;
    for (j, n) in names.iter().enumerate() {
        write!(md, "| {n} |")?;
        for r in runs {
            write!(md, " {:.2} |", r.scored.summary.per_joint_mean_mm[j])?;
        }
        writeln!(md)?;
    }
    let files: Vec<String> = figures
        .iter()
        .chain(&ours_figs)
        .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    writeln!(md, "\nFiles: {}", files.join(", "))?;
    let path = dir.join("report.md");
    std::fs::write(&path, md).with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn named(first: &str) -> JointSequence {
        let frames = vec![JointFrame {
            name: Some(first.to_owned()),
            joints: vec![nalgebra::Point3::new(160.0, 120.0, 300.0); 16],
        }];
        JointSequence::from_frames("gt.txt", frames, &Intrinsics::ICVL, JointFormat::Uvd)
    }

    #[test]
    fn icvl_test_sequences_are_found_by_their_image_names() {
        assert_eq!(
            icvl_test_offset(&named("test_seq_1/image_0000.png")),
            Some(0)
        );
        assert_eq!(
            icvl_test_offset(&named("Depth\\test_seq_2\\image_0003.png")),
            Some(702)
        );
        assert_eq!(icvl_test_offset(&named("synth_000/image_0000.png")), None);
    }

    #[test]
    fn several_methods_get_one_prediction_file_each() {
        let p = Path::new("out/pred.txt");
        assert_eq!(
            with_suffix(p, "combined"),
            PathBuf::from("out/pred-combined.txt")
        );
        assert_eq!(
            with_suffix(Path::new("pred"), "model-only"),
            PathBuf::from("pred-model-only")
        );
    }

    #[test]
    fn published_results_line_up_with_sequence_two_frames() {
        // The first two frames of test sequence 2 (lines 703-704 of the combined ground truth):
        // V2V-PoseNet's errors there must equal what `score` computes on the same lines.
        let data = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/data/icvl");
        let all = Path::new(data).join("groundtruth/icvl_test_groundtruth_label.txt");
        let all = JointSequence::read(all, Dataset::Icvl, JointFormat::Uvd).unwrap();
        let seq2 = Path::new(data).join("groundtruth/test_seq_2.txt");
        let mut gt = JointSequence::read(seq2, Dataset::Icvl, JointFormat::Uvd).unwrap();
        gt.names.truncate(2);
        gt.xyz.truncate(2);
        let args = Args {
            dataset: Dataset::Icvl,
            labels: PathBuf::new(),
            forest: PathBuf::new(),
            method: vec![],
            frames: None,
            intrinsics: None,
            json: false,
            report: None,
            pred_out: None,
            published: Path::new(data).join("results"),
            quiet: true,
        };
        let published = published_beside(&args, &gt, 0);
        assert_eq!(
            published.len(),
            15,
            "the two sequence-1-only files are left out"
        );
        let v2v = published
            .iter()
            .find(|s| s.summary.name == "V2V-PoseNet")
            .unwrap();
        let file = Path::new(data).join("results/CVPR18_ICVL_V2V_PoseNet.txt");
        let pred = JointSequence::read(file, Dataset::Icvl, JointFormat::Uvd).unwrap();
        let r = FrameRange {
            start: 702,
            end: Some(704),
        };
        let direct = score_sequences(Dataset::Icvl, &all, &pred, r, "v").unwrap();
        assert_eq!(v2v.errors, direct.errors);
    }
}
