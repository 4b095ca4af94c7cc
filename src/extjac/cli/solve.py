"""``extjac solve``: one inverse-kinematics problem with one method."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from .._io import to_jsonable
from .._progress import stderr_progress
from ..codistribution import Codistribution, TaskCodistribution
from ..errors import ExtjacError, InvalidValueError
from ..known_tasks import closed_form_codistribution, known_task, known_task_of, known_tasks
from ..methods import make_inverse
from ..robot import Robot
from ..solver import DEFAULT_RTOL, DEFAULT_STEP, RTOL_RANGE, SolveOptions, Trajectory, solve
from ..task_maps import MultiFrameTaskMap, RobotTask, TaskMap
from .codes import EXIT_INCOMPLETE, EXIT_OK
from .options import (
    add_method_options,
    add_problem_options,
    add_robot_options,
    add_run_options,
    default_start,
    frames_of,
    load_task,
    method_help,
    method_options,
)
from .outputs import Outputs, check_output_files
from .values import positive_option, real_option

__all__ = ["Problem", "problem_of", "register"]

def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``solve`` subcommand."""
    p = sub.add_parser("solve", help="solve an inverse-kinematics problem with one method")
    add_robot_options(p)
    add_problem_options(p)
    p.add_argument("--method", default="pinv", metavar="METHOD", help=method_help("pinv"))
    add_method_options(p)
    add_run_options(p)
    p.add_argument("--discrete", action="store_true", help="use the discrete algorithm (Eq. 3)")
    p.add_argument("--step", type=positive_option("step"), default=DEFAULT_STEP,
                   help=f"theta step of the discrete algorithm (default {DEFAULT_STEP:g})")
    p.add_argument("--rtol", type=real_option("rtol", low=RTOL_RANGE[0], high=RTOL_RANGE[1], high_open=True),
                   default=DEFAULT_RTOL,
                   help=f"relative tolerance of the ODE solver (in [{RTOL_RANGE[0]:.3g}, {RTOL_RANGE[1]:g}), "
                        f"default {DEFAULT_RTOL:g})")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="also draw the joint trajectories")
    p.add_argument("--animate", default=None, metavar="FILE.html", help="also write a static meshcat animation")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


class Problem(NamedTuple):
    """A problem as the command line states it: a name, x0 and the target."""

    name: str
    x0: np.ndarray
    target: np.ndarray


def problem_of(
    args: argparse.Namespace,
    robot: Robot,
    task: TaskMap,
    default_target: Callable[[np.ndarray], np.ndarray] | None = None,
) -> Problem:
    """The problem of --problem / --x0 / --target: one of a known robot's problems
    (its default one without --problem: Problem 1 on POLYCRANK), possibly modified, else
    a custom one, whose target without --target is ``default_target(x0)`` if given
    (else --target is required)."""
    known = known_task(robot)
    problems = {} if known is None else known.problems
    if args.problem is not None and args.problem not in problems:
        which = " or ".join(f"{k.name} problems" for k in known_tasks() if k.problems) or "a known task's problems"
        raise InvalidValueError(f"--problem is one of {which}; robot is {robot.name!r}: give --x0 and --target")
    if args.problem is None and (args.x0 is not None or args.target is not None or known is None or not problems):
        if args.target is None and default_target is None:
            each = "" if not isinstance(task, MultiFrameTaskMap) else f", for each of its {len(task.frames)} frames"
            raise InvalidValueError(f"--target is required (task dimension {task.m}: position, then "
                                    f"{task.identity.chart} angles{each})")
        x0 = np.asarray(default_start(robot, task) if args.x0 is None else args.x0, dtype=float)
        if args.target is not None:
            return Problem("custom", x0, np.asarray(args.target, dtype=float))
        assert default_target is not None  # checked above
        return Problem("custom", x0, np.asarray(default_target(x0), dtype=float))
    assert known is not None  # it has problems
    paper = problems[args.problem or known.default_problem]
    modified = args.x0 is not None or args.target is not None
    x0 = paper.x0 if args.x0 is None else args.x0
    target = paper.target if args.target is None else args.target
    name = f"{paper.name} (modified)" if modified else paper.name
    return Problem(name, np.asarray(x0, dtype=float), np.asarray(target, dtype=float))


def delta_omega(task: TaskMap, traj: Trajectory) -> float | None:
    """‖ω(x(θ_end)) − ω(x0)‖ (the paper's page-closeness measure), or None if ω is undefined."""
    if task.redundancy < 1:
        return None
    try:
        closed = closed_form_codistribution(task)
        codist: Codistribution = TaskCodistribution(task) if closed is None else closed
        w = codist.value(traj.x[[0, -1]])
    except ExtjacError:
        return None
    return float(np.linalg.norm(w[1] - w[0]))


def paper_velocity_norm(args: argparse.Namespace, task: TaskMap, problem: Problem, traj: Trajectory) -> float | None:
    """The published velocity norm (the paper's Table 1) of the same problem and method,
    where the run is a published one of a known task."""
    known = known_task_of(task)
    if known is None or known.published is None or traj.discrete:
        return None
    return known.published.velocity_norm(problem.name, args.method, args.gamma, args.theta_max)


def run(args: argparse.Namespace) -> int:
    """Solve one inverse-kinematics problem with one method.

    The time budget counts from here: building the method (a geometric design) is
    part of it. On an interruption the message names the pictures written and not.
    """
    started = time.monotonic()
    check_output_files(plot=args.plot, animate=args.animate)
    outputs = Outputs("extjac solve", args.plot, args.animate)
    with outputs.interruptible():
        return _run(args, started, outputs)


def _run(args: argparse.Namespace, started: float, outputs: Outputs) -> int:
    robot, task = load_task(args)
    problem = problem_of(args, robot, task)
    inverse = make_inverse(args.method, task, method_options(args))
    options = SolveOptions(gamma=args.gamma, theta_max=args.theta_max, discrete=args.discrete, step=args.step,
                           rtol=args.rtol, max_steps=args.max_steps, time_budget=args.time_budget,
                           tolerance=args.tolerance, limits=args.limits)
    traj = solve(
        task, inverse, problem.x0, problem.target, options,
        progress=None if args.json else stderr_progress(label=f"solve ({args.method})", unit="% of theta_max"),
        started=started,
    )
    out: dict[str, Any] = {"problem": problem.name, "robot": robot.name, "frame": task.frame,
                           "chart": task.chart.name, "excluded_joints": list(robot.excluded_joints)}
    out.update(traj.to_dict())
    out["method"] = args.method
    delta = delta_omega(task, traj)
    if delta is not None:
        out["delta_omega_norm"] = delta
    paper = paper_velocity_norm(args, task, problem, traj)
    if paper is not None:
        out["paper_velocity_norm"] = paper
        out["relative_difference"] = traj.velocity_norm / paper - 1.0
    out.update(_write_pictures(args, robot, task, problem, traj, outputs))
    code = EXIT_OK if traj.status.success else EXIT_INCOMPLETE
    if code:
        what = "stopped early" if traj.status.stopped_early else str(traj.status)
        print(f"extjac: {what}: {traj.message}", file=sys.stderr)
    if args.json:
        print(json.dumps(to_jsonable(out)))
    else:
        _print_text(args, robot, task, problem, traj, out)
    return code


def _write_pictures(args: argparse.Namespace, robot: Robot, task: RobotTask, problem: Problem,
                    traj: Trajectory, outputs: Outputs) -> dict[str, str]:
    out = {}
    if args.plot:
        from ..viz.plots import plot_trajectories

        out["plot"] = str(plot_trajectories({args.method: traj}, args.plot,
                                            title=f"{robot.name}, problem {problem.name}: {args.method}"))
        outputs.wrote(args.plot)
    if args.animate:
        from ..viz.meshcat import write_animation_html

        out["animation"] = str(write_animation_html(robot, {args.method: traj}, args.animate,
                                                    frame=frames_of(task)).path)
        outputs.wrote(args.animate)
    return out


def _print_text(args: argparse.Namespace, robot: Robot, task: RobotTask, problem: Problem, traj: Trajectory,
                out: dict[str, Any]) -> None:
    paper = out.get("paper_velocity_norm")
    print(f"robot {robot.name}, frame {task.frame!r}, chart {task.chart.name!r}; problem {problem.name}; "
          f"method {args.method}")
    print(f"status            {traj.status}: {traj.message}")
    print(f"velocity norm     {traj.velocity_norm:.6f}" + (
        f"   (paper {paper:.6f}, {100 * out['relative_difference']:+.3f} %)" if paper is not None else ""))
    print(f"task error        {traj.initial_task_error:.3e} -> {traj.final_task_error:.3e}"
          f"   (tolerance {traj.tolerance:g})")
    if "delta_omega_norm" in out:
        known = known_task_of(task)
        published = None if known is None or paper is None else known.published
        ref = None if published is None else published.delta_omega_norms.get(args.method, {}).get(problem.name)
        print(f"|delta omega|     {out['delta_omega_norm']:.6f}" + (f"   (paper {ref:.6f})" if ref else ""))
    print("x final           " + " ".join(f"{v:.6f}" for v in traj.x_final))
    print(f"wall time         {traj.wall_time:.3f} s ({traj.n_evaluations} evaluations)")
    for key in ("plot", "animation"):
        if key in out:
            print(f"{key:<17s} {out[key]}")
