//! The published ICVL results (the authors' released predictions on ICVL's test sequences):
//! which file holds which method, where a test sequence's frames sit in them, and their scores
//! on the frames of one of our runs.

use handpose_depth::Dataset;
use handpose_eval::{FrameRange, JointFormat, JointSequence, Scored, score_sequences};
use std::path::Path;

/// The published ICVL result files and the names the literature gives their methods.
pub const PUBLISHED: [(&str, &str); 17] = [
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
pub const ICVL_SEQ1_FRAMES: usize = 702;

/// Where the labels file's frames sit in the published files (`test_seq_1/…` from 0,
/// `test_seq_2/…` from 702), or `None` if it is not an ICVL test sequence.
pub fn icvl_test_offset(gt: &JointSequence) -> Option<usize> {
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

/// Scores the published results in `dir` on the same frames as `gt` (which starts at frame
/// `first_frame` of its ICVL test sequence); files that do not cover them are left out.
pub fn published_beside(dir: &Path, gt: &JointSequence, first_frame: usize) -> Vec<Scored> {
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
            let path = dir.join(file);
            let pred = JointSequence::read(&path, Dataset::Icvl, JointFormat::Uvd).ok()?;
            score_sequences(Dataset::Icvl, gt, &pred, frames, name).ok()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use handpose_depth::{Intrinsics, JointFrame};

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
    fn published_results_line_up_with_sequence_two_frames() {
        // The first two frames of test sequence 2 (lines 703-704 of the combined ground truth):
        // V2V-PoseNet's errors there must equal what `score` computes on the same lines.
        let data = &handpose_testdata::require_data!("icvl");
        let all = Path::new(data).join("groundtruth/icvl_test_groundtruth_label.txt");
        let all = JointSequence::read(all, Dataset::Icvl, JointFormat::Uvd).unwrap();
        let seq2 = Path::new(data).join("groundtruth/test_seq_2.txt");
        let mut gt = JointSequence::read(seq2, Dataset::Icvl, JointFormat::Uvd).unwrap();
        gt.names.truncate(2);
        gt.xyz.truncate(2);
        let published = published_beside(&Path::new(data).join("results"), &gt, 0);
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
