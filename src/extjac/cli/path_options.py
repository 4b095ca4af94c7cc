"""The closed-path options shared by ``repeat`` and ``fit --path``, and the path they describe.

--path picks a circle, a figure eight, a polygon or a CSV's task points; --radius,
--normal, --waypoints, --csv, --period and --x0 shape it. Without --radius and --normal
a circle or figure eight is the library's loop inside the joint limits
(:func:`~extjac.default_loop.choose_loop`). :func:`loop_record` is what a design fitted
for the loop records of it, and what ``repeat`` compares it with.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..augmenters.polynomial import PolynomialAugmenter
from ..cyclic import RepeatOptions
from ..default_loop import DEFAULT_CYCLES, DEFAULT_NORMAL, DEFAULT_SIZE, choose_loop, loop_path
from ..errors import InvalidValueError
from ..inverses import DEFAULT_COND_MAX, ExtendedJacobian, PseudoInverse, RightInverse
from ..loop_fit import loop_mismatch
from ..paths import MAX_PATH_SIZE, MAX_PERIOD, MIN_PERIOD, PolygonPath, SampledPath, SelectedPath, TaskPath
from ..task_maps import FrameTaskMap, MultiFrameTaskMap, TaskMap
from .values import bounded_option, number

__all__ = ["PATHS", "add_path_options", "check_path_options", "choose_default_loop", "loop_record", "path_of",
           "warn_other_loop"]

#: The closed paths ``repeat`` can track (and ``fit --path`` fit for).
PATHS = ("circle", "figure8", "polygon", "csv")


def add_path_options(p: argparse.ArgumentParser, default: str | None) -> None:
    """--path (``default``: its default, None for none), --radius, --waypoints, --csv,
    --period, --normal and --x0."""
    p.add_argument("--path", choices=PATHS, default=default,
                   help="the closed task path: a circle, a figure eight (both through the start, of size "
                        "--radius), a polygon through --waypoints, or the task points of a --csv file "
                        + (f"(default {default})" if default else "(default: none)"))
    p.add_argument("--radius", type=bounded_option("radius", 0.0, MAX_PATH_SIZE, "m"), default=None,
                   help=f"circle radius, or half the length of the figure eight (m, default {DEFAULT_SIZE:g}; without "
                        "--radius and --normal the loop is shrunk or moved to a vertical plane where the "
                        "pseudo-inverse would leave the joint limits, and a line says so)")
    p.add_argument("--waypoints", type=number, nargs="+", default=None, metavar="XYZ",
                   help="polygon: positions x y z of its corners after the start (m), three numbers each "
                        "(with several --frame, x y z of every frame a corner)")
    p.add_argument("--csv", default=None, metavar="FILE.csv",
                   help="csv: one task point a row (position, then chart angles), closed by a periodic spline")
    p.add_argument("--period", type=bounded_option("period", MIN_PERIOD, MAX_PERIOD), default=10.0,
                   help="theta-length of one loop (default 10)")
    p.add_argument("--normal", type=number, nargs=3, default=None, metavar=("NX", "NY", "NZ"),
                   help="normal of the circle's plane (default 0 0 1: horizontal; see --radius)")
    p.add_argument("--x0", type=number, nargs="+", default=None, metavar="X",
                   help="start configuration (default: Problem 1's for polycrank, else the reference)")


def check_path_options(args: argparse.Namespace) -> None:
    """Refuse, before any work, a path option the chosen --path does not use (it would be ignored).

    Raises:
        InvalidValueError: --waypoints without --path polygon, or --csv without --path csv.
    """
    for option, value, path in (("--waypoints", args.waypoints, "polygon"), ("--csv", args.csv, "csv")):
        if value is not None and args.path != path:
            raise InvalidValueError(f"{option} is for --path {path}, but the path is {args.path}: "
                                    f"add --path {path}, or leave {option} out")


def path_of(args: argparse.Namespace, task: TaskMap, x0: np.ndarray) -> TaskPath:
    """The closed path --path describes, starting at k(x0); with several frames each
    frame's position traces it in its own position coordinates (a polygon's corner is
    then one position a frame); a partial task follows its components of the path of its
    whole frame (a CSV holds the task's own components)."""
    if args.path in ("circle", "figure8"):
        return loop_path(task, x0, args.path, args.radius, args.period, tuple(args.normal))
    if isinstance(task, FrameTaskMap) and task.partial and args.path != "csv":
        return SelectedPath(path_of(args, task.whole, x0), task.selection.rows)
    start = task.value(x0)
    positions = tuple(int(o) for o in task.offsets) if isinstance(task, MultiFrameTaskMap) else (0,)
    if args.path == "polygon":
        size = 3 * len(positions)
        if not args.waypoints or len(args.waypoints) % size:
            what = "three numbers a corner" if size == 3 else f"{size} numbers a corner (x y z of each frame)"
            raise InvalidValueError(f"--path polygon needs --waypoints x y z [x y z ...]: {what}, "
                                    f"got {len(args.waypoints or [])}")
        return PolygonPath(start, np.reshape(args.waypoints, (-1, size)), args.period, positions=positions)
    if args.csv is None:
        raise InvalidValueError("--path csv needs --csv FILE.csv (one task point a row)")
    return SampledPath.from_csv(args.csv, task.m, args.period)


def choose_default_loop(args: argparse.Namespace, task: TaskMap, x0: np.ndarray, run: RepeatOptions | None) -> None:
    """--radius and --normal of a circle or figure eight: as given, or, with neither given,
    the library's loop inside the joint limits (:func:`~extjac.default_loop.choose_loop`),
    said in one line on stderr where it is not the default one."""
    if args.path not in ("circle", "figure8") or args.radius is not None or args.normal is not None:
        args.radius = DEFAULT_SIZE if args.radius is None else args.radius
        args.normal = DEFAULT_NORMAL if args.normal is None else args.normal
        return
    cond_max, damping = getattr(args, "cond_max", None), getattr(args, "damping", None)
    pinv = PseudoInverse(DEFAULT_COND_MAX if cond_max is None else cond_max, damping=damping or 0.0)
    # fit --path has no --cycles: its loop is chosen for the loops repeat runs by default
    choice = choose_loop(task, x0, args.path, args.period, getattr(args, "cycles", DEFAULT_CYCLES), run, pinv)
    args.radius, args.normal = choice.size, choice.normal
    if not choice.inside or (choice.size, choice.normal) != (DEFAULT_SIZE, DEFAULT_NORMAL):
        print(f"extjac {getattr(args, 'command', None) or 'repeat'}: {choice.reason}", file=sys.stderr)


def loop_record(args: argparse.Namespace, x0: np.ndarray) -> dict[str, Any]:
    """The loop the options describe, JSON-ready: what a design fitted for it records."""
    record: dict[str, Any] = {"path": args.path, "x0": [float(v) for v in x0]}
    if args.path in ("circle", "figure8"):
        record.update(radius=float(args.radius), normal=[float(v) for v in args.normal])
    elif args.path == "polygon":
        record["waypoints"] = [float(v) for v in args.waypoints]
    else:
        record["csv"] = str(Path(args.csv).resolve())
    return record


def warn_other_loop(method: str, inverse: RightInverse, loop: dict[str, Any]) -> None:
    """One line on stderr where ``method`` is a design fitted for another loop than ``loop``."""
    if not (isinstance(inverse, ExtendedJacobian) and isinstance(inverse.augmenter, PolynomialAugmenter)):
        return
    fitted_for = inverse.augmenter.metadata.get("loop")
    differs = loop_mismatch(fitted_for if isinstance(fitted_for, dict) else None, loop)
    if differs is not None:
        print(f"extjac repeat: warning: {method} was fitted for another loop ({differs}); it may leave the box "
              f"it was fitted on (fit --path for this loop)", file=sys.stderr)
