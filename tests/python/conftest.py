"""Shared fixtures of the Python binding tests (run with: make test-python)."""
import os
import pathlib

# The tests run OpenMP worlds with 2 threads on small (2-core, shared) machines;
# GNU OpenMP's default spin-waiting makes oversubscribed runs crawl. Passive
# waiting keeps them fast and does not change results (set before mpm loads libgomp).
os.environ.setdefault("OMP_WAIT_POLICY", "passive")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import mpm  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
HEADER = ROOT / "libmpm" / "include" / "mpm.h"


@pytest.fixture
def world():
    """A small world: 64x64 cells of 1/64 m (1 m square), capacity 10000."""
    with mpm.World(grid=(64, 64), cell_size=1 / 64, capacity=10000) as w:
        yield w


@pytest.fixture
def rng():
    return np.random.default_rng(1234)
