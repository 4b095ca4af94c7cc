"""Sampled paths from data: :class:`SampledPath`, a periodic cubic spline through task points,
read from an array or a CSV file (:meth:`SampledPath.from_csv`)."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from .._io import read_input_text
from .._validation import as_points, integer
from ..errors import InputFileError, InvalidValueError, ShapeError
from .base import MAX_CSV_BYTES, MAX_PATH_POINTS, MAX_TASK_DIMENSION, TaskPath, _period, _shape, check_task_values

__all__ = ["SampledPath"]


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
        #: The knots θ_k = k P / K, where the spline's third derivative jumps.
        self.breaks = knots[:-1]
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
