r"""Desired task-space motions y_d(θ) for the solver.

A constant target is point-to-point regulation (Eq. 2): dx/dθ = −γ J#(x)(k(x) − y_d).
A :class:`TaskPath` is tracked with the feed-forward term,

.. math::  \frac{dx}{d\theta} = J^{\#}(x)\Big(\frac{dy_d}{d\theta} - \gamma\,(k(x) - y_d(\theta))\Big),

which is how cyclic tasks are run: with the extended Jacobian, a closed path brings
the joints back to where they started; with the pseudo-inverse they drift.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from ._validation import as_points, check_finite
from .errors import InvalidValueError, ShapeError

__all__ = ["CirclePath", "ConstantTarget", "FunctionPath", "TaskPath"]


class TaskPath(ABC):
    """y_d(θ) and dy_d/dθ(θ) in task coordinates (position m, angles rad).

    Attributes:
        m: Task dimension.
        period: θ-length of one cycle for closed paths, else None.
    """

    m: int
    period: float | None = None

    @abstractmethod
    def __call__(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        """(y_d(θ), dy_d/dθ(θ)), each of shape (m,)."""

    def sample(self, theta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """y_d and dy_d/dθ at many θ, each of shape (K, m)."""
        ys, dys = zip(*(self(float(t)) for t in np.atleast_1d(theta)), strict=True)
        return np.array(ys), np.array(dys)


class ConstantTarget(TaskPath):
    """A fixed target y_d (regulation)."""

    def __init__(self, target: ArrayLike, m: int | None = None):
        y = np.array(target, dtype=float).reshape(-1)
        if m is not None and y.shape != (m,):
            raise ShapeError("target", f"{m} values", y.shape)
        check_finite(y, "target")
        self.y = y
        self.m = y.shape[0]

    def __call__(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        return self.y, np.zeros(self.m)

    def sample(self, theta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        K = np.size(theta)
        return np.repeat(self.y[None], K, axis=0), np.zeros((K, self.m))


class CirclePath(TaskPath):
    """A circle of the tool position at fixed orientation, starting at ``start``.

    y_d(θ) = start + R (cos φ − 1) u + R sin φ v with φ = 2π θ / period, the angles
    (if any) held at their start values.

    Args:
        start: Task point at θ = 0 (usually k(x0)), shape (m,).
        radius: R (m), > 0.
        period: θ-length of one loop, > 0.
        normal: Normal of the circle's plane (default: z, a horizontal circle).
    """

    period: float

    def __init__(self, start: ArrayLike, radius: float, period: float = 10.0, normal: ArrayLike = (0, 0, 1)):
        y0 = np.array(start, dtype=float).reshape(-1)
        check_finite(y0, "start")
        if y0.shape[0] < 3:
            raise ShapeError("start", "a task point with a position (at least 3 values)", y0.shape)
        if not (np.isfinite(radius) and radius > 0):
            raise InvalidValueError(f"radius must be positive and finite, got {radius}")
        if not (np.isfinite(period) and period > 0):
            raise InvalidValueError(f"period must be positive and finite, got {period}")
        nrm = np.array(normal, dtype=float)
        if nrm.shape != (3,) or not np.all(np.isfinite(nrm)) or np.linalg.norm(nrm) == 0:
            raise InvalidValueError(f"normal must be a non-zero 3-vector, got {normal!s}")
        nrm = nrm / np.linalg.norm(nrm)
        seed = np.eye(3)[int(np.argmin(np.abs(nrm)))]
        u = np.cross(nrm, seed)
        u /= np.linalg.norm(u)
        self.start = y0
        self.radius = float(radius)
        self.period = float(period)
        self.u, self.v = u, np.cross(nrm, u)
        self.m = y0.shape[0]

    def sample(self, theta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        th = np.atleast_1d(np.asarray(theta, dtype=float))
        w = 2 * np.pi / self.period
        phi = w * th
        y = np.repeat(self.start[None], th.size, axis=0)
        dy = np.zeros_like(y)
        y[:, :3] += self.radius * (np.outer(np.cos(phi) - 1, self.u) + np.outer(np.sin(phi), self.v))
        dy[:, :3] = self.radius * w * (np.outer(-np.sin(phi), self.u) + np.outer(np.cos(phi), self.v))
        return y, dy

    def __call__(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        y, dy = self.sample(theta)
        return y[0], dy[0]


class FunctionPath(TaskPath):
    """A user-defined path: a callable θ ↦ (y_d(θ), dy_d/dθ(θ)).

    Args:
        function: The callable; each output of shape (m,).
        m: Task dimension.
        period: θ-length of one cycle, if the path is closed.
    """

    def __init__(self, function: Callable[[float], tuple[ArrayLike, ArrayLike]], m: int, period: float | None = None):
        self.function = function
        self.m = int(m)
        self.period = period

    def __call__(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        y, dy = self.function(theta)
        y_arr, _ = as_points(y, self.m, "path value y_d(theta)")
        dy_arr, _ = as_points(dy, self.m, "path derivative dy_d/dtheta")
        return y_arr[0], dy_arr[0]
