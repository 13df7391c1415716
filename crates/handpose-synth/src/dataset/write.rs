//! Writing a dataset in the ICVL layout, with its manifest.

use super::{FrameMaker, SynthParams, ValidSynthParams, plan_sequence};
use crate::{Error, Result};
use handpose_depth::Intrinsics;
use handpose_depth::labels::{JointFrame, write_joint_file};
use handpose_model::HandDimensions;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What `manifest.json` records about one sequence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SequenceRecord {
    /// Name and folder.
    pub name: String,
    /// Number of frames.
    pub frames: usize,
    /// The hand's dimensions.
    pub hand: HandDimensions,
    /// "wall", "table" or "none".
    pub background: String,
    /// The background plane `normal · p = offset` (camera frame, mm), if any.
    pub background_plane: Option<[f32; 4]>,
}

/// `manifest.json`: everything needed to know what a dataset is and to make it again.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// What wrote it.
    pub generator: String,
    /// The seed.
    pub seed: u64,
    /// All parameters.
    pub params: SynthParams,
    /// The camera (also inside `params`).
    pub intrinsics: Intrinsics,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Total frames.
    pub total_frames: usize,
    /// Label meanings: 0..=16 bones (project order), 17 background, 255 no depth.
    pub labels: Vec<String>,
    /// The joint files' format.
    pub joints: String,
    /// Each sequence.
    pub sequences: Vec<SequenceRecord>,
}

/// Writes the dataset of `config` under `dir` (see the [module docs](crate::dataset) for the
/// layout) and returns its manifest. `progress` is called once per finished frame, from any
/// thread.
pub fn write_dataset(
    dir: &Path,
    config: &ValidSynthParams,
    progress: &(dyn Fn() + Sync),
) -> Result<Manifest> {
    let p = &config.params;
    let mkdir = |d: &PathBuf| std::fs::create_dir_all(d).map_err(|e| Error::io(d, e));
    let mut records = Vec::with_capacity(p.sequences);
    for s in 0..p.sequences {
        let plan = plan_sequence(config, s)?;
        let depth_dir = dir.join("Depth").join(&plan.name);
        let label_dir = dir.join("Labels").join(&plan.name);
        mkdir(&depth_dir)?;
        mkdir(&label_dir)?;
        let joints: Vec<JointFrame> = (0..p.frames)
            .into_par_iter()
            .map_init(
                || FrameMaker::new(config, &plan.model),
                |maker, f| -> Result<JointFrame> {
                    let maker = maker
                        .as_mut()
                        .map_err(|e| Error::param("model", e.to_string()))?;
                    let fr = maker.make(&plan, s, f);
                    let file = format!("image_{f:04}.png");
                    handpose_depth::io::write_depth_png(depth_dir.join(&file), &fr.depth)?;
                    handpose_depth::io::write_label_png(label_dir.join(&file), &fr.labels)?;
                    progress();
                    Ok(JointFrame {
                        name: Some(format!("{}/{file}", plan.name)),
                        joints: fr.joints_uvd,
                    })
                },
            )
            .collect::<Result<Vec<_>>>()?;
        write_joint_file(dir.join(format!("{}.txt", plan.name)), &joints)?;
        records.push(SequenceRecord {
            name: plan.name.clone(),
            frames: p.frames,
            hand: plan.dimensions.clone(),
            background: plan.background_kind.to_string(),
            background_plane: plan
                .background
                .map(|b| [b.normal.x, b.normal.y, b.normal.z, b.offset]),
        });
    }
    let mut labels: Vec<String> = handpose_model::Bone::ALL
        .iter()
        .map(|b| format!("{}: {}", b.index(), b.name()))
        .collect();
    labels.push("17: background (wall, table)".into());
    labels.push("255: no depth".into());
    let manifest = Manifest {
        generator: format!("handpose-synth {}", env!("CARGO_PKG_VERSION")),
        seed: p.seed,
        params: p.clone(),
        intrinsics: p.intrinsics,
        width: p.width,
        height: p.height,
        total_frames: p.sequences * p.frames,
        labels,
        joints: "ICVL: <seq>/image_NNNN.png then 16 joints x (u v d), px px mm; palm; thumb \
                 root mid tip; index, middle, ring, pinky root mid tip"
            .into(),
        sequences: records,
    };
    let path = dir.join("manifest.json");
    let text = serde_json::to_string_pretty(&manifest).map_err(|error| Error::Json {
        path: path.clone(),
        error,
    })?;
    std::fs::write(&path, text).map_err(|e| Error::io(&path, e))?;
    Ok(manifest)
}

#[cfg(test)]
mod tests {
    use super::*;
    use handpose_depth::labels::read_joint_file;

    fn small(seed: u64) -> ValidSynthParams {
        SynthParams::icvl(seed, 2, 4)
            .with_size(160, 120)
            .check()
            .unwrap()
    }

    fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
        let mut out = Vec::new();
        let mut stack = vec![dir.to_path_buf()];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else {
                    out.push((
                        p.strip_prefix(dir).unwrap().to_path_buf(),
                        std::fs::read(&p).unwrap(),
                    ));
                }
            }
        }
        out.sort();
        out
    }

    #[test]
    fn the_same_seed_writes_identical_bytes_whatever_the_thread_count() {
        let a = tempfile::tempdir().unwrap();
        let b = tempfile::tempdir().unwrap();
        let c = tempfile::tempdir().unwrap();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        one.install(|| write_dataset(a.path(), &small(5), &|| {}))
            .unwrap();
        let three = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        three
            .install(|| write_dataset(b.path(), &small(5), &|| {}))
            .unwrap();
        write_dataset(c.path(), &small(6), &|| {}).unwrap();
        let (fa, fb, fc) = (files(a.path()), files(b.path()), files(c.path()));
        assert_eq!(fa.len(), 2 * 4 * 2 + 2 + 1);
        assert!(fa == fb, "thread count changed the output");
        assert!(fa != fc, "another seed gave the same dataset");
    }

    #[test]
    fn a_written_dataset_reads_back_through_handpose_depth() {
        let dir = tempfile::tempdir().unwrap();
        let cfg = small(11);
        let count = std::sync::atomic::AtomicUsize::new(0);
        let m = write_dataset(dir.path(), &cfg, &|| {
            count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
        assert_eq!(count.into_inner(), 8);
        assert_eq!(m.total_frames, 8);
        let k = cfg.params().intrinsics;
        for s in &m.sequences {
            let lines = read_joint_file(dir.path().join(format!("{}.txt", s.name)), 16).unwrap();
            assert_eq!(lines.len(), 4);
            for (f, line) in lines.iter().enumerate() {
                let name = line.name.as_deref().unwrap();
                assert_eq!(name, format!("{}/image_{f:04}.png", s.name));
                let d = handpose_depth::io::read_depth_png(dir.path().join("Depth").join(name), &k)
                    .unwrap();
                let l = handpose_depth::io::read_label_png(dir.path().join("Labels").join(name))
                    .unwrap();
                assert_eq!((d.width(), d.height()), (160, 120));
                // Labels agree with depth: no depth where 255, depth wherever a bone is.
                let mut hand = 0;
                for (&z, &lab) in d.depth().iter().zip(l.labels()) {
                    assert_eq!(z == 0, lab == crate::NO_DEPTH);
                    hand += (lab < crate::BACKGROUND) as usize;
                }
                assert!(hand > 100, "{name}: {hand} hand pixels");
                // The palm joint projects onto the image at a hand-like depth.
                let palm = line.joints[0];
                assert!((250.0 - 60.0..450.0 + 60.0).contains(&palm.z), "{palm:?}");
            }
        }
        let text = std::fs::read_to_string(dir.path().join("manifest.json")).unwrap();
        let back: Manifest = serde_json::from_str(&text).unwrap();
        assert_eq!(back, m);
    }
}
