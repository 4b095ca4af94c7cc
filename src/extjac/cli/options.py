"""Options shared by the subcommands, and their conversion into the library's typed values.

The defaults and choices come from the library's own constants; the Namespace is
read here and in the command modules only, and the library gets typed values. The
command line is 1-based for joints and coordinates; the library's values are 0-based.
The converters that read a value's text are in :mod:`~extjac.cli.values`; the output
files are checked and recorded by :mod:`~extjac.cli.outputs`.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import numpy as np

from ..augmenters.geometric_settings import DH_CHOICES, MAX_RK4_STEPS
from ..charts import Chart
from ..errors import InvalidValueError, RobotLoadError
from ..inverses import DEFAULT_COND_MAX, MAX_DAMPING
from ..known_tasks import known_task, known_tasks
from ..methods import METHOD_NAMES, MethodOptions
from ..robot import Robot, keep_moving_joints, load_robot
from ..robot.loading import frame_names
from ..solver import (
    DEFAULT_GAMMA,
    DEFAULT_MAX_STEPS,
    DEFAULT_THETA_MAX,
    DEFAULT_TIME_BUDGET,
    DEFAULT_TOLERANCE,
    MAX_GAMMA,
    MAX_STEPS_LIMIT,
    THETA_MAX_RANGE,
)
from ..solver.limit_checks import LIMIT_MODES
from ..task_maps import FrameTaskMap, MultiFrameTaskMap, RobotTask, TaskMap, check_task_rank
from .values import MAX_SEED, bounded_option, integer_option, number, positive_option, real_option

__all__ = [
    "MAX_RK4_STEPS",
    "ONE_BASED_OPTIONS",
    "add_method_options",
    "add_problem_options",
    "add_robot_options",
    "add_run_options",
    "default_chart",
    "default_start",
    "excluded_line",
    "fixed_base_line",
    "frames_of",
    "leave_out_still_joints",
    "load_robot_of",
    "load_task",
    "make_task",
    "method_help",
    "method_options",
    "one_based",
    "option_name",
    "task_frames",
    "task_of",
]


#: The options that take 1-based joint coordinates {Namespace attribute: option}:
#: checked against the robot's n by :func:`load_task`, before any work.
ONE_BASED_OPTIONS = {"leaf": "--leaf", "basis_coordinates": "--basis-coordinates"}
#: How many of the joints left out the stderr line names (then "+N more").
_NAMES_SHOWN = 6


def add_robot_options(parser: argparse.ArgumentParser) -> None:
    """--robot, --frame, --chart, --lock, --package-dir, --tip, --free-base."""
    parser.add_argument(
        "--robot",
        default="polycrank",
        metavar="SPEC",
        help="'polycrank', an example-robot-data name (panda, ur5, ...) or a URDF path (default: polycrank)",
    )
    parser.add_argument(
        "--frame",
        action="append",
        default=None,
        metavar="FRAME",
        help="task frame; repeat it for a task of several frames, stacked (e.g. --frame left_gripper --frame "
             "right_gripper; default: the --tip frames, else 'tool' or the model's last frame)",
    )
    parser.add_argument(
        "--chart",
        default=None,
        help="orientation chart: log (rotation vector), position, zxz (the paper's) or another intrinsic Euler "
             "sequence (default: zxz for POLYCRANK's tool, the paper's task; log otherwise, singular nowhere)",
    )
    parser.add_argument(
        "--axes",
        nargs="+",
        default=None,
        metavar="AXIS",
        help="keep only these components of the frame's task, e.g. --chart position --axes x y (a planar arm), "
             "or --chart zyx --axes x y z yaw; position x y z, then the chart's angles: log rx ry rz (together), "
             "an Euler chart r<axis> (zxz: rz1 rx rz2; zyx also yaw pitch roll) (default: all)",
    )
    parser.add_argument(
        "--lock",
        nargs="+",
        action="extend",
        default=None,
        metavar="JOINT",
        help="joints to lock at the reference configuration (e.g. Panda's fingers)",
    )
    parser.add_argument(
        "--package-dir",
        action="append",
        default=None,
        metavar="DIR",
        help="directory for package:// URIs of a URDF (repeatable)",
    )
    parser.add_argument(
        "--tip",
        action="append",
        default=None,
        metavar="FRAME",
        help="keep only the joints from the base to this frame, lock the others at the reference "
             "configuration; the default task frame (e.g. baxter's left_gripper); repeatable: the joints moving "
             "any of the tips are kept, and the default task is all of them",
    )
    parser.add_argument(
        "--free-base",
        action="store_true",
        help="keep a floating base (a free-flyer or planar root joint) free instead of fixing it at the reference "
             "pose; extjac refuses and says why (its joint coordinates are 1-dof joints)",
    )


def load_robot_of(args: argparse.Namespace) -> Robot:
    """The robot the robot options describe, without the joints that move none of the
    task's frames (:func:`leave_out_still_joints`); a floating base the library fixed is
    said in one line on stderr (:func:`fixed_base_line`)."""
    tip = None if args.tip is None else frame_names(args.tip, "--tip")
    robot = load_robot(args.robot, tip=tip, lock_joints=args.lock or (), package_dirs=args.package_dir,
                       free_base=bool(getattr(args, "free_base", False)))
    if robot.fixed_base_joints:
        print(f"extjac {getattr(args, 'command', None) or 'task'}: {fixed_base_line(robot)}", file=sys.stderr)
    return leave_out_still_joints(args, robot)


def fixed_base_line(robot: Robot) -> str:
    """What the CLI says of the floating base ``load_robot`` fixed (:attr:`Robot.fixed_base_joints`)."""
    joints = " ".join(robot.fixed_base_joints)
    return (f"fixed {robot.name}'s floating base {joints} at the reference pose (extjac moves 1-dof joints only; "
            f"--lock {joints} says the same without this line)")


def task_frames(args: argparse.Namespace, robot: Robot) -> tuple[str, ...]:
    """The task's frames: those of --frame, else the --tip frames, else the robot's default frame.

    Raises:
        InvalidValueError: --frame names a frame twice.
    """
    if args.frame is not None:
        return frame_names(args.frame, "--frame")
    return robot.tips or (robot.default_frame,)


def leave_out_still_joints(args: argparse.Namespace, robot: Robot) -> Robot:
    """``robot`` without the joints that move none of the task's frames (:func:`task_frames`),
    locked at the reference configuration like --lock (:func:`~extjac.robot.keep_moving_joints`),
    said in one line on stderr; ``robot`` itself where every joint moves a frame, or where a
    frame is fixed to the base (the task then says so in its own words).

    Raises:
        UnknownFrameError: A task frame is not in the model (the message names it).
    """
    frames = task_frames(args, robot)
    try:
        kept = keep_moving_joints(robot, frames)
    except RobotLoadError:
        return robot
    if kept is not robot:
        print(f"extjac {getattr(args, 'command', None) or 'task'}: {excluded_line(kept.excluded_joints, frames)}",
              file=sys.stderr)
    return kept


def excluded_line(excluded: Sequence[str], frames: Sequence[str]) -> str:
    """What the CLI says of the joints it left out: how many, the frames, the first few names."""
    count = len(excluded)
    joints = "1 joint that does not" if count == 1 else f"{count} joints that do not"
    names = ", ".join(excluded[:_NAMES_SHOWN]) + (f", ... (+{count - _NAMES_SHOWN} more)"
                                                  if count > _NAMES_SHOWN else "")
    return f"left out {joints} move {' or '.join(frames)} (locked at the reference configuration): {names}"


def make_task(robot: Robot, frames: Sequence[str] | None, chart: str | Chart,
              axes: Sequence[str] | None = None) -> RobotTask:
    """The task of ``frames`` (None: the robot's default frame) in ``chart``: a
    :class:`FrameTaskMap` for one frame (keeping ``axes``), a :class:`MultiFrameTaskMap`
    for several.

    Raises:
        InvalidValueError: ``axes`` with several frames.
    """
    if frames is None or len(frames) == 1:
        return FrameTaskMap(robot, None if frames is None else frames[0], chart, axes)
    if axes is not None:
        raise InvalidValueError(f"--axes keeps components of one frame's task, but the task has {len(frames)} "
                                f"frames ({', '.join(frames)}): give one --frame, or leave --axes out")
    return MultiFrameTaskMap(robot, frames, chart)


def task_of(args: argparse.Namespace, robot: Robot) -> RobotTask:
    """The task the robot options describe, on ``robot``: the --frame frames (else the
    --tip frames, else the robot's default frame), in --chart (else :func:`default_chart`),
    keeping the --axes components."""
    frames = task_frames(args, robot)
    chart = default_chart(robot, frames) if args.chart is None else args.chart
    return make_task(robot, frames, chart, getattr(args, "axes", None))


def load_task(args: argparse.Namespace) -> tuple[Robot, RobotTask]:
    """The robot and the task the robot options describe; the 1-based coordinate
    options (:data:`ONE_BASED_OPTIONS`) are checked against the robot's n here.

    Raises:
        InvalidValueError: A coordinate option outside 1..n (``--leaf must be in 1..7, got 0``).
    """
    robot = load_robot_of(args)
    for dest, option in ONE_BASED_OPTIONS.items():
        value = getattr(args, dest, None)
        if value is not None:
            one_based(value if isinstance(value, (list, tuple)) else [value], robot.nx, option)
    task = task_of(args, robot)
    check_task_rank(task, task.reference, "the task's reference configuration")
    return robot, task


def default_chart(robot: Robot, frame: str | Sequence[str] | None) -> str:
    """The chart without --chart: a known task's (the paper's ZXZ on its task), else
    ``log``, whose only singularity is at rotations by π from the target (the Euler
    charts have gimbal locks at common poses, e.g. a tool pointing down). ``frame``: the
    task's frame or frames (None: the robot's default)."""
    if frame is not None and not isinstance(frame, str):
        if len(frame) != 1:
            return "log"
        frame = frame[0]
    known = known_task(robot, frame or robot.default_frame)
    return "log" if known is None else known.chart


def frames_of(task: RobotTask) -> str | tuple[str, ...]:
    """What the pictures trace: the frame of a one-frame task, the frames of a multi-frame one."""
    return task.frames if isinstance(task, MultiFrameTaskMap) else task.frame


def default_start(robot: Robot, task: TaskMap) -> np.ndarray:
    """Where a run starts without --x0: a known robot's default start (Problem 1's x0 on
    POLYCRANK), else the task's reference configuration (regular for the task, inside
    the joint limits)."""
    known = known_task(robot)
    return np.array(task.reference) if known is None else known.start


def add_problem_options(p: argparse.ArgumentParser) -> None:
    """--problem, --x0, --target, --gamma, --theta-max."""
    known = [k for k in known_tasks() if k.problems]
    p.add_argument("--problem", choices=sorted({name for k in known for name in k.problems}), default=None,
                   help="; ".join(f"{k.name} problem (default {k.default_problem})" for k in known)
                   or "a known task's problem")
    p.add_argument("--x0", type=number, nargs="+", default=None, metavar="X", help="initial configuration (rad)")
    p.add_argument("--target", type=number, nargs="+", default=None, metavar="Y",
                   help="target task point: position (m), then chart angles (rad)")
    p.add_argument("--gamma", type=bounded_option("gamma", 0.0, MAX_GAMMA), default=DEFAULT_GAMMA,
                   help=f"convergence gain (default {DEFAULT_GAMMA:g})")
    p.add_argument("--theta-max", type=bounded_option("theta_max", *THETA_MAX_RANGE), default=DEFAULT_THETA_MAX,
                   help=f"length of the run in theta (default {DEFAULT_THETA_MAX:g})")


def add_method_options(p: argparse.ArgumentParser) -> None:
    """The settings of the named methods (:class:`~extjac.methods.MethodOptions`) and
    the solver's limits."""
    defaults = MethodOptions()
    p.add_argument("--leaf", type=integer_option("leaf"), nargs="+", default=None, metavar="J",
                   help="geometric: 1-based leaf coordinates, as many as the redundancy (default x4 for polycrank, "
                        "else automatic)")
    p.add_argument("--zero-leaf", type=number, nargs="+", default=None, metavar="C",
                   help="geometric: a point of the zero-leaf (default: the paper's for polycrank)")
    p.add_argument("--dh", choices=DH_CHOICES, default=defaults.dh,
                   help="geometric: Dh by central differences (fd) or forward sensitivity; auto: the sensitivity "
                        f"in the compiled core, else differences (default {defaults.dh})")
    p.add_argument("--steps", type=integer_option("steps", 1, MAX_RK4_STEPS), default=defaults.steps,
                   help="geometric: RK4 steps of the characteristic equation where RK4 is used (large "
                        "batches; one solver step uses Chebyshev collocation)")
    p.add_argument("--seed", type=integer_option("seed", 0, MAX_SEED), default=defaults.seed,
                   help=f"seed of the nonoptimal random map (default {defaults.seed})")
    p.add_argument("--cond-max", type=real_option("cond_max", low=1.0, low_open=True), default=DEFAULT_COND_MAX,
                   help=f"condition number counted as singular (> 1, default {DEFAULT_COND_MAX:g})")
    p.add_argument("--damping", type=real_option("damping", low=0.0, high=MAX_DAMPING), default=defaults.damping,
                   help="pinv: damped least squares with this lambda (default 0: off; breaks J J# = I)")
    p.add_argument("--max-steps", type=integer_option("max_steps", 1, MAX_STEPS_LIMIT), default=DEFAULT_MAX_STEPS,
                   help=f"largest number of solver steps (default {DEFAULT_MAX_STEPS})")
    p.add_argument("--time-budget", type=positive_option("time_budget"), default=DEFAULT_TIME_BUDGET,
                   help=f"wall-clock budget of the command's work, set-up included (s, default "
                        f"{DEFAULT_TIME_BUDGET:g})")


def add_run_options(p: argparse.ArgumentParser, scale: bool = False, along: bool = False) -> None:
    """--tolerance and --limits: what a run must achieve to be ``completed`` (``scale``:
    the fixed-rate controller's time scaling is a choice of --limits too; ``along``: the
    tolerance holds at every sample of a path, not only at its end)."""
    where = "stay within at every sample (each frame's position in m, its angles in rad)" if along else "end within"
    p.add_argument("--tolerance", type=positive_option("tolerance"), default=DEFAULT_TOLERANCE,
                   help=f"task error (m and rad) a run must {where} (default {DEFAULT_TOLERANCE:g})")
    choices = LIMIT_MODES + ("scale", "qp") if scale else LIMIT_MODES
    what = (", or with --rate: scale (slow the loop down where a joint would exceed its velocity limit) or qp "
            "(a velocity QP keeps the rows, falling behind the path)") if scale else ""
    clamped = " (a loop clamping changed is 'clamped')" if along else ""
    p.add_argument("--limits", choices=choices, default=LIMIT_MODES[0],
                   help=f"joint limits: report a motion that leaves them (default), clamp the motion{clamped}, or "
                        f"ignore them{what}")


def method_help(default: str) -> str:
    """The help of a --method option."""
    return f"{', '.join(METHOD_NAMES)}, or an augmenter FILE.json (default {default})"


def method_options(args: argparse.Namespace) -> MethodOptions:
    """The :class:`~extjac.methods.MethodOptions` of the method options (0-based leaf)."""
    return MethodOptions(
        seed=args.seed,
        cond_max=args.cond_max,
        leaf=None if args.leaf is None else tuple(j - 1 for j in args.leaf),
        zero_leaf=None if args.zero_leaf is None else tuple(args.zero_leaf),
        dh=args.dh,
        steps=args.steps,
        damping=args.damping,
    )


def option_name(name: str) -> str:
    """How the command line names a library's choice that the user gave (``half_width``
    → ``--half-width``), e.g. in a fit plan's reasons."""
    return "--" + name.replace("_", "-")


def one_based(values: Sequence[int], n: int, option: str) -> list[int]:
    """1-based joint coordinates from the command line as the library's 0-based ones.

    Raises:
        InvalidValueError: A value outside 1..n, naming the option and the 1-based range.
    """
    bad = [v for v in values if not 1 <= v <= n]
    if bad:
        raise InvalidValueError(f"{option} must be in 1..{n} (1-based joint coordinates), "
                                f"got {', '.join(str(v) for v in bad)}")
    return [v - 1 for v in values]
