"""Task maps through Pinocchio: values, Jacobians against finite differences, batching."""

from __future__ import annotations

import pickle
from dataclasses import FrozenInstanceError

import numpy as np
import pytest
import scipy.linalg

import extjac
from extjac import backend
from extjac import polycrank as pc
from extjac.errors import ChartError, InvalidValueError, ShapeError, UnknownFrameError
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
        except ChartError:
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
        # one point takes the one-point path (the chart's one-rotation angles)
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


@pytest.mark.parametrize("robot, frame, chart, error, fragment", [
    (None, "tool", "zxz", InvalidValueError, "robot must be an extjac.robot.Robot, got NoneType"),
    ("polycrank", "tool", "zxz", InvalidValueError,
     r"robot must be an extjac.robot.Robot, got str \(load it first: extjac.load_robot\('polycrank'\)\)"),
    ("robot", 7, "zxz", InvalidValueError, "frame must be a frame's name .* got int"),
    ("robot", b"tool", "zxz", InvalidValueError, "frame must be a frame's name .* got bytes"),
    ("robot", "tool", None, ChartError, "chart must be a name or a Chart, got NoneType"),
])
def test_argument_types(polycrank_robot, robot, frame, chart, error, fragment):
    robot = polycrank_robot if robot == "robot" else robot
    with pytest.raises(error, match=fragment) as err:
        extjac.FrameTaskMap(robot, frame, chart)
    assert "\n" not in str(err.value)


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


# ------------------------------------------------------------------ regular references


@pytest.fixture(scope="module")
def xarm7_task():
    return extjac.FrameTaskMap(extjac.load_robot("xarm7"), chart="zxz")


def test_a_singular_reference_is_moved_to_a_regular_one_inside_the_limits(xarm7_task):
    """xArm7's zero posture (arm straight up, wrist axes aligned) is singular."""
    from extjac.task_maps import (
        REFERENCE_COND_MAX,
        REFERENCE_COND_TARGET,
        REFERENCE_MARGIN,
        neighbourhood_condition,
        spatial_condition,
    )

    robot = xarm7_task.robot
    assert np.array_equal(robot.x_reference, np.zeros(7)) and spatial_condition(xarm7_task, robot.x_reference) > 1e15
    choice = xarm7_task.reference_choice
    x = xarm7_task.reference
    assert choice.moved and np.array_equal(x, choice.x) and choice.start_condition > 1e15
    assert choice.condition <= REFERENCE_COND_TARGET < REFERENCE_COND_MAX
    assert np.isclose(neighbourhood_condition(xarm7_task, x)[0], choice.condition)
    assert spatial_condition(xarm7_task, x) <= choice.condition  # the point is part of its neighbourhood
    limits = robot.joint_limits
    assert limits.contains(x) and np.all(x >= limits.lower + REFERENCE_MARGIN - 1e-12)
    assert np.all(x <= limits.upper - REFERENCE_MARGIN + 1e-12)
    assert "cond 3.12e+16" in choice.reason or "> 100" in choice.reason


def test_the_reference_is_computed_once_deterministically_and_handed_out_as_copies(xarm7_task):
    first = xarm7_task.reference_choice
    assert xarm7_task.reference_choice is first  # computed once
    again = extjac.FrameTaskMap(xarm7_task.robot, chart="log").reference  # another task map, same search
    assert np.array_equal(again, first.x)
    x = xarm7_task.reference
    x[0] += 1.0  # a copy: the task's reference does not move
    assert np.array_equal(xarm7_task.reference, first.x) and not first.x.flags.writeable


def test_a_regular_reference_is_kept(panda_robot):
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "zxz")
    assert np.array_equal(task.reference, panda_robot.x_reference)
    assert not task.reference_choice.moved and task.reference_choice.condition < 10
    assert task.reference_choice.reason.startswith("the robot's reference, cond")


def test_a_straight_elbow_is_moved():
    """Baxter's left arm at zero has its (offset) elbow nearly straight: the spatial
    Jacobian is singular within 0.25 rad, the search bends the elbow."""
    from extjac.task_maps import REFERENCE_COND_MAX, spatial_condition

    baxter = extjac.load_robot("baxter", tip="left_gripper")
    task = extjac.FrameTaskMap(baxter, "left_gripper", "zxz")
    choice = task.reference_choice
    elbow = baxter.joint_names.index("left_e1")
    assert spatial_condition(task, baxter.x_reference) < REFERENCE_COND_MAX  # regular at the point itself ...
    assert choice.moved and choice.start_condition > 5 * REFERENCE_COND_MAX  # ... not around it
    assert choice.condition <= REFERENCE_COND_MAX and abs(task.reference[elbow]) > 0.5
    assert baxter.joint_limits.contains(task.reference)


def test_a_start_outside_the_limits_is_brought_inside(panda_robot):
    """The Panda at all-zero angles: outside the limits (joint 4) and straight (singular)."""
    from extjac.task_maps import REFERENCE_COND_MAX, regular_reference, spatial_condition

    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "zxz")
    limits = panda_robot.joint_limits
    start = np.zeros(7)
    assert not limits.contains(start) and spatial_condition(task, start) > 1e15
    choice = regular_reference(task, start)
    assert limits.contains(choice.x) and choice.condition <= REFERENCE_COND_MAX and choice.moved
    assert choice.start_condition > 1e15  # outside the limits: the condition at the point
    assert "brought inside the joint limits" in choice.reason
    assert np.array_equal(regular_reference(task, start).x, choice.x)  # deterministic
    other = regular_reference(task, start, seed=1)
    assert limits.contains(other.x) and other.condition <= REFERENCE_COND_MAX
    with pytest.raises(ShapeError, match="start"):
        regular_reference(task, np.zeros(6))


def test_unbounded_joints_keep_their_reference_angle():
    """Kinova's joints 1, 4, 6 are unbounded (cos, sin); the reference is regular."""
    kinova = extjac.load_robot("kinova")
    task = extjac.FrameTaskMap(kinova, "j2s6s200_end_effector", "position")
    assert kinova.joint_limits.contains(task.reference)
    assert task.reference_choice.condition < 10


def test_spatial_condition_is_infinite_where_the_jacobian_loses_rank(xarm7_task):
    from extjac.task_maps import spatial_condition

    X = np.array([np.zeros(7), xarm7_task.reference])
    cond = spatial_condition(xarm7_task, X)
    assert cond.shape == (2,) and cond[0] > 1e15 and 1 <= cond[1] < 100
    assert spatial_condition(xarm7_task, X[1]) == cond[1]


# ------------------------------------------------------------------ the reference
@pytest.mark.parametrize("chart", ["zxz", "log", "position"])
def test_the_reference_is_checked_like_x(polycrank_task, chart):
    """A NaN, inf, complex or misshapen reference is an error, in the batch and on one
    point, for every chart (also for one without angles, which does not use it)."""
    from extjac.errors import InvalidValueError

    task = extjac.FrameTaskMap(polycrank_task.robot, "tool", chart)
    X = np.stack([pc.PROBLEM_1.x0, pc.PROBLEM_2.x0])
    good = task.value(pc.PROBLEM_1.x0)
    for x in (X, pc.PROBLEM_1.x0, list(pc.PROBLEM_1.x0)):
        with pytest.raises(InvalidValueError, match="reference: all values must be finite, got nan"):
            task.jacobian(x, reference=np.full(task.m, np.nan))
        with pytest.raises(InvalidValueError, match="reference: all values must be finite, got inf"):
            task.value(x, reference=np.r_[good[:-1], np.inf])
        with pytest.raises(InvalidValueError, match="reference: expected real numbers, got complex values"):
            task.value_and_jacobian(x, reference=good + 0j)
        with pytest.raises(ShapeError, match="reference: expected"):
            task.jacobian(x, reference=good[:-1])
    with pytest.raises(ShapeError, match=rf"reference: expected shape \({task.m},\) or \(2, {task.m}\), got \(3, "):
        task.jacobian(X, reference=np.stack([good] * 3))
    assert np.all(np.isfinite(task.jacobian(X, reference=np.stack([good, good]))))
    assert np.allclose(task.jacobian(pc.PROBLEM_1.x0, reference=list(good)), task.jacobian(X, reference=good)[0])


def test_complex_configurations_are_refused(polycrank_task):
    from extjac.errors import InvalidValueError
    from extjac.task_maps.reference import neighbourhood_condition, regular_reference, spatial_condition

    x = pc.PROBLEM_1.x0 + 1e-3j
    for call in (polycrank_task.value, polycrank_task.jacobian, polycrank_task.spatial_jacobian,
                 lambda v: spatial_condition(polycrank_task, v), lambda v: neighbourhood_condition(polycrank_task, v),
                 lambda v: polycrank_task.value(np.stack([v, v]))):
        with pytest.raises(InvalidValueError, match="expected real numbers, got complex values"):
            call(x)
    with pytest.raises(InvalidValueError, match="start: expected real numbers"):
        regular_reference(polycrank_task, x)
    with pytest.raises(InvalidValueError, match="radius must be positive and finite, got nan"):
        regular_reference(polycrank_task, radius=float("nan"))


# ----------------------------------------------------------------------------- frozen
@pytest.mark.parametrize("setting", ["chart", "frame", "frame_id", "robot", "m"])
def test_a_changed_setting_is_a_new_task_map(polycrank_robot, setting):
    task = extjac.FrameTaskMap(polycrank_robot, "tool", "zxz")
    before = getattr(task, setting)
    with pytest.raises(FrozenInstanceError, match=f"FrameTaskMap is frozen: cannot assign to '{setting}'"):
        setattr(task, setting, extjac.charts.get_chart("log") if setting == "chart" else 0)
    assert getattr(task, setting) is before


def test_the_compiled_twin_is_built_once_with_the_task_map(polycrank_robot):
    if not backend.available():
        pytest.skip(f"no compiled core: {backend.unavailable_reason()}")
    with backend.use("python"):
        task = extjac.FrameTaskMap(polycrank_robot, "tool", "log")  # made under the reference: a twin all the same
        assert task.core_task() is None
    with backend.use("core"):
        twin = task.core_task()
        assert twin is not None and task.core_task() is twin


def test_a_task_map_pickles_as_its_robot_frame_and_chart(polycrank_robot):
    task = extjac.FrameTaskMap(polycrank_robot, "tool", "zyx")
    reference = task.reference  # computed once, and not shipped
    back = pickle.loads(pickle.dumps(task))
    assert repr(back) == repr(task) and back.identity == task.identity and "reference_choice" not in vars(back)
    assert np.array_equal(back.reference, reference)
    x = np.array(pc.PROBLEM_1.x0)
    for which in ["python"] + (["core"] if backend.available() else []):
        with backend.use(which):
            assert np.array_equal(back.value_and_jacobian_one(x)[1], task.value_and_jacobian_one(x)[1])
            assert (back.core_task() is None) == (which == "python")
