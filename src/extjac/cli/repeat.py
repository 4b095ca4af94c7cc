"""``extjac repeat``: track a closed task path several times and report the joint drift."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .._io import to_jsonable
from .._progress import stderr_progress
from .._validation import as_points
from ..controller import MAX_RATE
from ..cyclic import MAX_CYCLES, Approach, RepeatOptions, RepeatResult, plan_approach, repeat
from ..default_loop import DEFAULT_CYCLES
from ..errors import InvalidValueError
from ..methods import make_inverse
from ..paths import APPROACH_SPEED, TaskPath
from ..solver import DEFAULT_GAMMA, MAX_GAMMA
from ..task_maps import TaskMap
from .codes import EXIT_INCOMPLETE, EXIT_OK
from .options import (
    add_method_options,
    add_robot_options,
    add_run_options,
    default_start,
    frames_of,
    load_task,
    method_help,
    method_options,
)
from .outputs import Outputs, check_output_directory, check_output_files
from .path_options import (
    add_path_options,
    check_path_options,
    choose_default_loop,
    loop_record,
    path_of,
    warn_other_loop,
)
from .repeat_rate import check_rate_options, run_at_rate
from .values import bounded_option, integer_option

__all__ = ["MAX_CYCLES", "register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``repeat`` subcommand."""
    p = sub.add_parser("repeat", help="track a closed task path several times and report the joint drift")
    add_robot_options(p)
    add_path_options(p, default="circle")
    p.add_argument("--cycles", type=integer_option("cycles", 1, MAX_CYCLES), default=DEFAULT_CYCLES,
                   help=f"number of loops (1 to {MAX_CYCLES}, default 5)")
    p.add_argument("--gamma", type=bounded_option("gamma", 0.0, MAX_GAMMA), default=DEFAULT_GAMMA,
                   help=f"gain of the error feedback (default {DEFAULT_GAMMA:g})")
    p.add_argument("--method", nargs="+", default=["pinv"], metavar="METHOD",
                   help="one or more of " + method_help("pinv") + "; with --rate also posture (the pseudo-inverse "
                        "with a null-space pull to the start, as a QP-IK posture task)")
    p.add_argument("--rate", type=bounded_option("rate", 1e-3, MAX_RATE, "Hz"), default=None, metavar="HZ",
                   help="run the loops as the fixed-rate controller at HZ (--period is then seconds a loop); "
                        "without it, the ODE")
    p.add_argument("--posture-gain", type=bounded_option("posture gain", 1e-9, 1.0), default=1.0, metavar="G",
                   help="posture: the fraction of the posture error pulled in each tick (default 1)")
    p.add_argument("--no-approach", action="store_true",
                   help="refuse a loop whose first point is not at the tool's pose (default: run a straight "
                        f"approach to it first, at most {APPROACH_SPEED:g} m of tool speed per unit of theta, and "
                        "measure the drift from where it ends)")
    add_method_options(p)
    add_run_options(p, scale=True, along=True)
    p.add_argument("--plot", default=None, metavar="FILE.png",
                   help="draw the drift after each loop beside every joint over the loops")
    p.add_argument("--report", default=None, metavar="DIR",
                   help="write DIR/index.html: the loops' table, figure and animation on one page (no server)")
    p.add_argument("--animate", default=None, metavar="FILE.html",
                   help="also write a static meshcat animation of the cycles")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Track a closed task-space path several times and report the joint drift per cycle.

    The time budget is the command's, for all methods together, counted from here (set-up
    included), as --time-budget says; on an interruption the message names the files
    written and not.
    """
    started = time.monotonic()
    check_path_options(args)
    check_rate_options(args)
    check_output_files(plot=args.plot, animate=args.animate)
    if args.report is not None:
        check_output_directory("--report", args.report)
    page = None if args.report is None else str(Path(args.report) / "index.html")  # the report's page
    outputs = Outputs("extjac repeat", args.plot, args.animate, page)
    with outputs.interruptible():
        return _run(args, started, outputs)


def _run(args: argparse.Namespace, started: float, outputs: Outputs) -> int:
    robot, task = load_task(args)
    x0 = default_start(robot, task) if args.x0 is None else np.asarray(args.x0, dtype=float)
    as_points(x0, task.n, "x0")  # checked here, before the path evaluates k(x0)
    # the fixed-rate loop's limits modes are its own: its loop is chosen with the defaults'
    run = None if args.rate is not None else RepeatOptions(gamma=args.gamma, max_steps=args.max_steps,
                                                           time_budget=args.time_budget, tolerance=args.tolerance,
                                                           limits=args.limits, approach=not args.no_approach)
    choose_default_loop(args, task, x0, run)
    path = path_of(args, task, x0)
    plan = _approach(args, task, x0, path)
    if run is None:
        return run_at_rate(args, robot, task, x0, path, outputs, started)
    options = method_options(args)
    results: dict[str, RepeatResult] = {}
    loop = loop_record(args, x0)
    for method in args.method:
        progress = None if args.json else stderr_progress(label=f"repeat ({method})", unit="% of the cycles")
        inverse = make_inverse(method, task, options)
        warn_other_loop(method, inverse, loop)
        results[method] = repeat(task, inverse, x0, path, args.cycles, run, progress=progress, started=started)
    out: dict[str, Any] = {
        "robot": robot.name, "frame": task.frame, "chart": task.chart.name, "path": args.path,
        "radius": args.radius, "period": args.period, "cycles": args.cycles, "x0": x0.tolist(),
        "methods": {m: r.to_dict() for m, r in results.items()}, "excluded_joints": list(robot.excluded_joints),
        "approach": None if plan is None else plan.to_dict(),
    }
    if args.plot:
        from ..viz.plots import plot_repeat_motion

        title = f"{robot.name}: drift after each loop of a {args.radius:g} m circle, and the joints over the loops"
        out["plot"] = str(plot_repeat_motion(results, args.plot, title=title))
        outputs.wrote(args.plot)
    if args.report:
        from ..viz.repeat_report import write_repeat_report  # matplotlib and meshcat: only when asked

        title = f"extjac repeat: {robot.name}, {args.cycles} loops of {args.path}"
        out["report"] = write_repeat_report(robot, results, args.report, title, frames_of(task))
        outputs.wrote(out["report"]["report"])
    if args.animate:
        from ..viz.meshcat import write_animation_html

        trajectories = {m: r.trajectory for m, r in results.items()}
        drift = {m: r.largest_drift for m, r in results.items()}
        out["animation"] = str(write_animation_html(robot, trajectories, args.animate, drift=drift,
                                                    frame=frames_of(task)).path)
        outputs.wrote(args.animate)
    code = _exit_code(results)
    if args.json:
        print(json.dumps(to_jsonable(out)))
        return code
    _print_table(args, robot.name, task.frame, plan, results)
    for key in ("plot", "animation"):
        if key in out:
            print(f"{key} {out[key]}")
    return code


def _exit_code(results: dict[str, RepeatResult]) -> int:
    """0, or 3 with one line on stderr for each method whose run did not complete."""
    for m, r in results.items():
        if not r.status.success:
            what = "stopped early" if r.status.stopped_early else str(r.status)
            print(f"extjac: {what} ({m}): {r.message}", file=sys.stderr)
    return EXIT_OK if all(r.status.success for r in results.values()) else EXIT_INCOMPLETE


def _approach(args: argparse.Namespace, task: TaskMap, x0: np.ndarray, path: TaskPath) -> Approach | None:
    """The approach the library plans from the tool's pose to the loop's first point (None:
    the loop starts there); refused, before any run, with --no-approach or --rate.

    Raises:
        InvalidValueError: The loop is off the tool's pose and --no-approach or --rate is given.
    """
    plan = plan_approach(task, x0, path, args.tolerance)
    if plan is None:
        return None
    if args.no_approach:
        raise InvalidValueError(plan.refusal("--no-approach"))
    if args.rate is not None:
        raise InvalidValueError(plan.refusal("--rate", " (the ODE runs an approach first)"))
    return plan


def _print_table(args: argparse.Namespace, robot: str, frame: str, plan: Approach | None,
                 results: dict[str, RepeatResult]) -> None:
    """The text report: what ran, the approach (if any), one row a method."""
    shape = f"a {args.radius:g} m circle" if args.path == "circle" else f"the {args.path} path"
    print(f"robot {robot}, frame {frame!r}: {args.cycles} loops of {shape} (period {args.period:g})")
    if plan is not None:
        print(f"added {plan}; the drift is measured from where it ends")
    print(f"{'method':<14s} {'status':<14s} {'velocity norm':>14s} {'max err m':>9s} {'rad':>8s}  "
          "distance from the loops' start after each cycle (rad)")
    for m, r in results.items():
        t = r.tracking
        print(f"{m:<14s} {r.status:<14s} {r.velocity_norm:14.6f} {t.position_error:9.1e} {t.orientation_error:8.1e}  "
              + " ".join(f"{d:.2e}" for d in r.drift))
