"""``extjac reproduce``: the paper's experiments on POLYCRANK (Table 1, Eq. 28, figures)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable

from .._io import to_jsonable
from ..paper.experiments import reproduce
from ..paper.report import format_report
from .outputs import check_output_directory

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``reproduce`` subcommand."""
    p = sub.add_parser("reproduce", help="the paper's experiments: Table 1, Eq. 28, figures, animation")
    p.add_argument("--out", default="extjac-out", help="output directory (default ./extjac-out)")
    p.add_argument("--no-animation", action="store_true", help="skip the meshcat animation pages")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def progress_printer(enabled: bool = True) -> Callable[[str], None]:
    """Progress lines on stderr ("[  3.2 s] fitting ..."), so stdout stays clean for --json."""
    started = time.perf_counter()

    def say(message: str) -> None:
        if enabled:
            print(f"[{time.perf_counter() - started:6.1f} s] {message}", file=sys.stderr, flush=True)

    return say


def run(args: argparse.Namespace) -> int:
    """The paper's experiments on POLYCRANK: Table 1, Eq. 28, figures, animation.

    The output directory is checked before any work; on an interruption the library
    names the files written and not.
    """
    check_output_directory("--out", args.out)
    results = reproduce(args.out, animation=not args.no_animation, progress=progress_printer(not args.quiet))
    print(json.dumps(to_jsonable(results)) if args.json else format_report(results))
    return 0
