"""``extjac info``: a robot's joints, limits and frames, and the redundancy of a task.

It describes every robot that loads, even when the task asked for (or the default
one) cannot be built: a default frame fixed to the base (TIAGo's, Baxter's last
frame), or a task larger than the robot (r = n − m < 0). It then says
"not a valid task: ..." where the redundancy would be, and still shows the
reference configuration, the joint limits, the suggested tip frames
(:func:`~extjac.cli.robots.tip_frames`) and the redundancy of the position-only
(m = 3) and the full (m = 6) task of the frame.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from typing import Any

import numpy as np

from .. import backend
from .._io import to_jsonable
from ..charts import Chart, get_chart
from ..errors import InvalidValueError
from ..robot import Robot
from ..robot.loading import frame_names
from ..task_maps import FRAME_SEPARATOR, MultiFrameTaskMap, RobotTask, check_task_rank
from .options import add_robot_options, default_chart, load_robot_of, make_task, task_of
from .robots import finger_joints, tip_frames

__all__ = ["frame_is_fixed", "info_of", "load_robot_and_task", "register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``info`` subcommand."""
    p = sub.add_parser("info", help="describe a robot and the redundancy of a task")
    add_robot_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _finite_or_none(values: np.ndarray) -> list[float | None]:
    return [float(v) if np.isfinite(v) else None for v in values]


def _redundancy(robot: Robot, frames: Sequence[str], chart: str | Chart) -> tuple[int | None, str | None]:
    """r = n − m of the task (frames, chart), or None and why it is not a valid task."""
    try:
        return make_task(robot, frames, chart).redundancy, None
    except InvalidValueError as exc:
        return None, " ".join(str(exc).split())


def info_of(robot: Robot, task: RobotTask | None, *, frame: str | Sequence[str] | None = None,
            chart: str | Chart | None = None, task_error: str | None = None) -> dict[str, Any]:
    """What ``info`` reports, JSON-ready (configurations and limits in x: rad, or m
    for prismatic joints).

    Args:
        robot: The robot.
        task: The task, or None when it cannot be built.
        frame, chart: The task's frame (or frames) and chart when ``task`` is None
            (default: the robot's default frame; ``default_chart``).
        task_error: Why the task cannot be built (with ``task`` None).

    Returns:
        The keys of every ``info`` (robot, source, dof, nq, joints, lower_limits,
        upper_limits, locked_joints, joint_map, frames, frame, chart, task_dim,
        redundancy: None for an invalid task), and ``reference`` (x), ``task_frames``
        (the task's frames; ``frame`` joins them with ``+``), ``excluded_joints``, ``tip_frames``,
        ``finger_joints``, ``task_valid``, ``task_error``, ``redundancy_position`` and
        ``redundancy_full`` (r of the frame's m = 3 and m = 6 tasks, None when not
        valid) with ``redundancy_position_error`` and ``redundancy_full_error``, and
        ``backend`` (``"core"`` or ``"python"``) with ``backend_note`` (why the
        compiled core is unavailable, or None).
    """
    if task is not None:
        frames, chart_obj = task.frames if isinstance(task, MultiFrameTaskMap) else (task.frame,), task.chart
    else:
        frames = (robot.default_frame,) if frame is None else frame_names(frame, "--frame")
        chart_obj = get_chart(default_chart(robot, frames) if chart is None else chart)
    frame_name = FRAME_SEPARATOR.join(frames)
    # m = 6 a frame with the task's chart if it has angles, else the default chart (zxz or log)
    full_chart: str | Chart = chart_obj if chart_obj.n_angles == 3 else default_chart(robot, frames)
    r_position, position_error = _redundancy(robot, frames, "position")
    r_full, full_error = _redundancy(robot, frames, full_chart)
    return {
        "robot": robot.name,
        "source": robot.source,
        "dof": robot.nx,
        "nq": robot.nq,
        "joints": robot.joint_names,
        "lower_limits": _finite_or_none(robot.lower_limits),
        "upper_limits": _finite_or_none(robot.upper_limits),
        "locked_joints": list(robot.locked_joints),
        "excluded_joints": list(robot.excluded_joints),
        "joint_map": "identity" if robot.joint_map.is_identity else robot.joint_map.matrix,
        "frames": robot.frame_names,
        "frame": frame_name,
        "task_frames": list(frames),
        "chart": chart_obj.name,
        "task_dim": len(frames) * (3 + chart_obj.n_angles) if task is None else task.m,
        "axes": None if task is None else list(task.component_names),
        "redundancy": None if task is None else task.redundancy,
        "reference": robot.x_reference,
        "tip_frames": tip_frames(robot),
        "finger_joints": finger_joints(robot),
        "task_valid": task is not None,
        "task_error": None if task is not None else task_error,
        "redundancy_position": r_position,
        "redundancy_position_error": position_error,
        "redundancy_full": r_full,
        "redundancy_full_error": full_error,
        "backend": backend.active(),
        "backend_note": backend.unavailable_reason(),
    }


def load_robot_and_task(args: argparse.Namespace) -> tuple[Robot, RobotTask | None, str | None]:
    """The robot of the robot options, its task (None if it cannot be built) and why not.

    An unknown robot, frame, chart or joint is still an error (exit 2), and so is a
    frame the user named that the robot cannot serve: only a default task the robot
    cannot do (its last frame fixed to the base, m > n) is returned as a reason.
    """
    robot = load_robot_of(args)
    try:
        task = task_of(args, robot)
        check_task_rank(task, task.reference, "the task's reference configuration")
        return robot, task, None
    except InvalidValueError as exc:
        if args.frame is not None:
            raise
        return robot, None, " ".join(str(exc).split())


def frame_is_fixed(robot: Robot, frame: str) -> bool:
    """Whether no joint moves the frame (it is fixed to the base)."""
    return bool(robot.model.frames[robot.frame_id(frame)].parentJoint == 0)


def run(args: argparse.Namespace) -> int:
    """Describe a robot: dof, joints, frames, and the redundancy of a task."""
    robot, task, task_error = load_robot_and_task(args)
    info = info_of(robot, task, frame=args.frame, chart=args.chart, task_error=task_error)
    if args.json:
        print(json.dumps(to_jsonable(info)))
        return 0
    print(f"robot      {info['robot']}  ({info['source']})")
    note = info["backend_note"]
    print(f"backend    {info['backend']}" + (f"  ({note})" if note and info["backend"] == "python" else ""))
    print(f"dof        {info['dof']} (nq = {info['nq']})")
    print("joints     " + ", ".join(info["joints"]))
    if info["locked_joints"]:
        print("locked     " + ", ".join(info["locked_joints"]))
    if robot.joint_map.is_identity:
        print("joint map  x = q")
    else:
        print("joint map  x = T q + c with T =")
        for row in robot.joint_map.matrix:
            print("             " + " ".join(f"{v:4g}" for v in row))
    _print_joints(info)
    print(f"frames     {len(info['frames'])}: " + ", ".join(info["frames"]))
    tips = info["tip_frames"]
    print("tip frames " + (", ".join(tips) + "  (suggested --frame)" if tips else "none (no joint moves a frame)"))
    if info["finger_joints"]:
        print("fingers    " + ", ".join(info["finger_joints"]) + "  (--lock them for an arm-only task)")
    n, m = robot.nx, info["task_dim"]
    what = "frame" if len(info["task_frames"]) == 1 else "frames"
    axes = f", components {' '.join(info['axes'])}" if info["axes"] else ""
    print(f"task       {what} {info['frame']!r}, chart {info['chart']!r}{axes}: m = {m}")
    if task is not None:
        print(f"redundancy r = n - m = {n} - {m} = {task.redundancy}"
              + ("  (no redundancy: every method is the plain inverse)" if task.redundancy == 0 else ""))
    else:
        fixed = any(frame_is_fixed(robot, f) for f in info["task_frames"])
        hint = f"; try --frame {tips[0]}" if fixed and tips else ""
        print(f"redundancy not a valid task: {info['task_error']}{hint}")
    count = len(info["task_frames"])
    for label, m_task, key in (("position", 3 * count, "redundancy_position"), ("full", 6 * count,
                                                                              "redundancy_full")):
        r, error = info[key], info[key + "_error"]
        if r is not None:
            what = f"r = {n} - {m_task} = {r}"
        else:
            what = "not a valid task" + (" (as above)" if error == info["task_error"] else f": {error}")
        print(f"  {label:9s}m = {m_task}: {what}")
    return 0


def _print_joints(info: dict[str, Any]) -> None:
    """The reference configuration and the limits, one joint a line (x: rad, or m)."""
    width = max([len(j) for j in info["joints"]] + [5])
    print(f"reference  x = {' '.join(f'{float(v) + 0.0:.6g}' for v in info['reference'])}")
    print(f"limits     {'':4}{'joint':{width}}  {'reference':>10}  {'lower':>10}  {'upper':>10}  (x: rad, or m)")
    for i, (name, x, lo, hi) in enumerate(zip(info["joints"], info["reference"], info["lower_limits"],
                                               info["upper_limits"], strict=True), start=1):
        low = "-inf" if lo is None else f"{lo:.4f}"
        high = "inf" if hi is None else f"{hi:.4f}"
        print(f"           {i:>3} {name:{width}}  {float(x) + 0.0:10.4f}  {low:>10}  {high:>10}")
