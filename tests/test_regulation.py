"""Point-to-point IK with the discrete algorithm run to convergence (extjac.regulation)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import extjac
from extjac import polycrank as pc
from extjac.errors import InvalidValueError, ShapeError
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.regulation import STATUSES, RegulateOptions, regulate


@pytest.fixture(scope="module")
def hand(panda_robot):
    return extjac.FrameTaskMap(panda_robot, "panda_hand", "log")


def _placement(robot, frame, x):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q_from_x(x))
    return data.oMf[robot.frame_id(frame)].copy()


def _errors(robot, frame, x, target):
    M = _placement(robot, frame, x)
    return np.linalg.norm(M.translation - target.translation), np.linalg.norm(pin.log3(target.rotation.T @ M.rotation))


@pytest.mark.parametrize("seed", range(5))
def test_pinv_reaches_a_nearby_placement_checked_by_pinocchio(panda_robot, hand, seed):
    rng = np.random.default_rng(seed)
    goal = panda_robot.x_reference + rng.uniform(-0.5, 0.5, 7)
    target = _placement(panda_robot, "panda_hand", goal)
    start = goal + rng.uniform(-0.3, 0.3, 7)
    res = regulate(hand, PseudoInverse(), start, hand.target(target), RegulateOptions(tolerance=1e-9))
    assert res.status == "converged" and res.success
    assert res.iterations <= 7  # Newton: quadratic convergence from 0.3 rad
    pos, ang = _errors(panda_robot, "panda_hand", res.x, target)
    assert pos <= 1e-9 and ang <= 1e-9
    assert np.isclose(pos, res.position_error, atol=1e-12) and np.isclose(ang, res.orientation_error, atol=1e-12)


def test_extended_jacobian_regulation_on_polycrank_problem1():
    task = extjac.FrameTaskMap(extjac.load_robot("polycrank"), "tool", "zxz")
    p = pc.PROBLEM_1
    for inverse in (PseudoInverse(), ExtendedJacobian(pc.eq28_augmenter())):
        res = regulate(task, inverse, p.x0, p.target, RegulateOptions(tolerance=1e-10))
        assert res.success, res
        assert np.max(np.abs(pc.kinematics(res.x) - p.target)) <= 1e-10


def test_extended_jacobian_keeps_h_to_second_order():
    """Each step has Dh Δx = 0, so h drifts only by O(|Δx|²): halving the gain halves
    the drift (γ → 0 is the continuous, exactly repeatable algorithm), while the
    pseudo-inverse's change of h is the continuous motion's own and stays."""
    task = extjac.FrameTaskMap(extjac.load_robot("polycrank"), "tool", "zxz")
    h = pc.eq28_augmenter()
    p = pc.PROBLEM_1

    def drift(inverse, gain):
        res = regulate(task, inverse, p.x0, p.target, RegulateOptions(gain=gain, max_iterations=5000, tolerance=1e-9))
        assert res.success
        return abs(float(h.value(res.x)[0] - h.value(p.x0)[0]))

    ext = [drift(ExtendedJacobian(h), g) for g in (0.1, 0.05, 0.025)]
    pinv = [drift(PseudoInverse(), g) for g in (0.1, 0.05, 0.025)]
    assert 0.4 < ext[1] / ext[0] < 0.6 and 0.4 < ext[2] / ext[1] < 0.6
    assert ext[2] < 0.05 * pinv[2] and 0.9 < pinv[2] / pinv[0] < 1.1


def test_kinematic_singularity_stops_without_nan():
    task = extjac.FrameTaskMap(extjac.load_robot("polycrank"), "tool", "zxz")
    x = np.array(pc.PROBLEM_1.x0)
    x[3] = x[4] = 0.0
    res = regulate(task, PseudoInverse(), x, pc.PROBLEM_1.target)
    assert res.status == "kinematic_singularity" and not res.success
    assert np.all(np.isfinite(res.x)) and res.condition > 1e8


def test_chart_singularity_is_a_status():
    task = extjac.FrameTaskMap(extjac.load_robot("polycrank"), "tool", "zxz")
    x = np.array(pc.PROBLEM_1.x0)
    x[5] = 0.0  # the ZXZ chart's gimbal lock (sin x6 = 0)
    res = regulate(task, PseudoInverse(), x, pc.PROBLEM_1.target)
    assert res.status == "chart_singularity" and res.iterations == 0


def test_max_iterations(hand, panda_robot):
    target = hand.target(_placement(panda_robot, "panda_hand", panda_robot.x_reference + 0.3))
    res = regulate(hand, PseudoInverse(), panda_robot.x_reference, target, RegulateOptions(max_iterations=1))
    assert res.status == "not_converged" and res.iterations == 1 and res.position_error > 1e-6


def test_answer_outside_the_limits_is_reported_or_clamped(hand, panda_robot):
    """Joint 1 of the Panda ends at 2.8973: a target made beyond it is reached outside."""
    goal = panda_robot.x_reference.copy()
    goal[0] = 3.05
    start = goal.copy()
    start[0] = 2.85
    target = hand.target(_placement(panda_robot, "panda_hand", goal))
    free = regulate(hand, PseudoInverse(), start, target)
    assert free.status == "outside_limits" and not free.success and free.x[0] > panda_robot.upper_limits[0]
    ignored = regulate(hand, PseudoInverse(), start, target, RegulateOptions(limits="ignore"))
    assert ignored.status == "converged"
    clamped = regulate(hand, PseudoInverse(), start, target, RegulateOptions(limits="clamp"))
    assert clamped.x[0] <= panda_robot.upper_limits[0] + 1e-12
    assert clamped.status in STATUSES


@pytest.mark.parametrize(
    "kwargs, error, fragment",
    [
        ({"tolerance": 0.0}, InvalidValueError, "tolerance must be positive and finite, got 0.0"),
        ({"orientation_tolerance": float("nan")}, InvalidValueError, "orientation_tolerance must be positive"),
        ({"gain": 2.5}, InvalidValueError, r"gain must be in \(0, 2\)"),
        ({"max_iterations": -1}, InvalidValueError, r"max_iterations must be an integer in \[0, 10000000\], got -1"),
        ({"max_iterations": "ten"}, InvalidValueError, r"max_iterations must be an integer in \[0, 10000000\], got 't"),
        ({"max_iterations": True}, InvalidValueError, "max_iterations must be an integer"),
        ({"gain": "1"}, InvalidValueError, "gain must be a number, got '1'"),
        ({"tolerance": 10**400}, InvalidValueError, "tolerance must be positive and finite"),
        ({"x0": np.zeros((2, 7))}, ShapeError, r"x0: expected 7 values, got \(2, 7\)"),
        ({"x0": np.zeros(7) + 0j}, InvalidValueError, "x0: expected real numbers, got complex values"),
        ({"target": [0.1, 0.2, 1e4, 0, 0, 0]}, InvalidValueError, "target: task values must lie within ±1000"),
        ({"target": "abc"}, InvalidValueError, "target: expected numbers, got 'abc'"),
        ({"limits": "soft"}, InvalidValueError, "limits must be 'report', 'clamp' or 'ignore', got 'soft'"),
        ({"x0": np.zeros(6)}, ShapeError, "x0: expected 7 values"),
        ({"target": [0.1, 0.2, np.nan, 0, 0, 0]}, InvalidValueError, "target: all values must be finite"),
    ],
)
def test_bad_inputs_are_named(hand, panda_robot, kwargs, error, fragment):
    args = {"x0": panda_robot.x_reference, "target": hand.value(panda_robot.x_reference)}
    x0, target = kwargs.pop("x0", args["x0"]), kwargs.pop("target", args["target"])
    with pytest.raises(error, match=fragment):
        regulate(hand, PseudoInverse(), x0, target, RegulateOptions(**kwargs))


def test_operands_that_are_not_a_task_or_an_inverse(hand, panda_robot):
    y = hand.value(panda_robot.x_reference)
    with pytest.raises(InvalidValueError, match="inverse must be a RightInverse .* got str"):
        regulate(hand, "pinv", panda_robot.x_reference, y)
    with pytest.raises(InvalidValueError, match="task_map must be a TaskMap .* got Robot"):
        regulate(panda_robot, PseudoInverse(), panda_robot.x_reference, y)


def test_a_diverging_iteration_is_not_converged_and_finite(hand, panda_robot):
    """A far target with a gain close to 2 and many steps: whatever happens, the answer
    is a status of the vocabulary and a finite configuration, never NaN."""
    x0 = panda_robot.x_reference
    far = hand.value(x0) + [900.0, -900.0, 900.0, 0, 0, 0]
    res = regulate(hand, PseudoInverse(), x0, far, RegulateOptions(gain=1.99, max_iterations=2000, limits="ignore"))
    assert res.status in STATUSES and res.status != "converged"
    assert np.all(np.isfinite(res.x)) and np.isfinite(res.position_error)


def test_target_of_a_placement(hand, panda_robot):
    M = _placement(panda_robot, "panda_hand", panda_robot.x_reference)
    y = hand.target(M)
    assert np.allclose(y, hand.value(panda_robot.x_reference), atol=1e-12)
    assert np.allclose(hand.target(M.homogeneous), y)
    with pytest.raises(ShapeError, match="placement"):
        hand.target(np.eye(3))
    with pytest.raises(InvalidValueError, match="placement: all values must be finite"):
        hand.target(np.full((4, 4), np.nan))
    bad = M.homogeneous.copy()
    bad[:3, :3] *= 2
    with pytest.raises(InvalidValueError, match="not a rotation matrix"):
        hand.target(bad)


def test_a_start_where_the_chart_is_singular_reports_finite_errors(hand, panda_robot):
    """The hand points down at the reference (a half turn), where the rotation vector
    relative to the identity is singular: ``chart_singularity`` at once, with the
    position error of x0 itself, not inf."""
    x0 = panda_robot.x_reference
    target = np.r_[hand.value(x0)[:3] + [0.05, 0.0, 0.0], 0.0, 0.0, 0.0]
    res = regulate(hand, PseudoInverse(), x0, target)
    assert res.status == "chart_singularity" and res.iterations == 0 and np.array_equal(res.x, x0)
    assert res.position_error == pytest.approx(0.05, abs=1e-12) and np.isfinite(res.orientation_error)
