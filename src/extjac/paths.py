r"""Desired task-space motions y_d(θ) for the solver.

A constant target is point-to-point regulation (Eq. 2): dx/dθ = −γ J#(x)(k(x) − y_d).
A :class:`TaskPath` is tracked with the feed-forward term,

.. math::  \frac{dx}{d\theta} = J^{\#}(x)\Big(\frac{dy_d}{d\theta} - \gamma\,(k(x) - y_d(\theta))\Big),

which is how cyclic tasks are run: with the extended Jacobian, a closed path brings
the joints back to where they started; with the pseudo-inverse they drift.

Closed paths (``period`` set, y_d(θ + period) = y_d(θ)): :class:`CirclePath`,
:class:`Figure8Path` (a lemniscate), :class:`PolygonPath` (straight segments through
waypoints) and :class:`SampledPath` (a periodic cubic spline through task points,
e.g. from a CSV file). The first three move the position only and hold the angles.
"""

from __future__ import annotations

import csv
import io
import os
from abc import ABC, abstractmethod
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ._io import read_input_text
from ._validation import as_point, as_points, integer, positive
from .errors import InputFileError, InvalidValueError, ShapeError

__all__ = [
    "MAX_CSV_BYTES",
    "MAX_PATH_POINTS",
    "MAX_PATH_SIZE",
    "MAX_PERIOD",
    "MAX_TASK_DIMENSION",
    "MAX_TASK_VALUE",
    "MIN_PERIOD",
    "CirclePath",
    "ConstantTarget",
    "Figure8Path",
    "FunctionPath",
    "PolygonPath",
    "SampledPath",
    "TaskPath",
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


class CirclePath(TaskPath):
    """A circle of the tool position at fixed orientation, starting at ``start``.

    y_d(θ) = start + R (cos φ − 1) u + R sin φ v with φ = 2π θ / period, the angles
    (if any) held at their start values.

    Args:
        start: Task point at θ = 0 (usually k(x0)), shape (m,).
        radius: R (m), in (0, :data:`MAX_PATH_SIZE`].
        period: θ-length of one loop, in [:data:`MIN_PERIOD`, :data:`MAX_PERIOD`].
        normal: Normal of the circle's plane (default: z, a horizontal circle).

    Raises:
        ShapeError, InvalidValueError: A bad start, radius, period or normal.
    """

    period: float

    def __init__(self, start: ArrayLike, radius: float, period: float = 10.0, normal: ArrayLike = (0, 0, 1)):
        y0 = _start_point(start)
        self.start = y0
        self.radius = bounded(radius, "radius", 0.0, MAX_PATH_SIZE, "m")
        self.period = _period(period)
        self.u, self.v = _plane_basis(normal)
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
            raise InvalidValueError(f"function must be a callable theta -> (y_d, dy_d/dtheta), got {function!r}")
        self.function = function
        self.m = integer(m, "m", minimum=1, maximum=MAX_TASK_DIMENSION)
        self.period = None if period is None else _period(period)

    def __call__(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        out = self.function(theta)
        if not isinstance(out, tuple) or len(out) != 2:
            raise InvalidValueError(f"the path function must return (y_d, dy_d/dtheta), got {_short(out)} "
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
        raise InvalidValueError(f"{name}: expected an array of numbers, got {_short(value)}") from None


def _short(value: object) -> str:
    """``repr(value)``, cut to one short line."""
    text = " ".join(repr(value).split())
    return text if len(text) <= 60 else text[:57] + "..."


def _start_point(start: ArrayLike) -> np.ndarray:
    """A finite task point with a position, as a float vector (m,), 3 ≤ m ≤ :data:`MAX_TASK_DIMENSION`,
    every |value| ≤ :data:`MAX_TASK_VALUE`."""
    shape = _shape(start, "start")
    if len(shape) != 1 or not 3 <= shape[0] <= MAX_TASK_DIMENSION:
        raise ShapeError("start", f"a task point with a position (3 to {MAX_TASK_DIMENSION} values)", shape)
    return check_task_values(as_point(start, shape[0], "start"), "start")


def _plane_basis(normal: ArrayLike, axis: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
    """An orthonormal basis (u, v) of the plane through the origin normal to ``normal``.

    u is ``axis`` projected onto the plane (normalised), or, without an axis, the
    cross product of the normal with the coordinate axis least aligned with it; v = n × u.
    """
    nrm = _direction(normal, "normal")
    if nrm is None:
        raise InvalidValueError(f"normal must be a non-zero 3-vector, got {_short(normal)}")
    if axis is None:
        seed = np.eye(3)[int(np.argmin(np.abs(nrm)))]
        u = np.cross(nrm, seed)
    else:
        a = _direction(axis, "axis")
        if a is None:
            raise InvalidValueError(f"axis must be a non-zero 3-vector, got {_short(axis)}")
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

    Raises:
        ShapeError: ``start`` has fewer than 3 values.
        InvalidValueError: A size or period out of range, a zero normal, or an axis
            parallel to the normal.
    """

    period: float

    def __init__(self, start: ArrayLike, size: float, period: float = 10.0, normal: ArrayLike = (0, 0, 1),
                 axis: ArrayLike | None = None):
        self.start = _start_point(start)
        self.size = bounded(size, "size", 0.0, MAX_PATH_SIZE, "m")
        self.period = _period(period)
        self.u, self.v = _plane_basis(normal, axis)
        self.m = self.start.shape[0]

    def sample(self, theta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        th = np.atleast_1d(np.asarray(theta, dtype=float))
        w = 2 * np.pi / self.period
        phi = w * th
        a = self.size
        y = np.repeat(self.start[None], th.size, axis=0)
        dy = np.zeros_like(y)
        y[:, :3] += a * (np.outer(np.sin(phi), self.u) + np.outer(0.5 * np.sin(2 * phi), self.v))
        dy[:, :3] = a * w * (np.outer(np.cos(phi), self.u) + np.outer(np.cos(2 * phi), self.v))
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
            every |value| ≤ :data:`MAX_TASK_VALUE`.
        period: P, the θ-length of one loop, in [:data:`MIN_PERIOD`, :data:`MAX_PERIOD`].

    Raises:
        ShapeError: ``start`` has fewer than 3 values, or ``waypoints`` is not (K, 3).
        InvalidValueError: Non-finite or too large waypoints, two consecutive corners
            that coincide, or a period out of range.
    """

    period: float

    def __init__(self, start: ArrayLike, waypoints: ArrayLike, period: float = 10.0):
        self.start = _start_point(start)
        self.period = _period(period)
        shape = _shape(waypoints, "waypoints")
        one = shape == (3,)  # one waypoint given as a point
        if not one and (len(shape) != 2 or shape[1] != 3 or not 1 <= shape[0] <= MAX_PATH_POINTS):
            raise ShapeError("waypoints", f"positions of shape (K, 3), 1 <= K <= {MAX_PATH_POINTS}", shape)
        pts = check_task_values(as_points(waypoints, 3, "waypoints")[0], "waypoints")
        corners = np.vstack([self.start[None, :3], pts, self.start[None, :3]])
        lengths = np.linalg.norm(np.diff(corners, axis=0), axis=1)
        short = np.flatnonzero(lengths <= 1e-12)
        if short.size:
            i = int(short[0])
            names = ["start", *(f"waypoint {k}" for k in range(1, pts.shape[0] + 1)), "start"]
            raise InvalidValueError(
                f"waypoints: {names[i]} and {names[i + 1]} coincide at {corners[i].tolist()}: "
                "consecutive corners of a polygon must differ"
            )
        self.waypoints = pts
        self.corners = corners
        self.m = self.start.shape[0]
        #: θ at each corner, from 0 to P, shape (K + 2,).
        self.corner_theta = np.concatenate([[0.0], self.period * np.cumsum(lengths) / lengths.sum()])
        self.corner_theta[-1] = self.period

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
        y[:, :3] = self.corners[seg] + s[:, None] * delta
        dy[:, :3] = ds[:, None] * delta
        return y, dy

    def __call__(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        y, dy = self.sample(theta)
        return y[0], dy[0]


class SampledPath(TaskPath):
    r"""A periodic cubic spline through task points y_0, …, y_{K−1}.

    The points are placed uniformly in θ, y_k at θ_k = k P / K, and the path closes
    back to y_0 at θ = P; the spline (``scipy.interpolate.CubicSpline`` with
    ``bc_type="periodic"``) has continuous y_d, dy_d/dθ and d²y_d/dθ² everywhere,
    the closing point included, and repeats with period P.

    If the last point equals the first (within 1e-12 of the largest coordinate) it is
    taken as the closing point; otherwise the path is closed automatically.

    Args:
        points: Task points (position m, then angles rad), shape (K, m); at least 3
            rows (counting a closing row), at most :data:`MAX_PATH_POINTS` distinct ones,
            every |value| ≤ :data:`MAX_TASK_VALUE`.
        period: P, the θ-length of one loop, in [:data:`MIN_PERIOD`, :data:`MAX_PERIOD`].

    Raises:
        ShapeError: ``points`` is not a 2-D array of at most that many rows.
        InvalidValueError: Non-finite or too large values, fewer than 3 rows or 2
            distinct points, or a period out of range.
    """

    period: float

    def __init__(self, points: ArrayLike, period: float = 10.0):
        from scipy.interpolate import CubicSpline

        shape = _shape(points, "points")
        if len(shape) != 2 or not 1 <= shape[1] <= MAX_TASK_DIMENSION or shape[0] > MAX_PATH_POINTS + 1:
            raise ShapeError("points", f"task points of shape (K, m), K <= {MAX_PATH_POINTS}, "
                                       f"1 <= m <= {MAX_TASK_DIMENSION}", shape)
        pts = check_task_values(as_points(points, shape[1], "points")[0], "points")
        if pts.shape[0] < 3:
            raise InvalidValueError(f"points: a closed path needs at least 3 rows, got {pts.shape[0]}")
        self.period = _period(period)
        scale = max(1.0, float(np.max(np.abs(pts))))
        if np.max(np.abs(pts[-1] - pts[0])) <= 1e-12 * scale:
            pts = pts[:-1]
        if np.max(np.abs(pts - pts[0])) <= 1e-12 * scale:
            raise InvalidValueError("points: a closed path needs at least 2 distinct points, all are equal")
        #: The distinct points y_0..y_{K-1} (the closing row removed), shape (K, m).
        self.points = pts
        self.m = pts.shape[1]
        knots = np.linspace(0.0, self.period, pts.shape[0] + 1)
        closed = np.vstack([pts, pts[:1]])
        self._spline = CubicSpline(knots, closed, axis=0, bc_type="periodic", extrapolate="periodic")
        self._derivative = self._spline.derivative()

    @classmethod
    def from_csv(cls, path: str | os.PathLike, m: int, period: float = 10.0) -> SampledPath:
        """Read the task points from a CSV file, one point per row.

        Each row holds m comma-separated numbers (position m, then the chart's angles
        rad; ``pi`` is not understood, write numbers). Blank lines and lines starting
        with ``#`` are skipped; a first line that is not numeric is taken as a header.

        Args:
            path: The file: a regular file of at most :data:`MAX_CSV_BYTES` bytes of
                UTF-8 text, at most :data:`MAX_PATH_POINTS` rows of points.
            m: Task dimension: the number of columns every row must have.
            period: P, the θ-length of one loop, in [:data:`MIN_PERIOD`, :data:`MAX_PERIOD`].

        Raises:
            InvalidValueError: The file is missing, unreadable, not a regular file,
                too large or not text, a value is not a number, not finite or too
                large, or there are fewer than 3 or more than :data:`MAX_PATH_POINTS` rows.
            ShapeError: A row does not have m columns (the message names the line).
        """
        m = integer(m, "m", minimum=1, maximum=MAX_TASK_DIMENSION)
        file = Path(path).expanduser()
        try:
            text = read_input_text(file, MAX_CSV_BYTES)
        except InputFileError as exc:
            raise InvalidValueError(f"{file}: {exc.reason}") from None
        try:
            lines = list(csv.reader(io.StringIO(text, newline="")))
        except csv.Error as exc:
            raise InvalidValueError(f"{file}: cannot read: {exc}") from None
        rows: list[list[float]] = []
        for lineno, fields in enumerate(lines, start=1):
            cells = [f.strip() for f in fields]
            if not any(cells) or cells[0].startswith("#"):
                continue
            try:
                values = [float(c) for c in cells]
            except ValueError:
                if not rows and lineno == _first_content_line(lines):
                    continue  # a header
                bad = next(c for c in cells if not _is_float(c))
                raise InvalidValueError(f"{file} line {lineno}: not a number: {bad!r}") from None
            if len(values) != m:
                raise ShapeError(f"{file} line {lineno}", f"{m} columns (the task dimension)", (len(values),))
            if not all(np.isfinite(values)):
                raise InvalidValueError(f"{file} line {lineno}: all values must be finite, got {fields}")
            if len(rows) >= MAX_PATH_POINTS:
                raise InvalidValueError(f"{file} line {lineno}: a path has at most {MAX_PATH_POINTS} points")
            rows.append(values)
        if len(rows) < 3:
            raise InvalidValueError(f"{file}: a closed path needs at least 3 rows of task points, got {len(rows)}")
        return cls(np.array(rows), period)

    def sample(self, theta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        th = np.atleast_1d(np.asarray(theta, dtype=float))
        return np.asarray(self._spline(th)), np.asarray(self._derivative(th))

    def __call__(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        y, dy = self.sample(theta)
        return y[0], dy[0]


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _first_content_line(lines: list[list[str]]) -> int:
    """1-based number of the first line that is neither blank nor a comment (0 if none)."""
    for lineno, fields in enumerate(lines, start=1):
        cells = [f.strip() for f in fields]
        if any(cells) and not cells[0].startswith("#"):
            return lineno
    return 0
