r"""A per-point adaptive Runge–Kutta integrator for the characteristic equation, backward from t = 1 to t = 0.

The geometric design integrates, for a batch of B points at once, an ODE dy/dt = f(t, y) from y(1) = y₁ back to
t = 0. Its right-hand side is smooth on [0, 1] for most points, but near a singular face of the joint region it is
fast for *some* points only, where a fixed-step RK4 is wrong. This module integrates every row with its own step.

Method. The explicit embedded pair of Dormand & Prince, "A family of embedded Runge–Kutta formulae", J. Comput.
Appl. Math. 6 (1980) 19–26 (DOPRI5; the tableau as printed in Hairer, Nørsett & Wanner, *Solving Ordinary
Differential Equations I*, 2nd ed., Table II.5.2): seven stages, the order-5 solution

.. math::  y_{n+1} = y_n + \Delta t \sum_{i=1}^{7} b_i k_i,\qquad
           k_i = f\Big(t_n + c_i \Delta t,\; y_n + \Delta t \sum_{j<i} a_{ij} k_j\Big),\qquad \Delta t = -h < 0,

is propagated (local extrapolation) and the order-4 solution b̂ only estimates the error,
err = Δt Σ (b_i − b̂_i) k_i. The last stage is evaluated at (t_{n+1}, y_{n+1}) (b = a₇, "first same as last"), so
an accepted step's k₇ is the next step's k₁: six evaluations of f per step.

Error norm (Hairer's, I.II.4), per row over its entries (all of them, or the ``error_rows`` selection):

.. math::  \lVert err \rVert = \sqrt{\frac{1}{k} \sum_{i=1}^{k}
           \Big(\frac{err_i}{atol + rtol \max(|y_{n,i}|, |y_{n+1,i}|)}\Big)^2 }.

The step is accepted when this is ≤ 1; either way the next step is h · min(5, max(0.2, 0.9 ‖err‖^{−1/5}))
(after a rejection the factor is at most 1 on the next accepted step, to avoid oscillating). The first step is
Hairer's starting-step heuristic (I.II.4) per row, or ``first_step``; no step passes t = 0 (a step that reaches
within 1 % of t = 0 is stretched to land on it exactly, so no sliver of a last step remains).

Why lockstep rows. The right-hand side is a batched evaluation (ω at many points in one numpy call), whose cost is
set by the per-call overhead, not by B. All active rows therefore advance together, one batched call per stage,
each with its own time t and step h (the stage times t + c_i Δt differ per row, so ``rhs`` receives a time per
row). A row leaves the batch when it reaches t = 0, when ``rhs`` returns a non-finite value for it, when its step
falls below 1e-14, or when it has used ``max_steps`` attempts; the others never wait for it or see its values.
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from typing import NamedTuple

import numpy as np

from .._deadline import check_deadline
from .._validation import integer, positive
from ..errors import InvalidValueError, ShapeError

__all__ = ["AdaptiveResult", "integrate_backward"]

#: ``rhs(t, y, rows)``: per-row times (b,), states (b, *shape), the rows' indices (b,) into 0..B−1 → dy/dt.
RightHandSide = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
#: ``error_rows(v)``: the entries (b, k) of v (b, *shape) that enter the error norm.
ErrorSelection = Callable[[np.ndarray], np.ndarray]
#: ``monitor(t, y, rows)``: vectors (b, k, d) that must not turn by 90° or more within one accepted step.
Monitor = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]

_F = Fraction
#: Dormand & Prince (1980), DOPRI5: nodes c, stage matrix a (row i: a_i1..a_i,i−1), order-5 weights b = a₇,
#: order-4 weights b̂; exact fractions so that e = b − b̂ is computed without rounding.
_C_EXACT = (_F(0), _F(1, 5), _F(3, 10), _F(4, 5), _F(8, 9), _F(1), _F(1))
_A_EXACT: tuple[tuple[Fraction, ...], ...] = (
    (),
    (_F(1, 5),),
    (_F(3, 40), _F(9, 40)),
    (_F(44, 45), _F(-56, 15), _F(32, 9)),
    (_F(19372, 6561), _F(-25360, 2187), _F(64448, 6561), _F(-212, 729)),
    (_F(9017, 3168), _F(-355, 33), _F(46732, 5247), _F(49, 176), _F(-5103, 18656)),
    (_F(35, 384), _F(0), _F(500, 1113), _F(125, 192), _F(-2187, 6784), _F(11, 84)),
)
_B_HAT_EXACT = (_F(5179, 57600), _F(0), _F(7571, 16695), _F(393, 640), _F(-92097, 339200), _F(187, 2100),
                _F(1, 40))
_C = tuple(float(c) for c in _C_EXACT)
_A = tuple(tuple(float(a) for a in row) for row in _A_EXACT)
_E = tuple(float(b - bh) for b, bh in zip(_A_EXACT[6] + (_F(0),), _B_HAT_EXACT, strict=True))

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 5.0
EXPONENT = 1.0 / 5.0  # 1/(q + 1), q = 4 the order of the embedded error estimate
MIN_STEP = 1e-14


class AdaptiveResult(NamedTuple):
    """The outcome of :func:`integrate_backward` for a batch of B rows.

    Attributes:
        y: (B, *shape) the state at t = 0; for an unresolved row its last accepted state (not to be used).
        resolved: (B,) bool, the row reached t = 0 within ``max_steps`` attempts with finite values.
        steps: (B,) int, accepted steps per row.
        rejected: (B,) int, rejected steps per row.
    """

    y: np.ndarray
    resolved: np.ndarray
    steps: np.ndarray
    rejected: np.ndarray


class _Attempt(NamedTuple):
    """One DOPRI5 step tried for the active rows: ``live`` are the positions (into them) whose stages stayed finite;
    the other arrays hold those rows only."""

    live: np.ndarray
    y_new: np.ndarray
    k_last: np.ndarray
    err: np.ndarray


def integrate_backward(
    rhs: RightHandSide,
    y1: np.ndarray,
    *,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_steps: int = 20000,
    first_step: float | None = None,
    error_rows: ErrorSelection | None = None,
    monitor: Monitor | None = None,
) -> AdaptiveResult:
    """Integrate dy/dt = rhs(t, y) for each row of ``y1`` from t = 1 back to t = 0, each row with its own step.

    Args:
        rhs: ``rhs(t, y, rows)`` with t (b,) per-row times, y (b, *shape) the active rows' states and rows (b,)
            their indices into 0..B−1 (to pick per-row data); returns dy/dt of y's shape (units of y per unit t).
            A non-finite value for a row makes that row unresolved (no exception); it is not called for it again.
        y1: (B, *shape) the states at t = 1. Rows holding NaN or inf are unresolved without a call.
        rtol: Relative tolerance of the error norm (module docstring), > 0.
        atol: Absolute tolerance of the error norm (units of y), > 0.
        max_steps: Attempts (accepted + rejected steps) allowed per row, ≥ 1.
        first_step: The first step |Δt| of every row (cut to 1); None: Hairer's heuristic per row.
        error_rows: ``error_rows(v)`` selects, from v (b, *shape), the entries (b, k ≥ 1) that enter the error norm
            (e.g. control the step on z but not on its sensitivity); None: all entries.
        monitor: ``monitor(t, y, rows)`` gives k vectors (b, k, d) that vary continuously along a solution
            (e.g. ω along a characteristic); a row whose vectors turn by 90° or more within one accepted step
            (a non-positive dot product with the previous step's), or become non-finite, is unresolved: the
            step went over a place where they change sign through infinity, which no evaluation saw.

    Returns:
        The states at t = 0, which rows were resolved, and the accepted and rejected step counts per row.

    Raises:
        InvalidValueError: rtol, atol or first_step is not a positive finite number, or max_steps not an integer ≥ 1.
        ShapeError: y1 has no batch axis, or rhs or error_rows returns an array of the wrong shape.
        OutOfTime: the deadline in force (:mod:`extjac._deadline`) passed during the integration.
    """
    rtol, atol = positive(rtol, "rtol"), positive(atol, "atol")
    max_steps = integer(max_steps, "max_steps", minimum=1)
    h_first = None if first_step is None else min(positive(first_step, "first_step"), 1.0)
    if not callable(rhs) or (error_rows is not None and not callable(error_rows)):
        raise InvalidValueError("rhs and error_rows must be callables (error_rows may be None)")
    y = np.array(y1, dtype=float)  # a copy: the rows' states are updated in place
    if y.ndim < 1:
        raise ShapeError("y1", "a batch of states (B, *shape)", y.shape)
    b_all = y.shape[0]
    if monitor is not None and not callable(monitor):
        raise InvalidValueError("monitor must be a callable or None")
    control = _Control(rtol, atol, error_rows, monitor)
    running = _finite_rows(y)
    t, h = np.ones(b_all), np.zeros(b_all)
    k1 = np.zeros_like(y)
    act = np.flatnonzero(running)
    if act.size:
        f0, ok = _evaluate(rhs, t[act], y[act], act)
        running[act[~ok]] = False
        act, f0 = act[ok], f0[ok]
        k1[act] = f0
        h[act] = h_first if h_first is not None else _initial_step(rhs, y[act], f0, act, control)
        running[act[~control.continuous(t[act], y[act], act)]] = False  # the monitor's starting vectors
    return _march(rhs, y, t, h, k1, running, max_steps, control)


class _Control:
    """The error norm's tolerances and entry selection (module docstring)."""

    def __init__(self, rtol: float, atol: float, error_rows: ErrorSelection | None, monitor: Monitor | None):
        self.rtol, self.atol, self.error_rows, self.monitor = rtol, atol, error_rows, monitor
        self.watched: np.ndarray | None = None  # the monitor's vectors at each row's last accepted state

    def continuous(self, t: np.ndarray, y: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """(b,) bool: the monitored vectors at the rows' new states stayed finite and within 90° of the last
        ones (always True without a monitor); the last ones are updated."""
        if self.monitor is None or rows.size == 0:
            return np.ones(rows.size, dtype=bool)
        with np.errstate(all="ignore"):
            v = np.asarray(self.monitor(t, y, rows), dtype=float)
        if v.ndim != 3 or v.shape[0] != rows.size:
            raise ShapeError("monitor(t, y, rows)", f"vectors of shape ({rows.size}, k, d)", v.shape)
        ok = _finite_rows(v)
        if self.watched is not None:
            with np.errstate(all="ignore"):
                ok &= np.all(np.einsum("bkd,bkd->bk", self.watched[rows], v) > 0.0, axis=1)
        else:
            self.watched = np.full((int(rows.max()) + 1,) + v.shape[1:], np.nan)
        self.watched[rows] = v
        return np.asarray(ok)

    def select(self, v: np.ndarray) -> np.ndarray:
        """The entries of v (b, *shape) that enter the norm, as (b, k)."""
        b = v.shape[0]
        if self.error_rows is None:
            return v.reshape(b, int(np.prod(v.shape[1:])))  # also for b = 0, where -1 is ambiguous
        s = np.asarray(self.error_rows(v), dtype=float)
        if s.ndim < 1 or s.shape[0] != b or (s.size == 0 and b > 0):
            raise ShapeError("error_rows(v)", f"a selection of shape ({b}, k ≥ 1)", s.shape)
        return s.reshape(b, int(np.prod(s.shape[1:])))

    def norm(self, v: np.ndarray, y_old: np.ndarray, y_new: np.ndarray) -> np.ndarray:
        """Hairer's RMS norm per row of v (b, *shape) against atol + rtol·max(|y_old|, |y_new|); (b,)."""
        scale = self.atol + self.rtol * np.maximum(np.abs(self.select(y_old)), np.abs(self.select(y_new)))
        with np.errstate(over="ignore", invalid="ignore"):  # a huge ratio means reject, not a warning
            r = self.select(v) / scale
            return np.sqrt(np.mean(r * r, axis=1))


def _march(rhs: RightHandSide, y: np.ndarray, t: np.ndarray, h: np.ndarray, k1: np.ndarray, running: np.ndarray,
           max_steps: int, control: _Control) -> AdaptiveResult:
    """Advance all running rows in lockstep until none is left; y, t, h, k1 and running are updated in place."""
    b_all = y.shape[0]
    steps, rejected = np.zeros(b_all, dtype=np.int64), np.zeros(b_all, dtype=np.int64)
    resolved, after_reject = np.zeros(b_all, dtype=bool), np.zeros(b_all, dtype=bool)
    while (act := np.flatnonzero(running)).size:
        check_deadline("the adaptive integration of the characteristic equation")  # one run can outlast a budget
        ta, ya = t[act], y[act]
        ha = np.where(1.01 * h[act] >= ta, ta, h[act])  # land on t = 0 exactly, leave no sliver
        att = _attempt(rhs, ta, ha, ya, k1[act], act)
        running[act] = False
        act, ta, ha, ya = act[att.live], ta[att.live], ha[att.live], ya[att.live]
        norm = control.norm(att.err, ya, att.y_new)
        norm[~(np.isfinite(norm) & _finite_rows(att.y_new))] = np.inf  # overflow: a (much) smaller step
        accept = norm <= 1.0
        with np.errstate(divide="ignore"):  # norm 0: the largest factor
            factor = np.clip(SAFETY * norm**-EXPONENT, MIN_FACTOR, MAX_FACTOR)
        factor = np.where(accept & after_reject[act], np.minimum(factor, 1.0), factor)
        acc, rej = act[accept], act[~accept]
        y[acc], k1[acc], t[acc] = att.y_new[accept], att.k_last[accept], ta[accept] - ha[accept]
        steps[acc] += 1
        rejected[rej] += 1
        broken = acc[~control.continuous(t[acc], y[acc], acc)]
        after_reject[act] = ~accept
        h[act] = ha * factor
        resolved[acc[t[acc] == 0.0]] = True
        resolved[broken] = False
        running[act] = ~resolved[act] & (h[act] >= MIN_STEP) & (steps[act] + rejected[act] < max_steps)
        running[broken] = False
    return AdaptiveResult(y, resolved, steps, rejected)


def _attempt(rhs: RightHandSide, t: np.ndarray, h: np.ndarray, y: np.ndarray, k1: np.ndarray,
             rows: np.ndarray) -> _Attempt:
    """One DOPRI5 step Δt = −h (h (b,) > 0) from (t, y) with k₁ = f(t, y) given; rows whose stages turn non-finite
    are dropped at once (not passed to rhs again), the others' order-5 state, k₇ and error estimate returned."""
    live = np.arange(len(t))
    ks = [k1]
    dt = (-h).reshape((-1,) + (1,) * (y.ndim - 1))
    for i in range(1, 7):
        with np.errstate(over="ignore", invalid="ignore"):  # an overflowing stage makes rhs non-finite: dropped
            y_stage = y + dt * _combination(_A[i], ks)
        k, ok = _evaluate(rhs, t - _C[i] * h, y_stage, rows)
        if not ok.all():
            live, t, h, y, rows, dt, y_stage, k = (a[ok] for a in (live, t, h, y, rows, dt, y_stage, k))
            ks = [kj[ok] for kj in ks]
        ks.append(k)
    with np.errstate(over="ignore", invalid="ignore"):
        err = dt * _combination(_E, ks)
    return _Attempt(live, y_stage, ks[6], err)  # the last stage's state is the order-5 solution (b = a₇)


def _combination(weights: tuple[float, ...], ks: list[np.ndarray]) -> np.ndarray:
    """Σ_j weights_j · ks_j over the nonzero weights."""
    total = np.zeros_like(ks[0])
    for w, k in zip(weights, ks, strict=True):
        if w != 0.0:
            total += w * k
    return total


def _initial_step(rhs: RightHandSide, y0: np.ndarray, f0: np.ndarray, rows: np.ndarray,
                  control: _Control) -> np.ndarray:
    """Hairer's starting step (Hairer, Nørsett & Wanner I, II.4) per row, at most 1 (the whole interval).

    With ‖·‖ the error norm scaled by atol + rtol|y₀|: h₀ = 0.01 ‖y₀‖/‖f₀‖ (1e-6 if either is below 1e-5);
    d₂ = ‖f(1 − h₀, y₀ − h₀ f₀) − f₀‖ / h₀ estimates the second derivative; h₁ = (0.01 / max(‖f₀‖, d₂))^{1/5}
    (max(1e-6, 1e-3 h₀) if that max is ≤ 1e-15); h = min(100 h₀, h₁, 1). A row whose trial evaluation is not
    finite takes h₀ (the march then decides on its own).
    """
    d0, d1 = control.norm(y0, y0, y0), control.norm(f0, y0, y0)
    with np.errstate(divide="ignore", invalid="ignore"):
        h0 = np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / d1)
    h0 = np.minimum(h0, 1.0)
    dt = (-h0).reshape((-1,) + (1,) * (y0.ndim - 1))
    f1, ok = _evaluate(rhs, 1.0 - h0, y0 + dt * f0, rows)
    d2 = control.norm(np.where(ok.reshape(dt.shape), f1 - f0, 0.0), y0, y0) / h0
    d12 = np.maximum(d1, d2)
    with np.errstate(divide="ignore"):
        h1 = np.where(d12 <= 1e-15, np.maximum(1e-6, 1e-3 * h0), (0.01 / d12) ** EXPONENT)
    return np.where(ok, np.minimum(np.minimum(100 * h0, h1), 1.0), h0)


def _evaluate(rhs: RightHandSide, t: np.ndarray, y: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """rhs at the rows' (t, y), as a float array of y's shape, and which rows (b,) it is finite for."""
    k = np.asarray(rhs(t, y, rows), dtype=float)
    if k.shape != y.shape:
        raise ShapeError("rhs(t, y, rows)", f"the shape of y, {y.shape}", k.shape)
    return k, _finite_rows(k)


def _finite_rows(v: np.ndarray) -> np.ndarray:
    """(b,) bool: row i of v (b, *shape) holds only finite values."""
    return np.asarray(np.isfinite(v).reshape(v.shape[0], -1 if v.shape[0] else 0).all(axis=1))
