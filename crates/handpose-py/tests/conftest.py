"""Shared fixtures: the real data's location (as handpose-testdata finds it for the Rust tests),
a forest and a synthetic held-out sequence, each made once per session through the bindings."""

import os
import pathlib

import pytest

import handpose

# crates/handpose-py/tests/conftest.py -> the checkout.
CHECKOUT = pathlib.Path(__file__).resolve().parents[3]

# The seed of the CI regression's held-out sequences (ExperimentSpec::ci): hands, poses and
# backgrounds the `ci` forest was not trained on.
HELD_OUT_SEED = 20_000


def data_dir() -> pathlib.Path:
    """HANDPOSE_DATA if set and not empty (no fallback then), else shared/data beside the
    checkout: the order of crates/handpose-testdata."""
    env = os.environ.get("HANDPOSE_DATA", "")
    if env:
        return pathlib.Path(env)
    return CHECKOUT.parent / "shared" / "data"


def require_data(relative: str) -> pathlib.Path:
    """The data file `relative`, else a skip that says why; with HANDPOSE_REQUIRE_DATA set
    (CI sets it), a failure, so that CI never skips a real-data test."""
    path = data_dir() / relative
    if path.exists():
        return path
    why = f"needs {path} (set HANDPOSE_DATA or put the data at ../shared/data)"
    if os.environ.get("HANDPOSE_REQUIRE_DATA", "") not in ("", "0"):
        pytest.fail(f"not skipped (HANDPOSE_REQUIRE_DATA is set): {why}")
    pytest.skip(why)


@pytest.fixture(scope="session")
def forest(tmp_path_factory) -> pathlib.Path:
    """The CI regression's forest (deterministic; about 15 s on two cores)."""
    return handpose.train_synthetic_forest(tmp_path_factory.mktemp("forest") / "ci.forest")


@pytest.fixture(scope="session")
def labels_file(tmp_path_factory) -> pathlib.Path:
    """The labels file of one held-out synthetic sequence of 30 frames, noise and background on
    (beside it `Depth/` and `Labels/`)."""
    out = tmp_path_factory.mktemp("synth")
    (labels,) = handpose.synthesize(out, sequences=1, frames=30, seed=HELD_OUT_SEED)
    return labels


@pytest.fixture(scope="session")
def sequence(labels_file) -> handpose.IcvlSequence:
    """That sequence, opened."""
    return handpose.IcvlSequence(labels_file)
