"""The dataset readers from Python: depth frames, joint files and ICVL-layout sequences."""

import numpy as np

import handpose
from conftest import require_data


def test_a_sequence_reads_its_frames_in_order(sequence):
    assert len(sequence) == 30
    names = sequence.names
    assert names[0] == "synth_000/image_0000.png" and len(names) == 30
    frames = list(sequence)
    assert [f.name for f in frames] == names
    assert [f.index for f in frames] == list(range(30))
    f = frames[3]
    assert f.depth.shape == (240, 320) and f.depth.dtype == np.uint16
    assert f.labels.shape == (240, 320) and f.labels.dtype == np.uint8
    assert f.joints_uvd.shape == (16, 3)
    np.testing.assert_array_equal(sequence.joints_uvd[3], f.joints_uvd)
    np.testing.assert_array_equal(sequence[-27].depth, f.depth)


def test_the_hand_is_where_its_labels_are(sequence):
    f = sequence[0]
    bones = f.labels <= 16
    assert bones.sum() > 500
    # Every bone pixel has a depth reading, close to the joints' depth.
    assert (f.depth[bones] > 0).all()
    assert abs(np.median(f.depth[bones]) - np.median(f.joints_uvd[:, 2])) < 60


def test_read_depth_reads_the_files_a_sequence_names(sequence, labels_file):
    for i in [0, 17]:
        path = labels_file.parent / "Depth" / sequence.names[i]
        np.testing.assert_array_equal(handpose.read_depth(path), sequence[i].depth)
        np.testing.assert_array_equal(handpose.read_depth(path, format="png"), sequence[i].depth)
    # Scaling the units scales the depth (halves round away from zero, as Rust's round does).
    half = handpose.read_depth(path, mm_per_unit=0.5)
    expected = np.floor(sequence[17].depth / 2.0 + 0.5).astype(np.uint16)
    np.testing.assert_array_equal(half, expected)


def test_read_joints_reads_ground_truth_with_names_and_without(sequence):
    gt = handpose.read_joints(require_data("icvl/groundtruth/test_seq_1.txt"))
    bare = handpose.read_joints(require_data("icvl/groundtruth/icvl_test_groundtruth_label.txt"))
    assert gt.shape == (702, 16, 3)
    np.testing.assert_array_equal(gt, bare[:702])
    # SOURCES.md: u 45-247 px, v 45-210 px, d 190-453 mm.
    assert 40 < bare[..., 0].min() and bare[..., 0].max() < 250
    assert 185 < bare[..., 2].min() and bare[..., 2].max() < 460


def test_an_icvl_labels_file_opens_as_a_sequence_of_its_joints():
    seq = handpose.IcvlSequence(require_data("icvl/groundtruth/test_seq_2.txt"))
    assert len(seq) == 894
    assert seq.names[0] == "test_seq_2/image_0000.png"
    bare = handpose.read_joints(require_data("icvl/groundtruth/icvl_test_groundtruth_label.txt"))
    np.testing.assert_array_equal(seq.joints_uvd, bare[702:])


def test_a_real_sr305_frame_reads_in_millimetres():
    frames = sorted(require_data("sr305_ondris").rglob("*.png"))
    assert frames, "no PNG under sr305_ondris"
    units = handpose.read_depth(frames[0])
    mm = handpose.read_depth(frames[0], mm_per_unit=0.125)
    assert units.dtype == mm.dtype == np.uint16 and units.shape == mm.shape
    valid = units > 0
    np.testing.assert_allclose(mm[valid], units[valid] * 0.125, atol=0.5)
