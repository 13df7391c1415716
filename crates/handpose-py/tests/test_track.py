"""The tracker on numpy depth: a held-out synthetic sequence tracked frame by frame."""

import numpy as np
import pytest

import handpose

ICVL = (240.99, 240.96, 160.0, 120.0)


def track_all(forest, sequence, **kwargs):
    tracker = handpose.Tracker(forest=forest, intrinsics=ICVL, **kwargs)
    return [tracker.track(frame.depth) for frame in sequence]


@pytest.fixture(scope="module")
def hands(forest, sequence):
    return track_all(forest, sequence)


def test_every_frame_has_a_hand_and_the_first_initialises(hands):
    assert hands[0].status == "initialised"
    assert all(h.found for h in hands)
    assert [h.frame for h in hands] == list(range(len(hands)))
    # The refined fit keeps its track on this sequence: most frames follow the previous one.
    assert sum(h.status == "tracked" for h in hands) >= len(hands) - 3


def test_arrays_have_the_documented_shapes_and_types(hands):
    h = hands[-1]
    for name, shape in [
        ("joints_mm", (16, 3)),
        ("joints_uvd", (16, 3)),
        ("bone_positions", (17, 3)),
        ("bone_rotations", (17, 4)),
        ("centroids", (17, 3)),
        ("voxels_mm", (h.voxels, 3)),
    ]:
        a = getattr(h, name)
        assert a.shape == shape and a.dtype == np.float32, name
    assert h.labels.shape == (h.voxels,) and h.labels.dtype == np.uint8
    assert h.voxels > 100
    pose = h.pose
    assert pose["root_position"].shape == (3,)
    assert pose["joint_rotations"].shape == (16, 4)
    np.testing.assert_allclose(np.linalg.norm(h.bone_rotations, axis=1), 1.0, atol=1e-4)
    np.testing.assert_allclose(np.linalg.norm(pose["joint_rotations"], axis=1), 1.0, atol=1e-4)


def test_uvd_joints_are_the_projection_of_the_camera_joints(hands):
    fx, fy, cx, cy = ICVL
    for h in hands:
        x, y, z = h.joints_mm.T
        uvd = np.stack([fx * x / z + cx, fy * y / z + cy, z], axis=1)
        np.testing.assert_allclose(h.joints_uvd, uvd, rtol=1e-4, atol=1e-2)


def test_timings_add_up(hands):
    for h in hands:
        t = h.timings_ms
        assert set(t) == {"segmentation", "forest", "fit", "total"}
        assert all(v >= 0 for v in t.values())
        assert t["total"] == pytest.approx(t["segmentation"] + t["forest"] + t["fit"])


def test_voxel_labels_agree_with_the_rendered_labels(hands, sequence):
    # Each voxel projected into the image lands on a pixel of the renderer's label image; the
    # forest's label of the voxel agrees with it as often as a CI forest labels correctly, which
    # only holds if labels and voxels come in the same order.
    fx, fy, cx, cy = ICVL
    right = total = 0
    for h, frame in zip(hands, sequence):
        x, y, z = h.voxels_mm.T
        u = np.clip(np.rint(fx * x / z + cx).astype(int), 0, 319)
        v = np.clip(np.rint(fy * y / z + cy).astype(int), 0, 239)
        truth = frame.labels[v, u]
        labelled = h.labels != 255
        right += int(np.sum(h.labels[labelled] == truth[labelled]))
        total += int(np.sum(labelled))
    assert total > 0
    # Measured 0.435 on this sequence; the same labels shuffled among the voxels agree 0.169.
    assert right / total > 0.35


def test_tracked_joints_score_near_the_ground_truth(hands, sequence):
    pred = np.stack([h.joints_uvd for h in hands])
    refined = handpose.score(sequence.joints_uvd, pred, dataset="icvl")
    # Measured 22.86 mm over these 30 frames (the hand's size is still being searched; the CI
    # regression's 300 frames give 14 mm).
    assert refined["mean_error_mm"] < 25.0
    assert refined["frames"] == len(sequence)


def test_the_paper_method_beats_the_forest_alone(forest, sequence):
    gt = sequence.joints_uvd
    mean = {}
    for method in ["combined", "forest-only"]:
        pred = np.stack([h.joints_uvd for h in track_all(forest, sequence, method=method)])
        mean[method] = handpose.score(gt, pred)["mean_error_mm"]
    assert mean["combined"] < mean["forest-only"], mean


def test_tracking_is_deterministic(forest, sequence, hands):
    again = track_all(forest, sequence)
    for a, b in zip(hands, again):
        np.testing.assert_array_equal(a.joints_mm, b.joints_mm)
        np.testing.assert_array_equal(a.labels, b.labels)


def test_an_empty_frame_has_no_hand_and_nan_joints(forest):
    tracker = handpose.Tracker(forest=forest, intrinsics="icvl")
    h = tracker.track(np.zeros((240, 320), np.uint16), timestamp_us=1234)
    assert h.status == "no_hand" and not h.found
    assert h.rejection is not None
    assert h.timestamp_us == 1234
    assert h.joints_mm.shape == (16, 3) and np.isnan(h.joints_mm).all()
    assert h.voxels == 0 and h.labels.shape == (0,)


def test_any_memory_layout_of_the_depth_gives_the_same_answer(forest, sequence):
    depth = sequence[5].depth
    # The same image, stored column-major and as a strided view of a larger array.
    fortran = np.asfortranarray(depth)
    strided = np.zeros((240, 640), np.uint16)
    strided[:, ::2] = depth
    answers = []
    for d in [depth, fortran, strided[:, ::2]]:
        tracker = handpose.Tracker(forest=forest, intrinsics=ICVL)
        answers.append(tracker.track(d).joints_mm)
    np.testing.assert_array_equal(answers[0], answers[1])
    np.testing.assert_array_equal(answers[0], answers[2])
