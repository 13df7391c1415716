//! `cargo xtask faults`: the tracker under faults (issue 16, item 3): each of the standard
//! faults put into synthetic sequences, with the frames to re-acquire the hand and the error
//! after recovery against each sequence's fault-free twin. The figures of docs/reliability.md.

use crate::cli::MethodArg;
use anyhow::{Context, Result, bail};
use handpose::forest::Forest;
use handpose_experiment::faults::{FaultOutcome, fault_config, run_fault, standard_faults};
use handpose_experiment::{ExperimentSpec, TrackerSetup};
use std::path::PathBuf;

/// Arguments of `faults`.
#[derive(clap::Args)]
pub struct Args {
    /// The forest; without it the `ci` forest is trained first (about half a minute), except
    /// for `--method oracle`, which needs none.
    #[arg(long)]
    pub forest: Option<PathBuf>,
    /// The estimator; `oracle` labels from the renderer (the fit and segmentation alone).
    #[arg(long, value_enum, default_value = "refined")]
    pub method: MethodArg,
    /// Sequences per fault.
    #[arg(long, default_value_t = 10)]
    pub sequences: usize,
    /// Seed of the sequences (hands, motions, backgrounds).
    #[arg(long, default_value_t = 30_000)]
    pub seed: u64,
}

/// Runs `faults`.
pub fn run(args: Args) -> Result<()> {
    if args.sequences == 0 {
        bail!("--sequences 0: expected at least one");
    }
    let (method, oracle) = args.method.estimator();
    let forest = match &args.forest {
        Some(p) => Forest::load(p).with_context(|| format!("loading {}", p.display()))?,
        // The oracle never asks the forest; the setup needs one all the same.
        None if oracle => handpose_experiment::tiny_forest()?,
        None => {
            eprintln!("training the ci forest (pass --forest to skip)");
            ExperimentSpec::ci().train_forest()?
        }
    };
    let setup = TrackerSetup {
        oracle,
        ..TrackerSetup::new(forest)
    };
    let specs = standard_faults();
    let config = fault_config(args.seed, args.sequences, &specs)?;
    println!(
        "| fault | sequences | frames out of view reported as a hand | during the fault: frames without a hand, error (mm) | frames to re-acquire: median, max, not back | error after (mm) | twin's (mm) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for spec in specs {
        let outcomes: Vec<FaultOutcome> = (0..args.sequences)
            .map(|s| run_fault(&setup, method, &config, s, spec))
            .collect::<Result<_, _>>()?;
        let mut back: Vec<usize> = outcomes
            .iter()
            .filter_map(|o| o.frames_to_reacquire)
            .collect();
        back.sort_unstable();
        let not_back = outcomes.len() - back.len();
        let n = outcomes.len() as f64;
        let absent: usize = outcomes.iter().map(|o| o.absent).sum();
        let found: usize = outcomes.iter().map(|o| o.absent_but_found).sum();
        let found = if absent > 0 {
            format!("{found} of {absent}")
        } else {
            "-".into()
        };
        let during: usize = outcomes.iter().map(|o| o.during).sum();
        let during = if during > 0 {
            let no_hand: usize = outcomes.iter().map(|o| o.during_no_hand).sum();
            let error = outcomes
                .iter()
                .map(|o| o.during_error_mm.unwrap_or(0.0) * o.during as f64)
                .sum::<f64>()
                / during as f64;
            format!("{no_hand} of {during}, {error:.1}")
        } else {
            "-".into()
        };
        println!(
            "| {} | {} | {found} | {during} | {}, {}, {not_back} | {:.2} | {:.2} |",
            spec.fault.name(),
            outcomes.len(),
            back.get(back.len() / 2)
                .map_or("-".into(), |m| m.to_string()),
            back.last().map_or("-".into(), |m| m.to_string()),
            outcomes.iter().map(|o| o.error_after_mm).sum::<f64>() / n,
            outcomes.iter().map(|o| o.twin_after_mm).sum::<f64>() / n,
        );
    }
    Ok(())
}
