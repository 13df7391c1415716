"""The benchmark metrics from Python: the published ICVL results reproduce, arrays in either
shape, files as `cargo xtask score` reads them."""

import numpy as np
import pytest

import handpose
from conftest import require_data

GT = "icvl/groundtruth/icvl_test_groundtruth_label.txt"
V2V = "icvl/results/CVPR18_ICVL_V2V_PoseNet.txt"

# The keys of a `cargo xtask score --json` line (handpose_eval::Summary).
SUMMARY_KEYS = {
    "name",
    "file",
    "dataset",
    "first_frame",
    "frames",
    "joints",
    "mean_error_mm",
    "frames_within_40mm",
    "frames_mean_within_40mm",
    "joints_within_40mm",
    "per_joint_mean_mm",
    "median_frame_mean_mm",
    "worst_frame",
    "max_frame_curve",
    "mean_frame_curve",
    "joint_curve",
}


@pytest.fixture(scope="module")
def icvl():
    gt = handpose.read_joints(require_data(GT), dataset="icvl")
    v2v = handpose.read_joints(require_data(V2V), dataset="icvl")
    return gt, v2v


def test_v2v_posenet_scores_its_published_mean_error(icvl):
    gt, v2v = icvl
    assert gt.shape == v2v.shape == (1596, 16, 3)
    s = handpose.score(gt, v2v, dataset="icvl", name="V2V")
    # V2V-PoseNet's paper: 6.28 mm on ICVL; docs/results.md: 6.284 mm.
    assert round(s["mean_error_mm"], 3) == 6.284
    assert set(s) == SUMMARY_KEYS
    assert (s["name"], s["dataset"], s["frames"], s["joints"]) == ("V2V", "icvl", 1596, 16)
    assert len(s["per_joint_mean_mm"]) == 16
    assert len(s["joint_curve"]) == 81


def test_flat_rows_score_as_joint_arrays(icvl):
    gt, v2v = icvl
    a = handpose.score(gt, v2v)
    b = handpose.score(gt.reshape(-1, 48), v2v.reshape(-1, 48).astype(np.float64))
    assert a == b


def test_the_files_score_as_the_arrays_read_from_them(icvl):
    gt, v2v = icvl
    (from_files,) = handpose.score_files(require_data(GT), str(require_data(V2V)))
    from_arrays = handpose.score(gt, v2v, name="CVPR18_ICVL_V2V_PoseNet")
    for key in SUMMARY_KEYS - {"file"}:
        assert from_files[key] == pytest.approx(from_arrays[key]), key
    assert from_files["file"].endswith("CVPR18_ICVL_V2V_PoseNet.txt")


def test_xyz_input_scores_as_uvd_converted_with_the_evaluation_intrinsics(icvl):
    gt, v2v = icvl
    fx, fy, cx, cy = 240.99, 240.96, 160.0, 120.0

    def xyz(uvd):
        u, v, d = np.moveaxis(uvd.astype(np.float64), -1, 0)
        return np.stack([(u - cx) * d / fx, (v - cy) * d / fy, d], axis=-1)

    a = handpose.score(gt, v2v)
    b = handpose.score(xyz(gt), xyz(v2v), gt_format="xyz", pred_format="xyz")
    assert b["mean_error_mm"] == pytest.approx(a["mean_error_mm"], rel=1e-5)


def test_a_frame_range_scores_part_of_the_sequence(icvl):
    gt, v2v = icvl
    seq1 = handpose.score(gt, v2v, frames="0..702")
    # The prediction may hold just the selected frames.
    short = handpose.score(gt, v2v[:702], frames="0..702")
    assert seq1["frames"] == short["frames"] == 702
    assert seq1["mean_error_mm"] == short["mean_error_mm"]
    seq2 = handpose.score(gt, v2v, frames="702..")
    assert (seq2["first_frame"], seq2["frames"]) == (702, 894)
    whole = (702 * seq1["mean_error_mm"] + 894 * seq2["mean_error_mm"]) / 1596
    assert whole == pytest.approx(handpose.score(gt, v2v)["mean_error_mm"])


def test_a_perfect_prediction_scores_zero():
    rng = np.random.default_rng(0)
    gt = np.concatenate(
        [rng.uniform(50, 250, (10, 16, 2)), rng.uniform(200, 450, (10, 16, 1))], axis=2
    )
    s = handpose.score(gt, gt)
    assert s["mean_error_mm"] == 0.0
    assert s["frames_within_40mm"] == 1.0
    # In camera mm, every joint 10 mm further away is 10 mm off (in uvd, d moves x and y too).
    moved = gt.copy()
    moved[:, :, 2] += 10.0
    xyz = {"gt_format": "xyz", "pred_format": "xyz"}
    assert handpose.score(gt, moved, **xyz)["mean_error_mm"] == pytest.approx(10.0, rel=1e-5)
    assert handpose.score(gt, moved)["mean_error_mm"] > 10.0


def test_nyu_and_msra_take_their_own_joint_counts():
    nyu = np.full((3, 14, 3), 300.0)
    assert handpose.score(nyu, nyu, dataset="nyu")["joints"] == 14
    msra = np.full((3, 21 * 3), 300.0)
    assert handpose.score(msra, msra, dataset="msra")["joints"] == 21
