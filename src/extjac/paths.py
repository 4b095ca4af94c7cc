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
import os
from abc import ABC, abstractmethod
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ._validation import as_points, check_finite, positive
from .errors import InvalidValueError, ShapeError

__all__ = [
    "CirclePath",
    "ConstantTarget",
    "Figure8Path",
    "FunctionPath",
    "PolygonPath",
    "SampledPath",
    "TaskPath",
]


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
        y0 = _start_point(start)
        if not (np.isfinite(radius) and radius > 0):
            raise InvalidValueError(f"radius must be positive and finite, got {radius}")
        if not (np.isfinite(period) and period > 0):
            raise InvalidValueError(f"period must be positive and finite, got {period}")
        self.start = y0
        self.radius = float(radius)
        self.period = float(period)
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


def _start_point(start: ArrayLike) -> np.ndarray:
    """A finite task point with a position, as a float vector (m,), m ≥ 3."""
    y0 = np.array(start, dtype=float).reshape(-1)
    check_finite(y0, "start")
    if y0.shape[0] < 3:
        raise ShapeError("start", "a task point with a position (at least 3 values)", y0.shape)
    return y0


def _plane_basis(normal: ArrayLike, axis: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
    """An orthonormal basis (u, v) of the plane through the origin normal to ``normal``.

    u is ``axis`` projected onto the plane (normalised), or, without an axis, the
    cross product of the normal with the coordinate axis least aligned with it; v = n × u.
    """
    nrm = np.array(normal, dtype=float)
    if nrm.shape != (3,) or not np.all(np.isfinite(nrm)) or np.linalg.norm(nrm) == 0:
        raise InvalidValueError(f"normal must be a non-zero 3-vector, got {normal!s}")
    nrm = nrm / np.linalg.norm(nrm)
    if axis is None:
        seed = np.eye(3)[int(np.argmin(np.abs(nrm)))]
        u = np.cross(nrm, seed)
    else:
        a = np.array(axis, dtype=float)
        if a.shape != (3,) or not np.all(np.isfinite(a)):
            raise InvalidValueError(f"axis must be a finite 3-vector, got {axis!s}")
        u = a - (a @ nrm) * nrm
        if np.linalg.norm(u) <= 1e-12 * max(1.0, float(np.linalg.norm(a))):
            raise InvalidValueError(f"axis {axis!s} must not be parallel to the normal {normal!s}")
    u = u / np.linalg.norm(u)
    return u, np.cross(nrm, u)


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
        size: a (m), half the length of the figure along its long axis, > 0.
        period: P, the θ-length of one loop, > 0.
        normal: Normal of the figure's plane (default: z, a horizontal figure).
        axis: Direction of the long axis u, projected onto the plane (default: the
            same in-plane direction :class:`CirclePath` starts along).

    Raises:
        ShapeError: ``start`` has fewer than 3 values.
        InvalidValueError: A non-positive size or period, a zero normal, or an axis
            parallel to the normal.
    """

    period: float

    def __init__(self, start: ArrayLike, size: float, period: float = 10.0, normal: ArrayLike = (0, 0, 1),
                 axis: ArrayLike | None = None):
        self.start = _start_point(start)
        self.size = positive(size, "size")
        self.period = positive(period, "period")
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
            K ≥ 1 (one waypoint: out and back along a line).
        period: P, the θ-length of one loop, > 0.

    Raises:
        ShapeError: ``start`` has fewer than 3 values, or ``waypoints`` is not (K, 3).
        InvalidValueError: Non-finite waypoints, two consecutive corners that coincide,
            or a non-positive period.
    """

    period: float

    def __init__(self, start: ArrayLike, waypoints: ArrayLike, period: float = 10.0):
        self.start = _start_point(start)
        self.period = positive(period, "period")
        pts = np.array(waypoints, dtype=float)
        if pts.ndim == 1 and pts.shape[0] == 3:
            pts = pts[None]
        if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 1:
            raise ShapeError("waypoints", "positions of shape (K, 3), K >= 1", pts.shape)
        check_finite(pts, "waypoints")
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
            rows (counting a closing row).
        period: P, the θ-length of one loop, > 0.

    Raises:
        ShapeError: ``points`` is not a 2-D array.
        InvalidValueError: Non-finite values, fewer than 3 rows or 2 distinct points,
            or a non-positive period.
    """

    period: float

    def __init__(self, points: ArrayLike, period: float = 10.0):
        from scipy.interpolate import CubicSpline

        pts = np.array(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] < 1:
            raise ShapeError("points", "task points of shape (K, m)", pts.shape)
        check_finite(pts, "points")
        if pts.shape[0] < 3:
            raise InvalidValueError(f"points: a closed path needs at least 3 rows, got {pts.shape[0]}")
        self.period = positive(period, "period")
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
            path: The file.
            m: Task dimension: the number of columns every row must have.
            period: P, the θ-length of one loop, > 0.

        Raises:
            InvalidValueError: The file is missing or unreadable, a value is not a
                number or not finite, or there are fewer than 3 rows.
            ShapeError: A row does not have m columns (the message names the line).
        """
        file = Path(path).expanduser()
        if not file.is_file():
            raise InvalidValueError(f"{file}: file not found" if not file.exists() else f"{file}: not a file")
        try:
            with file.open(newline="", encoding="utf-8") as fh:
                lines = list(csv.reader(fh))
        except (OSError, UnicodeDecodeError, csv.Error) as exc:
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
