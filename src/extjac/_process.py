"""This process's age and resident memory, for estimates of what a command costs.

Linux reports both under ``/proc``; elsewhere the age is unknown (None) and the
resident set is its peak from :func:`resource.getrusage` where there is one.
"""

from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path

__all__ = ["process_seconds", "resident_bytes"]


def process_seconds() -> float | None:
    """Wall time since this process started (s, to the kernel's 10 ms ticks), or None
    where ``/proc`` does not say: the interpreter's start-up and imports included."""
    try:
        # starttime is field 22 of /proc/self/stat, the 20th after the ")" that ends the command's name
        fields = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        started = int(fields[19]) / os.sysconf("SC_CLK_TCK")
        uptime = float(Path("/proc/uptime").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None
    return max(0.0, uptime - started)


def resident_bytes() -> tuple[int | None, int | None]:
    """(resident set now, its peak so far) in bytes; None for what this system does not report."""
    now: int | None = None
    with contextlib.suppress(OSError, ValueError, IndexError):
        now = int(Path("/proc/self/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    try:
        import resource
    except ImportError:  # not on Windows
        return now, None
    peak = int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
    return now, peak if sys.platform == "darwin" else peak * 1024  # bytes on macOS, KiB on Linux
