"""Tasks of several frames (:class:`MultiFrameTaskMap`), the joints left out because they
move none of the task's frames (:func:`keep_moving_joints`), and both in the CLI."""

from __future__ import annotations

import json
import pickle
from dataclasses import FrozenInstanceError

import numpy as np
import pytest

from extjac import backend
from extjac.cli import main
from extjac.errors import InvalidValueError, UnknownFrameError
from extjac.paths import CirclePath, Figure8Path, PolygonPath
from extjac.robot import JointMap, keep_moving_joints, load_robot
from extjac.task_maps import (
    REFERENCE_COND_MAX,
    FrameTaskMap,
    MultiFrameTaskMap,
    neighbourhood_condition,
)
from helpers import PANDA_FINGERS

GRIPPERS = ("left_gripper", "right_gripper")
BAXTER = ["--robot", "baxter", "--frame", GRIPPERS[0], "--frame", GRIPPERS[1]]
#: A two-arm posture of Baxter away from its singularities (rad): shoulders and elbows bent.
X_BAXTER = np.array([0.1, -0.5, 0.0, 1.3, 0.0, 0.3, 0.0, -0.1, -0.5, 0.0, 1.5, 0.0, 0.3, 0.0])


@pytest.fixture(scope="module")
def arms():
    """Baxter cut at both grippers: 14 joints."""
    return load_robot("baxter", tip=list(GRIPPERS))


@pytest.fixture(scope="module")
def task(arms):
    return MultiFrameTaskMap(arms, GRIPPERS, "log")


def _points(robot, count, seed):
    rng = np.random.default_rng(seed)
    return X_BAXTER + rng.uniform(-0.3, 0.3, size=(count, robot.nx))


# ----------------------------------------------------------------------------- the task map
def test_the_tips_and_the_sizes(arms, task):
    assert arms.tip == GRIPPERS and arms.tips == GRIPPERS and arms.default_frame == "left_gripper"
    assert arms.nx == 14 and task.n == 14 and task.m == 12 and task.redundancy == 2
    assert task.frames == GRIPPERS and task.frame == "left_gripper+right_gripper" and task.chart.name == "log"
    assert task.offsets.tolist() == [0, 6] and task.core_task() is None
    assert tuple(task.identity) == ("baxter", "left_gripper+right_gripper", "log")
    assert load_robot("baxter", tip=["left_gripper"]).tip == "left_gripper"  # one tip stays a name


def test_values_and_jacobians_are_those_of_each_frame_stacked(arms, task):
    single = [FrameTaskMap(arms, f, "log") for f in GRIPPERS]
    X = _points(arms, 6, seed=1)
    k, J = task.value_and_jacobian(X)
    assert k.shape == (6, 12) and J.shape == (6, 12, 14)
    for i, t in enumerate(single):
        ki, Ji = t.value_and_jacobian(X)
        assert np.abs(k[:, 6 * i:6 * i + 6] - ki).max() <= 1e-12
        assert np.abs(J[:, 6 * i:6 * i + 6] - Ji).max() <= 1e-12
        assert np.abs(task.spatial_jacobian(X)[:, 6 * i:6 * i + 6] - t.spatial_jacobian(X)).max() <= 1e-12
    for x, kx, Jx in zip(X, k, J, strict=True):  # the one-point hot path, and value / jacobian alone
        k1, J1 = task.value_and_jacobian_one(x)
        assert np.abs(k1 - kx).max() <= 1e-12 and np.abs(J1 - Jx).max() <= 1e-12
        assert np.abs(task.value(x) - kx).max() <= 1e-12 and np.abs(task.jacobian(x) - Jx).max() <= 1e-12


def test_a_changed_setting_is_a_new_task_map_and_it_pickles_as_its_settings(arms, task):
    for setting in ("frames", "chart", "tasks"):
        with pytest.raises(FrozenInstanceError, match=f"MultiFrameTaskMap is frozen: cannot assign to '{setting}'"):
            setattr(task, setting, None)
    back = pickle.loads(pickle.dumps(task))
    assert repr(back) == repr(task) and back.identity == task.identity and back.offsets.tolist() == [0, 6]
    x = X_BAXTER
    assert all(np.array_equal(a, b) for a, b in zip(back.value_and_jacobian_one(x), task.value_and_jacobian_one(x),
                                                    strict=True))


def test_the_reference_branch_is_split_per_frame(arms, task):
    """A reference 2π away on one frame's angle moves that frame's branch only."""
    x = X_BAXTER
    k = task.value(x)
    shifted = k.copy()
    axis = k[9:12] / np.linalg.norm(k[9:12])
    shifted[9:12] += 2 * np.pi * axis  # the right gripper's rotation vector, one turn further
    k_ref = task.value(x, reference=shifted)
    right = FrameTaskMap(arms, "right_gripper", "log").value(x, reference=shifted[6:])
    assert np.abs(k_ref[:6] - k[:6]).max() <= 1e-12 and np.abs(k_ref[6:] - right).max() <= 1e-12
    assert np.abs(k_ref[9:12] - k[9:12]).max() > 1.0  # the branch did change
    k_one, _ = task.value_and_jacobian(x, shifted)
    assert np.abs(k_one - k_ref).max() <= 1e-12
    with pytest.raises(Exception, match="reference"):
        task.value(x, reference=np.zeros(6))


@pytest.mark.parametrize("with_reference", [False, True])
def test_the_jacobian_by_central_differences(arms, task, with_reference):
    """J against central differences of k in the same chart (the log chart is taken
    relative to the reference's rotation, so each reference is its own chart)."""
    x = _points(arms, 1, seed=2)[0]
    ref = task.value(x) + 0.1 if with_reference else None
    h = 1e-6
    fd = np.column_stack([(task.value(x + h * e, ref) - task.value(x - h * e, ref)) / (2 * h) for e in np.eye(14)])
    # central differences: O(h²) truncation and 1e-16/h rounding, ~1e-9 on entries of order 1
    assert np.abs(fd - task.jacobian(x, ref)).max() < 1e-7


def test_both_backends_agree(task):
    X = _points(task.robot, 3, seed=3)
    k, J = task.value_and_jacobian(X[0])
    with backend.use("python"):
        k_py, J_py = task.value_and_jacobian(X[0])
    assert np.abs(k - k_py).max() <= 1e-12 and np.abs(J - J_py).max() <= 1e-12


def test_the_reference_is_regular_and_inside_the_limits(task):
    x = task.reference
    limits = task.joint_limits
    assert limits.contains(x)
    # κ_ρ of the stacked task, measured here (the choice's own number is not used)
    assert float(neighbourhood_condition(task, x)[0]) <= REFERENCE_COND_MAX
    assert np.array_equal(task.reference, x)  # computed once


def test_targets_from_placements(arms, task):
    import pinocchio as pin

    rng = np.random.default_rng(4)
    placements = [pin.SE3(pin.exp3(rng.normal(size=3) * 0.5), rng.normal(size=3)) for _ in GRIPPERS]
    y = task.target(placements)
    for i, (f, p) in enumerate(zip(GRIPPERS, placements, strict=True)):
        assert np.abs(y[6 * i:6 * i + 3] - p.translation).max() == 0.0
        assert np.abs(pin.exp3(y[6 * i + 3:6 * i + 6]) - p.rotation).max() < 1e-12
        assert np.array_equal(y[6 * i:6 * i + 6], FrameTaskMap(arms, f, "log").target(p))
    with pytest.raises(InvalidValueError, match="one for each of the 2 frames"):
        task.target(placements[:1])


def test_bad_frames_are_refused(arms):
    with pytest.raises(UnknownFrameError, match="nosuchframe"):
        MultiFrameTaskMap(arms, ["left_gripper", "nosuchframe"])
    with pytest.raises(InvalidValueError, match="more than once"):
        MultiFrameTaskMap(arms, ["left_gripper", "left_gripper"])
    with pytest.raises(InvalidValueError, match="single string"):
        MultiFrameTaskMap(arms, "left_gripper")
    with pytest.raises(InvalidValueError, match="dimension 18"):
        MultiFrameTaskMap(arms, ["left_gripper", "right_gripper", "left_wrist"])


# ----------------------------------------------------------------------- joints left out
def test_keep_moving_joints_reduces_the_loaded_model():
    full = load_robot("baxter")
    left = keep_moving_joints(full, "left_gripper")
    assert left.nx == 7 and left.joint_names == ["left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1",
                                                  "left_w2"]
    assert set(left.excluded_joints) == set(full.joint_names) - set(left.joint_names)
    assert set(left.excluded_joints) <= set(left.locked_joints)
    kept = [full.joint_names.index(j) for j in left.joint_names]
    x = full.x_reference.copy()
    x[kept] += 0.2
    # the frame moves the same on the reduced model (the joints left out sit at the reference)
    assert np.abs(FrameTaskMap(left, "left_gripper").value(x[kept])
                  - FrameTaskMap(full, "left_gripper").value(x)).max() < 1e-12
    polycrank = load_robot("polycrank")
    assert keep_moving_joints(polycrank, "tool") is polycrank  # every joint moves its tool
    with pytest.raises(UnknownFrameError, match="nosuchframe"):
        keep_moving_joints(full, ["left_gripper", "nosuchframe"])


def test_keep_moving_joints_carries_the_joint_map():
    """x = T v + c with T mixing the fingers into the arm: T' = T_kk, c' = c_k + T_ke v_e."""
    rng = np.random.default_rng(5)
    T = np.eye(9) + np.triu(rng.uniform(-0.5, 0.5, size=(9, 9)), 1)
    full = load_robot("panda", joint_map=JointMap(T, rng.normal(size=9)))
    arm = keep_moving_joints(full, "panda_hand_tcp")
    assert arm.nx == 7 and arm.excluded_joints == PANDA_FINGERS
    v = full.joint_map.to_v(full.x_from_q(full.q_reference))  # the fingers at the reference
    v[:7] += rng.uniform(-0.3, 0.3, size=7)
    x = full.joint_map.to_x(v)
    assert np.abs(FrameTaskMap(arm, "panda_hand_tcp").value(x[:7])
                  - FrameTaskMap(full, "panda_hand_tcp").value(x)).max() < 1e-12


# ------------------------------------------------------------------------------ the paths
def test_loops_move_every_frame_position():
    start = np.arange(12.0) / 10
    for path in (CirclePath(start, 0.05, 10.0, positions=(0, 6)), Figure8Path(start, 0.05, 10.0, positions=(0, 6))):
        y, dy = path.sample(np.array([0.0, 2.5, 7.0]))
        assert np.abs(y[0] - start).max() <= 1e-15
        assert np.abs((y[:, 0:3] - start[0:3]) - (y[:, 6:9] - start[6:9])).max() <= 1e-15  # the same shift
        assert np.array_equal(y[:, 3:6], np.repeat(start[None, 3:6], 3, 0)) and np.all(dy[:, 3:6] == 0)
        assert np.abs(y[1, :3] - start[:3]).max() > 0.01
        one = type(path)(start[:6], 0.05, 10.0)  # one frame: the same curve
        assert np.array_equal(one.sample(np.array([2.5, 7.0]))[0][:, :3], y[1:, :3])
    corner = np.concatenate([start[:3] + [0.1, 0, 0], start[6:9] + [0, 0.1, 0]])
    poly = PolygonPath(start, corner[None], 10.0, positions=(0, 6))
    y, _ = poly.sample(np.array([0.0, 5.0]))
    assert np.abs(y[1, [0, 1, 2, 6, 7, 8]] - corner).max() < 1e-12 and np.abs(y[0] - start).max() == 0.0
    with pytest.raises(InvalidValueError, match="do not overlap"):
        CirclePath(start, 0.05, positions=(0, 2))


# -------------------------------------------------------------------------------- the CLI
def _run(capsys, argv, code=0):
    assert main(argv) == code
    return capsys.readouterr()


def test_a_two_gripper_fit_then_repeat_returns(capsys, tmp_path):
    """Degree 2 on a small box; both hands on circles: the fitted map comes back, pinv drifts."""
    out = tmp_path / "baxter.json"
    fitted = json.loads(_run(capsys, ["fit", *BAXTER, "--degree", "2", "--half-width", "0.1", "--out", str(out),
                                      "--json"]).out)
    assert fitted["frame"] == "left_gripper+right_gripper" and len(fitted["leaf"]) == 2
    captured = _run(capsys, ["repeat", *BAXTER, "--method", str(out), "pinv", "--radius", "0.01", "--cycles", "2",
                             "--json"])
    result = json.loads(captured.out)
    assert result["frame"] == "left_gripper+right_gripper"
    assert "head_pan" in result["excluded_joints"] and len(result["x0"]) == 14
    fit_run, pinv_run = result["methods"][str(out)], result["methods"]["pinv"]
    assert fit_run["status"] == "completed" and max(fit_run["drift"]) < 1e-9
    assert pinv_run["drift"][-1] > 1e-4
    assert "extjac repeat: left out 5 joints that do not move left_gripper or right_gripper" in captured.err


def test_solve_takes_twelve_target_numbers(capsys):
    fk = json.loads(_run(capsys, ["fk", *BAXTER, "--x", *map(str, X_BAXTER), "--json"]).out)
    assert len(fk["target"]) == 12 and fk["frames"] == list(GRIPPERS) and len(fk["position"]) == 2
    out = json.loads(_run(capsys, ["solve", *BAXTER, "--target", *map(str, fk["target"]), "--json"]).out)
    assert out["status"] == "completed" and out["frame"] == "left_gripper+right_gripper"
    x = np.array(out["x_final"])
    k = MultiFrameTaskMap(load_robot("baxter", tip=list(GRIPPERS)), GRIPPERS).value(x)
    assert np.abs(k - fk["target"]).max() < 1e-3
    err = _run(capsys, ["solve", *BAXTER, "--target", "1", "2", "3"], code=2).err
    assert "expected 12 values, got 3" in err


def test_tiago_keeps_the_eight_joints_that_move_its_tool(capsys):
    captured = _run(capsys, ["fk", "--robot", "tiago", "--frame", "arm_tool_link", "--json"])
    out = json.loads(captured.out)
    assert out["n"] == 8 and len(out["excluded_joints"]) == 40
    assert {"head_1_joint", "wheel_left_joint", "hand_thumb_joint"} <= set(out["excluded_joints"])
    line = captured.err.strip()
    assert len(captured.err.splitlines()) == 1
    assert line.startswith("extjac fk: left out 40 joints that do not move arm_tool_link (locked at the reference "
                           "configuration): ") and line.endswith(" (+34 more)")
    info = json.loads(_run(capsys, ["info", "--robot", "tiago", "--frame", "arm_tool_link", "--json"]).out)
    assert info["joints"] == ["torso_lift_joint", *(f"arm_{i}_joint" for i in range(1, 8))]
    solved = json.loads(_run(capsys, ["solve", "--robot", "tiago", "--frame", "arm_tool_link", "--target",
                                      *map(str, out["target"]), "--limits", "ignore", "--json"]).out)
    assert solved["excluded_joints"] == out["excluded_joints"] and len(solved["x_final"]) == 8


def test_panda_leaves_its_fingers_out_unless_locked(capsys):
    captured = _run(capsys, ["fk", "--robot", "panda", "--json"])
    assert json.loads(captured.out)["excluded_joints"] == list(PANDA_FINGERS) and json.loads(captured.out)["n"] == 7
    assert "left out 2 joints that do not move panda_hand_tcp" in captured.err
    captured = _run(capsys, ["fk", "--robot", "panda", "--lock", *PANDA_FINGERS, "--json"])
    assert json.loads(captured.out)["excluded_joints"] == [] and captured.err == ""


def test_polycrank_is_unchanged(capsys):
    captured = _run(capsys, ["fk", "--json"])
    assert json.loads(captured.out)["excluded_joints"] == [] and json.loads(captured.out)["n"] == 7
    assert "left out" not in captured.err


@pytest.mark.parametrize("command", [["fk"], ["solve", "--target", "0", "0", "0"], ["info"]])
def test_a_bad_frame_among_several_is_named(capsys, command):
    err = _run(capsys, [*command, "--robot", "baxter", "--frame", "left_gripper", "--frame", "left_grip"],
               code=2).err
    assert len(err.strip().splitlines()) == 1 and "unknown frame 'left_grip'" in err


def test_every_frame_path_is_traced():
    """The animation draws one trace a frame (the first under ``trace``, as for one frame)."""
    from types import SimpleNamespace

    from extjac.viz.tool_path import add_traces

    nodes: list[str] = []

    class _Node:
        def __init__(self, path):
            self.path = path

        def set_object(self, *args):
            nodes.append(self.path)

        def set_transform(self, *args):
            pass

    class _Viewer:
        def __getitem__(self, path):
            return _Node(path)

    robot = load_robot("baxter", tip=list(GRIPPERS))
    tools = [FrameTaskMap(robot, f, "position") for f in GRIPPERS]
    traj = SimpleNamespace(x=np.vstack([X_BAXTER, X_BAXTER + 0.1]))  # what the traces read of a Trajectory
    add_traces(_Viewer(), "root", tools, traj, "#1f77b4", 0.01, 0)
    assert {"root/trace/tube", "root/trace2/tube", "root/trace/end", "root/trace2/end"} <= set(nodes)


def test_a_two_arm_degree_4_fit_returns_on_both_circles(capsys, tmp_path):
    """Degree 4 over both arms (3059 Legendre polynomials, r = 2) on the default box:
    both hands on circles, the map comes back within 1e-9 rad; the Ritz system stays
    well conditioned."""
    out = tmp_path / "baxter4.json"
    fitted = json.loads(_run(capsys, ["fit", *BAXTER, "--degree", "4", "--rule", "sobol", "--points", "4096",
                                      "--out", str(out), "--json"]).out)
    assert len(fitted["coefficients"]) == 3059 and fitted["condition"] < 1e4 and fitted["points"] == 4096
    result = json.loads(_run(capsys, ["repeat", *BAXTER, "--method", str(out), "--cycles", "2", "--json"]).out)
    run = result["methods"][str(out)]
    assert run["status"] == "completed" and max(run["drift"]) < 1e-9


def test_a_geometric_fit_over_too_many_coordinates_is_refused(capsys, tmp_path):
    out = tmp_path / "g.json"
    err = _run(capsys, ["fit", *BAXTER, "--design", "geometric", "--out", str(out)], code=2).err.strip().splitlines()
    assert "E(h) of the geometric design needs Gauss 4 nodes over the 10 coordinates omega depends on" in err[-1]
    assert "solve or repeat with --method geometric" in err[-1] and not out.exists()
