"""Shared test setup: a headless matplotlib, and every figure closed after each test."""

import os

import matplotlib

matplotlib.use("Agg")
# long loops in the labs (sweeps) run their short version under test; nbval's kernels inherit this
os.environ.setdefault("TURTLELAB_QUICK", "1")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")
