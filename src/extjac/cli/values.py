"""Command-line text as values: numbers and expressions (:func:`number`), intervals,
and the ``type=`` converters of the numeric options, which check a value's range at
parse time (with the library's own limits where the library has them).
"""

from __future__ import annotations

import argparse
import ast
import operator
from collections.abc import Callable

import numpy as np

from ..errors import InvalidValueError
from ..paths import bounded

__all__ = [
    "MAX_NUMBER_TEXT",
    "MAX_SEED",
    "bounded_option",
    "integer_option",
    "interval",
    "is_numeric_value",
    "memory_size",
    "number",
    "positive_option",
    "real_option",
]

#: The longest text one number (or one end of an interval) may have on the command line
#: (characters): far above any number or expression typed by hand (``-3*pi/4``, a
#: float's 17 digits), far below what would overflow a float or exhaust the parser.
MAX_NUMBER_TEXT = 100
#: The largest seed (``--seed``) of the random maps and problem sets: a 32-bit seed.
#: Deliberately narrower than the library, which takes any integer >= 0
#: (:class:`~extjac.methods.MethodOptions`, :class:`~extjac.bench.run.BenchConfig`):
#: a seed typed on the command line is a 32-bit one, and the bound keeps a
#: thousand-digit one out of numpy's seeding.
MAX_SEED = 2**32 - 1

_OPS: dict[type, Callable[[float, float], float]] = {
    ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
}
_NAMES = {"pi": np.pi, "nan": np.nan, "inf": np.inf}


def _clip(text: str, width: int = 24) -> str:
    """``text`` shortened for a message."""
    return text if len(text) <= width else text[: width - 3] + "..."


def number(text: str) -> float:
    """A float from the command line; accepts ``pi`` and arithmetic such as ``-3*pi/4``.

    ``nan`` and ``inf`` are numbers here (the library refuses them where values must
    be finite, naming the parameter); the typed options (:func:`real_option`) refuse
    them at once.

    Raises:
        argparse.ArgumentTypeError: Not a number or an expression of numbers, ``pi``
            and ``+ - * /``, or longer than :data:`MAX_NUMBER_TEXT` characters.
    """
    accepted = "numbers, pi and + - * / are accepted"
    if len(text) > MAX_NUMBER_TEXT:
        raise argparse.ArgumentTypeError(
            f"not a number: {_clip(text)!r} ({len(text)} characters; the limit is {MAX_NUMBER_TEXT})")

    def ev(node: ast.expr) -> float:
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(
                node.value, bool):  # not True, not complex
            return float(node.value)
        if isinstance(node, ast.Name) and node.id in _NAMES:
            return float(_NAMES[node.id])
        if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            return -ev(node.operand) if isinstance(node.op, ast.USub) else ev(node.operand)
        raise ValueError(text)

    try:
        return ev(ast.parse(text.strip(), mode="eval").body)
    except (SyntaxError, ValueError, ZeroDivisionError):
        raise argparse.ArgumentTypeError(f"not a number: {_clip(text)!r} ({accepted})") from None
    except (OverflowError, RecursionError, MemoryError):
        raise argparse.ArgumentTypeError(f"not a number: {_clip(text)!r} (too large or too deeply nested; "
                                         f"{accepted})") from None


def interval(text: str) -> tuple[float, float]:
    """``lo,hi`` for one coordinate (each end as :func:`number` reads it: ``-pi,pi``)."""
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected lo,hi for one coordinate, got {_clip(text)!r}")
    return number(parts[0]), number(parts[1])


def is_numeric_value(text: str) -> bool:
    """Whether a command-line word starting with ``-`` is a value (``-pi/2``, ``-1e-3``,
    ``-2,-1``) rather than an option: it reads as a number or an interval, or it starts
    like one (``-1,0,1``, ``-pi/0``: then the option's converter says what is wrong).

    Words starting with ``--`` are always options (or ``--`` itself).
    """
    if not text.startswith("-") or text.startswith("--"):
        return False
    if text[1:2] and (text[1] in "0123456789.(" or text[1:].startswith(tuple(_NAMES))):
        return True
    try:
        interval(text) if "," in text else number(text)
    except argparse.ArgumentTypeError:
        return False
    return True


def _range_words(low: float | None, low_open: bool, high: float | None, high_open: bool) -> str:
    """"positive and finite", "finite and at least 0", "finite and in [a, b)", ..."""
    if low == 0 and low_open and high is None:
        return "positive and finite"
    if high is None and low is not None:
        return f"finite and {'above' if low_open else 'at least'} {low:g}"
    if low is None and high is not None:
        return f"finite and {'below' if high_open else 'at most'} {high:g}"
    if low is None or high is None:
        return "finite"
    return f"finite and in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"


def real_option(name: str, *, low: float | None = None, low_open: bool = False, high: float | None = None,
                high_open: bool = False) -> Callable[[str], float]:
    """The ``type=`` of a numeric option: :func:`number`, then finite and in range.

    Args:
        name: The parameter the option sets (the library's name, e.g. ``theta_max``),
            for the message; argparse puts the flag in front of it.
        low, high: The bounds (None: unbounded).
        low_open, high_open: Whether the bound itself is excluded.

    Returns:
        A converter raising :class:`argparse.ArgumentTypeError` with, e.g.,
        ``theta_max must be positive and finite, got -10``.
    """
    words = _range_words(low, low_open, high, high_open)

    def convert(text: str) -> float:
        value = number(text)
        bad = not np.isfinite(value)
        bad = bad or (low is not None and (value <= low if low_open else value < low))
        bad = bad or (high is not None and (value >= high if high_open else value > high))
        if bad:
            raise argparse.ArgumentTypeError(f"{name} must be {words}, got {value:g}")
        return value

    convert.__name__ = name
    return convert


def positive_option(name: str) -> Callable[[str], float]:
    """The ``type=`` of an option that must be a positive finite number (see :func:`real_option`)."""
    return real_option(name, low=0.0, low_open=True)


def bounded_option(name: str, low: float, high: float, unit: str = "") -> Callable[[str], float]:
    """The ``type=`` of an option whose library parameter is checked by
    :func:`extjac.paths.bounded` (positive, finite, in [low, high]): the same check at
    parse time, so the message names the option.

    Not positive and finite: the message of :func:`positive_option`; out of
    [low, high]: the library's own (``radius must be in (0, 1000] m, got 2000``).

    Args:
        name: The parameter the option sets, for the message.
        low, high: The library's range (its constants, e.g. ``THETA_MAX_RANGE``).
        unit: The unit the library's message names (``m``), if any.
    """
    positive = positive_option(name)

    def convert(text: str) -> float:
        value = positive(text)
        try:
            return bounded(value, name, low, high, unit)
        except InvalidValueError as error:
            raise argparse.ArgumentTypeError(str(error)) from None

    convert.__name__ = name
    return convert


def integer_option(name: str, minimum: int | None = None, maximum: int | None = None) -> Callable[[str], int]:
    """The ``type=`` of an integer option: decimal digits (or an integral number such as
    ``1e6``), in [minimum, maximum].

    Raises (from the converter):
        argparse.ArgumentTypeError: ``name must be an integer``, ``name must be at
            least 1, got 0``, ``name must be at most ..., got ...``.
    """

    def convert(text: str) -> int:
        if len(text) > MAX_NUMBER_TEXT:
            raise argparse.ArgumentTypeError(
                f"{name} must be an integer, got {_clip(text)!r} ({len(text)} characters; the limit is "
                f"{MAX_NUMBER_TEXT})")
        try:
            value = int(text)
        except ValueError:
            try:
                real = number(text)
            except argparse.ArgumentTypeError:
                real = float("nan")
            if not (np.isfinite(real) and real.is_integer()):
                raise argparse.ArgumentTypeError(f"{name} must be an integer, got {_clip(text)!r}") from None
            value = int(real)
        if minimum is not None and value < minimum:
            raise argparse.ArgumentTypeError(f"{name} must be at least {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"{name} must be at most {maximum}, got {value}")
        return value

    convert.__name__ = name
    return convert


_MEMORY_UNITS = {"": 1 << 20, "k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}


def memory_size(text: str) -> int:
    """A memory size in bytes from ``512M``, ``1.5G``, ``800k`` or ``512`` (MiB without a
    unit; K, M, G, T are powers of 1024, an optional trailing B or iB is allowed).

    Raises:
        argparse.ArgumentTypeError: Not a positive size, or above 1 TiB.
    """
    raw = text.strip().lower().removesuffix("ib").removesuffix("b")
    unit = raw[-1:] if raw[-1:] in _MEMORY_UNITS else ""
    try:
        value = float(raw[: len(raw) - len(unit)])
    except ValueError:
        value = float("nan")
    size = value * _MEMORY_UNITS[unit] if np.isfinite(value) else float("nan")
    if not (np.isfinite(size) and 1 << 20 <= size <= 1 << 40):
        raise argparse.ArgumentTypeError(
            f"invalid memory size {_clip(text)!r}: give a size from 1M to 1T such as 512M or 2G (MiB without a unit)"
        )
    return int(size)
