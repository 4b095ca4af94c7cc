"""The ``extjac`` command's entry point: loads the command line inside a guard, so that
a Ctrl-C while numpy, scipy and Pinocchio load is one line and exit 130, as it is
once the command runs (a traceback otherwise)."""

from __future__ import annotations

import sys

#: The exit status of a command ended by Ctrl-C (128 + SIGINT): ``cli.codes.EXIT_INTERRUPTED``,
#: not imported from there, since importing the command line is what this guards.
EXIT_INTERRUPTED = 130


def main(argv: list[str] | None = None) -> int:
    """Run ``extjac`` with ``argv`` (default: the process's arguments); its exit status."""
    try:
        from .cli.main import main as run
    except KeyboardInterrupt:
        print("extjac: interrupted while starting; nothing was done", file=sys.stderr)
        return EXIT_INTERRUPTED
    return run(argv)
