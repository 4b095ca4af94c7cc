r"""Point-to-point inverse kinematics: the discrete algorithm run until it converges.

:func:`regulate` iterates Eq. 3 with a constant target,

.. math::  x_{k+1} = x_k - \gamma\, J^{\#}(x_k)\,\big(k(x_k) - y_d\big),

for any right inverse J# (the pseudo-inverse, or an extended Jacobian), and stops
as soon as the task error is within tolerance. With γ = 1 this is Newton's method
on k(x) = y_d (Gauss–Newton in the minimum-norm sense for the pseudo-inverse), so it
converges quadratically from a nearby start; with an extended Jacobian every step
also keeps Dh Δx = 0, so the answer stays (to second order in the step) on the leaf
h(x) = h(x0): the same start and target give the same answer whatever came before.

It is the lean sibling of :func:`extjac.solver.solve` (``discrete=True``): no
trajectory is kept, one Pinocchio call and a few LAPACK calls per iteration.

With the ``log`` chart the angular error is Log(R_dᵀ R), so the orientation
tolerance is an angle (rad); with an Euler chart it bounds the angle differences.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ._validation import as_points
from .errors import ChartError, InvalidValueError
from .inverses import RightInverse
from .task_maps import TaskMap

__all__ = ["Regulation", "regulate", "STATUSES"]

#: What :attr:`Regulation.status` can be.
STATUSES = (
    "converged",
    "max_iterations",
    "kinematic_singularity",
    "algorithmic_singularity",
    "chart_singularity",
    "outside_limits",
)


class Regulation(NamedTuple):
    """The answer of :func:`regulate`.

    Attributes:
        x: The last configuration (rad), shape (n,).
        status: One of :data:`STATUSES`; only ``"converged"`` is a solution.
        iterations: Steps taken.
        position_error: ‖position part of k(x) − y_d‖ at ``x`` (m).
        orientation_error: ‖angle part of k(x) − y_d‖ at ``x`` (rad).
        condition: Condition number of the inverted matrix at the last step (an
            estimate far from singular, exact near ``cond_max``; inf if no step).
    """

    x: np.ndarray
    status: str
    iterations: int
    position_error: float
    orientation_error: float
    condition: float

    @property
    def success(self) -> bool:
        """Whether the task error is within tolerance (and x within the limits)."""
        return self.status == "converged"


def _positive(value: float, name: str) -> float:
    v = float(value)
    if not math.isfinite(v) or v <= 0:
        raise InvalidValueError(f"{name} must be positive and finite, got {value}")
    return v


def regulate(
    task_map: TaskMap,
    inverse: RightInverse,
    x0: ArrayLike,
    target: ArrayLike,
    *,
    tolerance: float = 1e-6,
    orientation_tolerance: float | None = None,
    max_iterations: int = 100,
    gain: float = 1.0,
    respect_limits: bool = True,
) -> Regulation:
    """Drive k(x) to a fixed target with the discrete algorithm (Eq. 3).

    Args:
        task_map: k and J (for a 6-d target, a ``FrameTaskMap`` with the ``log``
            chart; :meth:`~extjac.task_maps.FrameTaskMap.target` turns a placement
            into y_d).
        inverse: The right inverse (``PseudoInverse()``, ``ExtendedJacobian(h)``).
        x0: Start (rad), shape (n,).
        target: y_d, shape (m,).
        tolerance: Bound on the position error (m).
        orientation_tolerance: Bound on the angle error (rad); default ``tolerance``.
        max_iterations: Largest number of steps.
        gain: γ in (0, 2); 1 is Newton's step.
        respect_limits: Report ``"outside_limits"`` when the answer is outside the
            robot's joint limits (a ``FrameTaskMap``'s robot) instead of converged.

    Returns:
        A :class:`Regulation`; never NaN: a singular step stops with the singularity
        status and the last regular configuration.

    Raises:
        ShapeError, InvalidValueError: Bad x0, target, tolerances, gain or count.
        AugmenterError: The inverse's augmenter was made for another task.
    """
    n, m = task_map.n, task_map.m
    x, _ = as_points(x0, n, "x0")
    x = x[0].copy()
    y = task_map._check_target(target)
    if y.ndim != 1:
        raise InvalidValueError(f"target: expected one task point of {m} values, got shape {y.shape}")
    tol_p = _positive(tolerance, "tolerance")
    tol_o = tol_p if orientation_tolerance is None else _positive(orientation_tolerance, "orientation_tolerance")
    gain = _positive(gain, "gain")
    if gain >= 2:
        raise InvalidValueError(f"gain must be in (0, 2) for the iteration to converge, got {gain}")
    if int(max_iterations) < 0:
        raise InvalidValueError(f"max_iterations must be non-negative, got {max_iterations}")
    inverse.check_task(task_map)
    robot = getattr(task_map, "robot", None)
    cond_max = inverse.cond_max
    p_rows = min(3, m)

    status, cond, sign, k_iter = "max_iterations", math.inf, None, 0
    err_p = err_o = math.inf
    while True:
        try:
            k, J = task_map.value_and_jacobian(x, reference=y)
        except ChartError:
            status = "chart_singularity"
            break
        e = k - y
        ep, eo = e[:p_rows], e[p_rows:]
        err_p, err_o = math.sqrt(ep @ ep), math.sqrt(eo @ eo)
        if err_p <= tol_p and err_o <= tol_o:
            status = "converged"
            break
        if k_iter >= max_iterations:
            break
        step = inverse.apply_one(x, J, e)
        cond = step.condition
        crossed = sign is not None and step.sign is not None and step.sign != sign
        if crossed or not cond <= cond_max:
            status = f"{inverse.classify(x, J)}_singularity" if not crossed else "algorithmic_singularity"
            break
        sign = step.sign
        x -= gain * step.dx
        k_iter += 1
    if status == "converged" and respect_limits and robot is not None and not _within_limits(robot, x):
        status = "outside_limits"
    return Regulation(x, status, k_iter, float(err_p), float(err_o), float(cond))


def _within_limits(robot, x: np.ndarray, tol: float = 1e-9) -> bool:
    v = robot.joint_map.to_v(x)
    return bool(np.all(v >= robot.lower_limits - tol) and np.all(v <= robot.upper_limits + tol))
