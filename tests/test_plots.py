"""Figures: PNGs of the expected size that are not blank."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from extjac.viz.plots import plot_repeatability, plot_trajectories


def assert_real_png(path, size):
    with Image.open(path) as img:
        assert img.format == "PNG" and img.size == size
        pixels = np.asarray(img.convert("RGB")).astype(int)
    # not blank: many pixels differ from the dominant (background) colour
    background = np.median(pixels.reshape(-1, 3), axis=0)
    differing = np.mean(np.abs(pixels - background).sum(axis=2) > 30)
    assert differing > 0.03


@pytest.fixture(scope="module")
def trajectories(problem1_trajectories):
    return problem1_trajectories


def test_trajectory_figure(trajectories, tmp_path):
    path = plot_trajectories(trajectories, tmp_path / "p1.png", title="Problem 1")
    assert_real_png(path, (1200, 620))
    assert [p.name for p in tmp_path.iterdir()] == ["p1.png"]


def test_repeatability_figure(tmp_path):
    path = plot_repeatability({"pinv": [0.08, 0.16, 0.25], "eq28": [1e-11, 2e-11, 0.0]}, tmp_path / "r.png")
    assert_real_png(path, (800, 500))


def test_figure_into_a_missing_directory(trajectories, tmp_path):
    from extjac.errors import OutputError

    with pytest.raises(OutputError, match="does not exist"):
        plot_trajectories(trajectories, tmp_path / "nope" / "p.png")
