//! Labelled datasets in the ICVL layout (`Depth/<seq>/image_NNNN.png` beside
//! `Labels/<seq>/image_NNNN.png`, as `cargo xtask synth` writes them): finding their
//! sequences, reading a frame masked to the hand, and holding out whole sequences.

use crate::masking::mask_to_hand;
use crate::{Error, Result};
use handpose_depth::io::{read_depth_png, read_label_png};
use handpose_depth::{DepthFrame, Intrinsics, LabelImage};
use std::path::{Path, PathBuf};

/// One sequence: its name and its depth and label files, in frame order.
#[derive(Clone, Debug, PartialEq)]
pub struct Sequence {
    /// `DIR:SEQ`.
    pub name: String,
    /// `(depth, labels)` file pairs.
    pub frames: Vec<(PathBuf, PathBuf)>,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_owned(),
        source,
    }
}

/// The sequences under `dir`, by name; each depth frame must have its label image.
pub fn find_sequences(dir: &Path) -> Result<Vec<Sequence>> {
    let depth_root = dir.join("Depth");
    let label_root = dir.join("Labels");
    if !depth_root.is_dir() {
        return Err(Error::Dataset {
            path: dir.to_owned(),
            message: "expected a Depth/ folder".into(),
        });
    }
    let mut names: Vec<String> = std::fs::read_dir(&depth_root)
        .map_err(io(&depth_root))?
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut out = Vec::new();
    for name in names {
        let seq_dir = depth_root.join(&name);
        let mut files: Vec<PathBuf> = std::fs::read_dir(&seq_dir)
            .map_err(io(&seq_dir))?
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "png"))
            .collect();
        files.sort();
        let mut frames = Vec::with_capacity(files.len());
        for f in files {
            let l = label_root
                .join(&name)
                .join(f.file_name().unwrap_or_default());
            if !l.exists() {
                return Err(Error::Dataset {
                    path: f,
                    message: format!("no label image {}", l.display()),
                });
            }
            frames.push((f, l));
        }
        if !frames.is_empty() {
            out.push(Sequence {
                name: format!("{}:{name}", dir.display()),
                frames,
            });
        }
    }
    Ok(out)
}

/// Reads a frame (ICVL's camera) and keeps only the depth of hand pixels (labels 0..=16, or
/// 0..=17 with `background`), as the segmentation would.
pub fn read_masked(
    depth: &Path,
    labels: &Path,
    background: bool,
) -> Result<(DepthFrame, LabelImage)> {
    let mut d = read_depth_png(depth, &Intrinsics::ICVL)?;
    let l = read_label_png(labels)?;
    if (d.width(), d.height()) != (l.width(), l.height()) {
        return Err(Error::Dataset {
            path: depth.to_owned(),
            message: format!(
                "{}x{} but its labels {} are {}x{}",
                d.width(),
                d.height(),
                labels.display(),
                l.width(),
                l.height()
            ),
        });
    }
    mask_to_hand(&mut d, &l, background);
    Ok((d, l))
}

/// Splits `sequences` sequences into held-out and training indices: a `fraction` of them
/// (at least one and at most all but one, when there are two or more and `fraction > 0`),
/// chosen by a shuffle seeded with `seed`.
pub fn hold_out(sequences: usize, fraction: f64, seed: u64) -> (Vec<usize>, Vec<usize>) {
    let mut order: Vec<usize> = (0..sequences).collect();
    handpose_depth::seed::shuffle(&mut order, seed ^ 0x5eed);
    let held = if fraction > 0.0 && sequences > 1 {
        ((fraction * sequences as f64).round() as usize).clamp(1, sequences - 1)
    } else {
        0
    };
    let train = order.split_off(held);
    (order, train)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hold_out_keeps_at_least_one_sequence_on_each_side() {
        let (test, train) = hold_out(8, 0.2, 0);
        assert_eq!((test.len(), train.len()), (2, 6));
        // The seed-0 order of 8 is [7, 3, 2, 0, 5, 4, 1, 6] (pinned in handpose_depth::seed).
        assert_eq!(test, [7, 3]);
        assert_eq!(hold_out(2, 0.01, 3).0.len(), 1);
        assert_eq!(hold_out(2, 0.99, 3).1.len(), 1);
        assert_eq!(hold_out(1, 0.5, 3), (vec![], vec![0]));
        assert_eq!(hold_out(5, 0.0, 3).0.len(), 0);
    }

    #[test]
    fn a_folder_without_depth_is_a_typed_error() {
        let dir = std::env::temp_dir();
        assert!(matches!(
            find_sequences(&dir.join("handpose-no-such-dataset")),
            Err(Error::Dataset { .. })
        ));
    }
}
