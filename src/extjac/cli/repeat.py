"""``extjac repeat``: track a closed task path several times and report the joint drift."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

from .._io import to_jsonable
from .._validation import as_points
from ..cyclic import RepeatResult, circle, repeat
from ..methods import make_inverse
from ..solver import DEFAULT_GAMMA
from .codes import EXIT_INCOMPLETE, EXIT_OK
from .options import (
    add_method_options,
    add_robot_options,
    check_output_files,
    default_start,
    load_task,
    method_help,
    method_options,
    number,
)

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``repeat`` subcommand."""
    p = sub.add_parser("repeat", help="track a closed task path several times and report the joint drift")
    add_robot_options(p)
    p.add_argument("--path", choices=["circle"], default="circle", help="the closed task path (default circle)")
    p.add_argument("--radius", type=number, default=0.05, help="circle radius (m, default 0.05)")
    p.add_argument("--period", type=number, default=10.0, help="theta-length of one loop (default 10)")
    p.add_argument("--normal", type=number, nargs=3, default=(0.0, 0.0, 1.0), metavar=("NX", "NY", "NZ"),
                   help="normal of the circle's plane (default 0 0 1: horizontal)")
    p.add_argument("--cycles", type=int, default=5, help="number of loops (default 5)")
    p.add_argument("--x0", type=number, nargs="+", default=None, metavar="X",
                   help="start configuration (default: Problem 1's for polycrank, else the reference)")
    p.add_argument("--gamma", type=number, default=DEFAULT_GAMMA,
                   help=f"gain of the error feedback (default {DEFAULT_GAMMA:g})")
    p.add_argument("--method", nargs="+", default=["pinv"], metavar="METHOD",
                   help="one or more of " + method_help("pinv"))
    add_method_options(p)
    p.add_argument("--plot", default=None, metavar="FILE.png", help="draw the drift per cycle")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Track a closed task-space path several times and report the joint drift per cycle."""
    check_output_files(plot=args.plot)
    robot, task = load_task(args)
    x0 = default_start(robot) if args.x0 is None else np.asarray(args.x0, dtype=float)
    as_points(x0, task.n, "x0")  # checked here, before circle() evaluates k(x0)
    path = circle(task, x0, args.radius, args.period, args.normal)
    options = method_options(args)
    results: dict[str, RepeatResult] = {}
    for method in args.method:
        results[method] = repeat(task, make_inverse(method, task, options), x0, path, args.cycles, gamma=args.gamma,
                                 max_steps=args.max_steps, time_budget=args.time_budget)
    out: dict[str, Any] = {
        "robot": robot.name, "frame": task.frame, "chart": task.chart.name, "path": args.path,
        "radius": args.radius, "period": args.period, "cycles": args.cycles, "x0": x0.tolist(),
        "methods": {m: r.to_dict() for m, r in results.items()},
    }
    if args.plot:
        from ..viz.plots import plot_repeatability

        title = f"{robot.name}: drift after each loop of a {args.radius:g} m circle"
        out["plot"] = str(plot_repeatability({m: r.drift for m, r in results.items()}, args.plot, title=title))
    code = EXIT_OK if all(r.status.success for r in results.values()) else EXIT_INCOMPLETE
    for m, r in results.items():
        if not r.status.success:
            print(f"extjac: stopped early ({m}): {r.trajectory.message}", file=sys.stderr)
    if args.json:
        print(json.dumps(to_jsonable(out)))
        return code
    print(f"robot {robot.name}, frame {task.frame!r}: {args.cycles} loops of a {args.radius:g} m circle "
          f"(period {args.period:g})")
    print(f"{'method':<14s} {'status':<10s} {'velocity norm':>14s}  distance from the start after each cycle (rad)")
    for m, r in results.items():
        print(f"{m:<14s} {r.status:<10s} {r.velocity_norm:14.6f}  " + " ".join(f"{d:.2e}" for d in r.drift))
    if "plot" in out:
        print(f"plot {out['plot']}")
    return code
