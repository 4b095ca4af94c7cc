"""``extjac animate``: several methods on one problem, as a static page or a live viewer."""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
from numpy.typing import ArrayLike

from ..errors import Interrupted, InvalidValueError
from ..known_tasks import known_task, known_task_of
from ..methods import make_inverse
from ..robot import Robot
from ..solver import SolveOptions, Trajectory, solve
from ..task_maps import RobotTask, TaskMap
from .codes import EXIT_INCOMPLETE, EXIT_OK
from .options import (
    add_method_options,
    add_problem_options,
    add_robot_options,
    frames_of,
    load_task,
    method_help,
    method_options,
)
from .outputs import Outputs, check_output_files
from .solve import problem_of
from .values import integer_option, real_option

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``animate`` subcommand."""
    from ..viz.meshcat import LAYOUTS, MAX_FPS, MAX_SECONDS, MIN_SECONDS

    p = sub.add_parser("animate", help="animate several methods on one problem with meshcat")
    add_robot_options(p)
    add_problem_options(p)
    p.add_argument("--methods", nargs="+", default=None, metavar="METHOD",
                   help="methods to show: " + method_help("pinv eq28 on the paper's task, pinv fitted (extjac "
                                                          "fit's default design) on a redundant one, pinv otherwise"))
    add_method_options(p)
    p.add_argument("--layout", choices=LAYOUTS, default="auto",
                   help="copies side by side, or semi-transparent in one place (default auto: side by side "
                        "for several methods, which share their base and start)")
    p.add_argument("--seconds", type=real_option("seconds", low=MIN_SECONDS, high=MAX_SECONDS), default=6.0,
                   help=f"length of the animation in seconds, in [{MIN_SECONDS:g}, {MAX_SECONDS:g}] (default 6; "
                        "the run's theta range is mapped onto it)")
    p.add_argument("--fps", type=integer_option("fps", 1, MAX_FPS), default=30,
                   help=f"frames a second, an integer in [1, {MAX_FPS}] (default 30); fewer frames or seconds "
                        "make a lighter page")
    p.add_argument("--out", default=None, metavar="FILE.html", help="write a self-contained static page")
    p.add_argument("--serve", action="store_true", help="start a meshcat server on 127.0.0.1 and play")
    p.add_argument("--serve-seconds", type=real_option("serve_seconds", low=0.0), default=None,
                   help=argparse.SUPPRESS)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def default_target(task: TaskMap, x0: ArrayLike) -> np.ndarray:
    """Where ``animate`` goes without --target: the task point of the configuration
    0.3 rad (or m) from x0 on every joint, towards the middle of its limits, and at most
    half way there (a start on a limit, as a reference configuration may be, then moves
    away from it, and a short joint, as a prismatic one, stays clear of its other limit:
    the task-space path between the two does not follow the joints' straight line)."""
    x = np.asarray(x0, dtype=float)
    box = task.joint_limits
    bounded = np.isfinite(box.lower) & np.isfinite(box.upper)
    middle = x.copy()  # an unbounded joint has no middle: it moves the positive way
    middle[bounded] = (box.lower[bounded] + box.upper[bounded]) / 2
    inward = np.sign(middle - x)
    step = np.where(bounded, np.minimum(0.3, 0.5 * np.abs(middle - x)), 0.3)
    moved = box.clamp(x + step * np.where(inward == 0, 1.0, inward))
    return task.value(moved if box.contains(moved) else x)


def default_methods(task: TaskMap) -> list[str]:
    """What ``animate`` shows without --methods: a known task's comparison (the paper's
    pinv and eq28 on its task), else the pseudo-inverse beside the design ``extjac fit``
    makes by default (``fitted``) where there is redundancy."""
    known = known_task_of(task)
    if known is not None and known.compare_methods:
        return list(known.compare_methods)
    return ["pinv", "fitted"] if task.redundancy > 0 else ["pinv"]


def run(args: argparse.Namespace) -> int:
    """Solve one problem with several methods and animate them (static HTML or live).

    Exit 3 when a method's run did not complete (the page still shows it). The time
    budget counts from here, for all methods together.
    """
    started = time.monotonic()
    if args.serve == (args.out is not None):  # neither, or both (one of them would be ignored)
        both = ", not both" if args.serve else ""
        raise InvalidValueError(f"give --out FILE.html for a static page or --serve for a live viewer{both}")
    check_output_files(out=args.out)
    outputs = Outputs("extjac animate", args.out)
    with outputs.interruptible():
        trajectories, problem_name, robot, task = _solve_all(args, started)
        code = _exit_code(trajectories)
        if args.serve:
            _serve(args, robot, task, trajectories)
            return code
        _write_page(args, robot, task, trajectories, problem_name, outputs)
        return code


def _solve_all(args: argparse.Namespace, started: float) -> tuple[dict[str, Trajectory], str, Robot, RobotTask]:
    robot, task = load_task(args)
    known = known_task(robot)
    near = None if known is not None and not known.target_near_start else (lambda x0: default_target(task, x0))
    problem = problem_of(args, robot, task, default_target=near)
    options = method_options(args)
    run = SolveOptions(gamma=args.gamma, theta_max=args.theta_max, max_steps=args.max_steps,
                       time_budget=args.time_budget)
    trajectories: dict[str, Trajectory] = {}
    for method in args.methods or default_methods(task):
        inverse = make_inverse(method, task, options)
        trajectories[method] = solve(task, inverse, problem.x0, problem.target, run, started=started)
    return trajectories, problem.name, robot, task


def _serve(args: argparse.Namespace, robot: Robot, task: RobotTask, trajectories: dict[str, Trajectory]) -> None:
    from ..viz.meshcat import build_animation

    scene = build_animation(robot, trajectories, frame=frames_of(task), layout=args.layout, fps=args.fps,
                            seconds=args.seconds)
    try:
        print(f"meshcat viewer at {scene.url} (Ctrl-C to stop)", flush=True)
        time.sleep(args.serve_seconds if args.serve_seconds is not None else 1e9)
    except KeyboardInterrupt:
        raise Interrupted("serving the animation") from None  # exit 130, the server stopped
    finally:
        scene.close()


def _write_page(args: argparse.Namespace, robot: Robot, task: RobotTask, trajectories: dict[str, Trajectory],
                problem_name: str, outputs: Outputs) -> None:
    from ..viz.meshcat import write_animation_html

    written = write_animation_html(robot, trajectories, args.out, frame=frames_of(task), layout=args.layout,
                                   fps=args.fps, seconds=args.seconds)
    outputs.wrote(args.out)
    summary = {"problem": problem_name, "out": str(written.path), "methods": list(trajectories),
               "status": {k: t.status.value for k, t in trajectories.items()}, "layout": written.layout,
               "page_bytes": written.size, "page_budget_bytes": written.budget,
               "within_budget": written.within_budget, "mesh_triangles": written.triangles}
    size = f"{written.size / 1e6:.2f} MB of a {written.budget / 1e6:g} MB budget"
    print(json.dumps(summary) if args.json else f"wrote {written.path} ({size}, {written.layout})")


def _exit_code(trajectories: dict[str, Trajectory]) -> int:
    """3 (and one line each on stderr, said before the page is written or served) if a
    method's run did not complete."""
    code = EXIT_OK
    for method, traj in trajectories.items():
        if not traj.status.success:
            print(f"extjac: {method}: {traj.status}: {traj.message}", file=sys.stderr)
            code = EXIT_INCOMPLETE
    return code
