"""The ``extjac`` command: the parser of every subcommand, and how errors become exit codes.

Each subcommand lives in a module of its own with ``register(subparsers)`` and a
``run(args) -> int``; :func:`main` runs one and turns every
:class:`~extjac.errors.ExtjacError` into one line on stderr and exit code 2
(argparse does the same for malformed options).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence
from typing import TextIO

from .. import __version__
from ..errors import ExtjacError, ExtjacWarning, Interrupted
from . import animate, bench, fit, fk, info, repeat, reproduce, robots, solve
from .codes import EXIT_BAD_INPUT, EXIT_INCOMPLETE, EXIT_INTERRUPTED

__all__ = ["EXIT_BAD_INPUT", "EXIT_INCOMPLETE", "EXIT_INTERRUPTED", "get_parser", "main"]

#: The subcommands, in the order ``extjac --help`` lists them.
COMMANDS = (robots, info, fk, solve, fit, reproduce, repeat, animate, bench)


def get_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``extjac`` command."""
    parser = argparse.ArgumentParser(
        prog="extjac",
        description="Repeatable inverse kinematics: extended Jacobian algorithms that approximate the pseudo-inverse.",
    )
    parser.add_argument("--version", action="version", version=f"extjac {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for command in COMMANDS:
        command.register(sub)
    return parser


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: TextIO | None = None, line: str | None = None) -> None:
    print(f"extjac: warning: {' '.join(str(message).split())}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 success, 2 bad input, 3 stopped
    early, 130 interrupted)."""
    args = get_parser().parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("once", ExtjacWarning)
            warnings.showwarning = _show_warning
            code: int = args.func(args)
            return code
    except Interrupted as exc:
        print(f"extjac: {' '.join(str(exc).split())}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except ExtjacError as exc:
        print(f"extjac: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("extjac: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


