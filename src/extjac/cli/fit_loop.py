"""``extjac fit --path``: a design fitted for the loop ``repeat`` will run.

The path options are ``repeat``'s (:mod:`~extjac.cli.path_options`); the library fits
over the neighbourhood of the loop's joint trajectory and checks the design along the
loop before it is saved (:func:`~extjac.loop_fit.fit_for_loop`), and the file records
the loop.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from .._io import to_jsonable
from ..augmenters.fit_plan import PlanOptions
from ..errors import InvalidValueError
from ..loop_fit import fit_for_loop
from ..robot import Robot
from ..task_maps import RobotTask
from .options import default_start
from .outputs import Outputs
from .path_options import check_path_options, choose_default_loop, loop_record, path_of

__all__ = ["check_loop_options", "run_for_loop"]


def check_loop_options(args: argparse.Namespace) -> None:
    """Refuse, before any work, options --path does not go with (or path options without it).

    Raises:
        InvalidValueError: --region, --center or --half-width, or a geometric design, with
            --path; a path option without --path.
    """
    given = [o for o, v in (("--radius", args.radius), ("--normal", args.normal), ("--waypoints", args.waypoints),
                            ("--csv", args.csv), ("--x0", args.x0)) if v is not None]
    if args.path is None:
        if given:
            raise InvalidValueError(f"{given[0]} shapes the loop of --path: add --path circle (or figure8, "
                                    f"polygon, csv), or leave {given[0]} out")
        return
    box = [o for o, v in (("--region", args.region), ("--center", args.center), ("--half-width", args.half_width))
           if v is not None]
    if box:
        raise InvalidValueError(f"{box[0]} gives the fit's box, but --path fits around the loop's joint trajectory: "
                                f"leave one of them out")
    if args.design != "variational":
        raise InvalidValueError("--path fits a variational design for the loop: leave --design geometric out")
    check_path_options(args)


def run_for_loop(args: argparse.Namespace, outputs: Outputs, robot: Robot, task: RobotTask,
                 options: PlanOptions) -> int:
    """Fit for the loop of the path options, save, and report."""
    x0 = default_start(robot, task) if args.x0 is None else np.asarray(args.x0, dtype=float)
    choose_default_loop(args, task, x0, None)
    path = path_of(args, task, x0)
    loop = loop_record(args, x0)
    fit = fit_for_loop(task, x0, path, loop, options)
    out_path = Path(args.out)
    fit.augmenter.save(out_path)
    outputs.wrote(args.out)
    summary: dict[str, Any] = {"robot": robot.name, "frame": task.frame, "out": str(out_path), "loop": loop}
    summary.update(fit.to_dict())
    if args.json:
        print(json.dumps(to_jsonable(summary)))
        return 0
    print(f"fitted {len(fit.augmenter.basis)} monomials for robot {robot.name!r}, frame {task.frame!r}, around "
          f"the joint trajectory of the {args.path} loop; checked along it: it completes the loop and comes back")
    print(f"region     {fit.system.region}")
    print(f"E(h)       {fit.error:.6g}  (relative to the integral of |omega|^2: {fit.relative_error:.6g})")
    print(f"saved      {out_path}")
    print("extjac fit: the file records the loop; repeat warns when it runs another", file=sys.stderr)
    return 0
