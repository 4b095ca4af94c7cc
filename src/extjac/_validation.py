"""Shape and value checks used at the public boundary."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .errors import InvalidValueError, ShapeError


def as_points(x: ArrayLike, n: int, name: str = "x") -> tuple[np.ndarray, bool]:
    """Validate one point (n,) or a batch (N, n) of finite values.

    Args:
        x: The point(s).
        n: The required length of each point.
        name: What ``x`` is, for the error message.

    Returns:
        The points as a float array of shape (N, n), and whether a single point was
        given (so the caller can squeeze its result).

    Raises:
        ShapeError: ``x`` is not of shape (n,) or (N, n).
        InvalidValueError: ``x`` holds NaN or inf.
    """
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidValueError(f"{name}: expected numbers, got {x!r} ({exc})") from None
    single = arr.ndim == 1
    if single:
        if arr.shape[0] != n:
            raise ShapeError(name, f"{n} values", arr.shape)
        check_finite(arr, name)
        return arr[None, :], True
    if arr.ndim != 2 or arr.shape[1] != n:
        raise ShapeError(name, f"shape ({n},) or (N, {n})", arr.shape)
    check_finite(arr, name)
    return arr, False


def check_finite(arr: np.ndarray, name: str) -> None:
    """Raise :class:`InvalidValueError` if ``arr`` holds NaN or inf."""
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(np.atleast_1d(arr)))[0]
        raise InvalidValueError(
            f"{name}: all values must be finite, got {np.atleast_1d(arr)[tuple(bad)]} "
            f"at index {tuple(int(i) for i in bad) if len(bad) > 1 else int(bad[0])}"
        )


def positive(value: float, name: str) -> float:
    """``value`` as a float, or :class:`InvalidValueError` unless it is positive and finite."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidValueError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise InvalidValueError(f"{name} must be positive and finite, got {value}")
    return v


_FLOAT64 = np.dtype(np.float64)


def plain_vector(value: ArrayLike, size: int) -> np.ndarray | None:
    """``value`` itself if it is a finite float64 array of shape (size,), else None.

    The hot paths' quick test: a None answer sends the value through
    :func:`as_points`, which converts it or names what is wrong.
    """
    if (
        type(value) is np.ndarray
        and value.dtype is _FLOAT64
        and value.shape == (size,)
        and np.isfinite(value.dot(value))  # NaN and inf propagate into the sum
    ):
        return value
    return None
