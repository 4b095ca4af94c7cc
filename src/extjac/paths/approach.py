r"""The approach to a loop: :class:`ApproachPath`, a straight line in task coordinates from
the tool's pose to the loop's first point, and the rule that sets its θ-length
(:func:`approach_duration`).

The line is y_d(θ) = y_a + s(θ / T) (y_b − y_a) for θ in [0, T], every coordinate
linear in s: the position along the segment, the chart's angles along theirs (the
start's angles on the branch nearest the end). s is the minimum-jerk law
s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, so the tool leaves and arrives at rest (s' = s'' = 0 at both
ends) and moves fastest at τ = 1/2, where s' = 15/8. The duration bounds that peak rate:

.. math::  T = \max\Big(T_{\min},\ \tfrac{15}{8}\,\frac{L}{v_{\max}},\ \tfrac{15}{8}\,\frac{\phi}{\omega_{\max}}\Big),

L the largest position distance (m) and φ the largest chart-angle distance (rad) of a
frame, :data:`APPROACH_SPEED`, :data:`APPROACH_ANGULAR_SPEED`, :data:`MIN_APPROACH_DURATION`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_point
from ..errors import InvalidValueError
from .base import MAX_PERIOD, MIN_PERIOD, TaskPath, bounded, check_task_values

__all__ = [
    "APPROACH_ANGULAR_SPEED",
    "APPROACH_SPEED",
    "MIN_APPROACH_DURATION",
    "PEAK_RATE",
    "ApproachPath",
    "approach_duration",
]

#: The approach's largest tool speed, m per unit θ (m/s where θ is time): a careful
#: speed for an arm near its work, about that of a 5 cm circle in 6 s.
APPROACH_SPEED = 0.05
#: Its largest rate of the chart's angles, rad per unit θ.
APPROACH_ANGULAR_SPEED = 0.5
#: The shortest approach (θ): even a tiny offset is crossed at rest-to-rest pace.
MIN_APPROACH_DURATION = 1.0
#: The minimum-jerk law's largest rate, s'(1/2) = 15/8.
PEAK_RATE = 1.875


def approach_duration(length: float, angle: float = 0.0) -> float:
    """The θ-length of an approach of ``length`` (m) and ``angle`` (rad): the shortest at
    which neither the tool's speed nor its angles' rate passes its bound at the peak of
    the minimum-jerk law, and at least :data:`MIN_APPROACH_DURATION`.

    Raises:
        InvalidValueError: A negative or non-finite distance, or one too long to approach
            in at most :data:`~extjac.paths.MAX_PERIOD`.
    """
    for name, value in (("length", length), ("angle", angle)):
        if not (np.isfinite(value) and value >= 0):
            raise InvalidValueError(f"approach {name} must be a finite number >= 0, got {value!r}")
    duration = max(MIN_APPROACH_DURATION, PEAK_RATE * float(length) / APPROACH_SPEED,
                   PEAK_RATE * float(angle) / APPROACH_ANGULAR_SPEED)
    return bounded(duration, "approach duration", MIN_PERIOD, MAX_PERIOD)


class ApproachPath(TaskPath):
    """A straight line in task coordinates from ``start`` to ``end``, at rest at both
    ends (the minimum-jerk law), over θ in [0, ``duration``]; held at ``end`` after it.

    Args:
        start: y_a, the task point at θ = 0 (usually k(x0) on the end's angle branch).
        end: y_b, the task point at θ = T (a loop's first point), of the same length.
        duration: T, in [:data:`~extjac.paths.MIN_PERIOD`, :data:`~extjac.paths.MAX_PERIOD`]
            (:func:`approach_duration` picks it from the distance).

    Raises:
        ShapeError, InvalidValueError: Points of different lengths, non-finite or too
            large values, or a duration out of range.
    """

    def __init__(self, start: ArrayLike, end: ArrayLike, duration: float):
        self.start = check_task_values(as_point(start, np.size(start), "start"), "start")
        self.end = check_task_values(as_point(end, self.start.size, "end"), "end")
        self.m = self.start.size
        self.duration = bounded(duration, "duration", MIN_PERIOD, MAX_PERIOD)
        self._step = self.end - self.start

    def sample(self, theta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        th = np.atleast_1d(np.asarray(theta, dtype=float))
        tau = np.clip(th / self.duration, 0.0, 1.0)
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        rate = 30.0 * tau**2 * (1.0 - tau) ** 2 / self.duration
        return self.start + np.outer(s, self._step), np.outer(rate, self._step)

    def __call__(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        y, dy = self.sample(theta)
        return y[0], dy[0]
