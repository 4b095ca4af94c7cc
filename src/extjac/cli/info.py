"""``extjac info``: a robot's joints, limits and frames, and the redundancy of a task."""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from .._io import to_jsonable
from ..robot import Robot
from ..task_maps import FrameTaskMap
from .options import add_robot_options, load_task

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``info`` subcommand."""
    p = sub.add_parser("info", help="describe a robot and the redundancy of a task")
    add_robot_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _finite_or_none(values: np.ndarray) -> list[float | None]:
    return [float(v) if np.isfinite(v) else None for v in values]


def info_of(robot: Robot, task: FrameTaskMap) -> dict[str, Any]:
    """What ``info`` reports, JSON-ready (limits in x)."""
    return {
        "robot": robot.name,
        "source": robot.source,
        "dof": robot.nx,
        "nq": robot.nq,
        "joints": robot.joint_names,
        "lower_limits": _finite_or_none(robot.lower_limits),
        "upper_limits": _finite_or_none(robot.upper_limits),
        "locked_joints": list(robot.locked_joints),
        "joint_map": "identity" if robot.joint_map.is_identity else robot.joint_map.matrix,
        "frames": robot.frame_names,
        "frame": task.frame,
        "chart": task.chart.name,
        "task_dim": task.m,
        "redundancy": task.redundancy,
    }


def run(args: argparse.Namespace) -> int:
    """Describe a robot: dof, joints, frames, and the redundancy of a task."""
    robot, task = load_task(args)
    info = info_of(robot, task)
    if args.json:
        print(json.dumps(to_jsonable(info)))
        return 0
    print(f"robot      {info['robot']}  ({info['source']})")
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
    print(f"frames     {len(info['frames'])}: " + ", ".join(info["frames"]))
    print(f"task       frame {task.frame!r}, chart {task.chart.name!r}: m = {task.m}")
    print(f"redundancy r = n - m = {robot.nx} - {task.m} = {task.redundancy}"
          + ("  (no redundancy: every method is the plain inverse)" if task.redundancy == 0 else ""))
    return 0
