"""``extjac fit``: fit an augmenting map by the variational (Ritz) method and save it.

Where the user does not choose, the library chooses
(:func:`~extjac.augmenters.fit_plan.plan_fit`: the region, the half-width, the leaf
coordinates, the rule), and ``fit`` says what and why (on stderr in text mode, under
``center``, ``half_width`` and ``choices`` in the JSON).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from .._io import to_jsonable
from .._progress import stderr_progress
from ..augmenters import MonomialBasis, VariationalFit, fit_variational
from ..augmenters.fit_options import FitOptions
from ..augmenters.fit_plan import (
    DEFAULT_DEGREE,
    DEFAULT_HALF_WIDTH,
    DEFAULT_SOBOL_POINTS,
    DESIGNS,
    HALVINGS,
    MAX_DEFAULT_RULE_POINTS,
    OMEGA_CHOICES,
    FitPlan,
    PlanOptions,
    plan_fit,
)
from ..augmenters.monomials import MAX_DEGREE as MONOMIAL_MAX_DEGREE
from ..augmenters.ritz import plan_ritz
from ..cluster import open_runner
from ..errors import InvalidValueError
from ..quadrature import RULE_NAMES, Region
from ..robot import Robot
from ..task_maps import RobotTask
from .fit_geometric import check_geometric_options, run_geometric
from .fit_loop import check_loop_options, run_for_loop
from .fit_scale import add_scale_options, check_scale_options, print_plan
from .options import add_robot_options, load_task, one_based, option_name
from .outputs import Outputs, check_output_files
from .path_options import add_path_options
from .values import integer_option, interval, number, positive_option

__all__ = ["MAX_DEGREE", "MAX_POINTS", "plan_options", "register"]

#: The largest ``--degree`` (the basis's own limit; its size is bounded by
#: :data:`~extjac.augmenters.monomials.MAX_BASIS_SIZE` for the coordinates it is over).
MAX_DEGREE = MONOMIAL_MAX_DEGREE
#: The largest ``--points`` (Sobol points, or the Gauss rule's size).
MAX_POINTS = MAX_DEFAULT_RULE_POINTS


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``fit`` subcommand."""
    p = sub.add_parser("fit", help="fit an augmenting map by the variational (Ritz) method, or design a geometric one")
    add_robot_options(p)
    p.add_argument("--design", choices=DESIGNS, default=DESIGNS[0],
                   help="variational (a polynomial by the Ritz method, default) or geometric (a foliation and its "
                        "characteristics)")
    p.add_argument("--degree", type=integer_option("degree", 1, MAX_DEGREE), default=None,
                   help=f"highest degree of the monomial basis (1 to {MAX_DEGREE}, default {DEFAULT_DEGREE})")
    p.add_argument("--basis-coordinates", type=integer_option("basis_coordinates"), nargs="+", default=None,
                   metavar="J",
                   help="1-based coordinates the monomials use (default all)")
    p.add_argument("--region", type=interval, nargs="+", default=None, metavar="LO,HI",
                   help="the box of joint space, one lo,hi per coordinate (default: D for polycrank)")
    p.add_argument("--center", type=number, nargs="+", default=None, metavar="X",
                   help="centre of the default box (default: the task's regular reference configuration)")
    p.add_argument("--half-width", type=positive_option("half_width"), default=None,
                   help=f"half-width of the default box (rad; default {DEFAULT_HALF_WIDTH:g}, halved up to "
                        f"{HALVINGS} times while the box is not regular)")
    p.add_argument("--rule", choices=RULE_NAMES, default=None,
                   help=f"quadrature rule (default {RULE_NAMES[0]}, or {DEFAULT_SOBOL_POINTS} sobol points where the "
                        f"graded tensor rule would exceed {MAX_DEFAULT_RULE_POINTS} points: many coordinates omega "
                        "depends on)")
    p.add_argument("--points", type=integer_option("points", 2, MAX_POINTS), default=None,
                   help=f"points of the sobol rule (or gauss size; 2 to {MAX_POINTS})")
    p.add_argument("--leaf", type=integer_option("leaf"), nargs="+", default=None, metavar="J",
                   help="1-based leaf coordinates normalising omega (default: x4 for polycrank, else automatic)")
    p.add_argument("--omega", choices=OMEGA_CHOICES, default=OMEGA_CHOICES[0],
                   help="omega from Eq. 26 (polycrank) or from the task Jacobian (default auto)")
    p.add_argument("--zero-leaf", type=number, nargs="+", default=None, metavar="C",
                   help="geometric: a point of the zero-leaf, the homotopy's centre (default: the paper's for "
                        "polycrank, else the region's centre)")
    p.add_argument("--optimize", action="store_true",
                   help="geometric: move the zero-leaf to minimise E(h) over the region (L-BFGS-B)")
    p.add_argument("--optimize-direction", action="store_true",
                   help="geometric: also tilt the leaves (implies --optimize)")
    p.add_argument("--starts", type=integer_option("starts", 1, 100), default=None,
                   help="geometric: optimisation starts, the design and seeded random zero-leaves (default 1)")
    p.add_argument("--seed", type=integer_option("seed", 0), default=0,
                   help="geometric: seed of the extra starts (default 0)")
    add_path_options(p, default=None)
    add_scale_options(p)
    p.add_argument("--out", default=None, help="where to save the augmenter (JSON; required unless --plan)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _leaf_option(values: list[int], redundancy: int) -> tuple[int, ...]:
    """--leaf (1-based, each in 1..n already) as 0-based leaf coordinates: as many as the
    redundancy and distinct, said in the option's own 1-based terms.

    Raises:
        InvalidValueError: A count other than the redundancy, or a repeated coordinate.
    """
    if len(values) != redundancy or len(set(values)) != len(values):
        raise InvalidValueError(
            f"--leaf needs {redundancy} distinct leaf coordinate(s) (the redundancy of the task, 1-based), "
            f"got {' '.join(str(j) for j in values)}"
        )
    return tuple(j - 1 for j in values)


def plan_options(args: argparse.Namespace, robot: Robot, task: RobotTask) -> PlanOptions:
    """The :class:`~extjac.augmenters.fit_plan.PlanOptions` of the fit's options, each
    checked against the robot in the option's own terms.

    Raises:
        InvalidValueError: Bad --region, --center or --leaf.
    """
    region = None
    if args.region is not None:
        if len(args.region) != robot.nx:
            raise InvalidValueError(
                f"--region: expected {robot.nx} intervals lo,hi (one per joint coordinate), got {len(args.region)}"
            )
        lo, hi = np.array(args.region, dtype=float).T
        region = Region(lo, hi)
    if args.center is not None and len(args.center) != robot.nx:
        raise InvalidValueError(f"--center: expected {robot.nx} values, got {len(args.center)}")
    return PlanOptions(
        region=region,
        center=None if args.center is None else tuple(args.center),
        half_width=args.half_width,
        leaf=None if args.leaf is None else _leaf_option(args.leaf, task.redundancy),
        omega=args.omega,
        rule=getattr(args, "rule", None),
        points=getattr(args, "points", None),
        degree=getattr(args, "degree", None),
        design=args.design,
    )


def run(args: argparse.Namespace) -> int:
    """Fit an augmenting map by the variational (Ritz) method and save it.

    On an interruption the message says whether the augmenter was saved.
    """
    check_geometric_options(args)
    check_scale_options(args)
    check_loop_options(args)
    check_output_files(out=args.out)
    outputs = Outputs("extjac fit", args.out)
    with outputs.interruptible():
        return _run(args, outputs)


def _run(args: argparse.Namespace, outputs: Outputs) -> int:
    robot, task = load_task(args)
    options = plan_options(args, robot, task)
    if args.path is not None:
        return run_for_loop(args, outputs, robot, task, options)
    if args.design == "geometric":
        return run_geometric(args, outputs, robot, task, options)
    coordinates = None if args.basis_coordinates is None else one_based(args.basis_coordinates, robot.nx,
                                                                         "--basis-coordinates")
    plan = plan_fit(task, options)
    assert plan.rule is not None and plan.degree is not None  # a variational plan
    basis = MonomialBasis.full(robot.nx, plan.degree, coordinates=coordinates)
    choices = plan.choices(option_name)
    omega = plan.fit_codistribution
    settings = FitOptions(memory=args.memory, polynomials=args.polynomials)
    if args.plan:
        ritz = plan_ritz(omega, plan.region, basis, plan.rule, settings)
        code = print_plan(args, ritz, {"robot": robot.name, "frame": task.frame, "degree": plan.degree,
                                       "region": plan.region.to_dict(), "choices": choices,
                                       "excluded_joints": list(robot.excluded_joints)})
        if not args.json:
            _print_choices(choices)
        return code
    with open_runner(args.workers, args.scheduler) as runner:
        fit = fit_variational(task, plan.region, basis, plan.rule, codistribution=omega, options=settings,
                              progress=stderr_progress(), runner=runner)
    out_path = Path(args.out)
    fit.augmenter.save(out_path)
    outputs.wrote(args.out)
    summary: dict[str, Any] = {"robot": robot.name, "frame": task.frame, "degree": plan.degree, "out": str(out_path),
                               "omega": plan.omega_name, "leaf": [j + 1 for j in plan.codistribution.leaf],
                               "excluded_joints": list(robot.excluded_joints)}
    summary.update(fit.to_dict())
    summary["center"] = None if plan.center is None else plan.center.tolist()
    summary["half_width"] = plan.half_width
    summary["choices"] = choices
    if args.json:
        print(json.dumps(to_jsonable(summary)))
        return 0
    _print_text(robot, task, plan, fit)
    print(f"saved      {out_path}")
    _print_choices(choices)
    return 0


def _print_choices(choices: dict[str, Any]) -> None:
    """What the fit chose and why, on stderr (one line each)."""
    lines = [f"region      {choices['region']}"]
    if "center" in choices:
        lines.append(f"centre      {np.round(choices['center']['x'], 4).tolist()}: {choices['center']['reason']}")
    if "half_width" in choices:
        lines.append(f"half-width  {choices['half_width']['value']:g} rad: {choices['half_width']['reason']}")
    lines.append(f"leaf        {', '.join(f'x{j}' for j in choices['leaf']['leaf'])}: {choices['leaf']['reason']}")
    if "rule" in choices:
        lines.append(f"rule        {choices['rule']['rule']}: {choices['rule']['reason']}")
    for line in lines:
        print(f"extjac fit: {line}", file=sys.stderr)


def _print_text(robot: Robot, task: RobotTask, plan: FitPlan, fit: VariationalFit) -> None:
    """The fit, and beside its coefficients the published ones where the plan is the published fit."""
    published = plan.published
    print(f"fitted {len(fit.augmenter.basis)} monomials of degree <= {plan.degree} for robot {robot.name!r}, "
          f"frame {task.frame!r}")
    print(f"region     {plan.region}")
    print(f"rule       {fit.system.rule}, {fit.system.n_points} points, {fit.wall_time:.2f} s")
    print(f"E(h)       {fit.error:.6g}  (relative to the integral of |omega|^2: {fit.relative_error:.6g})")
    print(f"cond(M)    {fit.condition:.3g}")
    label = "" if published is None else f" {published.fit_label:>12s} {'rel. diff':>10s}"
    print(f"{'monomial':>10s} {'coefficient':>14s}" + label)
    for name, value in fit.augmenter.coefficients_by_name().items():
        if isinstance(value, list):
            print(f"{name:>10s} " + " ".join(f"{v:14.6g}" for v in value))
            continue
        line = f"{name:>10s} {value:14.6g}"
        if published is not None:
            ref = published.fit_coefficients.get(name)
            line += f" {ref:12.6g} {value / ref - 1:10.2e}" if ref else f" {0:12g} {'':>10s}"
        print(line)
