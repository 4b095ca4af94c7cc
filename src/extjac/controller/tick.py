r"""One tick of the fixed-rate controller, the numpy reference the compiled core is held to.

A tick solves F(x) = 0 for the tick's target y by Newton's method from the last
tick's x (its warm start):

.. math::  x \leftarrow x - A(x)^{-1} F(x),

* pseudo-inverse: F = e = k(x) − y and the minimum-norm step Δx = −J^{\#} e;
* extended Jacobian: F = (e, h(x) − h₀), A = [J; Dh], a square solve;
* posture: Δx = −J^{\#} e + (I − J^{\#} J)(p − x), F = (e, (I − J^{\#} J)(p − x)).

It stops once every component of F is at most the tolerance (the F of the x it
returns: the residual is always measured, never predicted) or after the iteration cap,
so neither a lag nor round-off is carried from tick to tick.

The first update of a tick (pseudo-inverse, extended Jacobian) reuses the matrix of the
last tick's last update (:class:`TickRows`): that matrix was taken within one tick's
motion of x, so the update is Newton's to first order, and the updates after it, with
the matrix at their own iterate, converge as Newton's do. It saves one factorisation a
tick; the compiled core, which does the same, then measures the residual of the
iterate after an exact update without the Jacobian there.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import SingularityError
from ..inverses import ExtendedJacobian, PseudoInverse
from ..status import Singularity
from ..task_maps import TaskMap
from .designs import ControllerDesign, Posture
from .options import ControllerOptions

__all__ = ["Tick", "TickRows", "design_rows", "reference_tick"]


class Tick(NamedTuple):
    """What one tick did.

    Attributes:
        x: The configuration it ends at (rad), shape (n,).
        iterations: Newton updates taken (0: x was already within the tolerance).
        residual: max |F| at x (m, rad): task and augmenting rows together.
        position_error: ‖p(x) − p_d‖ (m).
        orientation_error: ‖angles(x) − angles_d‖ (rad, in the task's chart); 0 for a
            position task.
        condition: Condition number of the matrix of the tick's last update (J, or
            [J; Dh]); where it took none, of the matrix its first update would have used.
    """

    x: np.ndarray
    iterations: int
    residual: float
    position_error: float
    orientation_error: float
    condition: float


class TickRows(NamedTuple):
    """The matrix of a tick's last update and its condition number, which the next tick's
    first update reuses (pseudo-inverse and extended Jacobian designs).

    Attributes:
        matrix: J (m, n), or [J; Dh] (n, n).
        condition: Its condition number (at most the options' ``cond_max``).
    """

    matrix: np.ndarray
    condition: float


def _pinv_parts(J: np.ndarray, damping: float) -> tuple[np.ndarray, np.ndarray, float]:
    """J^# (n, m), the null-space projector I − V Vᵀ of J (n, n; I − J^# J when undamped) and
    κ(J) (damped as the pseudo-inverse is; inf where J loses rank, damped or not)."""
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    if not s[-1] > 0:
        return np.zeros(J.T.shape), np.eye(J.shape[1]), float("inf")
    lam2 = damping**2
    g = s / (s**2 + lam2)
    cond = float(np.sqrt((s[0] ** 2 + lam2) / (s[-1] ** 2 + lam2)))
    pinv = (Vt.T * g) @ U.T
    return pinv, np.eye(J.shape[1]) - Vt.T @ Vt, cond


def design_rows(task_map: TaskMap, design: ControllerDesign, x: np.ndarray, y: np.ndarray, anchor: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """k(x), the design's rows A and their residual F at x for the target y: A = [J; Dh],
    F = (k − y, h − h₀) for an extended Jacobian, else A = J and F = k − y."""
    k, J = task_map.value_and_jacobian_one(x, y)
    if isinstance(design, ExtendedJacobian):
        aug = design.augmenter
        h = np.asarray(aug.value(x), dtype=float).reshape(-1)
        return k, np.vstack((J, aug.differential_one(x))), np.concatenate((k - y, h - anchor))
    return k, J, k - y


def _damping(design: ControllerDesign) -> float:
    return design.damping if isinstance(design, PseudoInverse) else 0.0


def _measure(task_map: TaskMap, design: ControllerDesign, x: np.ndarray, y: np.ndarray, anchor: np.ndarray,
             pull: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, float]:
    """At x: the residual F, the matrix A an update there inverts and its condition number."""
    _, A, F = design_rows(task_map, design, x, y, anchor)
    if isinstance(design, ExtendedJacobian):
        s = np.linalg.svd(A, compute_uv=False)
        return F, A, float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    _, N, cond = _pinv_parts(A, _damping(design))
    if pull is None:
        return F, A, cond
    return np.concatenate((F, N @ (pull - x))), A, cond


def _update(design: ControllerDesign, rows: TickRows, F: np.ndarray, x: np.ndarray, pull: np.ndarray | None,
            m: int) -> np.ndarray:
    """The Newton update Δx with the matrix of ``rows`` for the residual F at x."""
    if isinstance(design, ExtendedJacobian):
        return -np.linalg.solve(rows.matrix, F)
    pinv, N, _ = _pinv_parts(rows.matrix, _damping(design))
    dx = -pinv @ F[:m]
    return dx if pull is None else dx + N @ (pull - x)


def reference_tick(task_map: TaskMap, design: ControllerDesign, x: np.ndarray, y: np.ndarray,
                   anchor: np.ndarray, options: ControllerOptions, theta: float | None = None,
                   rows: TickRows | None = None) -> tuple[Tick, TickRows | None]:
    """Newton from x to the target y (m,) of the tick; ``anchor`` is h₀ (an extended
    Jacobian) or the rest configuration x₀ (the posture baseline), else empty; ``rows``
    the last tick's (None: the first update inverts the matrix at x). Returns the tick
    and the rows for the next one (None for the posture baseline).

    Raises:
        SingularityError: The matrix to invert is singular (condition above
            ``options.cond_max``) at an iterate: the tick does not move.
        ChartError: The orientation chart is singular at an iterate.
    """
    posture = isinstance(design, Posture)
    pull = x + design.gain * (anchor - x) if isinstance(design, Posture) else None
    lag = None if posture else rows
    m = task_map.m
    iterations, used = 0, None
    while True:
        F, A, cond = _measure(task_map, design, x, y, anchor, pull)
        residual = float(np.max(np.abs(F)))
        if residual <= options.tolerance or iterations == options.max_iterations:
            break
        if iterations == 0 and lag is not None:
            used = lag  # checked against cond_max when it was made
        elif cond <= options.cond_max:
            used = TickRows(A, cond)
        else:
            kind = "algorithmic" if isinstance(design, ExtendedJacobian) and _regular(task_map, x, y, options) \
                else "kinematic"
            raise SingularityError(Singularity(kind, cond, x, options.cond_max, theta))
        x = x + _update(design, used, F, x, pull, m)
        iterations += 1
    if used is None:
        used = lag if lag is not None else TickRows(A, cond)
    e, p = F[:m], task_map.position_rows
    tick = Tick(x.copy(), iterations, residual, float(np.linalg.norm(e[:p])), float(np.linalg.norm(e[p:])),
                used.condition)
    return tick, None if posture or not used.condition <= options.cond_max else used


def _regular(task_map: TaskMap, x: np.ndarray, y: np.ndarray, options: ControllerOptions) -> bool:
    """Whether J itself is regular at x (an extended Jacobian's singularity is then algorithmic)."""
    J = task_map.value_and_jacobian_one(x, y)[1]
    s = np.linalg.svd(J, compute_uv=False)
    return bool(s[-1] > 0 and s[0] / s[-1] <= options.cond_max)
