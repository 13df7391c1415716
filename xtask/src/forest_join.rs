//! `cargo xtask forest-join`: one forest from forests of single trees (`train --tree I`, run
//! as separate jobs: deploy/), in the order given.

use anyhow::{Context, Result, bail};
use handpose::forest::Forest;
use std::path::PathBuf;

/// Arguments of `forest-join`.
#[derive(clap::Args)]
pub struct Args {
    /// The forests to join, in tree order (tree 0's first).
    #[arg(num_args = 1.., required = true)]
    pub forests: Vec<PathBuf>,
    /// Where to write the joined forest.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `forest-join`.
pub fn run(a: Args) -> Result<()> {
    let mut joined: Option<Forest> = None;
    for path in &a.forests {
        let f = Forest::load(path).with_context(|| format!("joining {}", path.display()))?;
        match &mut joined {
            None => joined = Some(f),
            Some(j) => {
                // Everything but the trees and their sample counts must be the same run's.
                let mut h = f.header.clone();
                h.data.samples_per_tree = j.header.data.samples_per_tree.clone();
                if h != j.header {
                    bail!(
                        "{}: trained with other parameters or data than {}",
                        path.display(),
                        a.forests[0].display()
                    );
                }
                j.header
                    .data
                    .samples_per_tree
                    .extend(f.header.data.samples_per_tree);
                j.trees.extend(f.trees);
            }
        }
    }
    let joined = joined.context("no forests to join")?;
    if joined.trees.len() != joined.header.params.trees {
        eprintln!(
            "note: {} trees joined, the parameters name {}",
            joined.trees.len(),
            joined.header.params.trees
        );
    }
    joined.save(&a.out)?;
    println!(
        "joined {} trees into {}",
        joined.trees.len(),
        a.out.display()
    );
    Ok(())
}
