"""Task maps through Pinocchio: values, Jacobians against finite differences, batching."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import extjac
from extjac import polycrank as pc
from extjac.errors import ShapeError, UnknownFrameError
from helpers import central_difference


@pytest.fixture(scope="module")
def panda_configs(panda_robot):
    rng = np.random.default_rng(11)
    lo, hi = panda_robot.lower_limits, panda_robot.upper_limits
    return rng.uniform(lo + 0.1, hi - 0.1, size=(12, 7))


@pytest.mark.parametrize("chart", ["zxz", "zyx", "xyz", "position"])
def test_panda_jacobian_matches_finite_differences(panda_robot, panda_configs, chart):
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", chart)
    for x in panda_configs:
        ref = task.value(x)
        try:
            J = task.jacobian(x, reference=ref)
        except extjac.ChartError:
            continue  # this orientation is at the chart's gimbal lock
        J_fd = central_difference(lambda y, ref=ref: task.value(y, reference=ref), x)
        assert np.max(np.abs(J - J_fd)) <= 1e-7


def test_panda_task_is_6d_with_redundancy_1(panda_robot):
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "zxz")
    assert (task.n, task.m, task.redundancy) == (7, 6, 1)
    position = extjac.FrameTaskMap(panda_robot, "panda_hand", "position")
    assert position.redundancy == 4


def test_batched_equals_one_at_a_time(panda_robot, panda_configs):
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "zyx")
    k, J = task.value_and_jacobian(panda_configs)
    assert k.shape == (12, 6) and J.shape == (12, 6, 7)
    for i, x in enumerate(panda_configs):
        ki, Ji = task.value_and_jacobian(x)
        # one point takes the hot path (closed-form angles, one Pinocchio call)
        assert np.allclose(ki, k[i], rtol=0, atol=1e-12) and np.allclose(Ji, J[i], rtol=0, atol=1e-12)
        assert np.array_equal(task.value(x), k[i]) and np.allclose(task.jacobian(x), J[i], rtol=0, atol=1e-12)


@pytest.mark.parametrize("chart", ["zxz", "xyz", "zyx", "yxy", "log", "position"])
def test_one_point_path_equals_the_batch_with_a_reference(chart):
    robot = extjac.load_robot("polycrank")
    task = extjac.FrameTaskMap(robot, "tool", chart)
    rng = np.random.default_rng(4)
    X = rng.uniform(-3, 3, size=(40, 7))
    Y = task.value(X) + rng.normal(scale=0.3, size=(40, task.m))  # references near, not at, k(x)
    k, J = task.value_and_jacobian(X, reference=Y)
    for i in range(len(X)):
        ki, Ji = task.value_and_jacobian(X[i], reference=Y[i])
        assert np.allclose(ki, k[i], rtol=0, atol=1e-11)
        assert np.allclose(Ji, J[i], rtol=0, atol=1e-9 * max(1.0, np.abs(J[i]).max()))


def test_one_point_path_rejects_bad_values():
    task = extjac.FrameTaskMap(extjac.load_robot("polycrank"), "tool", "zxz")
    with pytest.raises(extjac.errors.InvalidValueError, match="x: all values must be finite, got nan at index 2"):
        task.value_and_jacobian(np.array([0.1, 0.2, np.nan, 0.4, 0.5, 0.6, 0.7]))
    with pytest.raises(extjac.errors.ShapeError, match="reference"):
        task.value_and_jacobian(np.full(7, 0.3), reference=np.zeros(5))


def test_null_space_does_not_depend_on_the_chart(panda_robot, panda_configs):
    charts = [extjac.FrameTaskMap(panda_robot, "panda_hand", c) for c in ("zxz", "zyx", "xzx")]
    spatial = charts[0].spatial_jacobian(panda_configs)
    for x, Js in zip(panda_configs, spatial, strict=True):
        n_ref = scipy.linalg.null_space(Js)[:, 0]
        for task in charts:
            n = scipy.linalg.null_space(task.jacobian(x))[:, 0]
            assert abs(abs(n @ n_ref) - 1) <= 1e-9


def test_polycrank_jacobian_is_in_x_not_q(polycrank_robot, polycrank_task):
    """J_x = J_q T⁻¹: moving x4 alone moves only joint 4 and compensates joints 5, 6 in q."""
    x = np.array(pc.PROBLEM_1.x0)
    J_x = polycrank_task.jacobian(x, reference=pc.kinematics(x))
    assert np.allclose(J_x, pc.jacobian(x), atol=1e-12)
    J_q = J_x @ pc.T
    assert not np.allclose(J_q, J_x)


def test_problem2_starts_on_the_targets_branch(polycrank_task):
    p = pc.PROBLEM_2
    k = polycrank_task.value(p.x0, reference=p.target)
    assert np.isclose(k[3], np.pi, atol=1e-14)
    assert np.allclose(polycrank_task.error(p.x0, p.target), pc.kinematics(p.x0) - p.target, atol=1e-12)


def test_kinematics_fields(polycrank_task):
    kin = polycrank_task.kinematics(pc.PROBLEM_1.x0)
    assert kin.position.shape == (1, 3) and kin.rotation.shape == (1, 3, 3)
    assert kin.linear.shape == (1, 3, 7) and kin.angular.shape == (1, 3, 7)
    assert np.allclose(kin.rotation[0] @ kin.rotation[0].T, np.eye(3), atol=1e-14)


def test_default_frame(polycrank_robot):
    assert extjac.FrameTaskMap(polycrank_robot).frame == "tool"


def test_unknown_frame_lists_the_frames(polycrank_robot):
    with pytest.raises(UnknownFrameError) as err:
        extjac.FrameTaskMap(polycrank_robot, "gripper")
    assert "unknown frame 'gripper'" in str(err.value) and "tool" in str(err.value)
    assert "link7" in err.value.frames


@pytest.mark.parametrize("bad, fragment", [
    (np.zeros(6), "x: expected 7 values, got 6"),
    (np.zeros((3, 8)), r"x: expected shape \(7,\) or \(N, 7\), got \(3, 8\)"),
    (np.full(7, np.nan), "x: all values must be finite"),
])
def test_bad_configurations(polycrank_task, bad, fragment):
    with pytest.raises(extjac.ExtjacError, match=fragment):
        polycrank_task.value(bad)


def test_bad_target(polycrank_task):
    with pytest.raises(ShapeError, match="target: expected 6 values, got 3"):
        polycrank_task.error(pc.PROBLEM_1.x0, [0.0, 0.0, 1.0])
    with pytest.raises(ShapeError, match="reference"):
        polycrank_task.value(pc.PROBLEM_1.x0, reference=np.zeros(4))


@pytest.mark.parametrize("chart", ["position", "log"])
def test_one_point_path_with_unbounded_joints_equals_the_batch(chart):
    """Kinova: three unbounded joints stored as (cos, sin), so q is not affine in x."""
    kinova = extjac.load_robot("kinova")
    task = extjac.FrameTaskMap(kinova, chart=chart)
    X = np.random.default_rng(9).uniform(-2.5, 2.5, size=(15, kinova.nx))
    k, J = task.value_and_jacobian(X)
    for i, x in enumerate(X):
        ki, Ji = task.value_and_jacobian(x)
        assert np.allclose(ki, k[i], rtol=0, atol=1e-12) and np.allclose(Ji, J[i], rtol=0, atol=1e-10)
