"""The ``extjac`` command: the parser of every subcommand, and how errors become exit codes.

Each subcommand lives in a module of its own with ``register(subparsers)`` and a
``run(args) -> int``; :func:`main` runs one and turns every
:class:`~extjac.errors.ExtjacError` into one line on stderr and exit code 2. The
parser (:class:`Parser`) reports malformed options the same way: one line,
``extjac: error: solve: argument --gamma: ... (see extjac solve --help)``, exit 2.

While a command runs, SIGTERM and SIGHUP are raised as :class:`Terminated` (a
:class:`KeyboardInterrupt`), so every clean-up that runs on Ctrl-C runs on them
too (temporary files removed, child processes stopped, what was written reported),
and extjac exits 128 + the signal's number with one line on stderr.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import threading
import warnings
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from types import FrameType
from typing import Any, NoReturn, TextIO

from .. import __version__
from .._progress import end_line
from ..errors import ExtjacError, ExtjacWarning, Interrupted
from . import animate, bench, fit, fk, info, repeat, reproduce, robots, solve
from .codes import EXIT_BAD_INPUT, EXIT_INCOMPLETE, EXIT_INTERRUPTED, EXIT_SIGNAL_BASE
from .values import is_numeric_value

__all__ = ["EXIT_BAD_INPUT", "EXIT_INCOMPLETE", "EXIT_INTERRUPTED", "Parser", "Terminated", "get_parser", "main"]

#: The subcommands, in the order ``extjac --help`` lists them.
COMMANDS = (robots, info, fk, solve, fit, reproduce, repeat, animate, bench)
#: The signals raised as :class:`Terminated` while a command runs (those the platform has).
SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))
_PROG = "extjac"


class _NumericValues:
    """Stands in for argparse's negative-number pattern (which takes ``-1`` and
    ``-1.5`` only): a word starting with one ``-`` that reads as a number or an
    interval (``-pi/2``, ``-1e-3``, ``-2,-1``) is a value, not an unknown option."""

    def match(self, text: str) -> bool:
        return is_numeric_value(text)


class Parser(argparse.ArgumentParser):
    """The parser of ``extjac`` and of its subcommands (which inherit the class).

    * Negative numbers and expressions are values: ``--x0 -pi/2 0 ...``,
      ``--region -2,-1 ...`` (no option of extjac looks like a number).
    * An error is one line on stderr and exit 2 (:meth:`error`, argparse's hook).
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NumericValues()  # type: ignore[assignment]

    def error(self, message: str) -> NoReturn:
        """``extjac: error: COMMAND: MESSAGE (see extjac COMMAND --help)`` on stderr, exit 2."""
        command = self.prog.removeprefix(_PROG).strip()
        where = f"{command}: " if command else ""
        self.exit(EXIT_BAD_INPUT, f"extjac: error: {where}{' '.join(message.split())} (see {self.prog} --help)\n")


class Terminated(KeyboardInterrupt):
    """A signal (SIGTERM, SIGHUP) received while a command runs.

    A :class:`KeyboardInterrupt`, so that what cleans up after Ctrl-C (atomic
    writers, worker pools, :class:`~extjac.cli.outputs.Outputs`) does so for it too.

    Attributes:
        signum: The signal's number.
    """

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


def _build_parser() -> tuple[Parser, Mapping[str, argparse.ArgumentParser]]:
    """The parser, and the subcommands' parsers by name."""
    parser = Parser(
        prog=_PROG,
        description="Repeatable inverse kinematics: extended Jacobian algorithms that approximate the pseudo-inverse.",
    )
    parser.add_argument("--version", action="version", version=f"extjac {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for command in COMMANDS:
        command.register(sub)
    return parser, sub.choices


def get_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``extjac`` command (a :class:`Parser`)."""
    return _build_parser()[0]


def _parse(argv: Sequence[str] | None) -> argparse.Namespace:
    """The arguments; words no option takes are reported by the subcommand they follow.

    Raises:
        SystemExit: A parse error (one line on stderr, code 2), ``--help``, ``--version``.
    """
    parser, commands = _build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:
        commands.get(args.command, parser).error(f"unrecognized arguments: {' '.join(extra)}")
    return args


@contextlib.contextmanager
def _signals_raised() -> Iterator[list[int]]:
    """Raise :class:`Terminated` on :data:`SIGNALS` inside the block (main thread only);
    the previous handlers are restored after it. Yields the signals received.

    A signal the process ignores (``nohup``) stays ignored; a second signal while the
    first one's clean-up runs is ignored, so the clean-up finishes.
    """
    received: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield received
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        if received:
            return
        received.append(signum)
        raise Terminated(signum)

    previous: dict[int, Any] = {}
    for sig in SIGNALS:
        if signal.getsignal(sig) is not signal.SIG_IGN:
            previous[sig] = signal.signal(sig, handler)
    try:
        yield received
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def _origin(filename: str) -> str:
    """The package or module a warning comes from, from its file name."""
    path = Path(filename)
    package = Path(__file__).resolve().parents[1]
    with contextlib.suppress(ValueError, OSError):
        return ".".join(("extjac", *path.resolve().relative_to(package).with_suffix("").parts))
    for marker in ("site-packages", "dist-packages"):
        if marker in path.parts:
            index = path.parts.index(marker)
            if index + 1 < len(path.parts):
                return Path(path.parts[index + 1]).stem
    return path.stem or "python"


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: TextIO | None = None, line: str | None = None) -> None:
    """One line on stderr: ``extjac: warning: ...`` for extjac's own warnings
    (:class:`~extjac.errors.ExtjacWarning`), ``extjac: warning from numpy
    (RuntimeWarning): ...`` for the others."""
    text = " ".join(str(message).split())
    end_line()
    if issubclass(category, ExtjacWarning):
        print(f"extjac: warning: {text}", file=sys.stderr)
    else:
        print(f"extjac: warning from {_origin(filename)} ({category.__name__}): {text}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code.

    Returns:
        0 success (and ``--help``), 2 bad input (one line on stderr: ``extjac: error:
        ...``), 3 stopped early (a status), 130 interrupted (Ctrl-C), 128 + the signal's
        number when ended by SIGTERM (143) or SIGHUP (129).
    """
    try:
        args = _parse(argv)  # loads the subcommands' modules: a Ctrl-C may come here too
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return _interrupted([], ": interrupted while starting; nothing was done")
    with _signals_raised() as received:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("once", ExtjacWarning)
                warnings.showwarning = _show_warning
                code: int = args.func(args)
        except Interrupted as exc:
            return _interrupted(received, f": {' '.join(str(exc).split())}")
        except ExtjacError as exc:
            end_line()
            print(f"extjac: error: {' '.join(str(exc).split())}", file=sys.stderr)
            return EXIT_BAD_INPUT
        except KeyboardInterrupt:
            return _interrupted(received, "")
        except BrokenPipeError:
            return _stdout_closed()
    if received:  # swallowed by the command (a viewer's Ctrl-C to stop): still a signal's exit
        return _interrupted(received, "")
    return code


def _stdout_closed() -> int:
    """stdout was closed by its reader (``extjac ... | head``): quiet, as a shell's
    pipeline expects, with the exit code of SIGPIPE."""
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # Python's flush at exit then fails silently
    return EXIT_SIGNAL_BASE + int(getattr(signal, "SIGPIPE", 13))


def _interrupted(received: list[int], details: str) -> int:
    """Say how the command was stopped (``details``: what was written); the exit code."""
    end_line()
    if received:
        name = signal.Signals(received[0]).name
        print(f"extjac: terminated by {name}{details or ''}", file=sys.stderr)
        return EXIT_SIGNAL_BASE + received[0]
    print(f"extjac{details or ': interrupted'}", file=sys.stderr)
    return EXIT_INTERRUPTED


