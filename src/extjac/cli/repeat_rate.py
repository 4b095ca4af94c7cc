"""``extjac repeat --rate HZ``: the loops run by the fixed-rate controller, as a robot runs them."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

from .._io import to_jsonable
from ..controller import Controller, ControllerDesign, ControllerOptions, Posture
from ..controller.loop import MAX_TICKS, LoopResult, run_loop
from ..errors import InvalidValueError
from ..methods import make_inverse
from ..paths import TaskPath
from ..robot import Robot
from ..solver import DEFAULT_GAMMA
from ..solver.options import DEFAULT_MAX_STEPS
from ..task_maps import FrameTaskMap, TaskMap
from .codes import EXIT_INCOMPLETE, EXIT_OK
from .options import method_options
from .outputs import Outputs

__all__ = ["check_rate_options", "run_at_rate"]


def check_rate_options(args: argparse.Namespace) -> None:
    """Refuse, before any work, options that do not go with --rate (or need it).

    Raises:
        InvalidValueError: Naming the option, what it is for and what to use instead.
    """
    if args.rate is None:
        if args.limits in ("scale", "qp"):
            raise InvalidValueError(f"--limits {args.limits} keeps a fixed-rate loop within the velocity limits: "
                                    f"add --rate HZ, or use --limits report, clamp or ignore")
        if "posture" in args.method:
            raise InvalidValueError("--method posture is the fixed-rate baseline of QP-based IK: add --rate HZ")
        return
    if args.limits == "clamp":
        raise InvalidValueError("--limits clamp is for the ODE run; with --rate use --limits report, scale, qp or "
                                "ignore")
    for option, value in (("--report", args.report), ("--animate", args.animate)):
        if value is not None:
            raise InvalidValueError(f"{option} draws the ODE's run; with --rate use --plot, or leave --rate out")
    for option, value, default in (("--gamma", args.gamma, DEFAULT_GAMMA), ("--max-steps", args.max_steps,
                                                                          DEFAULT_MAX_STEPS)):
        if value != default:
            raise InvalidValueError(f"{option} is the ODE's; with --rate every tick solves to 1e-12 (leave {option} "
                                    f"out, or leave --rate out)")
    ticks = args.rate * args.period
    if ticks < 3 or ticks * args.cycles > MAX_TICKS:
        raise InvalidValueError(f"--period {args.period:g} at --rate {args.rate:g} is {ticks:.6g} ticks a loop, "
                                f"{ticks * args.cycles:.6g} in all: a loop needs at least 3 ticks and a run at most "
                                f"{MAX_TICKS:g}")
    if args.tolerance < 1e-12 or args.tolerance > 1.0:
        raise InvalidValueError(f"--tolerance must be in [1e-12, 1] with --rate (each tick solves to 1e-12), "
                                f"got {args.tolerance:g}")


def _design(method: str, task: TaskMap, args: argparse.Namespace) -> ControllerDesign:
    """The design --method names: the posture baseline, or a named method or design file."""
    if method == "posture":
        return Posture(gain=args.posture_gain)
    inverse = make_inverse(method, task, method_options(args))
    return inverse  # type: ignore[return-value]


def run_at_rate(args: argparse.Namespace, robot: Robot, task: TaskMap, x0: np.ndarray, path: TaskPath,
                outputs: Outputs, started: float) -> int:
    """Run every --method as the controller at --rate over --cycles loops of ``path``; print the report."""
    if not isinstance(task, FrameTaskMap):
        raise InvalidValueError("--rate runs the task of one frame: give one --frame")
    options = ControllerOptions(rate=args.rate, tracking_tolerance=args.tolerance, cond_max=args.cond_max,
                                limits=args.limits)
    results: dict[str, LoopResult] = {}
    for method in args.method:
        controller = Controller(task, _design(method, task, args), options, x0)
        results[method] = run_loop(controller, path, args.cycles, deadline=started + args.time_budget)
    out: dict[str, Any] = {
        "robot": robot.name, "frame": task.frame, "chart": task.chart.name, "path": args.path,
        "radius": args.radius, "period": args.period, "rate": args.rate, "cycles": args.cycles, "x0": x0.tolist(),
        "methods": {m: r.to_dict() for m, r in results.items()}, "excluded_joints": list(robot.excluded_joints),
    }
    if args.plot:
        from ..viz.controller_plots import plot_controller_motion

        title = f"{robot.name}: drift after each loop at {args.rate:g} Hz, and the joints over the loops"
        out["plot"] = str(plot_controller_motion(results, args.plot, title, robot.joint_names))
        outputs.wrote(args.plot)
    code = EXIT_OK if all(r.status.success for r in results.values()) else EXIT_INCOMPLETE
    for m, r in results.items():
        if not r.status.success:
            print(f"extjac: {r.status} ({m}): {r.message}", file=sys.stderr)
    if args.json:
        print(json.dumps(to_jsonable(out)))
        return code
    _print_table(args, robot, task, results)
    if "plot" in out:
        print(f"plot {out['plot']}")
    return code


def _print_table(args: argparse.Namespace, robot: Robot, task: FrameTaskMap, results: dict[str, LoopResult]) -> None:
    """One row a method: status, velocity norm, median step, largest errors, drift a loop."""
    ticks = round(args.rate * args.period)
    print(f"robot {robot.name}, frame {task.frame!r}: {args.cycles} loops of {ticks} ticks at {args.rate:g} Hz "
          f"({ticks / args.rate:g} s a loop before any time scaling)")
    print(f"{'method':<14s} {'status':<15s} {'velocity norm':>13s} {'step µs':>8s} {'max err m':>9s} "
          f"{'rad':>8s}  distance from the start after each loop (rad)")
    for m, r in results.items():
        print(f"{m:<14s} {r.status:<15s} {r.velocity_norm:13.6f} {r.median_step_us:8.2f} "
              f"{r.max_position_error:9.1e} {r.max_orientation_error:8.1e}  " + " ".join(f"{d:.2e}" for d in r.drift))
