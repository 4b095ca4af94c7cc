"""Time scaling of a loop: against a closed form and against toppra's time-optimal
parametrisation under joint velocity limits."""

from __future__ import annotations

import numpy as np
import pytest

from extjac.controller.time_scaling import scale_loop


def test_a_uniform_motion_too_fast_is_slowed_by_the_closed_form_factor():
    """One joint at a constant 3 rad/s against a 2 rad/s limit: every interval lasts
    3 / (0.95 · 2) nominal ticks, so the loop lasts 1000 · 3 / 1.9 ticks, rounded up."""
    rate, N = 1000.0, 1000
    thetas = np.arange(N + 1) / rate
    v = np.column_stack([3.0 * thetas, 0.1 * thetas])
    law = scale_loop(thetas, v, np.array([2.0, np.inf]), rate)
    ticks = int(np.ceil(N * 3.0 / 1.9))
    assert law.theta.shape == (ticks,) and law.duration == pytest.approx(ticks / rate)
    assert law.slowdown == pytest.approx(3.0 / 1.9) and law.theta[-1] == thetas[-1]
    speeds = np.abs(np.diff(np.concatenate(([0.0], law.theta)))) * 3.0 * rate
    assert np.max(speeds) <= 2.0 * 0.95 * (1 + 1e-9)


def test_a_slow_enough_loop_keeps_its_nominal_timing():
    rate = 500.0
    thetas = np.arange(501) / rate
    v = 0.5 * np.sin(2 * np.pi * thetas)[:, None]
    law = scale_loop(thetas, v, np.array([10.0]), rate)
    assert law.slowdown == 1.0 and law.duration == pytest.approx(1.0) and np.array_equal(law.theta, thetas[1:])


def test_duration_matches_toppra_under_velocity_limits():
    """A two-joint loop far too fast for its limits: the scaled duration (margin 1) is the
    time-optimal one toppra computes with velocity constraints only, within 1 %."""
    ta = pytest.importorskip("toppra")
    constraint = pytest.importorskip("toppra.constraint")
    algorithm = pytest.importorskip("toppra.algorithm")
    rate, N = 1000.0, 2000
    s = np.linspace(0.0, 1.0, N + 1)
    path = np.column_stack([np.sin(2 * np.pi * s), 0.5 * np.sin(4 * np.pi * s) + s])
    limits = np.array([0.8, 1.2])
    # nominally the loop takes N ticks = 2 s: far faster than the limits allow
    law = scale_loop(s * (N / rate), path, limits, rate, margin=1.0)
    spline = ta.SplineInterpolator(s, path)
    velocity = constraint.JointVelocityConstraint(np.column_stack([-limits, limits]))
    instance = algorithm.TOPPRA([velocity], spline, gridpoints=np.linspace(0, 1, 4001))
    trajectory = instance.compute_trajectory(0.0, 0.0)
    assert trajectory is not None
    assert law.duration == pytest.approx(trajectory.duration, rel=0.01)
    assert law.slowdown > 2.0
