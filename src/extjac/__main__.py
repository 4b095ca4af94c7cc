"""The ``extjac`` command line.

Each subcommand is a function ``cmd_NAME(args) -> int`` registered in
:func:`get_parser`; :func:`main` runs one and turns every :class:`ExtjacError` into
one line on stderr and exit code 2 (argparse does the same for malformed options).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

import numpy as np

from .errors import ExtjacError

__all__ = ["get_parser", "main"]


def _add_robot_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--robot",
        default="polycrank",
        metavar="SPEC",
        help="'polycrank', an example-robot-data name (panda, ur5, ...) or a URDF path (default: polycrank)",
    )
    parser.add_argument("--frame", default=None, help="task frame (default: 'tool' or the model's last frame)")
    parser.add_argument(
        "--chart",
        default="zxz",
        help="orientation chart: position, zxz (the paper's), or another intrinsic Euler sequence",
    )
    parser.add_argument(
        "--lock",
        nargs="+",
        default=(),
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


def _load_task_map(args):
    from .robot import load_robot
    from .task_maps import FrameTaskMap

    robot = load_robot(args.robot, lock_joints=args.lock, package_dirs=args.package_dir)
    return robot, FrameTaskMap(robot, args.frame, args.chart)


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    return value


def _finite_or_none(values: np.ndarray) -> list:
    return [float(v) if np.isfinite(v) else None for v in values]


def cmd_info(args) -> int:
    """Describe a robot: dof, joints, frames, and the redundancy of a task."""
    robot, task = _load_task_map(args)
    info = {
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
    if args.json:
        print(json.dumps(_jsonable(info)))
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
    print(f"redundancy r = n - m = {robot.nx} - {task.m} = {task.redundancy}")
    return 0


def get_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``extjac`` command."""
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="extjac",
        description="Repeatable inverse kinematics: extended Jacobian algorithms that approximate the pseudo-inverse.",
    )
    parser.add_argument("--version", action="version", version=f"extjac {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("info", help="describe a robot and the redundancy of a task")
    _add_robot_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_info)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 success, 2 bad input)."""
    parser = get_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ExtjacError as exc:
        message = " ".join(str(exc).split())
        print(f"extjac: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
