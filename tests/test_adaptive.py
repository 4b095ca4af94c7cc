"""The per-point adaptive DOPRI5 integrator (``extjac.augmenters.adaptive``), backward from t = 1 to t = 0.

Expected values are closed forms of the ODEs or scipy's DOP853 at tight tolerances, never the code under test.
"""

from __future__ import annotations

import types

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import extjac._deadline
from extjac.augmenters.adaptive import integrate_backward
from extjac.errors import InvalidValueError, OutOfTime, ShapeError

GENTLE = np.array([0.1, 1.0])
STIFF = np.array([1e3, 1e4])


def _linear(lam):
    """dy/dt = λ_row y: backward from y(1) = y1, y(t) = y1 exp(λ (t − 1)), so y(0) = y1 exp(−λ)."""
    return lambda t, y, rows: lam[rows] * y


def test_linear_rows_with_fast_and_slow_rates():
    lam = np.concatenate([GENTLE, STIFF])
    y1 = np.array([2.0, -3.0, 1.0, 1.0])
    res = integrate_backward(_linear(lam), y1, rtol=1e-10, atol=1e-12)
    assert res.resolved.all()
    gentle = slice(0, 2)
    np.testing.assert_allclose(res.y[gentle], y1[gentle] * np.exp(-GENTLE), rtol=1e-8, atol=0)
    # exp(−1e3) underflows: the stiff rows' y(0) is 0 to within the absolute tolerance's reach
    assert np.all(np.abs(res.y[2:]) < 1e-10)
    assert np.all(res.steps[gentle] < 50)
    assert res.steps[2] > 10 * res.steps[1] and res.steps[3] > 3 * res.steps[2]  # stability bounds h λ ≲ 3.3
    assert res.rejected[gentle].sum() == 0


def test_stiff_rows_are_accurate_where_the_solution_is_representable():
    """Prothero–Robinson: dy/dt = λ (y − cos t) − sin t, y(t) = cos t + (y1 − cos 1) e^{λ (t − 1)}: the fast
    transient forces small steps, y(0) = 1 + (y1 − cos 1) e^{−λ} stays of order 1."""
    lam = np.array([0.1, 1.0, 1e3, 1e4])
    y1 = np.array([0.3, 0.8, 2.0, -1.0])

    def rhs(t, y, rows):
        return lam[rows] * (y - np.cos(t)) - np.sin(t)

    res = integrate_backward(rhs, y1)
    assert res.resolved.all()
    exact = 1.0 + (y1 - np.cos(1.0)) * np.exp(-lam)
    np.testing.assert_allclose(res.y, exact, rtol=1e-8, atol=0)
    assert res.steps[3] > res.steps[2] > res.steps[1] and res.steps[1] < 50


def test_time_dependent_nonlinear_rows_of_shape_2_by_3_are_independent():
    """dy/dt = −2 t y²: y(t) = 1/(t² + C), C = 1/y(1) − 1 > 0, so y(0) = 1/C, per entry."""
    rng = np.random.default_rng(7)
    y1 = rng.uniform(0.2, 0.9, size=(4, 2, 3))
    y1[2] *= 0.3  # a row of different scale, with its own steps

    def rhs(t, y, rows):
        assert t.shape == rows.shape == y.shape[:1] and y.shape[1:] == (2, 3)
        return -2.0 * t[:, None, None] * y**2

    res = integrate_backward(rhs, y1)
    assert res.resolved.all() and res.y.shape == (4, 2, 3)
    np.testing.assert_allclose(res.y, 1.0 / (1.0 / y1 - 1.0), rtol=1e-8, atol=0)
    for i in range(4):  # a row alone takes the same steps to the same state: rows do not interact
        alone = integrate_backward(rhs, y1[i : i + 1])
        assert alone.steps[0] == res.steps[i] and alone.rejected[0] == res.rejected[i]
        np.testing.assert_allclose(alone.y[0], res.y[i], rtol=1e-14, atol=0)


def test_a_pendulum_with_per_row_lengths_agrees_with_scipy_dop853():
    """θ'' = −(g/L) sin θ as (θ, ω) with g/L per row, from large swings; scipy integrates each row alone.

    (Swings closer to the separatrix, θ → π, amplify the local errors more: θ(1) = 3, g/L = 200 ends 5e-8 off at
    rtol 1e-10, as tolerance proportionality predicts, so they are left out.)"""
    g_over_l = np.array([0.5, 4.0, 30.0, 100.0])
    y1 = np.array([[2.5, 0.0], [1.0, -1.5], [-0.3, 4.0], [2.0, 0.5]])

    def rhs(t, y, rows):
        return np.stack([y[:, 1], -g_over_l[rows] * np.sin(y[:, 0])], axis=1)

    for first_step in (None, 1e-3):
        res = integrate_backward(rhs, y1, first_step=first_step)
        assert res.resolved.all()
        for i in range(len(y1)):
            ref = solve_ivp(lambda t, u, i=i: [u[1], -g_over_l[i] * np.sin(u[0])], (1.0, 0.0), y1[i],
                            method="DOP853", rtol=1e-12, atol=1e-14)
            scale = max(1.0, np.abs(ref.y[:, -1]).max())  # ω reaches ~10 for g/L = 100: a relative 1e-8
            np.testing.assert_allclose(res.y[i], ref.y[:, -1], rtol=0, atol=1e-8 * scale)
    assert res.steps[3] > res.steps[0]


def test_a_row_whose_rhs_turns_nan_is_unresolved_and_not_called_again():
    lam = np.array([0.5, 2.0, 1.0, 3.0])
    y1 = np.array([1.0, 2.0, 3.0, 4.0])
    seen_after_nan = []

    def rhs(t, y, rows):
        seen_after_nan.extend(int(r) for r in rows if r == 2 and bad_seen)
        out = lam[rows] * y
        bad = (rows == 2) & (t < 0.5)  # row 2 is fine at first, then its rhs is NaN
        if bad.any():
            bad_seen.append(True)
        out[bad] = np.nan
        return out

    bad_seen: list[bool] = []
    res = integrate_backward(rhs, y1)
    assert res.resolved.tolist() == [True, True, False, True]
    assert res.steps[2] > 0 and not seen_after_nan
    ok = res.resolved
    np.testing.assert_allclose(res.y[ok], y1[ok] * np.exp(-lam[ok]), rtol=1e-8, atol=0)
    assert np.isfinite(res.y).all()  # the unresolved row keeps its last accepted (finite) state


def test_non_finite_start_rows_are_unresolved_without_a_call():
    calls = []

    def rhs(t, y, rows):
        calls.append(rows.copy())
        return -y

    res = integrate_backward(rhs, np.array([[1.0, 2.0], [np.inf, 0.0], [1.0, np.nan]]))
    assert res.resolved.tolist() == [True, False, False]
    assert all(set(r.tolist()) == {0} for r in calls)
    np.testing.assert_allclose(res.y[0], [np.e, 2 * np.e], rtol=1e-8)


def test_too_few_steps_leave_a_row_unresolved():
    lam = np.array([0.1, 1e3])
    res = integrate_backward(_linear(lam), np.ones(2), max_steps=40)
    assert res.resolved.tolist() == [True, False]
    assert res.steps[1] + res.rejected[1] == 40 and res.steps[1] <= 40
    full = integrate_backward(_linear(lam), np.ones(2))
    assert full.resolved.all() and full.steps[1] + full.rejected[1] > 40


def test_a_row_blowing_up_before_t_0_stops_at_the_minimum_step():
    """dy/dt = y²: y(t) = 1/(C − t), C = 1 + 1/y(1); y(1) = −2 blows up at t = 0.5, y(1) = 0.5 gives y(0) = 1/3."""
    res = integrate_backward(lambda t, y, rows: y**2, np.array([-2.0, 0.5]), max_steps=20000)
    assert res.resolved.tolist() == [False, True]
    assert res.steps[0] + res.rejected[0] < 20000  # stopped by the step size, not the step budget
    assert np.isfinite(res.y[0]) and res.y[0] < -1e9  # close to the pole (|y| ≈ 1/(t − 0.5))
    assert res.y[1] == pytest.approx(1.0 / 3.0, rel=1e-10)


def test_controlling_only_the_first_component_takes_fewer_steps_and_keeps_it_accurate():
    """(z, s): z' = −z·cos t (z(t) = z1 e^{sin 1 − sin t}), s' = 200 cos(200 t) (fast, uncontrolled)."""
    y1 = np.array([[1.0, 0.0], [2.0, 0.5]])

    def rhs(t, y, rows):
        return np.stack([-y[:, 0] * np.cos(t), 200.0 * np.cos(200.0 * t)], axis=1)

    both = integrate_backward(rhs, y1)
    first = integrate_backward(rhs, y1, error_rows=lambda v: v[:, :1])
    assert both.resolved.all() and first.resolved.all()
    assert np.all(first.steps < both.steps / 3)
    np.testing.assert_allclose(first.y[:, 0], y1[:, 0] * np.exp(np.sin(1.0)), rtol=1e-8, atol=0)
    np.testing.assert_allclose(both.y[:, 1], y1[:, 1] - np.sin(200.0), rtol=0, atol=1e-8)


def test_the_rhs_sees_the_indices_of_the_rows_it_is_given():
    """Each state carries its row's index as a constant second entry: the rows argument must match it, also after
    the gentle rows (first) have left the batch."""
    lam = np.array([0.1, 0.2, 500.0, 2000.0])
    y1 = np.stack([np.ones(4), np.arange(4.0)], axis=1)
    seen = set()

    def rhs(t, y, rows):
        assert np.array_equal(y[:, 1], rows)
        seen.add(tuple(rows.tolist()))
        return np.stack([lam[rows] * (y[:, 0] - np.cos(t)) - np.sin(t), np.zeros(len(rows))], axis=1)

    res = integrate_backward(rhs, y1)
    assert res.resolved.all() and (2, 3) in seen and (3,) in seen
    np.testing.assert_allclose(res.y[:, 0], 1.0 + (1.0 - np.cos(1.0)) * np.exp(-lam), rtol=1e-8, atol=0)


def test_an_empty_batch_is_returned_as_is():
    res = integrate_backward(lambda t, y, rows: y, np.zeros((0, 3)))
    assert res.y.shape == (0, 3) and res.resolved.shape == res.steps.shape == (0,)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"rtol": -1e-8}, "rtol must be positive"),
    ({"atol": 0.0}, "atol must be positive"),
    ({"max_steps": 0}, "max_steps must be an integer ≥ 1"),
    ({"max_steps": 2.5}, "max_steps must be an integer"),
    ({"first_step": float("nan")}, "first_step must be positive"),
    ({"error_rows": 3}, "must be callables"),
])
def test_bad_arguments_raise_invalid_value_error(kwargs, match):
    with pytest.raises(InvalidValueError, match=match):
        integrate_backward(lambda t, y, rows: y, np.ones(2), **kwargs)


def test_wrong_shapes_raise_shape_error():
    with pytest.raises(ShapeError, match="y1"):
        integrate_backward(lambda t, y, rows: y, np.float64(1.0))
    with pytest.raises(ShapeError, match="rhs"):
        integrate_backward(lambda t, y, rows: y[:, :1], np.ones((2, 3)))
    with pytest.raises(ShapeError, match="error_rows"):
        integrate_backward(lambda t, y, rows: y, np.ones((2, 3)), error_rows=lambda v: v[:1])


def test_a_deadline_interrupts_a_long_run(monkeypatch):
    """A fake clock that advances one second per reading: the deadline 30 s ahead passes mid-run."""
    clock = iter(range(10**6))
    monkeypatch.setattr(extjac._deadline, "time", types.SimpleNamespace(monotonic=lambda: float(next(clock))))
    calls = []

    def rhs(t, y, rows):
        calls.append(1)
        return 1e4 * y

    with extjac._deadline.deadline(30.0), pytest.raises(OutOfTime, match="adaptive integration"):
        integrate_backward(rhs, np.ones(3))
    assert 6 * 25 < len(calls) < 6 * 35  # it ran about 30 iterations of 6 stages, then stopped


def test_a_monitor_sign_flip_within_one_step_leaves_the_row_unresolved():
    """dy/dt = 1 is integrated in a few large steps; row 0's monitored vector is sign(t − 0.5),
    which flips between two accepted steps without any evaluation at t = 0.5; row 1's never flips."""
    def monitor(t, y, rows):
        s = np.where(rows == 0, np.sign(t - 0.5), 1.0)
        return s[:, None, None] * np.ones((t.size, 1, 2))

    out = integrate_backward(lambda t, y, rows: np.ones_like(y), np.zeros((2, 1)), monitor=monitor)
    assert not out.resolved[0] and out.resolved[1]
    assert out.y[1, 0] == pytest.approx(-1.0, abs=1e-12)


def test_a_non_finite_monitor_leaves_the_row_unresolved():
    def monitor(t, y, rows):
        return np.where((rows == 1)[:, None, None] & (t < 0.3)[:, None, None], np.nan, 1.0) * np.ones((t.size, 2, 3))

    out = integrate_backward(lambda t, y, rows: -y, np.ones((3, 1)), monitor=monitor)
    assert list(out.resolved) == [True, False, True]


def test_a_monitor_of_the_wrong_shape_raises_shape_error():
    with pytest.raises(ShapeError, match="monitor"):
        integrate_backward(lambda t, y, rows: -y, np.ones((2, 1)), monitor=lambda t, y, rows: np.ones(t.size))
