"""A wall-clock deadline that long computations deep in the library honour.

A solver sets it around the work its time budget covers (:func:`deadline`); a loop
whose single run can outlast that budget (the geometric design's RK4 integration with
many steps) calls :func:`check_deadline` at each iteration and raises
:class:`~extjac.errors.OutOfTime`, which the solver turns into status ``timeout``.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar

from .errors import OutOfTime

__all__ = ["check_deadline", "deadline"]

#: The :func:`time.monotonic` instant long loops give up at (inf: never).
_DEADLINE: ContextVar[float] = ContextVar("extjac_deadline", default=float("inf"))


@contextmanager
def deadline(instant: float) -> Iterator[None]:
    """Within the block, :func:`check_deadline` raises once :func:`time.monotonic` passes ``instant``."""
    token = _DEADLINE.set(float(instant))
    try:
        yield
    finally:
        _DEADLINE.reset(token)


def current_deadline() -> float:
    """The deadline in force in this context (``time.monotonic()`` seconds; inf when
    none), for code that checks it itself: the compiled core reads it at every call."""
    return _DEADLINE.get()


def check_deadline(what: str) -> None:
    """Raise :class:`~extjac.errors.OutOfTime` (naming ``what`` was abandoned) past the deadline."""
    if time.monotonic() > _DEADLINE.get():
        raise OutOfTime(f"{what} passed its deadline")
