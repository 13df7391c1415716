"""Bad input from Python: an exception with the library's message (which file, what was
expected), never a crash."""

import numpy as np
import pytest

import handpose


def test_a_missing_forest_names_the_file(tmp_path):
    missing = tmp_path / "none.forest"
    with pytest.raises(handpose.HandposeError, match="none.forest"):
        handpose.Tracker(forest=missing, intrinsics="icvl")


def test_a_corrupt_forest_is_refused(tmp_path):
    bad = tmp_path / "bad.forest"
    bad.write_bytes(b"not a forest at all")
    with pytest.raises(handpose.HandposeError, match="bad.forest"):
        handpose.Tracker(forest=bad, intrinsics="icvl")


def test_bad_tracker_arguments_say_what_is_expected(forest):
    with pytest.raises(ValueError, match="refined"):
        handpose.Tracker(forest=forest, intrinsics="icvl", method="best")
    with pytest.raises(TypeError, match=r"\(fx, fy, cx, cy\)"):
        handpose.Tracker(forest=forest, intrinsics=(1.0, 2.0))
    with pytest.raises(handpose.HandposeError, match="fx"):
        handpose.Tracker(forest=forest, intrinsics=(0.0, 240.0, 160.0, 120.0))
    with pytest.raises(ValueError, match="icvl"):
        handpose.Tracker(forest=forest, intrinsics="kinect9")


def test_depth_of_the_wrong_type_or_shape_is_a_type_error(forest):
    tracker = handpose.Tracker(forest=forest, intrinsics="icvl")
    with pytest.raises(TypeError, match="float32 array of shape \\(240, 320\\)"):
        tracker.track(np.zeros((240, 320), np.float32))
    with pytest.raises(TypeError, match="uint16"):
        tracker.track(np.zeros((240, 320, 1), np.uint16))
    with pytest.raises(TypeError, match="list"):
        tracker.track([[0, 1], [2, 3]])
    # The tracker is still usable afterwards.
    assert tracker.track(np.zeros((240, 320), np.uint16)).status == "no_hand"


def test_unreadable_depth_files_name_the_file_and_the_problem(tmp_path, labels_file, sequence):
    with pytest.raises(handpose.HandposeError, match="nothing.png"):
        handpose.read_depth(tmp_path / "nothing.png")
    garbage = tmp_path / "garbage.png"
    garbage.write_bytes(b"\x89PNG\r\n\x1a\nthis is not a PNG body")
    with pytest.raises(handpose.HandposeError, match="garbage.png"):
        handpose.read_depth(garbage)
    # An 8-bit label image is not depth: its scale is unknown.
    label_png = labels_file.parent / "Labels" / sequence.names[0]
    with pytest.raises(handpose.HandposeError, match="8-bit"):
        handpose.read_depth(label_png)
    with pytest.raises(handpose.HandposeError, match="frame.txt.*expected a .png, .exr or .bin"):
        handpose.read_depth(tmp_path / "frame.txt")
    with pytest.raises(ValueError, match="unknown depth format"):
        handpose.read_depth(garbage, format="jpeg")
    with pytest.raises(handpose.HandposeError, match="mm_per_unit"):
        handpose.read_depth(garbage, mm_per_unit=-1.0)


def test_a_joint_file_of_the_wrong_shape_names_file_and_line(tmp_path):
    path = tmp_path / "pred.txt"
    row = " ".join(["100.5"] * 48)
    path.write_text(f"{row}\n{' '.join(['100.5'] * 42)}\n")
    with pytest.raises(handpose.HandposeError, match=r"pred.txt:2.*expected 48"):
        handpose.read_joints(path)
    with pytest.raises(handpose.HandposeError, match=r"pred.txt:1"):
        handpose.read_joints(path, dataset="nyu")
    with pytest.raises(handpose.HandposeError, match="pred.txt"):
        handpose.IcvlSequence(path)


def test_an_icvl_sequence_whose_frames_are_missing_says_which(tmp_path):
    labels = tmp_path / "seq.txt"
    labels.write_text("seq/image_0000.png " + " ".join(["100.5"] * 48) + "\n")
    seq = handpose.IcvlSequence(labels)
    assert len(seq) == 1
    with pytest.raises(handpose.HandposeError, match="image_0000.png"):
        seq[0]
    with pytest.raises(IndexError):
        seq[1]
    with pytest.raises(IndexError):
        seq[-2]


def test_scoring_bad_arrays_says_what_is_expected():
    gt = np.zeros((4, 16, 3)) + 300.0
    with pytest.raises(ValueError, match=r"pred has shape \[4, 14, 3\].*16 joints"):
        handpose.score(gt, np.zeros((4, 14, 3)))
    with pytest.raises(ValueError, match="msra"):
        handpose.score(gt, gt, dataset="hands2017")
    with pytest.raises(ValueError, match="uvd or xyz"):
        handpose.score(gt, gt, pred_format="xy")
    with pytest.raises(TypeError, match="gt must be an array of numbers"):
        handpose.score([["a"] * 48], gt)
    with pytest.raises(handpose.HandposeError, match="<pred array>.*3 frames"):
        handpose.score(gt, gt[:3])
    with pytest.raises(handpose.HandposeError, match="0..4"):
        handpose.score(gt, gt, frames="2..9")
    with pytest.raises(handpose.HandposeError, match="frame index"):
        handpose.score(gt, gt, frames="a..b")


def test_scoring_missing_files_names_them(tmp_path):
    with pytest.raises(handpose.HandposeError, match="gt.txt"):
        handpose.score_files(tmp_path / "gt.txt", [str(tmp_path / "p.txt")])
    with pytest.raises(ValueError, match="no file name"):
        handpose.score_files(tmp_path / "gt.txt", "X=")


def test_bad_synthetic_parameters_are_refused(tmp_path):
    with pytest.raises(ValueError, match="ci or demo"):
        handpose.train_synthetic_forest(tmp_path / "f.forest", preset="huge")
    with pytest.raises(handpose.HandposeError):
        handpose.synthesize(tmp_path / "s", sequences=0)
