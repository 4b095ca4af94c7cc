r"""The task-path contract and the simple paths: :class:`TaskPath`, :class:`ConstantTarget`, :class:`FunctionPath`.

A constant target is point-to-point regulation (Eq. 2): dx/dθ = −γ J#(x)(k(x) − y_d).
A :class:`TaskPath` is tracked with the feed-forward term,

.. math::  \frac{dx}{d\theta} = J^{\#}(x)\Big(\frac{dy_d}{d\theta} - \gamma\,(k(x) - y_d(\theta))\Big),

which is how cyclic tasks are run: with the extended Jacobian, a closed path brings
the joints back to where they started; with the pseudo-inverse they drift.

Also here: the bounds every path checks (the MAX_*/MIN_* constants) and the checks
themselves (:func:`bounded`, :func:`check_task_values`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_point, describe, integer, positive
from ..errors import InvalidValueError, ShapeError

__all__ = [
    "MAX_CSV_BYTES",
    "MAX_PATH_POINTS",
    "MAX_PATH_SIZE",
    "MAX_PERIOD",
    "MAX_TASK_DIMENSION",
    "MAX_TASK_VALUE",
    "MIN_PERIOD",
    "ConstantTarget",
    "FunctionPath",
    "TaskPath",
    "bounded",
    "check_task_values",
]

#: The largest |value| of a task coordinate (m, or rad for the angles) in a target or
#: a path: no robot's task point lies a kilometre away, and the bound keeps the error
#: feedback γ (k(x) − y_d) and the path's derivatives far from overflow.
MAX_TASK_VALUE = 1e3
#: The largest radius of a circle and half-length of a figure eight (m).
MAX_PATH_SIZE = 1e3
#: The range of a closed path's period, the θ-length of one loop: below it the path's
#: speed 2π R / P would be beyond any integration, above it a loop is never finished.
MIN_PERIOD = 1e-6
MAX_PERIOD = 1e6
#: The most task points of a sampled path (rows of a CSV file) and polygon corners.
MAX_PATH_POINTS = 100_000
#: The largest CSV file of task points read (bytes).
MAX_CSV_BYTES = 16 * 2**20
#: The largest task dimension a path may have (six per frame of a multi-frame task).
MAX_TASK_DIMENSION = 600


def bounded(value: object, name: str, low: float, high: float, unit: str = "") -> float:
    """``value`` as a positive, finite float in [low, high], else :class:`InvalidValueError`.

    The message names ``name``, the value and the valid range (in ``unit``).
    """
    v = positive(value, name)
    if not low <= v <= high:
        opening = "(" if low <= 0 else "["
        unit_text = f" {unit}" if unit else ""
        raise InvalidValueError(f"{name} must be in {opening}{low:g}, {high:g}]{unit_text}, got {v:g}")
    return v


def check_task_values(values: np.ndarray, name: str) -> np.ndarray:
    """``values`` (finite, already checked) if every |value| ≤ :data:`MAX_TASK_VALUE`."""
    if values.ndim == 1 and values.size:  # quick for one point: plain floats beat numpy on a handful of values
        items = values.tolist()
        if min(items) >= -MAX_TASK_VALUE and max(items) <= MAX_TASK_VALUE:
            return values
    big = np.abs(values) > MAX_TASK_VALUE
    if np.any(big):
        index = np.argwhere(big)[0]
        where = int(index[0]) if index.size == 1 else tuple(int(i) for i in index)
        raise InvalidValueError(
            f"{name}: task values must lie within ±{MAX_TASK_VALUE:g} (m or rad), got {values[tuple(index)]:g} "
            f"at index {where}"
        )
    return values


def _period(period: object) -> float:
    """A closed path's period, in [:data:`MIN_PERIOD`, :data:`MAX_PERIOD`]."""
    return bounded(period, "period", MIN_PERIOD, MAX_PERIOD)


class TaskPath(ABC):
    """y_d(θ) and dy_d/dθ(θ) in task coordinates (position m, angles rad).

    Attributes:
        m: Task dimension.
        period: θ-length of one cycle for closed paths, else None.
        breaks: Where y_d is not smooth (a derivative jumps, e.g. a spline's knots), in
            θ, shape (B,): within [0, period) for a closed path (repeated each period);
            the solver ends its steps there. Empty by default: smooth everywhere.
    """

    m: int
    period: float | None = None
    breaks: np.ndarray = np.zeros(0)
    breaks.setflags(write=False)

    @abstractmethod
    def __call__(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        """(y_d(θ), dy_d/dθ(θ)), each of shape (m,)."""

    def sample(self, theta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """y_d and dy_d/dθ at many θ, each of shape (K, m)."""
        ys, dys = zip(*(self(float(t)) for t in np.atleast_1d(theta)), strict=True)
        return np.array(ys), np.array(dys)


class ConstantTarget(TaskPath):
    """A fixed target y_d (regulation).

    Args:
        target: y_d, one task point; every |value| ≤ :data:`MAX_TASK_VALUE`.
        m: The task dimension it must have (default: its length).

    Raises:
        ShapeError, InvalidValueError: Not one point of m finite, real values in range.
    """

    def __init__(self, target: ArrayLike, m: int | None = None):
        if m is None:
            shape = _shape(target, "target")
            if len(shape) != 1:
                raise ShapeError("target", "one task point (m values)", shape)
            m = shape[0]
        self.y = check_task_values(as_point(target, m, "target"), "target")
        self.m = self.y.shape[0]

    def __call__(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        return self.y, np.zeros(self.m)

    def sample(self, theta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        K = np.size(theta)
        return np.repeat(self.y[None], K, axis=0), np.zeros((K, self.m))



class SelectedPath(TaskPath):
    """Some components of another path: a partial task's view of a path made for its
    whole frame (a planar arm's x, y of a circle in the horizontal plane).

    Args:
        path: The whole path.
        rows: The indices of the components kept, in order.

    Raises:
        InvalidValueError: No rows, or rows outside the path's m.
    """

    def __init__(self, path: TaskPath, rows: Sequence[int]):
        self.path = path
        self.rows = [integer(r, "rows", minimum=0, maximum=path.m - 1) for r in rows]
        if not self.rows:
            raise InvalidValueError("rows must name at least one component of the path")
        self.m, self.period = len(self.rows), path.period
        self.breaks = path.breaks  # the whole path's: a kept component is no smoother

    def __call__(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        y, dy = self.path(theta)
        return y[self.rows], dy[self.rows]

    def sample(self, theta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        y, dy = self.path.sample(theta)
        return y[:, self.rows], dy[:, self.rows]


class FunctionPath(TaskPath):
    """A user-defined path: a callable θ ↦ (y_d(θ), dy_d/dθ(θ)).

    Args:
        function: The callable; each output of shape (m,), finite, |y_d| ≤
            :data:`MAX_TASK_VALUE` (checked at every call: a value that turns NaN is
            an :class:`~extjac.errors.InvalidValueError` naming θ, never passed on).
        m: Task dimension, 1 to :data:`MAX_TASK_DIMENSION`.
        period: θ-length of one cycle, if the path is closed, in
            [:data:`MIN_PERIOD`, :data:`MAX_PERIOD`].

    Raises:
        InvalidValueError: ``function`` is not callable, or a bad m or period.
    """

    def __init__(self, function: Callable[[float], tuple[ArrayLike, ArrayLike]], m: int, period: float | None = None):
        if not callable(function):
            raise InvalidValueError(f"function must be a callable theta -> (y_d, dy_d/dtheta), "
                                    f"got {describe(function)}")
        self.function = function
        self.m = integer(m, "m", minimum=1, maximum=MAX_TASK_DIMENSION)
        self.period = None if period is None else _period(period)

    def __call__(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        out = self.function(theta)
        if not isinstance(out, tuple) or len(out) != 2:
            raise InvalidValueError(f"the path function must return (y_d, dy_d/dtheta), got {describe(out)} "
                                    f"at theta = {theta:g}")
        y = check_task_values(as_point(out[0], self.m, f"path value y_d(theta = {theta:g})"),
                              f"path value y_d(theta = {theta:g})")
        dy = as_point(out[1], self.m, f"path derivative dy_d/dtheta(theta = {theta:g})")
        return y, dy


def _shape(value: ArrayLike, name: str) -> tuple[int, ...]:
    """The shape of an array-like, or :class:`InvalidValueError` for a ragged one."""
    try:
        return tuple(np.shape(value))
    except ValueError:
        raise InvalidValueError(f"{name}: expected an array of numbers, got {describe(value)}") from None
