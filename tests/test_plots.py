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


def test_the_repeat_figure_shows_the_drift_beside_every_joint(tmp_path):
    """pinv against Eq. 28 on POLYCRANK's circle: a drift panel, then one panel a joint
    with both methods' lines over the loops, every axis labelled with its unit."""
    import extjac
    from extjac.cyclic import repeat
    from extjac.inverses import ExtendedJacobian, PseudoInverse
    from extjac.paper import polycrank as pc
    from extjac.paths import CirclePath
    from extjac.viz.plots import plot_repeat_motion, repeat_motion_figure

    task = extjac.FrameTaskMap(extjac.load_robot("polycrank"), "tool", "zxz")
    x0 = np.array(pc.PROBLEM_1.x0)
    path = CirclePath(task.value(x0), radius=0.05, period=10.0)
    results = {"pinv": repeat(task, PseudoInverse(), x0, path, 3),
               "eq28": repeat(task, ExtendedJacobian(pc.eq28_augmenter()), x0, path, 3)}
    out = plot_repeat_motion(results, tmp_path / "r.png", title="POLYCRANK")
    assert_real_png(out, (1200, 620))
    fig = repeat_motion_figure(results, "POLYCRANK")
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert len(shown) == 8 and shown[0].get_yscale() == "log" and shown[0].get_xlabel() == "cycle"
    for i, ax in enumerate(shown[1:]):
        assert ax.get_title() == f"x{i + 1}" and ax.get_ylabel() == f"x{i + 1} [rad]"
        assert ax.get_xlabel() == "loop (θ / period)" and len(ax.get_lines()) == 2
        for line in ax.get_lines():  # over the three loops
            assert line.get_xdata()[0] == 0 and abs(line.get_xdata()[-1] - 3) < 1e-9
