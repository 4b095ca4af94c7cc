"""``extjac fit``: fit an augmenting map by the variational (Ritz) method and save it.

Where the user does not choose, ``fit`` chooses, and says what and why (on stderr
in text mode, under ``center``, ``half_width`` and ``choices`` in the JSON):

* the region: ``--region``; else D on POLYCRANK; else the box centre ± half-width
  clipped to the joint limits, centred on ``--center`` or the task's regular
  reference configuration (:attr:`~extjac.task_maps.FrameTaskMap.reference`);
* the half-width: ``--half-width``; else :data:`DEFAULT_HALF_WIDTH`, halved up to
  :data:`HALVINGS` times while the box is not regular for any leaf choice;
* the leaf coordinates: ``--leaf``; else the paper's x4 on the paper's task; else
  the choice that stays best conditioned over the region and passes its inspection
  (:func:`~extjac.augmenters.region_check.regular_codistribution`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._io import to_jsonable
from .._progress import stderr_progress
from ..augmenters import MonomialBasis, RegionReport, VariationalFit, fit_variational, inspect_region
from ..augmenters.fit_options import FitOptions
from ..augmenters.monomials import MAX_DEGREE as MONOMIAL_MAX_DEGREE
from ..augmenters.region_check import RegularCodistribution, regular_codistribution
from ..augmenters.ritz import plan_ritz
from ..cluster import open_runner
from ..codistribution import Codistribution, TaskCodistribution
from ..errors import CodistributionError, InvalidValueError, RegionError
from ..leaf_choice import leaf_names
from ..paper import polycrank
from ..quadrature import RULE_NAMES, GradedGaussRule, QuadratureRule, Region, SobolRule, get_rule
from ..robot import Robot
from ..task_maps import RobotTask
from .fit_geometric import check_geometric_options, run_geometric
from .fit_scale import add_scale_options, check_scale_options, print_plan
from .options import add_robot_options, load_task, one_based
from .outputs import Outputs, check_output_files
from .values import integer_option, interval, number, positive_option

__all__ = ["DEFAULT_HALF_WIDTH", "HALVINGS", "MAX_DEFAULT_RULE_POINTS", "MAX_DEGREE", "MAX_POINTS", "FitPlan",
           "plan_fit", "register"]

OMEGA_CHOICES = ("auto", "closed-form", "task")
#: What ``fit`` designs.
DESIGNS = ("variational", "geometric")
#: Half-width (rad) of the default box around the centre.
DEFAULT_HALF_WIDTH = 0.5
#: How many times the default half-width is halved while the box is not regular
#: (0.5 → 0.0625 rad at most).
HALVINGS = 3
#: Largest size of the default (graded Gauss) rule: a tensor rule over the d
#: coordinates ω depends on has 6^d points or more (Eq. 28's: 4.7e6 for d = 5);
#: beyond this the default is a Sobol rule of ``--points`` (default 2^16) points.
MAX_DEFAULT_RULE_POINTS = 1 << 23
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
                   help=f"highest degree of the monomial basis (1 to {MAX_DEGREE}, default 2)")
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
                   help=f"quadrature rule (default {RULE_NAMES[0]}, or sobol where the graded tensor rule would "
                        f"exceed {MAX_DEFAULT_RULE_POINTS} points: many coordinates omega depends on)")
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
    add_scale_options(p)
    p.add_argument("--out", default=None, help="where to save the augmenter (JSON; required unless --plan)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


class FitPlan(NamedTuple):
    """What a fit runs on, as chosen from the options.

    Attributes:
        region: The box D.
        codistribution: ω.
        closed: Whether ω is Eq. 26 in closed form.
        inspection: The region's inspection for ω (None: the fit runs it).
        center: Centre of the default box (None for --region or D).
        half_width: Half-width of the default box (rad; None for --region or D).
        choices: What was chosen and why, JSON-ready (the ``choices`` key).
    """

    region: Region
    codistribution: Codistribution
    closed: bool
    inspection: RegionReport | None
    center: np.ndarray | None
    half_width: float | None
    choices: dict[str, Any]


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


def plan_fit(args: argparse.Namespace, robot: Robot, task: RobotTask) -> FitPlan:
    """The region, ω and its leaf coordinates of a fit, each from its option or chosen.

    Raises:
        InvalidValueError: Bad --region, --center or --omega.
        RegionError, CodistributionError: No regular region or leaf (the default box
            after its halvings, naming the half-widths tried).
    """
    leaf = None if args.leaf is None else _leaf_option(args.leaf, task.redundancy)
    if args.region is not None:
        if len(args.region) != robot.nx:
            raise InvalidValueError(
                f"--region: expected {robot.nx} intervals lo,hi (one per joint coordinate), got {len(args.region)}"
            )
        lo, hi = np.array(args.region, dtype=float).T
        return _plan_on(args, task, Region(lo, hi), leaf, {"region": "--region"}, None, None)
    if polycrank.is_paper_robot(robot) and args.center is None:
        return _plan_on(args, task, polycrank.region_d(), leaf, {"region": "the paper's region D"}, None, None)
    if args.center is None:
        center, why = task.reference, f"the task's reference configuration: {task.reference_choice.reason}"
    else:
        center, why = np.asarray(args.center, dtype=float), "--center"
    if center.shape != (robot.nx,):
        raise InvalidValueError(f"--center: expected {robot.nx} values, got {center.size}")
    choices: dict[str, Any] = {
        "region": "the box centre +- half-width, clipped to the joint limits",
        "center": {"x": center.tolist(), "reason": why},
    }
    given = args.half_width is not None
    half_width = float(args.half_width) if given else DEFAULT_HALF_WIDTH
    tried: list[dict[str, Any]] = []
    if leaf is not None:
        TaskCodistribution(task, leaf=leaf)  # bad leaf coordinates: an error now, not a reason to shrink
    for halving in range(HALVINGS + 1):
        region = Region.around(center, half_width, robot.lower_limits, robot.upper_limits)
        try:
            plan = _plan_on(args, task, region, leaf, choices, center, half_width)
        except (RegionError, CodistributionError) as exc:
            if given or halving == HALVINGS or task.redundancy < 1:
                if not tried:
                    raise
                widths = ", ".join(f"{t['half_width']:g}" for t in tried + [{"half_width": half_width}])
                raise type(exc)(
                    f"{exc} (the default box around the centre was not regular at half-widths {widths} rad; "
                    "give --region, --center, --half-width or --leaf)"
                ) from None
            tried.append({"half_width": half_width, "reason": " ".join(str(exc).split())})
            half_width /= 2
            continue
        if given:
            reason = "--half-width"
        elif tried:
            first = tried[0]["reason"].split(" (other leaf choices tried:")[0]
            reason = (f"the default {DEFAULT_HALF_WIDTH:g} rad halved {len(tried)} time(s): the larger boxes "
                      f"were not regular (at {tried[0]['half_width']:g} rad: {first})")
        else:
            reason = "the default: the box is regular"
        plan.choices["half_width"] = {"value": half_width, "reason": reason, "tried": tried}
        return plan
    raise AssertionError("unreachable")  # pragma: no cover


def _plan_on(
    args: argparse.Namespace,
    task: RobotTask,
    region: Region,
    leaf: tuple[int, ...] | None,
    choices: dict[str, Any],
    center: np.ndarray | None,
    half_width: float | None,
) -> FitPlan:
    """ω and its inspection on one region: Eq. 26 where it applies, else the task's
    ω on --leaf, the paper's x4 on the paper's task, or leaf coordinates chosen."""
    closed = polycrank.paper_codistribution(task, leaf) if args.omega != "task" else None
    if args.omega == "closed-form" and closed is None:
        raise InvalidValueError(
            "--omega closed-form is Eq. 26: POLYCRANK's tool frame with a 6-D task and leaf x4 only")
    out = dict(choices)
    if closed is not None:
        out["leaf"] = {"leaf": [j + 1 for j in closed.leaf], "reason": "the paper's x4 (Eq. 26 in closed form)"}
        return FitPlan(region, closed, True, inspect_region(closed, region), center, half_width, out)
    if leaf is None and polycrank.is_paper_task(task):
        leaf, why = (polycrank.LEAF_COORDINATE,), "the paper's x4"
    else:
        why = "--leaf"
    chosen = regular_codistribution(task, region, leaf)
    codist = chosen.codistribution
    entry: dict[str, Any] = {"leaf": [j + 1 for j in codist.leaf], "reason": why}
    if chosen.choice is not None:
        entry["reason"] = chosen.choice.reason
        if chosen.rejected:
            refused = "; ".join(f"{leaf_names(c)}: {' '.join(m.split())}" for c, m in chosen.rejected)
            entry["reason"] = (f"the best-scored choice(s) failed the region's inspection ({refused}); "
                               f"{leaf_names(codist.leaf)} is the next best: {chosen.choice.reason}")
        entry["choice"] = chosen.choice.to_dict()
    out["leaf"] = entry
    return FitPlan(region, codist, False, chosen.report, center, half_width, out)


def _default_rule(args: argparse.Namespace, plan: FitPlan, rule: QuadratureRule) -> QuadratureRule:
    """The rule of the fit: --rule, else the graded rule unless it is too large for the
    coordinates ω depends on, then Sobol points (recorded in ``plan.choices``)."""
    if args.rule is not None:
        plan.choices["rule"] = {"rule": args.rule, "reason": "--rule"}
        return rule
    report = plan.inspection
    dep = [] if report is None else list(report.dependent)
    sized = rule
    if isinstance(rule, GradedGaussRule) and rule.faces is None and report is not None:
        sized = rule.with_faces(report.graded_faces)  # as the fit will grade it
    size = sized.size(plan.region, dep)
    if size <= MAX_DEFAULT_RULE_POINTS:
        plan.choices["rule"] = {"rule": rule.name, "reason": f"the default: {size} points over {len(dep)} coordinates"}
        return rule
    sobol = SobolRule(1 << 16 if args.points is None else args.points)
    plan.choices["rule"] = {
        "rule": sobol.name,
        "reason": f"the graded rule would have {size:.3g} points over the {len(dep)} coordinates omega depends on "
                  f"(> {MAX_DEFAULT_RULE_POINTS}): {sobol.points} Sobol points instead",
    }
    return sobol




def run(args: argparse.Namespace) -> int:
    """Fit an augmenting map by the variational (Ritz) method and save it.

    On an interruption the message says whether the augmenter was saved.
    """
    check_geometric_options(args)
    check_scale_options(args)
    check_output_files(out=args.out)
    outputs = Outputs("extjac fit", args.out)
    with outputs.interruptible():
        return _run(args, outputs)


def _run(args: argparse.Namespace, outputs: Outputs) -> int:
    robot, task = load_task(args)
    if args.design == "geometric":
        return run_geometric(args, outputs, robot, task, lambda a: plan_fit(a, robot, task))
    args.degree = 2 if args.degree is None else args.degree
    coordinates = None if args.basis_coordinates is None else one_based(args.basis_coordinates, robot.nx,
                                                                         "--basis-coordinates")
    basis = MonomialBasis.full(robot.nx, args.degree, coordinates=coordinates)
    rule = get_rule(RULE_NAMES[0] if args.rule is None else args.rule, args.points)
    plan = plan_fit(args, robot, task)
    rule = _default_rule(args, plan, rule)
    omega = plan.codistribution if plan.inspection is None else RegularCodistribution(plan.codistribution,
                                                                                      plan.inspection)
    options = FitOptions(memory=args.memory, polynomials=args.polynomials)
    if args.plan:
        ritz = plan_ritz(omega, plan.region, basis, rule, options)
        code = print_plan(args, ritz, {"robot": robot.name, "frame": task.frame, "degree": args.degree,
                                       "region": plan.region.to_dict(), "choices": plan.choices,
                                       "excluded_joints": list(robot.excluded_joints)})
        if not args.json:
            _print_choices(plan.choices)
        return code
    with open_runner(args.workers, args.scheduler) as runner:
        fit = fit_variational(task, plan.region, basis, rule, codistribution=omega, options=options,
                              progress=stderr_progress(), runner=runner)
    out_path = Path(args.out)
    fit.augmenter.save(out_path)
    outputs.wrote(args.out)
    summary: dict[str, Any] = {"robot": robot.name, "frame": task.frame, "degree": args.degree, "out": str(out_path),
                               "omega": "Eq. 26 (closed form)" if plan.closed else "from the task Jacobian",
                               "leaf": [j + 1 for j in plan.codistribution.leaf],
                               "excluded_joints": list(robot.excluded_joints)}
    summary.update(fit.to_dict())
    summary["center"] = None if plan.center is None else plan.center.tolist()
    summary["half_width"] = plan.half_width
    summary["choices"] = plan.choices
    if args.json:
        print(json.dumps(to_jsonable(summary)))
        return 0
    paper = plan.closed and args.degree == 2 and args.region is None and args.center is None
    _print_text(robot, task, plan.region, fit, args.degree, polycrank.EQ28_COEFFICIENTS if paper else None)
    print(f"saved      {out_path}")
    _print_choices(plan.choices)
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


def _print_text(robot: Robot, task: RobotTask, region: Region, fit: VariationalFit, degree: int,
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
