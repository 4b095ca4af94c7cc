"""Cyclic tasks: drift per cycle, user-defined closed paths, bad input."""

from __future__ import annotations

import numpy as np
import pytest

import extjac
from extjac import polycrank as pc
from extjac.cyclic import circle, repeat
from extjac.errors import InvalidValueError
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.paths import FunctionPath


def test_repeat_on_polycrank(polycrank_task):
    x0 = pc.PROBLEM_1.x0
    path = circle(polycrank_task, x0, 0.05, period=10.0)
    pinv = repeat(polycrank_task, PseudoInverse(), x0, path, cycles=3, samples_per_cycle=40)
    ext = repeat(polycrank_task, ExtendedJacobian(pc.eq28_augmenter()), x0, path, cycles=3, samples_per_cycle=40)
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
    ext = repeat(polycrank_task, ExtendedJacobian(pc.eq28_augmenter()), x0, path, cycles=2, samples_per_cycle=40)
    pinv = repeat(polycrank_task, PseudoInverse(), x0, path, cycles=2, samples_per_cycle=40)
    assert np.max(ext.drift) < 1e-8 and pinv.drift[-1] > 1e-4


def test_repeat_bad_input(polycrank_task):
    x0 = pc.PROBLEM_1.x0
    open_path = FunctionPath(lambda t: (polycrank_task.value(x0), np.zeros(6)), m=6)
    with pytest.raises(InvalidValueError, match="the path has no period"):
        repeat(polycrank_task, PseudoInverse(), x0, open_path)
    with pytest.raises(InvalidValueError, match="cycles must be at least 1, got 0"):
        repeat(polycrank_task, PseudoInverse(), x0, circle(polycrank_task, x0, 0.05), cycles=0)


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
