r"""``extjac fk``: the task point k(x) of a configuration, what ``--target`` takes.

.. math::  k(x) = (p(q(x)),\ \mathrm{angles}(R(q(x))))

with p the frame's position (m) in the world, R its orientation and the angles those
of the chart (rad); q(x) through the robot's joint map. Without ``--x`` the robot's
reference configuration is used.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from .._io import to_jsonable
from ..errors import InvalidValueError
from .info import frame_is_fixed, load_robot_and_task
from .options import add_robot_options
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
        frame = robot.default_frame if args.frame is None else args.frame
        if tips and frame_is_fixed(robot, frame):
            error = f"{error}; suggested tip frames: {', '.join(tips)} (e.g. --frame {tips[0]})"
        raise InvalidValueError(str(error))
    given = args.x is not None
    x = np.asarray(args.x, dtype=float) if given else robot.x_reference
    k = task.value(x)  # ShapeError: "x: expected n values, got ..."
    out: dict[str, Any] = {
        "robot": robot.name,
        "frame": task.frame,
        "chart": task.chart.name,
        "n": task.n,
        "m": task.m,
        "x": x,
        "x_is_reference": not given,
        "position": k[:3],
        "angles": k[3:],
        "target": k,
    }
    if args.json:
        print(json.dumps(to_jsonable(out)))
        return 0
    where = "the reference configuration" if not given else "given"
    print(f"robot     {robot.name}, frame {task.frame!r}, chart {task.chart.name!r} (m = {task.m})")
    print(f"x         {_numbers(x)}  ({where}, rad)")
    print(f"position  {_numbers(k[:3])}  (m)")
    if task.m > 3:
        print(f"angles    {_numbers(k[3:])}  ({task.chart.name}, rad)")
    print(f"--target  {_numbers(k)}")
    return 0


def _numbers(values: np.ndarray) -> str:
    """Numbers to 10 significant digits, space-separated (pasteable on the command line)."""
    return " ".join(f"{float(v) + 0.0:.10g}" for v in values)  # + 0.0: no "-0"
