"""``extjac fit --design geometric``: a geometric design, its foliation optionally optimised, saved.

The design is the differential-geometric one (leaves along the leaf coordinates ω is
normalised on, a zero-leaf through ``--zero-leaf``); ``--optimize`` moves the zero-leaf
to minimise E(h) over the region, ``--optimize-direction`` also tilts the leaves
(:func:`~extjac.augmenters.foliation_design.optimise_foliation`). The file it writes is a
method like any augmenter file (``solve``, ``repeat``, ``animate --method FILE``).

The region is the fit's plan (:func:`~extjac.augmenters.fit_plan.plan_fit`; on POLYCRANK's
task the middle half of D: over the whole of D, E(h) is dominated by ω's growth near the
singular faces, which no smooth h follows); a default box is halved further while the
design's E(h) is not resolved there.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from .._io import to_jsonable
from ..augmenters.base import DesignInfo
from ..augmenters.fit_plan import Decision, FitPlan, PlanOptions, plan_fit
from ..augmenters.foliation_design import (
    FoliationDesign,
    FoliationError,
    foliation_parameters,
    optimise_foliation,
    resolution_status,
    resolved_error,
)
from ..augmenters.geometric import GeometricAugmenter
from ..augmenters.geometric_file import save_design
from ..codistribution import Codistribution
from ..errors import InvalidValueError
from ..known_tasks import known_task_of
from ..quadrature import Region
from ..robot import Robot
from ..task_maps import RobotTask
from .codes import EXIT_INCOMPLETE
from .options import option_name
from .outputs import Outputs

__all__ = ["check_geometric_options", "run_geometric"]

#: Gauss nodes per coordinate ω depends on, for E(h) of a geometric design.
ORDER = 4
#: How many times the default box is halved while the design's E(h) is not resolved (as the fit's regularity).
HALVINGS = 3


def check_geometric_options(args: argparse.Namespace) -> None:
    """Refuse the variational fit's options with ``--design geometric`` and the
    geometric ones without it, before any work.

    Raises:
        InvalidValueError: Naming the option and the design it belongs to.
    """
    geometric = args.design == "geometric"
    for name in ("rule", "points", "basis_coordinates", "degree"):
        if geometric and getattr(args, name) is not None:
            raise InvalidValueError(f"--{name.replace('_', '-')} is an option of the variational fit; "
                                    "--design geometric has no basis and no fitting rule")
    for name in ("zero_leaf", "starts"):
        if not geometric and getattr(args, name) is not None:
            raise InvalidValueError(f"--{name.replace('_', '-')} needs --design geometric")
    for flag in ("optimize", "optimize_direction"):
        if not geometric and getattr(args, flag):
            raise InvalidValueError(f"--{flag.replace('_', '-')} needs --design geometric")
    if args.starts is not None and not (args.optimize or args.optimize_direction):
        raise InvalidValueError("--starts needs --optimize or --optimize-direction (it counts optimisation starts)")


def run_geometric(args: argparse.Namespace, outputs: Outputs, robot: Robot, task: RobotTask,
                  options: PlanOptions) -> int:
    """Build (and optimise) the design over the planned region, save it, report E(h).

    ``options``: the fit's choices (:func:`~extjac.augmenters.fit_plan.plan_fit` plans on them).
    """
    design, plan, checked = _planned_design(args, robot, task, options)
    region, choices = plan.region, plan.choices(option_name)
    free = ("zero_leaf", "direction") if args.optimize_direction else ("zero_leaf",)
    result: FoliationDesign | None = None
    if args.optimize or args.optimize_direction:
        result = optimise_foliation(design, region, free=free, order=ORDER, starts=args.starts or 1, seed=args.seed)
        design = result.augmenter
    summary: dict[str, Any] = {
        "design": "geometric", "robot": robot.name, "frame": task.frame, "out": args.out,
        "omega": plan.omega_name, "region": region.to_dict(),
        "foliation": foliation_parameters(design), "choices": choices,
        "excluded_joints": list(robot.excluded_joints),
    }
    if result is None:
        error, quadrature = checked or resolved_error(design, region, ORDER)
        summary["error"] = error.to_dict() | {"quadrature_error": quadrature}
        status, reason = resolution_status(quadrature, ORDER)
    else:
        summary["optimisation"] = result.to_dict()
        status, reason = result.status, result.reason
    summary["status"], summary["reason"] = status.value, reason
    save_design(design, Path(args.out), {"region": region.to_dict(), **{k: summary[k] for k in summary
                                                                       if k in ("error", "optimisation", "status")}})
    outputs.wrote(args.out)
    if args.json:
        print(json.dumps(to_jsonable(summary)))
    else:
        _print_text(summary, result)
    if not status.success:
        print(f"extjac fit: {status.value}: {reason}", file=sys.stderr)
        return EXIT_INCOMPLETE
    return 0


def _planned_design(
    args: argparse.Namespace, robot: Robot, task: RobotTask, options: PlanOptions
) -> tuple[GeometricAugmenter, FitPlan, tuple[FoliationError, float] | None]:
    """The starting design and its plan: a given or known region as planned; else the
    planned box, whose default half-width is halved (up to HALVINGS times) while the
    quadrature does not resolve the design's E(h) there. Last, the design's E(h) and its
    change (:func:`~extjac.augmenters.foliation_design.resolved_error`) where the halving
    computed them, else None."""
    p = plan_fit(task, options)
    tried: list[str] = []
    checked = None
    for _ in range(HALVINGS + 1):
        design = _design(args, robot, task, p.codistribution, p.region)
        if options.region is not None or options.half_width is not None or p.half_width is None:
            return design, p, None
        checked = resolved_error(design, p.region, ORDER)
        quadrature = checked[1]
        if resolution_status(quadrature, ORDER)[0].success or len(tried) == HALVINGS:
            break
        tried.append(f"{p.half_width:g} rad (a finer rule or twice the RK4 steps changes E by "
                     f"{100 * quadrature:.3g} %)")
        p = plan_fit(task, replace(options, half_width=p.half_width / 2))
    if tried:
        p = replace(p, half_width_why=Decision(False, f"halved {len(tried)} time(s): the geometric design's E(h) "
                                                      f"was not resolved on the larger boxes ({'; '.join(tried)})"))
    return design, p, checked


def _design(args: argparse.Namespace, robot: Robot, task: RobotTask, codistribution: Codistribution,
            region: Region) -> GeometricAugmenter:
    return GeometricAugmenter(codistribution, _zero_leaf(args, robot, task, region), info=DesignInfo.of_task(task))


def _zero_leaf(args: argparse.Namespace, robot: Robot, task: RobotTask, region: Region) -> np.ndarray:
    """--zero-leaf, else a known task's (the paper's on its task), else the region's centre."""
    if args.zero_leaf is not None:
        if len(args.zero_leaf) != robot.nx:
            raise InvalidValueError(f"--zero-leaf: expected {robot.nx} values, got {len(args.zero_leaf)}")
        return np.asarray(args.zero_leaf, dtype=float)
    known = known_task_of(task)
    return region.center if known is None else np.array(known.zero_leaf)


def _print_text(summary: dict[str, Any], result: FoliationDesign | None) -> None:
    fol = summary["foliation"]
    leaves = (f"leaf {', '.join(f'x{j}' for j in fol['leaf'])}" if "leaf" in fol
              else f"direction {np.round(fol['direction'], 4).tolist()}")
    print(f"geometric design for robot {summary['robot']!r}, frame {summary['frame']!r}: {leaves}")
    print(f"zero-leaf  {np.round(fol['zero_leaf'], 4).tolist()}")
    if result is None:
        e = summary["error"]
        print(f"E(h)       {e['error']:.6g} on {e['points']} Gauss nodes (relative {e['relative_error']:.4g}; "
              f"distribution error {e['distribution_error']:.4g}); quadrature |E / E(finer rule) - 1| = "
              f"{e['quadrature_error']:.1e}")
    else:
        b, a = result.before, result.after
        print(f"E(h)       {b.error:.6g} -> {a.error:.6g} ({result.ratio:.3f}x) on {b.points} Gauss nodes; "
              f"distribution error {b.distribution_error:.4g} -> {a.distribution_error:.4g}")
        q = result.quadrature_error
        print(f"quadrature |E / E(finer rule) - 1| = {q['before']:.1e} (start), {q['after']:.1e} (optimum); "
              f"L-BFGS-B, {result.optimiser['evaluations']} evaluations, {result.wall_time:.1f} s")
    print(f"saved      {summary['out']}")
    choices = summary["choices"]
    print(f"extjac fit: region      {choices['region']}", file=sys.stderr)
    if "half_width" in choices:
        print(f"extjac fit: half-width  {choices['half_width']['value']:g} rad: {choices['half_width']['reason']}",
              file=sys.stderr)
