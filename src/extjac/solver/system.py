r"""The system both algorithms integrate, and what each of them returns.

.. math::  \frac{dx}{d\theta} = J^{\#}(x)\Big(\frac{dy_d}{d\theta} - \gamma\,(k(x) - y_d(\theta))\Big).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ..errors import ChartError, InvalidValueError
from ..inverses import OneStep, RightInverse
from ..paths import (
    ApproachPath,
    CirclePath,
    ConstantTarget,
    Figure8Path,
    FunctionPath,
    PolygonPath,
    SampledPath,
    TaskPath,
)
from ..robot import JointLimits
from ..status import Singularity, Status
from ..task_maps import TaskMap
from .limit_checks import VelocityProjection
from .step import one_step

__all__ = ["Budget", "IKSystem", "Run", "check_operands", "limit_reached"]

#: The paths whose values are checked when they are made (bounded, finite): the others
#: (user subclasses of TaskPath) are checked at every evaluation.
_CHECKED_PATHS = (ConstantTarget, CirclePath, Figure8Path, PolygonPath, SampledPath, FunctionPath, ApproachPath)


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
        self._check_path = not isinstance(path, _CHECKED_PATHS)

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
        y, dy = self._path_at(theta)
        if not np.isfinite(x @ x):
            # an integrator's trial stage that overflowed: NaN makes it reject the stage, and
            # nothing non-finite reaches the task map
            m = self.task_map.m
            return (OneStep(np.full(x.shape, np.nan), float("inf"), None), np.full((m, x.shape[0]), np.nan),
                    np.full(m, np.nan))
        step, J, e = one_step(self.task_map, self.inverse, x, y, dy, self.gamma)
        if self._project is not None:
            step = step._replace(dx=self._project(x, step.dx))
        return step, J, e

    def _path_at(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        """y_d(θ) and dy_d/dθ(θ), refused if a user's path gives non-finite values."""
        y, dy = self.path(theta)
        if self._check_path:
            y, dy = np.asarray(y, dtype=float), np.asarray(dy, dtype=float)
            if y.shape != (self.path.m,) or dy.shape != (self.path.m,):
                raise InvalidValueError(f"the target path must give y_d and dy_d/dtheta of {self.path.m} values, "
                                        f"got shapes {y.shape} and {dy.shape} at theta = {theta:g}")
            if not (np.all(np.isfinite(y)) and np.all(np.isfinite(dy))):
                raise InvalidValueError(f"the target path gives non-finite values at theta = {theta:g}")
        return y, dy

    def errors(self, theta: np.ndarray, X: np.ndarray) -> np.ndarray:
        """Task errors k(x) − y_d(θ) at many samples, batched: forward kinematics only."""
        Y, _ = self._path_samples(theta)
        with warnings.catch_warnings():  # at a gimbal lock, which the run reports itself
            warnings.filterwarnings("ignore", message=".*gimbal lock")  # scipy's, or the chart's own
            return self.task_map.value(X, reference=Y) - Y

    def _path_samples(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        Y, dY = self.path.sample(theta)
        if self._check_path and not (np.all(np.isfinite(Y)) and np.all(np.isfinite(dY))):
            raise InvalidValueError("the target path gives non-finite values between theta = "
                                    f"{float(np.min(theta)):g} and {float(np.max(theta)):g}")
        return Y, dY

    def condition(self, theta: float, x: np.ndarray) -> float:
        """Condition number of the inverted matrix at (θ, x)."""
        y, _ = self._path_at(theta)
        J = self.task_map.jacobian(x, reference=y)
        return float(self.inverse.condition(x, J))

    def sample(self, theta: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """dx/dθ and task errors at many samples, batched."""
        dX, E = self._free_sample(theta, X)
        if self._project is not None:
            dX = np.array([self._project(x, dx) for x, dx in zip(X, dX, strict=True)])
        return dX, E

    def free_velocities(self, theta: np.ndarray, X: np.ndarray) -> np.ndarray:
        """dx/dθ at many samples as the design gives it, before any projection onto the
        joint limits, shape (K, n)."""
        return self._free_sample(theta, X)[0]

    def _free_sample(self, theta: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        Y, dY = self._path_samples(theta)
        K, J = self.task_map.value_and_jacobian(X, reference=Y)
        E = K - Y
        return self.inverse.apply(X, J, dY - self.gamma * E), E

    def singularity_at(self, theta: float, x: np.ndarray) -> Singularity:
        """The singularity record at (θ, x): its kind and condition number."""
        y, _ = self._path_at(theta)
        limit = self.inverse.cond_max
        try:
            J = self.task_map.jacobian(x, reference=y)
        except ChartError:
            return Singularity("chart", float("inf"), x, limit, float(theta))
        cond = float(self.inverse.condition(x, J))
        return Singularity(self.inverse.classify(x, J), cond, x, limit, float(theta))


class Budget(NamedTuple):
    """What a run may spend.

    Attributes:
        max_steps: Integrator (or discrete) steps.
        seconds: The wall-clock budget (s).
        deadline: The :func:`time.monotonic` instant it runs out.
    """

    max_steps: int
    seconds: float
    deadline: float

    def out_of_time(self) -> bool:
        """Whether the deadline has passed."""
        return time.monotonic() > self.deadline


def limit_reached(steps: int, budget: Budget) -> Status | None:
    """``MAX_STEPS`` or ``TIMEOUT`` once a solve has used up its budget, else None."""
    if steps >= budget.max_steps:
        return Status.MAX_STEPS
    if budget.out_of_time():
        return Status.TIMEOUT
    return None


def check_operands(task_map: object, *inverses: object) -> None:
    """Refuse a ``task_map`` that is not a :class:`~extjac.task_maps.TaskMap` or an
    inverse that is not a :class:`~extjac.inverses.RightInverse` (one line each)."""
    if not isinstance(task_map, TaskMap):
        raise InvalidValueError(f"task_map must be a TaskMap (e.g. FrameTaskMap(robot, frame, chart)), "
                                f"got {type(task_map).__name__}")
    for inverse in inverses:
        if isinstance(inverse, RightInverse):
            continue
        raise InvalidValueError(f"inverse must be a RightInverse (e.g. PseudoInverse(), ExtendedJacobian(h)), "
                                f"got {type(inverse).__name__}")
