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


def test_a_joint_that_does_not_move_reads_plain_ticks(trajectories):
    """POLYCRANK's x3 stays at π/2 to rounding on Problem 1: its panel's tick labels are
    plain numbers of a few digits, with no offset or exponent written beside the axis."""
    from extjac.viz.plots import trajectory_figure

    fig = trajectory_figure(trajectories, "Problem 1")
    fig.canvas.draw()
    x3 = fig.axes[2]
    assert x3.get_title() == "x3"
    assert np.ptp(np.concatenate([t.x[:, 2] for t in trajectories.values()])) < 1e-6  # the signal is constant
    labels = [t.get_text().replace("\u2212", "-") for t in x3.get_yticklabels() if t.get_text()]
    assert x3.yaxis.get_offset_text().get_text() == ""
    assert labels and all(len(text.split(".")[-1]) <= 3 for text in labels), labels
    low, high = x3.get_ylim()
    assert low < np.pi / 2 < high and high - low >= 0.01
    for ax in fig.axes[:2]:  # moving joints keep their own range
        assert ax.yaxis.get_offset_text().get_text() == ""
