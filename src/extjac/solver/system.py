r"""The system both algorithms integrate, and what each of them returns.

.. math::  \frac{dx}{d\theta} = J^{\#}(x)\Big(\frac{dy_d}{d\theta} - \gamma\,(k(x) - y_d(\theta))\Big).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ..errors import ChartError
from ..inverses import OneStep, RightInverse
from ..paths import TaskPath
from ..robot import JointLimits
from ..status import Singularity, Status
from ..task_maps import TaskMap
from .limit_checks import VelocityProjection

__all__ = ["IKSystem", "Run", "limit_reached"]


class Run(NamedTuple):
    """What an algorithm computed, before it becomes a :class:`~extjac.solver.Trajectory`.

    Attributes:
        theta: Samples of θ, shape (K,).
        x: x(θ) (rad), shape (K, n).
        dx: dx/dθ, shape (K, n).
        task_error: k(x) − y_d, shape (K, m).
        velocity_norm: ∫ ‖dx/dθ‖² dθ (or its discrete sum).
        status: How it ended.
        message: Why, in words.
        singularity: Where it stopped, for the singularity statuses.
        checkpoints: (θ (C,), x (C, n)) where the joint limits are checked: the
            continuous algorithm's every step, ends and interior points, so that an
            excursion between two samples is not missed; None: the samples themselves.
    """

    theta: np.ndarray
    x: np.ndarray
    dx: np.ndarray
    task_error: np.ndarray
    velocity_norm: float
    status: Status
    message: str
    singularity: Singularity | None
    checkpoints: tuple[np.ndarray, np.ndarray] | None = None


class IKSystem:
    """The right-hand side of Eq. 2 (and the step of Eq. 3) for one task, inverse,
    desired path and gain, counting its evaluations."""

    def __init__(self, task_map: TaskMap, inverse: RightInverse, path: TaskPath, gamma: float,
                 clamp: JointLimits | None = None, progress: Callable[[int, int], None] | None = None,
                 theta_max: float = 1.0):
        self.task_map, self.inverse, self.path, self.gamma = task_map, inverse, path, gamma
        self._project = None if clamp is None else VelocityProjection(clamp)
        self.evaluations = 0
        self._progress, self._theta_max, self._shown = progress, theta_max, -1

    def reached(self, theta: float) -> None:
        """Tell the progress callback (if any) that the run has reached θ."""
        if self._progress is None:
            return
        percent = min(100, int(100 * theta / self._theta_max))
        if percent != self._shown:
            self._shown = percent
            self._progress(percent, 100)

    def velocity(self, theta: float, x: np.ndarray) -> tuple[OneStep, np.ndarray, np.ndarray]:
        """(the step dx/dθ with its condition, J, task error) at one configuration."""
        self.evaluations += 1
        y, dy = self.path(theta)
        k, J = self.task_map.value_and_jacobian_one(x, y)
        e = k - y
        try:
            step = self.inverse.apply_one(x, J, dy - self.gamma * e)
        except np.linalg.LinAlgError:
            step = OneStep(np.full(x.shape, np.nan), float("inf"), None)
        if self._project is not None:
            step = step._replace(dx=self._project(x, step.dx))
        return step, J, e

    def condition(self, theta: float, x: np.ndarray) -> float:
        """Condition number of the inverted matrix at (θ, x)."""
        y, _ = self.path(theta)
        J = self.task_map.jacobian(x, reference=y)
        return float(self.inverse.condition(x, J))

    def sample(self, theta: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """dx/dθ and task errors at many samples, batched."""
        Y, dY = self.path.sample(theta)
        K, J = self.task_map.value_and_jacobian(X, reference=Y)
        E = K - Y
        dX = self.inverse.apply(X, J, dY - self.gamma * E)
        if self._project is not None:
            dX = np.array([self._project(x, dx) for x, dx in zip(X, dX, strict=True)])
        return dX, E

    def singularity_at(self, theta: float, x: np.ndarray) -> Singularity:
        """The singularity record at (θ, x): its kind and condition number."""
        y, _ = self.path(theta)
        limit = self.inverse.cond_max
        try:
            J = self.task_map.jacobian(x, reference=y)
        except ChartError:
            return Singularity("chart", float("inf"), x, limit, float(theta))
        cond = float(self.inverse.condition(x, J))
        return Singularity(self.inverse.classify(x, J), cond, x, limit, float(theta))


def limit_reached(steps: int, started: float, max_steps: int, time_budget: float) -> Status | None:
    """``MAX_STEPS`` or ``TIMEOUT`` once a solve has used up a limit, else None."""
    if steps >= max_steps:
        return Status.MAX_STEPS
    if time.perf_counter() - started > time_budget:
        return Status.TIMEOUT
    return None
