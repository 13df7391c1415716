//! `cargo xtask shard`: writes the training frames `train` would read from ICVL-layout folders
//! as Parquet shards with a manifest, for `train --manifest` (crates/handpose-shards).

use crate::train::select;
use anyhow::Result;
use handpose::depth::{DepthFrame, LabelImage};
use handpose_experiment::icvl_layout::read_masked;
use handpose_shards::{Row, Store, write_shards};
use rayon::prelude::*;
use std::path::PathBuf;

/// Arguments of `shard`.
#[derive(clap::Args)]
pub struct Args {
    /// Dataset folders (each with `Depth/<seq>/` and `Labels/<seq>/`).
    #[arg(long, num_args = 1.., required = true)]
    pub data: Vec<PathBuf>,
    /// Output folder (created): `shard-NNNNN.parquet` and `manifest.json`. A path, or a URL
    /// (`s3://bucket/run`, `gs://…`, `az://…`) when xtask is built with `--features cloud`.
    #[arg(long)]
    pub out: String,
    /// Number of shards; frame k goes to shard k mod N.
    #[arg(long, default_value_t = 4)]
    pub shards: usize,
    /// Fraction of the sequences held out (not written), as `train --holdout`.
    #[arg(long, default_value_t = 0.2)]
    pub holdout: f64,
    /// Seed of the hold-out choice and of training, recorded in the manifest.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// At most this many training frames, as `train --max-frames`.
    #[arg(long)]
    pub max_frames: Option<usize>,
    /// Keep the background's depth (for training the background label).
    #[arg(long)]
    pub background: bool,
}

/// Runs `shard`.
pub fn run(a: Args) -> Result<()> {
    let sel = select(&a.data, a.holdout, a.seed, a.max_frames)?;
    // Read in batches, in order, so that memory holds one batch of full-size frames.
    let mut rows: Vec<handpose_shards::Result<Row>> = Vec::new();
    let mut read = 0usize;
    let mut batches = sel.train.chunks(256).zip(sel.train_sequences.chunks(256));
    let mut failed: Option<anyhow::Error> = None;
    let frames = std::iter::from_fn(|| {
        if rows.is_empty() {
            let (files, names) = batches.next()?;
            let got: Result<Vec<(DepthFrame, LabelImage)>, _> = files
                .par_iter()
                .map(|(d, l)| read_masked(d, l, a.background))
                .collect();
            match got {
                Ok(got) => {
                    rows = got
                        .into_iter()
                        .zip(names)
                        .rev()
                        .map(|((depth, labels), seq)| {
                            Ok(Row {
                                id: 0,
                                sequence: seq.clone(),
                                depth,
                                labels,
                            })
                        })
                        .collect();
                }
                Err(e) => {
                    failed = Some(e.into());
                    return None;
                }
            }
        }
        read += 1;
        rows.pop()
    });
    let store = Store::create(&a.out)?;
    let m = write_shards(
        &store,
        a.shards,
        a.seed,
        &sel.description,
        a.background,
        frames,
    )?;
    if let Some(e) = failed {
        return Err(e);
    }
    println!(
        "wrote {} frames in {} shards to {} ({})",
        m.frames,
        m.shards.len(),
        a.out,
        m.shards
            .iter()
            .map(|s| s.rows.to_string())
            .collect::<Vec<_>>()
            .join(" + ")
    );
    Ok(())
}
