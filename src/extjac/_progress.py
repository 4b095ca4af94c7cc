"""A minimal progress bar for long computations run from a terminal."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

__all__ = ["end_line", "stderr_progress"]


class _Line:
    """Whether a bar is drawn on stderr without its line ended (the terminal's state,
    which is global too), so that a message printed after an interruption starts on a
    line of its own."""

    open = False


def end_line() -> None:
    """End the line of a bar interrupted mid-way (nothing when no bar is drawn)."""
    if _Line.open and sys.stderr is not None:
        sys.stderr.write("\n")
        sys.stderr.flush()
    _Line.open = False


def stderr_progress(
    min_seconds: float = 2.0, label: str = "fit", unit: str = "points"
) -> Callable[[int, int], None] | None:
    """A progress bar on a terminal's stderr, shown once a computation has run ``min_seconds``.

    The returned ``report(done, total)`` redraws ``label [####....] done/total unit``
    in place and ends the line when ``done >= total``. A computation that finishes
    before ``min_seconds`` prints nothing.

    Args:
        min_seconds: Delay before the bar first appears (s).
        label: The word in front of the bar.
        unit: What is counted.

    Returns:
        The callback, or None when stderr is not a terminal (logs and pipes stay clean).
    """
    if sys.stderr is None or not sys.stderr.isatty():
        return None
    started = time.perf_counter()
    shown = False

    def report(done: int, total: int) -> None:
        nonlocal shown
        if time.perf_counter() - started < min_seconds and done < total:
            return
        if done >= total and not shown:
            return
        shown = True
        width = 30
        filled = int(width * done / max(1, total))
        end = "\n" if done >= total else ""
        sys.stderr.write(f"\r{label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total} {unit}{end}")
        sys.stderr.flush()
        _Line.open = not end

    return report
