//! Validation: the published ICVL predictions score exactly as `../shared/data/SOURCES.md`
//! section 2 says (figures computed there with awesome-hand-pose-estimation's protocol).

use handpose_depth::{Dataset, Intrinsics};
use handpose_eval::{
    FrameRange, JointFormat, JointSequence, PredictionSpec, ScoreRequest, score_files,
    score_sequences,
};
use handpose_testdata::require_data;
use std::path::PathBuf;

/// ICVL's folder in the data; each test checks first with `require_data!` that it is there.
fn data() -> PathBuf {
    handpose_testdata::default_data_dir().join("icvl")
}

fn gt_all() -> PathBuf {
    data().join("groundtruth/icvl_test_groundtruth_label.txt")
}

/// SOURCES.md's table: file, mean all, mean seq1, mean seq2, max≤40 all, seq1, seq2, mean with
/// fx = fy = 241.42. `NAN` where the table has "–" (DeepPrior covers sequence 1 only).
const NAN: f64 = f64::NAN;
type Row = (&'static str, [f64; 7]);
const TABLE: [Row; 17] = [
    (
        "CVPR14_LRF_Results.txt",
        [12.578, 12.629, 12.537, 0.709, 0.697, 0.718, 12.564],
    ),
    (
        "IJCAI16_ICVL_DeepModel.txt",
        [11.561, 13.079, 10.370, 0.840, 0.782, 0.886, 11.547],
    ),
    (
        "CVWW15_ICVL_Prior.txt",
        [NAN, 10.427, NAN, NAN, 0.876, NAN, 10.414],
    ),
    (
        "CVWW15_ICVL_Prior-Refinement.txt",
        [NAN, 9.426, NAN, NAN, 0.905, NAN, 9.415],
    ),
    (
        "ICIP17_ICVL_Guo_Basic.txt",
        [8.358, 8.915, 7.921, 0.929, 0.909, 0.945, 8.348],
    ),
    (
        "ICIP17_ICVL_REN_4x6x6.txt",
        [7.628, 8.223, 7.161, 0.957, 0.932, 0.978, 7.618],
    ),
    (
        "JVCI18_ICVL_REN_9x6x6.txt",
        [7.305, 7.930, 6.814, 0.956, 0.947, 0.962, 7.296],
    ),
    (
        "CVPR18_ICVL_denseReg.txt",
        [7.239, 7.968, 6.667, 0.971, 0.940, 0.994, 7.232],
    ),
    (
        "Access18_ICVL_SHPR_Net.txt",
        [7.219, 7.695, 6.846, 0.949, 0.927, 0.966, 7.210],
    ),
    (
        "CVPR18_ICVL_HandPointNet.txt",
        [6.935, 7.779, 6.272, 0.969, 0.940, 0.992, 6.926],
    ),
    (
        "NEUCOM18_ICVL_Pose_REN.txt",
        [6.791, 7.523, 6.217, 0.953, 0.920, 0.979, 6.783],
    ),
    (
        "CVPR19_ICVL_CrossInfoNet.txt",
        [6.732, 7.051, 6.482, 0.980, 0.957, 0.998, 6.724],
    ),
    (
        "A2J_icvl_646_epoch12_UVD.txt",
        [6.461, 7.066, 5.987, 0.962, 0.942, 0.979, 6.454],
    ),
    (
        "ECCV18_ICVL_Point-to-Point.txt",
        [6.328, 7.104, 5.719, 0.975, 0.952, 0.993, 6.321],
    ),
    (
        "CVPR18_ICVL_V2V_PoseNet.txt",
        [6.284, 7.343, 5.452, 0.972, 0.940, 0.997, 6.276],
    ),
    (
        "TMM21_ICVL_SRNet.txt",
        [6.152, 6.927, 5.544, 0.977, 0.959, 0.991, 6.145],
    ),
    (
        "ArXiv_ICVL_TriHorn_Net.txt",
        [5.736, 6.702, 4.977, 0.974, 0.949, 0.994, 5.728],
    ),
];

const SEQ1: usize = 702;
const ALL: usize = 1596;

/// The table prints three decimals: a computed figure must round to it (half a unit of the last
/// place, plus a little for f32 parsing and the table's own rounding).
fn assert_close(what: &str, got: f64, want: f64) {
    if want.is_nan() {
        return;
    }
    assert!(
        (got - want).abs() <= 0.0006,
        "{what}: computed {got:.5}, SOURCES.md says {want}"
    );
}

#[test]
fn every_published_icvl_file_scores_as_the_table_says() {
    require_data!("icvl");
    let k241 = Intrinsics {
        fx: 241.42,
        fy: 241.42,
        ..Intrinsics::ICVL
    };
    let gt_frames = handpose_depth::labels::read_joint_file(gt_all(), 16).unwrap();
    let gt = JointSequence::from_frames(
        gt_all(),
        gt_frames.clone(),
        &Intrinsics::ICVL,
        JointFormat::Uvd,
    );
    let gt241 = JointSequence::from_frames(gt_all(), gt_frames, &k241, JointFormat::Uvd);
    for (file, want) in TABLE {
        let path = data().join("results").join(file);
        let pred_frames = handpose_depth::labels::read_joint_file(&path, 16).unwrap();
        let pred = JointSequence::from_frames(
            &path,
            pred_frames.clone(),
            &Intrinsics::ICVL,
            JointFormat::Uvd,
        );
        let pred241 = JointSequence::from_frames(&path, pred_frames, &k241, JointFormat::Uvd);
        let seq1_only = pred.len() == SEQ1;
        assert_eq!(pred.len(), if seq1_only { SEQ1 } else { ALL }, "{file}");
        let score = |start: usize, end: usize| {
            let r = FrameRange {
                start,
                end: Some(end),
            };
            score_sequences(Dataset::Icvl, &gt, &pred, r, file)
                .unwrap()
                .summary
        };
        let seq1 = score(0, SEQ1);
        assert_close(&format!("{file} mean seq1"), seq1.mean_error_mm, want[1]);
        assert_close(
            &format!("{file} max<=40 seq1"),
            seq1.frames_within_40mm,
            want[4],
        );
        let all_range = FrameRange {
            start: 0,
            end: Some(if seq1_only { SEQ1 } else { ALL }),
        };
        let k = score_sequences(Dataset::Icvl, &gt241, &pred241, all_range, file).unwrap();
        assert_close(
            &format!("{file} mean @241.42"),
            k.summary.mean_error_mm,
            want[6],
        );
        if seq1_only {
            continue;
        }
        let all = score(0, ALL);
        let seq2 = score(SEQ1, ALL);
        assert_eq!(
            (all.frames, seq2.frames, seq2.first_frame),
            (ALL, ALL - SEQ1, SEQ1)
        );
        assert_close(&format!("{file} mean all"), all.mean_error_mm, want[0]);
        assert_close(&format!("{file} mean seq2"), seq2.mean_error_mm, want[2]);
        assert_close(
            &format!("{file} max<=40 all"),
            all.frames_within_40mm,
            want[3],
        );
        assert_close(
            &format!("{file} max<=40 seq2"),
            seq2.frames_within_40mm,
            want[5],
        );
        // The headline figure is the curve's 40 mm point, and the mean is the per-joint means'.
        assert_eq!(all.max_frame_curve[40], all.frames_within_40mm);
        let joint_mean = all.per_joint_mean_mm.iter().sum::<f64>() / 16.0;
        assert!((joint_mean - all.mean_error_mm).abs() < 1e-9, "{file}");
    }
}

#[test]
fn issue_checks_v2v_all_frames_and_lrf_sequence_one() {
    require_data!("icvl");
    let v2v = ScoreRequest::new(
        Dataset::Icvl,
        gt_all(),
        vec![PredictionSpec::new(
            data().join("results/CVPR18_ICVL_V2V_PoseNet.txt"),
        )],
    );
    let s = &score_files(&v2v).unwrap()[0].summary;
    assert_eq!(s.frames, 1596);
    assert!(
        (s.mean_error_mm - 6.284).abs() < 0.0005,
        "{}",
        s.mean_error_mm
    );

    // LRF against the named sequence-1 file (`\r\r\n` endings, image names) and against the
    // combined file cut to 0..702 must agree.
    let mut lrf = ScoreRequest::new(
        Dataset::Icvl,
        data().join("groundtruth/test_seq_1.txt"),
        vec![PredictionSpec::new(
            data().join("results/CVPR14_LRF_Results.txt"),
        )],
    );
    lrf.frames = "0..702".parse().unwrap();
    let named = score_files(&lrf).unwrap().remove(0);
    lrf.gt = gt_all();
    let combined = score_files(&lrf).unwrap().remove(0);
    assert_eq!(named.errors.as_slice().len(), 702 * 16);
    for (a, b) in named
        .errors
        .as_slice()
        .iter()
        .zip(combined.errors.as_slice())
    {
        assert!((a - b).abs() < 1e-9);
    }
    assert!((named.summary.frames_within_40mm - 0.697).abs() < 0.0005);
}

#[test]
fn sequence_two_file_scores_the_tail_of_the_predictions() {
    require_data!("icvl");
    let mut r = ScoreRequest::new(
        Dataset::Icvl,
        data().join("groundtruth/test_seq_2.txt"),
        vec![PredictionSpec::new(
            data().join("results/ArXiv_ICVL_TriHorn_Net.txt"),
        )],
    );
    // 1596 predictions against 894 ground-truth frames: a clear error, not a silent truncation.
    let e = score_files(&r).unwrap_err().to_string();
    assert!(e.contains("1596 frames") && e.contains("894"), "{e}");
    r.gt = gt_all();
    r.frames = FrameRange {
        start: SEQ1,
        end: None,
    };
    let s = &score_files(&r).unwrap()[0].summary;
    assert!(
        (s.mean_error_mm - 4.977).abs() < 0.0006,
        "{}",
        s.mean_error_mm
    );
}

#[test]
fn densereg_original_xyz_release_agrees_with_its_uvd_conversion() {
    require_data!("icvl");
    let results = data().join("results");
    let r = ScoreRequest {
        predictions: vec![
            format!(
                "xyz:{}",
                results.join("CVPR18_ICVL_denseReg_ori.txt").display()
            )
            .parse()
            .unwrap(),
            PredictionSpec::new(results.join("CVPR18_ICVL_denseReg.txt")),
        ],
        ..ScoreRequest::new(
            Dataset::Icvl,
            data().join("groundtruth/test_seq_1.txt"),
            vec![],
        )
    };
    // Without a range, 1596 predictions do not fit the 702 ground-truth frames.
    let e = score_files(&r).unwrap_err().to_string();
    assert!(e.contains("1596") && e.contains("702"), "{e}");
    // With it, the xyz file's names (`test_seq_1\image_0000.png`) are checked line by line
    // against the named sequence-1 file.
    let seq1 = ScoreRequest {
        frames: "0..702".parse().unwrap(),
        ..r.clone()
    };
    let s1 = score_files(&seq1).unwrap();
    assert!((s1[1].summary.mean_error_mm - 7.968).abs() < 0.0006);
    let r = ScoreRequest { gt: gt_all(), ..r };
    let s = score_files(&r).unwrap();
    let (ori, uvd) = (&s[0].summary, &s[1].summary);
    assert!((uvd.mean_error_mm - 7.239).abs() < 0.0006);
    // The uvd file is the xyz one projected and printed to 3 decimals; measured: both 7.2389 mm
    // (they differ in the fifth decimal), so the xyz path must agree to the table's precision.
    assert!(
        (ori.mean_error_mm - 7.239).abs() < 0.0006,
        "{}",
        ori.mean_error_mm
    );
    assert!((ori.frames_within_40mm - 0.971).abs() < 0.0006);
}
