"""Closed loops of the tool position: :class:`CirclePath`, :class:`Figure8Path` (a lemniscate)
and :class:`PolygonPath` (straight segments through waypoints), with their plane and direction helpers.

Each has a ``period``, y_d(θ + period) = y_d(θ), moves the position only and holds the
angles (if any) at their start values. A task of several frames (a
:class:`~extjac.task_maps.MultiFrameTaskMap`) has a position block a frame: ``positions``
gives where each starts in the task point (its ``offsets``), and every frame's position
traces the loop in its own position coordinates (the circle and the figure eight: the
same curve about each frame's start; the polygon: one corner per frame at each waypoint).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_point, as_points, describe, integer
from ..errors import InvalidValueError, ShapeError
from .base import (
    MAX_PATH_POINTS,
    MAX_PATH_SIZE,
    MAX_TASK_DIMENSION,
    TaskPath,
    _period,
    _shape,
    bounded,
    check_task_values,
)

__all__ = ["MIN_SIDE", "CirclePath", "Figure8Path", "PolygonPath"]

#: Shortest side (m) of a polygon path: a shorter one is a corner repeated (e.g. a
#: waypoint equal to the start to the digits given), where the path does not move.
MIN_SIDE = 1e-6


class CirclePath(TaskPath):
    """A circle of the tool position at fixed orientation, starting at ``start``.

    y_d(θ) = start + R (cos φ − 1) u + R sin φ v with φ = 2π θ / period, the angles
    (if any) held at their start values.

    Args:
        start: Task point at θ = 0 (usually k(x0)), shape (m,).
        radius: R (m), in (0, :data:`MAX_PATH_SIZE`].
        period: θ-length of one loop, in [:data:`MIN_PERIOD`, :data:`MAX_PERIOD`].
        normal: Normal of the circle's plane (default: z, a horizontal circle).
        positions: Where each frame's position starts in the task point (default ``(0,)``:
            one frame); each traces the same circle about its own start.

    Raises:
        ShapeError, InvalidValueError: A bad start, radius, period, normal or positions.
    """

    period: float

    def __init__(self, start: ArrayLike, radius: float, period: float = 10.0, normal: ArrayLike = (0, 0, 1),
                 *, positions: Sequence[int] = (0,)):
        y0 = _start_point(start)
        self.start = y0
        self.radius = bounded(radius, "radius", 0.0, MAX_PATH_SIZE, "m")
        self.period = _period(period)
        self.u, self.v = _plane_basis(normal)
        self.m = y0.shape[0]
        self.positions = _position_offsets(positions, self.m)

    def sample(self, theta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        th = np.atleast_1d(np.asarray(theta, dtype=float))
        w = 2 * np.pi / self.period
        phi = w * th
        y = np.repeat(self.start[None], th.size, axis=0)
        dy = np.zeros_like(y)
        shift = self.radius * (np.outer(np.cos(phi) - 1, self.u) + np.outer(np.sin(phi), self.v))
        rate = self.radius * w * (np.outer(-np.sin(phi), self.u) + np.outer(np.cos(phi), self.v))
        _move_positions(y, dy, self.positions, shift, rate)
        return y, dy

    def __call__(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        y, dy = self.sample(theta)
        return y[0], dy[0]

def _start_point(start: ArrayLike) -> np.ndarray:
    """A finite task point with a position, as a float vector (m,), 3 ≤ m ≤ :data:`MAX_TASK_DIMENSION`,
    every |value| ≤ :data:`MAX_TASK_VALUE`."""
    shape = _shape(start, "start")
    if len(shape) != 1 or not 3 <= shape[0] <= MAX_TASK_DIMENSION:
        raise ShapeError("start", f"a task point with a position (3 to {MAX_TASK_DIMENSION} values)", shape)
    return check_task_values(as_point(start, shape[0], "start"), "start")


def _position_offsets(positions: Sequence[int], m: int) -> tuple[int, ...]:
    """The start of each frame's position block, checked: distinct blocks of 3 inside the task point (m,).

    Raises:
        InvalidValueError: Not a non-empty sequence of integers, or blocks that overlap or pass m.
    """
    if isinstance(positions, (str, bytes)) or not isinstance(positions, Sequence) or not positions:
        raise InvalidValueError(f"positions must be a non-empty list of offsets, got {describe(positions)}")
    offsets = tuple(integer(o, "positions", minimum=0, maximum=max(m - 3, 0)) for o in positions)
    ordered = sorted(offsets)
    if m < 3 or any(b - a < 3 for a, b in itertools.pairwise(ordered)):
        raise InvalidValueError(f"positions {list(offsets)}: blocks of 3 that do not overlap, inside {m} values")
    return offsets


def _move_positions(y: np.ndarray, dy: np.ndarray, positions: tuple[int, ...], shift: np.ndarray,
                    rate: np.ndarray) -> None:
    """Every frame's position block of y (N, m) moved by ``shift`` (N, 3), its rate in dy set to ``rate``."""
    for o in positions:
        y[:, o : o + 3] += shift
        dy[:, o : o + 3] = rate


def _position_index(positions: tuple[int, ...]) -> np.ndarray:
    """The task point's entries of the positions, frame after frame (3 a frame)."""
    return np.concatenate([np.arange(o, o + 3) for o in positions])


def _plane_basis(normal: ArrayLike, axis: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
    """An orthonormal basis (u, v) of the plane through the origin normal to ``normal``.

    u is ``axis`` projected onto the plane (normalised), or, without an axis, the
    cross product of the normal with the coordinate axis least aligned with it; v = n × u.
    """
    nrm = _direction(normal, "normal")
    if nrm is None:
        raise InvalidValueError(f"normal must be a non-zero 3-vector, got {describe(normal)}")
    if axis is None:
        seed = np.eye(3)[int(np.argmin(np.abs(nrm)))]
        u = np.cross(nrm, seed)
    else:
        a = _direction(axis, "axis")
        if a is None:
            raise InvalidValueError(f"axis must be a non-zero 3-vector, got {describe(axis)}")
        u = a - (a @ nrm) * nrm
        if np.linalg.norm(u) <= 1e-12 * max(1.0, float(np.linalg.norm(a))):
            raise InvalidValueError(f"axis {axis!s} must not be parallel to the normal {normal!s}")
    u = u / np.linalg.norm(u)
    return u, np.cross(nrm, u)


def _direction(value: ArrayLike, name: str) -> np.ndarray | None:
    """``value`` as a unit 3-vector (finite, real), or None if it is zero. Scaled by its
    largest entry first, so that neither 1e308 nor 1e-320 entries overflow the norm."""
    v = as_point(value, 3, name)
    largest = float(np.max(np.abs(v)))
    if largest == 0.0:
        return None
    v = v / largest
    return v / np.linalg.norm(v)


class Figure8Path(TaskPath):
    r"""A figure eight (lemniscate of Gerono) of the tool position, through ``start``.

    With φ = 2π θ / P,

    .. math::  y_d(\theta) = y_0 + a \sin\varphi\, u + \tfrac{a}{2} \sin 2\varphi\, v,\qquad
               \frac{dy_d}{d\theta} = \frac{2\pi}{P}\, a\,(\cos\varphi\, u + \cos 2\varphi\, v),

    the angles (if any) held at their start values. The curve crosses itself at
    ``start`` (φ = 0 and π), spans ±a along u and ±a/2 along v, and closes after one
    period: y_d(θ + P) = y_d(θ).

    Args:
        start: Task point at θ = 0 (usually k(x0)), shape (m,), m ≥ 3.
        size: a (m), half the length of the figure along its long axis, in (0, :data:`MAX_PATH_SIZE`].
        period: P, the θ-length of one loop, in [:data:`MIN_PERIOD`, :data:`MAX_PERIOD`].
        normal: Normal of the figure's plane (default: z, a horizontal figure).
        axis: Direction of the long axis u, projected onto the plane (default: the
            same in-plane direction :class:`CirclePath` starts along).
        positions: Where each frame's position starts in the task point (default ``(0,)``);
            each traces the same figure about its own start.

    Raises:
        ShapeError: ``start`` has fewer than 3 values.
        InvalidValueError: A size or period out of range, a zero normal, an axis
            parallel to the normal, or bad positions.
    """

    period: float

    def __init__(self, start: ArrayLike, size: float, period: float = 10.0, normal: ArrayLike = (0, 0, 1),
                 axis: ArrayLike | None = None, *, positions: Sequence[int] = (0,)):
        self.start = _start_point(start)
        self.size = bounded(size, "size", 0.0, MAX_PATH_SIZE, "m")
        self.period = _period(period)
        self.u, self.v = _plane_basis(normal, axis)
        self.m = self.start.shape[0]
        self.positions = _position_offsets(positions, self.m)

    def sample(self, theta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        th = np.atleast_1d(np.asarray(theta, dtype=float))
        w = 2 * np.pi / self.period
        phi = w * th
        a = self.size
        y = np.repeat(self.start[None], th.size, axis=0)
        dy = np.zeros_like(y)
        shift = a * (np.outer(np.sin(phi), self.u) + np.outer(0.5 * np.sin(2 * phi), self.v))
        rate = a * w * (np.outer(np.cos(phi), self.u) + np.outer(np.cos(2 * phi), self.v))
        _move_positions(y, dy, self.positions, shift, rate)
        return y, dy

    def __call__(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        y, dy = self.sample(theta)
        return y[0], dy[0]


class PolygonPath(TaskPath):
    r"""Straight segments of the tool position through waypoints, closing back to ``start``.

    The corners are c_0 = p(start), c_1..c_K = ``waypoints`` and c_{K+1} = c_0. Segment
    i (from c_i to c_{i+1}, length L_i) takes a share T_i = P L_i / ΣL of the period,
    so the mean speed is the same on every segment, and follows a cosine ramp: with
    τ = (θ − θ_i)/T_i ∈ [0, 1],

    .. math::  y_d = c_i + s(\tau)\,(c_{i+1} - c_i),\quad s(\tau) = \frac{1 - \cos\pi\tau}{2},\qquad
               \frac{dy_d}{d\theta} = \frac{\pi \sin\pi\tau}{2\,T_i}\,(c_{i+1} - c_i).

    The tool stops at every corner (dy_d/dθ = 0 there), so y_d and dy_d/dθ are
    continuous along the whole closed path; the angles (if any) are held at their start
    values. θ is taken modulo P: y_d(θ + P) = y_d(θ).

    Args:
        start: Task point at θ = 0 (usually k(x0)), shape (m,), m ≥ 3.
        waypoints: Positions (m) the tool visits in order after ``start``, shape (K, 3),
            1 ≤ K ≤ :data:`MAX_PATH_POINTS` (one waypoint: out and back along a line),
            every |value| ≤ :data:`MAX_TASK_VALUE`; with F frames (``positions``) shape
            (K, 3F), each row one position a frame, and the corners, lengths L_i and
            ramps are those of the stacked positions in R^{3F}.
        period: P, the θ-length of one loop, in [:data:`MIN_PERIOD`, :data:`MAX_PERIOD`].
        positions: Where each frame's position starts in the task point (default ``(0,)``).

    Raises:
        ShapeError: ``start`` has fewer than 3 values, or ``waypoints`` is not (K, 3) ((K, 3F)).
        InvalidValueError: Non-finite or too large waypoints, two consecutive corners
            (the start included) closer than :data:`MIN_SIDE`, or a period out of range.
    """

    period: float

    def __init__(self, start: ArrayLike, waypoints: ArrayLike, period: float = 10.0, *,
                 positions: Sequence[int] = (0,)):
        self.start = _start_point(start)
        self.period = _period(period)
        self.positions = _position_offsets(positions, self.start.shape[0])
        self._index = index = _position_index(self.positions)
        d = index.size
        shape = _shape(waypoints, "waypoints")
        one = shape == (d,)  # one waypoint given as a point
        if not one and (len(shape) != 2 or shape[1] != d or not 1 <= shape[0] <= MAX_PATH_POINTS):
            raise ShapeError("waypoints", f"positions of shape (K, {d}), 1 <= K <= {MAX_PATH_POINTS}", shape)
        pts = check_task_values(as_points(waypoints, d, "waypoints")[0], "waypoints")
        corners = np.vstack([self.start[None, index], pts, self.start[None, index]])
        lengths = np.linalg.norm(np.diff(corners, axis=0), axis=1)
        short = np.flatnonzero(~(lengths >= MIN_SIDE))
        if short.size:
            i = int(short[0])
            names = ["start", *(f"waypoint {k}" for k in range(1, pts.shape[0] + 1)), "start"]
            raise InvalidValueError(
                f"waypoints: {names[i]} and {names[i + 1]} coincide at {corners[i].tolist()} "
                f"({lengths[i]:.3g} m apart): consecutive corners of a polygon (the start included) must be "
                f"at least {MIN_SIDE:g} m apart"
            )
        self.waypoints = pts
        self.corners = corners
        self.m = self.start.shape[0]
        #: θ at each corner, from 0 to P, shape (K + 2,).
        self.corner_theta = np.concatenate([[0.0], self.period * np.cumsum(lengths) / lengths.sum()])
        self.corner_theta[-1] = self.period
        #: The corners, where the ramps' second derivative jumps.
        self.breaks = self.corner_theta[:-1]

    def sample(self, theta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        th = np.mod(np.atleast_1d(np.asarray(theta, dtype=float)), self.period)
        knots = self.corner_theta
        seg = np.clip(np.searchsorted(knots, th, side="right") - 1, 0, knots.size - 2)
        T = knots[seg + 1] - knots[seg]
        tau = np.clip((th - knots[seg]) / T, 0.0, 1.0)
        delta = self.corners[seg + 1] - self.corners[seg]
        s = 0.5 * (1 - np.cos(np.pi * tau))
        ds = 0.5 * np.pi * np.sin(np.pi * tau) / T
        y = np.repeat(self.start[None], th.size, axis=0)
        dy = np.zeros_like(y)
        y[:, self._index] = self.corners[seg] + s[:, None] * delta
        dy[:, self._index] = ds[:, None] * delta
        return y, dy

    def __call__(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        y, dy = self.sample(theta)
        return y[0], dy[0]
