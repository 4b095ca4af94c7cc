"""Partial tasks (:mod:`extjac.task_maps.axes`): a frame's task keeping some components.

The planar arm (tests/data/planar4.urdf: four joints about z, links 0.30, 0.25, 0.20 and
0.15 m, 0.1 m above the base) has the closed form x = Σ lᵢ cos φᵢ, y = Σ lᵢ sin φᵢ,
yaw = φ₄ with φᵢ = θ₁ + … + θᵢ, which the partial tasks are checked against; its z is
constant, so the 3-D position task has rank 2 everywhere. On the Panda, a partial
task's rows are those of the whole frame's task, and its Jacobian matches finite
differences.
"""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
import pytest

import extjac
from extjac.charts import get_chart
from extjac.cli import main
from extjac.errors import InvalidValueError, RankDeficientTaskError
from extjac.paths import CirclePath, SelectedPath
from extjac.task_maps import FrameTaskMap, axis_names, check_task_rank, select_axes

PLANAR = str(Path(__file__).parent / "data" / "planar4.urdf")
LINKS = np.array([0.30, 0.25, 0.20, 0.15])


@pytest.fixture(scope="module")
def planar():
    return extjac.load_robot(PLANAR)


def planar_closed_form(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(x, y, yaw) and its Jacobian (3, 4) of the planar arm."""
    phi = np.cumsum(theta)
    k = np.array([LINKS @ np.cos(phi), LINKS @ np.sin(phi), phi[-1]])
    J = np.zeros((3, 4))
    for j in range(4):
        J[0, j] = -LINKS[j:] @ np.sin(phi[j:])
        J[1, j] = LINKS[j:] @ np.cos(phi[j:])
        J[2, j] = 1.0
    return k, J


def test_component_names_of_each_chart():
    assert axis_names(get_chart("position")) == ("x", "y", "z")
    assert axis_names(get_chart("log")) == ("x", "y", "z", "rx", "ry", "rz")
    assert axis_names(get_chart("zxz")) == ("x", "y", "z", "rz1", "rx", "rz3")
    assert axis_names(get_chart("zyx")) == ("x", "y", "z", "rz", "ry", "rx")


def test_a_selection_is_put_in_the_task_points_order():
    s = select_axes(get_chart("zyx"), ["yaw", "y", "x"])
    assert s.names == ("x", "y", "rz") and s.rows == (0, 1, 3) and s.position_rows == 2 and not s.complete
    assert select_axes(get_chart("log"), None).complete


@pytest.mark.parametrize(("chart", "axes", "words"), [
    ("position", ["x", "w"], "components: x y z"),
    ("position", ["x", "x"], "x is named twice"),
    ("log", ["x", "rz"], "kept together or not at all"),
    ("zxz", ["yaw"], "components: x y z rz1 rx rz3"),
    ("position", "xy", "a non-empty list"),
    ("position", [], "a non-empty list"),
])
def test_a_bad_selection_is_one_line_naming_the_valid_components(chart, axes, words):
    with pytest.raises(InvalidValueError, match=words) as info:
        select_axes(get_chart(chart), axes)
    assert "\n" not in str(info.value)


def test_the_planar_arms_xy_and_yaw_tasks_are_the_closed_form(planar):
    rng = np.random.default_rng(5)
    xy = FrameTaskMap(planar, "tool", "position", ["x", "y"])
    xy_yaw = FrameTaskMap(planar, "tool", "zyx", ["x", "y", "yaw"])
    assert (xy.m, xy.redundancy, xy.position_rows) == (2, 2, 2)
    assert (xy_yaw.m, xy_yaw.redundancy, xy_yaw.position_rows, xy_yaw.axes) == (3, 1, 2, ("x", "y", "rz"))
    for theta in rng.uniform(-1.5, 1.5, (5, 4)):
        k, J = planar_closed_form(theta)
        kx, Jx = xy.value_and_jacobian(theta)
        assert np.allclose(kx, k[:2], atol=1e-12) and np.allclose(Jx, J[:2], atol=1e-12)
        ky, Jy = xy_yaw.value_and_jacobian_one(theta, k)
        assert np.allclose(ky, k, atol=1e-12) and np.allclose(Jy, J, atol=1e-12)


def test_a_kept_angle_alone_follows_its_reference_by_whole_turns(planar):
    task = FrameTaskMap(planar, "tool", "zyx", ["x", "y", "yaw"])
    theta = np.array([0.4, 0.3, 0.2, 0.1])
    k = planar_closed_form(theta)[0]
    shifted = task.value(theta, reference=k + [0, 0, 4 * np.pi])
    assert shifted[2] == pytest.approx(k[2] + 4 * np.pi, abs=1e-12)


def test_a_partial_panda_task_is_rows_of_its_frames_task_and_its_jacobian_matches_differences():
    robot = extjac.load_robot("panda", tip="panda_hand")
    whole = FrameTaskMap(robot, "panda_hand", "zyx")
    part = FrameTaskMap(robot, "panda_hand", "zyx", ["x", "z", "pitch"])
    assert part.identity.chart == "zyx[x z ry]" and part.whole.m == 6 and part.core_task() is None
    x = whole.reference + 0.05
    k, J = part.value_and_jacobian(x)
    kw, Jw = whole.value_and_jacobian(x)
    assert np.allclose(k, kw[[0, 2, 4]], atol=1e-12) and np.allclose(J, Jw[[0, 2, 4]], atol=1e-12)
    h = 1e-6  # central differences: error O(h²) ≈ 1e-12 times the third derivative, far below 1e-7
    fd = np.array([(part.value(x + h * e) - part.value(x - h * e)) / (2 * h) for e in np.eye(part.n)]).T
    assert np.allclose(fd, J, atol=1e-7)
    assert repr(pickle.loads(pickle.dumps(part))) == repr(part)


def test_positions_alone_are_the_position_charts_task(planar):
    assert FrameTaskMap(planar, "tool", "log", ["y", "x"]).identity.chart == "position[x y]"


def test_the_3d_position_of_a_planar_arm_is_rank_deficient_everywhere(planar):
    task = FrameTaskMap(planar, "tool", "position")
    with pytest.raises(RankDeficientTaskError, match=r"component z cannot be moved independently .*"
                                                     r"rank 2 of 3 .*--axes x y$"):
        check_task_rank(task, np.array([0.3, 0.2, 0.1, 0.4]))


def test_a_stretched_planar_arm_is_a_singular_start_not_a_bad_selection(planar):
    task = FrameTaskMap(planar, "tool", "position", ["x", "y"])
    with pytest.raises(RankDeficientTaskError, match=r"is singular for the task: its component x is a combination"
                                                     r".*rank 1 of 2"):
        check_task_rank(task, np.zeros(4))
    assert check_task_rank(task, np.array([0.3, 0.2, 0.1, 0.4])).full


def test_a_selected_circle_is_the_whole_frames_circle_components(planar):
    task = FrameTaskMap(planar, "tool", "position", ["x", "y"])
    x0 = np.array([0.3, 0.2, 0.1, 0.4])
    whole = CirclePath(task.whole.value(x0), 0.05, 2.0)
    path = SelectedPath(whole, task.selection.rows)
    y, _ = path.sample(np.linspace(0, 2, 8, endpoint=False))  # evenly around: their mean is the centre
    assert path.m == 2 and path.period == 2.0
    assert np.allclose(np.linalg.norm(y - y.mean(axis=0), axis=1), 0.05, atol=1e-12)


def test_cli_planar_arm_with_axes_x_y(capsys, tmp_path):
    """info shows m = 2 and r = 2; without --axes the 3-D task is refused in one line
    naming --axes x y; fit and five loops of repeat: the fitted design comes back to
    1e-9 rad a loop at most 1.10 times the pseudo-inverse's velocity norm."""
    robot = ["--robot", PLANAR, "--chart", "position"]
    assert main(["info", *robot, "--axes", "x", "y", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert (info["task_dim"], info["redundancy"], info["axes"]) == (2, 2, ["x", "y"])
    assert main(["fit", *robot, "--out", str(tmp_path / "h.json")]) == 2
    assert "--axes x y" in capsys.readouterr().err
    assert main(["fit", *robot, "--axes", "x", "y", "--out", str(tmp_path / "h.json")]) == 0
    capsys.readouterr()
    assert main(["repeat", *robot, "--axes", "x", "y", "--method", "pinv", str(tmp_path / "h.json"),
                 "--cycles", "5", "--json"]) == 0
    runs = json.loads(capsys.readouterr().out)["methods"]
    fitted = runs[str(tmp_path / "h.json")]
    assert fitted["status"] == "completed" and max(fitted["drift"]) <= 1e-9, fitted["drift"]
    assert runs["pinv"]["drift"][0] > 1e-4  # the pseudo-inverse is not repeatable: the loop tests something
    assert fitted["velocity_norm"] <= 1.10 * runs["pinv"]["velocity_norm"]


def test_cli_axes_with_several_frames_is_refused(capsys, tmp_path):
    robot = ["--robot", "baxter", "--tip", "left_gripper", "--tip", "right_gripper", "--axes", "x"]
    assert main(["fit", *robot, "--out", str(tmp_path / "h.json")]) == 2
    assert "--axes keeps components of one frame's task" in capsys.readouterr().err
    assert not (tmp_path / "h.json").exists()
