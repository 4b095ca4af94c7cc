r"""``extjac fk``: the task point k(x) of a configuration, what ``--target`` takes.

.. math::  k(x) = (p(q(x)),\ \mathrm{angles}(R(q(x))))

with p the frame's position (m) in the world, R its orientation and the angles those
of the chart (rad); q(x) through the robot's joint map. Without ``--x`` the robot's
reference configuration is used. With several ``--frame`` k stacks each frame's block
(position, then angles), and ``position``/``angles`` list them a frame at a time.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from .._io import to_jsonable
from ..errors import InvalidValueError
from ..task_maps import MultiFrameTaskMap, RobotTask
from .info import frame_is_fixed, load_robot_and_task
from .options import add_robot_options, task_frames
from .robots import tip_frames
from .values import number

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``fk`` subcommand."""
    p = sub.add_parser(
        "fk",
        help="print the task point k(x) of a configuration (what --target takes)",
        description="Forward kinematics: the task point k(x) of a configuration, position (m) then the chart's "
                    "angles (rad), ready to paste after --target.",
    )
    add_robot_options(p)
    p.add_argument("--x", type=number, nargs="+", default=None, metavar="X",
                   help="the configuration x (rad, or m for prismatic joints; default: the robot's reference)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print k(x): the frame's position (m) and the chart's angles (rad)."""
    robot, task, error = load_robot_and_task(args)
    if task is None:
        tips = tip_frames(robot)
        if tips and any(frame_is_fixed(robot, f) for f in task_frames(args, robot)):
            error = f"{error}; suggested tip frames: {', '.join(tips)} (e.g. --frame {tips[0]})"
        raise InvalidValueError(str(error))
    given = args.x is not None
    x = np.asarray(args.x, dtype=float) if given else robot.x_reference
    k = task.value(x)  # ShapeError: "x: expected n values, got ..."
    blocks = [k[s] for s in _blocks(task)]
    out: dict[str, Any] = {
        "robot": robot.name,
        "frame": task.frame,
        "chart": task.chart.name,
        "n": task.n,
        "m": task.m,
        "x": x,
        "x_is_reference": not given,
        "position": k[:3] if len(blocks) == 1 else [b[:3] for b in blocks],
        "angles": k[3:] if len(blocks) == 1 else [b[3:] for b in blocks],
        "target": k,
        "excluded_joints": list(robot.excluded_joints),
    }
    if isinstance(task, MultiFrameTaskMap):
        out["frames"] = list(task.frames)
    if args.json:
        print(json.dumps(to_jsonable(out)))
        return 0
    where = "the reference configuration" if not given else "given"
    print(f"robot     {robot.name}, frame {task.frame!r}, chart {task.chart.name!r} (m = {task.m})")
    print(f"x         {_numbers(x)}  ({where}, rad)")
    names = task.frames if isinstance(task, MultiFrameTaskMap) else ("",)
    for name, block in zip(names, blocks, strict=True):
        label = f", {name}" if name else ""
        print(f"position  {_numbers(block[:3])}  (m{label})")
        if block.size > 3:
            print(f"angles    {_numbers(block[3:])}  ({task.chart.name}, rad{label})")
    print(f"--target  {_numbers(k)}")
    return 0


def _blocks(task: RobotTask) -> list[slice]:
    """Each frame's entries of k: one block for a one-frame task."""
    return list(task.blocks) if isinstance(task, MultiFrameTaskMap) else [slice(0, task.m)]


def _numbers(values: np.ndarray) -> str:
    """Numbers to 10 significant digits, space-separated (pasteable on the command line)."""
    return " ".join(f"{float(v) + 0.0:.10g}" for v in values)  # + 0.0: no "-0"
