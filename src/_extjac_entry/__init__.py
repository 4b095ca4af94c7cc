"""The ``extjac`` command's entry point: loads extjac and its command line inside a guard,
so that a Ctrl-C while numpy, scipy and Pinocchio load is one line and exit 130, as it is
once the command runs (a traceback otherwise). A package of its own beside ``extjac``:
importing anything inside ``extjac`` loads those dependencies first."""

from __future__ import annotations

import signal
import sys

#: The exit status of a command ended by Ctrl-C (128 + SIGINT): ``cli.codes.EXIT_INTERRUPTED``,
#: not imported from there, since importing the command line is what this guards.
EXIT_INTERRUPTED = 130


class _Interrupts:
    """A SIGINT handler that remembers it ran: a library may turn the KeyboardInterrupt
    it raises into an ImportError (numpy does, while it loads)."""

    def __init__(self) -> None:
        self.seen = False

    def __call__(self, signum: int, frame: object) -> None:
        self.seen = True
        raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    """Run ``extjac`` with ``argv`` (default: the process's arguments); its exit status."""
    interrupts = _Interrupts()
    previous = signal.signal(signal.SIGINT, interrupts)
    try:
        from extjac.cli.main import main as run
    except (KeyboardInterrupt, ImportError):
        if not interrupts.seen:
            raise  # a real ImportError: a broken installation says so
        return _interrupted()
    finally:
        signal.signal(signal.SIGINT, previous)
    if interrupts.seen:  # raised where Python could only print it (a destructor, a callback)
        return _interrupted()
    return run(argv)


def _interrupted() -> int:
    print("extjac: interrupted while starting; nothing was done", file=sys.stderr)
    return EXIT_INTERRUPTED
