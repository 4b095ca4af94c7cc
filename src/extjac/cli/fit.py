"""``extjac fit``: fit an augmenting map by the variational (Ritz) method and save it."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from .._io import to_jsonable
from .._progress import stderr_progress
from ..augmenters import MonomialBasis, VariationalFit, fit_variational
from ..codistribution import Codistribution, TaskCodistribution
from ..errors import Interrupted, InvalidValueError
from ..paper import polycrank
from ..quadrature import RULE_NAMES, Region, get_rule
from ..robot import Robot
from ..task_maps import FrameTaskMap
from .options import add_robot_options, check_output_files, interval, load_task, number, one_based

__all__ = ["register"]

OMEGA_CHOICES = ("auto", "closed-form", "task")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``fit`` subcommand."""
    p = sub.add_parser("fit", help="fit an augmenting map by the variational (Ritz) method")
    add_robot_options(p)
    p.add_argument("--degree", type=int, default=2, help="highest degree of the monomial basis (default 2)")
    p.add_argument("--basis-coordinates", type=int, nargs="+", default=None, metavar="J",
                   help="1-based coordinates the monomials use (default all)")
    p.add_argument("--region", type=interval, nargs="+", default=None, metavar="LO,HI",
                   help="the box of joint space, one lo,hi per coordinate (default: D for polycrank)")
    p.add_argument("--center", type=number, nargs="+", default=None, metavar="X",
                   help="centre of the default box (default: the robot's reference configuration)")
    p.add_argument("--half-width", type=number, default=0.5, help="half-width of the default box (rad, default 0.5)")
    p.add_argument("--rule", choices=RULE_NAMES, default=RULE_NAMES[0], help="quadrature rule")
    p.add_argument("--points", type=int, default=None, help="points of the sobol rule (or gauss size)")
    p.add_argument("--leaf", type=int, nargs="+", default=None, metavar="J",
                   help="1-based leaf coordinates normalising omega (default: x4 for polycrank, else automatic)")
    p.add_argument("--omega", choices=OMEGA_CHOICES, default=OMEGA_CHOICES[0],
                   help="omega from Eq. 26 (polycrank) or from the task Jacobian (default auto)")
    p.add_argument("--out", required=True, help="where to save the augmenter (JSON)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def fit_region(args: argparse.Namespace, robot: Robot) -> Region:
    """The region of a fit: --region, or D on POLYCRANK (its region is stated in the
    robot's coordinates), or a box around a configuration within the joint limits."""
    if args.region is not None:
        if len(args.region) != robot.nx:
            raise InvalidValueError(
                f"--region: expected {robot.nx} intervals lo,hi (one per joint coordinate), got {len(args.region)}"
            )
        lo, hi = np.array(args.region, dtype=float).T
        return Region(lo, hi)
    if polycrank.is_paper_robot(robot) and args.center is None:
        return polycrank.region_d()
    center = robot.x_reference if args.center is None else np.asarray(args.center, dtype=float)
    if center.shape != (robot.nx,):
        raise InvalidValueError(f"--center: expected {robot.nx} values, got {center.size}")
    return Region.around(center, args.half_width, robot.lower_limits, robot.upper_limits)


def codistribution_of(args: argparse.Namespace, task: FrameTaskMap) -> tuple[Codistribution, bool]:
    """ω for the fit, and whether it is Eq. 26 in closed form."""
    leaf = None if args.leaf is None else tuple(j - 1 for j in args.leaf)  # the codistribution checks them
    closed = polycrank.paper_codistribution(task, leaf) if args.omega != "task" else None
    if args.omega == "closed-form" and closed is None:
        raise InvalidValueError(
            "--omega closed-form is Eq. 26: POLYCRANK's tool frame with a 6-D task and leaf x4 only")
    if closed is not None:
        return closed, True
    return TaskCodistribution(task, leaf=leaf), False


def run(args: argparse.Namespace) -> int:
    """Fit an augmenting map by the variational (Ritz) method and save it."""
    out_path = Path(args.out)
    check_output_files(out=args.out)
    robot, task = load_task(args)
    region = fit_region(args, robot)
    if args.degree < 1:
        raise InvalidValueError(f"--degree must be at least 1, got {args.degree}")
    coordinates = None if args.basis_coordinates is None else one_based(args.basis_coordinates, robot.nx,
                                                                         "--basis-coordinates")
    basis = MonomialBasis.full(robot.nx, args.degree, coordinates=coordinates)
    codist, closed = codistribution_of(args, task)
    rule = get_rule(args.rule, args.points)
    try:
        fit = fit_variational(task, region, basis, rule, codistribution=codist, progress=stderr_progress())
    except KeyboardInterrupt:
        raise Interrupted("extjac fit", not_written=[str(out_path)]) from None
    fit.augmenter.save(out_path)
    summary: dict[str, Any] = {"robot": robot.name, "frame": task.frame, "degree": args.degree, "out": str(out_path),
                               "omega": "Eq. 26 (closed form)" if closed else "from the task Jacobian",
                               "leaf": [j + 1 for j in codist.leaf]}
    summary.update(fit.to_dict())
    if args.json:
        print(json.dumps(to_jsonable(summary)))
        return 0
    paper = closed and args.degree == 2 and args.region is None and args.center is None
    _print_text(robot, task, region, fit, args.degree, polycrank.EQ28_COEFFICIENTS if paper else None)
    print(f"saved      {out_path}")
    return 0


def _print_text(robot: Robot, task: FrameTaskMap, region: Region, fit: VariationalFit, degree: int,
                paper: dict[str, float] | None) -> None:
    print(f"fitted {len(fit.augmenter.basis)} monomials of degree <= {degree} for robot {robot.name!r}, "
          f"frame {task.frame!r}")
    print(f"region     {region}")
    print(f"rule       {fit.system.rule}, {fit.system.n_points} points, {fit.wall_time:.2f} s")
    print(f"E(h)       {fit.error:.6g}  (relative to the integral of |omega|^2: {fit.relative_error:.6g})")
    print(f"cond(M)    {fit.condition:.3g}")
    print(f"{'monomial':>10s} {'coefficient':>14s}" + (f" {'Eq. 28':>12s} {'rel. diff':>10s}" if paper else ""))
    for name, value in fit.augmenter.coefficients_by_name().items():
        if isinstance(value, list):
            print(f"{name:>10s} " + " ".join(f"{v:14.6g}" for v in value))
            continue
        line = f"{name:>10s} {value:14.6g}"
        if paper:
            ref = paper.get(name)
            line += f" {ref:12.6g} {value / ref - 1:10.2e}" if ref else f" {0:12g} {'':>10s}"
        print(line)
