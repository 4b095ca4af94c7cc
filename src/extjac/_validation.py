"""Shape and value checks used at the public boundary."""

from __future__ import annotations

import math
import numbers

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
    arr = _real_array(x, name)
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


def as_point(x: ArrayLike, n: int, name: str = "x") -> np.ndarray:
    """Validate one point: a float array of shape (n,) of finite real values.

    Raises:
        ShapeError: ``x`` is not of shape (n,) (a batch is refused, not cut to its first row).
        InvalidValueError: ``x`` holds NaN, inf, complex or non-numeric values.
    """
    arr = _real_array(x, name)
    if arr.shape != (n,):
        raise ShapeError(name, f"{n} values", arr.shape)
    check_finite(arr, name)
    return arr


def _real_array(x: ArrayLike, name: str) -> np.ndarray:
    """``x`` as a float array; complex, non-numeric and out-of-range values are refused."""
    if np.iscomplexobj(x):
        raise InvalidValueError(f"{name}: expected real numbers, got complex values")
    try:
        return np.asarray(x, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidValueError(f"{name}: expected numbers, got {describe(x, 80)} ({exc})") from None


def check_finite(arr: np.ndarray, name: str) -> None:
    """Raise :class:`InvalidValueError` if ``arr`` holds NaN or inf."""
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(np.atleast_1d(arr)))[0]
        raise InvalidValueError(
            f"{name}: all values must be finite, got {np.atleast_1d(arr)[tuple(bad)]} "
            f"at index {tuple(int(i) for i in bad) if len(bad) > 1 else int(bad[0])}"
        )


def positive(value: object, name: str) -> float:
    """``value`` as a float, or :class:`InvalidValueError` unless it is a positive finite number."""
    if type(value) is float and 0.0 < value < math.inf:  # the common case, at every solve's entry
        return value
    v = _real_scalar(value)
    if v is None:
        raise InvalidValueError(f"{name} must be a number, got {describe(value)}")
    if not np.isfinite(v) or v <= 0:
        raise InvalidValueError(f"{name} must be positive and finite, got {describe(value)}")
    return v


def describe(value: object, limit: int = 60) -> str:
    """``value`` as text for a message: numbers plainly, anything else by its repr, at
    most ``limit`` characters (a 400-digit number or a long list stays one short line)."""
    try:
        text = str(value) if isinstance(value, (numbers.Number, np.generic)) else repr(value)
    except ValueError:  # an int longer than Python prints
        text = f"an integer of about {int(value.bit_length() * math.log10(2))} digits"  # type: ignore[attr-defined]
    text = " ".join(text.split())  # an array's repr spans lines
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _real_scalar(value: object) -> float | None:
    """``value`` as a float if it is one real number (Python or numpy, a Fraction, a 0-d
    array), else None; booleans are not numbers here. Too large for a float: inf."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value.item()
    if isinstance(value, (bool, np.bool_, np.timedelta64)) or not isinstance(
            value, (numbers.Real, np.integer, np.floating)):
        return None  # numpy's timedelta64 is an integer type, but a duration is no number here
    try:
        return float(value)
    except OverflowError:
        return math.inf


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
        and math.isfinite(value.dot(value))  # NaN and inf propagate into the sum
    ):
        return value
    return None


def integer(value: object, name: str, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as an int, or :class:`InvalidValueError` naming ``name`` and the valid range.

    Accepts Python and numpy integers (also as 0-d arrays) and integral floats (``3.0``);
    refuses booleans, fractional or non-finite numbers, strings and everything else.
    """
    if type(value) is int and (minimum is None or value >= minimum) and (maximum is None or value <= maximum):
        return value  # the common case, at every solve's entry
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    ok = isinstance(value, (numbers.Integral, np.integer)) and not isinstance(value, (bool, np.bool_))
    if isinstance(value, (float, np.floating)) and np.isfinite(value) and float(value).is_integer():
        ok, value = True, int(value)
    if not ok:
        raise InvalidValueError(f"{name} must be an integer{_range_text(minimum, maximum)}, got {describe(value)}")
    v = int(value)  # type: ignore[call-overload]
    if (minimum is not None and v < minimum) or (maximum is not None and v > maximum):
        raise InvalidValueError(f"{name} must be an integer{_range_text(minimum, maximum)}, got {describe(v)}")
    return v


def real(value: object, name: str, *, minimum: float | None = None, maximum: float | None = None) -> float:
    """``value`` as a finite float in [minimum, maximum], or :class:`InvalidValueError`."""
    v = value if type(value) is float else _real_scalar(value)
    if v is None or not np.isfinite(v) or (minimum is not None and v < minimum) or (
            maximum is not None and v > maximum):
        raise InvalidValueError(f"{name} must be a finite number{_range_text(minimum, maximum)}, "
                                f"got {describe(value)}")
    return v


def _range_text(minimum: float | None, maximum: float | None) -> str:
    if minimum is not None and maximum is not None:
        return f" in [{minimum}, {maximum}]"
    if minimum is not None:
        return f" ≥ {minimum}"
    if maximum is not None:
        return f" ≤ {maximum}"
    return ""


def name_list(value: object, name: str) -> list[str]:
    """A sequence of distinct strings as a list, or :class:`InvalidValueError`.

    A single string is refused (it would otherwise be read as a list of its letters).
    """
    if isinstance(value, (str, bytes)):
        raise InvalidValueError(f"{name} must be a list of names, not the single string {describe(value)} "
                                f"(write [{describe(value)}])")
    try:
        items = list(value)  # type: ignore[call-overload]
    except TypeError:
        raise InvalidValueError(f"{name} must be a list of names, got {describe(value)}") from None
    bad = [v for v in items if not isinstance(v, str)]
    if bad:
        raise InvalidValueError(f"{name} must be a list of names (strings), got {describe(bad[0])} in it")
    seen: set[str] = set()
    twice = [v for v in items if v in seen or seen.add(v)]  # type: ignore[func-returns-value]
    if twice:
        raise InvalidValueError(f"{name} names {describe(twice[0])} more than once")
    return items
