"""Cyclic tasks: drift per cycle, user-defined closed paths, bad input."""

from __future__ import annotations

import time

import numpy as np
import pytest

import extjac
from extjac import polycrank as pc
from extjac.cyclic import RepeatOptions, circle, repeat
from extjac.errors import InvalidValueError, ShapeError
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.paths import FunctionPath


def test_repeat_on_polycrank(polycrank_task):
    x0 = pc.PROBLEM_1.x0
    path = circle(polycrank_task, x0, 0.05, period=10.0)
    pinv = repeat(polycrank_task, PseudoInverse(), x0, path, cycles=3, options=RepeatOptions(samples_per_cycle=40))
    ext = repeat(polycrank_task, ExtendedJacobian(pc.eq28_augmenter()), x0, path, cycles=3,
                 options=RepeatOptions(samples_per_cycle=40))
    assert pinv.drift.shape == (3,) and np.all(np.diff(pinv.drift) > 0) and pinv.drift[0] > 1e-2
    assert np.max(ext.drift) < 1e-8
    assert ext.trajectory.theta[-1] == 30.0 and ext.max_tracking_error < 1e-8
    assert np.allclose(np.cumsum(pinv.drift_per_cycle), pinv.drift)
    s = ext.to_dict()
    assert s["cycles"] == 3 and s["method"] == "eq28" and s["status"] == "completed"


def test_user_defined_closed_path(polycrank_task):
    """A figure-eight of the tool position, given as a callable."""
    x0 = np.array(pc.PROBLEM_1.x0)
    y0 = polycrank_task.value(x0)
    w = 2 * np.pi / 8.0

    def eight(theta):
        y = y0.copy()
        dy = np.zeros(6)
        y[0] += 0.04 * np.sin(w * theta)
        y[1] += 0.02 * np.sin(2 * w * theta)
        dy[0] = 0.04 * w * np.cos(w * theta)
        dy[1] = 0.04 * w * np.cos(2 * w * theta)
        return y, dy

    path = FunctionPath(eight, m=6, period=8.0)
    ext = repeat(polycrank_task, ExtendedJacobian(pc.eq28_augmenter()), x0, path, cycles=2,
                 options=RepeatOptions(samples_per_cycle=40))
    pinv = repeat(polycrank_task, PseudoInverse(), x0, path, cycles=2, options=RepeatOptions(samples_per_cycle=40))
    assert np.max(ext.drift) < 1e-8 and pinv.drift[-1] > 1e-4


def test_repeat_bad_input(polycrank_task):
    x0 = pc.PROBLEM_1.x0
    open_path = FunctionPath(lambda t: (polycrank_task.value(x0), np.zeros(6)), m=6)
    with pytest.raises(InvalidValueError, match="the path has no period"):
        repeat(polycrank_task, PseudoInverse(), x0, open_path)
    with pytest.raises(InvalidValueError, match=r"cycles must be an integer in \[1, 10000\], got 0"):
        repeat(polycrank_task, PseudoInverse(), x0, circle(polycrank_task, x0, 0.05), cycles=0)


@pytest.mark.parametrize("kwargs, error, fragment", [
    ({"cycles": "a"}, InvalidValueError, r"cycles must be an integer in \[1, 10000\], got 'a'"),
    ({"cycles": 2.5}, InvalidValueError, "cycles must be an integer"),
    ({"cycles": True}, InvalidValueError, "cycles must be an integer"),
    ({"cycles": 10**6}, InvalidValueError, r"cycles must be an integer in \[1, 10000\], got 1000000"),
    ({"samples_per_cycle": 0}, InvalidValueError, "samples_per_cycle must be an integer"),
    ({"samples_per_cycle": 1000, "cycles": 2000}, InvalidValueError,
     "samples_per_cycle [*] cycles must be below 1000001, got 1000 [*] 2000 = 2000000"),
    ({"path": "circle"}, InvalidValueError, "path must be a TaskPath .* got str"),
    ({"x0": np.zeros((2, 7))}, ShapeError, r"x0: expected 7 values, got \(2, 7\)"),
    ({"x0": np.zeros(7) + 1j}, InvalidValueError, "x0: expected real numbers, got complex"),
    ({"gamma": 1e308}, InvalidValueError, r"gamma must be in \(0, 1e\+06\]"),
    ({"max_steps": -1}, InvalidValueError, "max_steps must be an integer"),
    ({"inverse": "pinv"}, InvalidValueError, "inverse must be a RightInverse"),
])
def test_repeat_parameters_out_of_range(polycrank_task, kwargs, error, fragment):
    x0 = pc.PROBLEM_1.x0
    args = {"inverse": PseudoInverse(), "x0": x0, "path": circle(polycrank_task, x0, 0.05), "cycles": 2}
    args.update({k: v for k, v in kwargs.items() if k in args})
    settings = {k: v for k, v in kwargs.items() if k not in args}
    with pytest.raises(error, match=fragment):
        repeat(polycrank_task, options=RepeatOptions(**settings), **args)


def test_circle_checks_its_start(polycrank_task):
    with pytest.raises(InvalidValueError, match="x0: all values must be finite"):
        circle(polycrank_task, np.r_[np.nan, pc.PROBLEM_1.x0[1:]], 0.05)
    with pytest.raises(ShapeError, match=r"x0: expected 7 values, got \(2, 7\)"):
        circle(polycrank_task, np.zeros((2, 7)), 0.05)


def test_repeat_counts_the_budget_from_started(polycrank_task):
    """The caller's set-up spent the budget: the cycles stop at once, ``timeout``, no cycle done."""
    x0 = pc.PROBLEM_1.x0
    res = repeat(polycrank_task, PseudoInverse(), x0, circle(polycrank_task, x0, 0.05), 2,
                 RepeatOptions(time_budget=1.0), started=time.monotonic() - 5.0)
    assert res.status == "timeout" and res.drift.shape == (0,) and res.trajectory.theta.tolist() == [0.0]
    assert res.to_dict()["cycles"] == 0


def test_a_cycle_through_the_joint_limits_is_outside_limits(panda_robot):
    """Joint 4 starts 0.02 rad below its upper limit; a vertical circle pushes it over."""
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "log")
    x0 = panda_robot.x_reference.copy()
    x0[3] = panda_robot.upper_limits[3] - 0.02
    res = repeat(task, PseudoInverse(), x0, circle(task, x0, 0.1, normal=(1, 0, 0)), 2)
    v = res.trajectory.limit_violation
    assert res.status == "outside_limits" and v.joint == "panda_joint4" and v.by > 0.5
    doc = res.to_dict()
    assert doc["limit_violation"]["joint"] == "panda_joint4" and len(doc["x_final"]) == 7
    assert np.array_equal(res.cycle_ends[-1], res.trajectory.x[-1]) and res.cycle_ends.shape == (2, 7)
