"""``extjac fit --design geometric``: a geometric design, its foliation optionally optimised, saved.

The design is the differential-geometric one (leaves along the leaf coordinates ω is
normalised on, a zero-leaf through ``--zero-leaf``); ``--optimize`` moves the zero-leaf
to minimise E(h) over the region, ``--optimize-direction`` also tilts the leaves
(:func:`~extjac.augmenters.foliation_design.optimise_foliation`). The file it writes is a
method like any augmenter file (``solve``, ``repeat``, ``animate --method FILE``).

On POLYCRANK the default region is the middle half of D: over the whole of D, E(h) is
dominated by ω's growth near the singular faces, which no smooth h follows.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from .._io import to_jsonable
from ..augmenters.base import DesignInfo
from ..augmenters.foliation_design import FoliationDesign, foliation_error, foliation_parameters, optimise_foliation
from ..augmenters.geometric import GeometricAugmenter
from ..augmenters.geometric_file import save_design
from ..errors import InvalidValueError
from ..paper import polycrank
from ..quadrature import Region
from ..robot import Robot
from ..task_maps import FrameTaskMap
from .outputs import Outputs

__all__ = ["check_geometric_options", "run_geometric"]

#: Gauss nodes per coordinate ω depends on, for E(h) of a geometric design.
ORDER = 4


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


def run_geometric(args: argparse.Namespace, outputs: Outputs, robot: Robot, task: FrameTaskMap,
                  region: Region, codistribution: Any, choices: dict[str, Any], closed: bool) -> int:
    """Build (and optimise) the design over ``region``, save it, report E(h)."""
    paper = closed and args.region is None and args.center is None
    if paper:
        D = polycrank.region_d()
        region = Region(D.lower + 0.25 * D.widths, D.upper - 0.25 * D.widths)
        choices["region"] = ("the middle half of D (over all of D, E(h) is dominated by omega's growth near "
                             "its singular faces, which no smooth h follows)")
    design = GeometricAugmenter(codistribution, _zero_leaf(args, robot, region, closed),
                                info=DesignInfo.of_task(task))
    free = ("zero_leaf", "direction") if args.optimize_direction else ("zero_leaf",)
    result: FoliationDesign | None = None
    if args.optimize or args.optimize_direction:
        result = optimise_foliation(design, region, free=free, order=ORDER, starts=args.starts or 1, seed=args.seed)
        design = result.augmenter
    summary: dict[str, Any] = {
        "design": "geometric", "robot": robot.name, "frame": task.frame, "out": args.out,
        "omega": "Eq. 26 (closed form)" if closed else "from the task Jacobian", "region": region.to_dict(),
        "foliation": foliation_parameters(design), "choices": choices,
    }
    if result is None:
        summary["error"] = foliation_error(design, region, ORDER).to_dict()
    else:
        summary["optimisation"] = result.to_dict()
    save_design(design, Path(args.out), {"region": region.to_dict(), **{k: summary[k] for k in summary
                                                                       if k in ("error", "optimisation")}})
    outputs.wrote(args.out)
    if args.json:
        print(json.dumps(to_jsonable(summary)))
        return 0
    _print_text(summary, result)
    return 0


def _zero_leaf(args: argparse.Namespace, robot: Robot, region: Region, closed: bool) -> np.ndarray:
    """--zero-leaf, else the paper's on Eq. 26, else the region's centre."""
    if args.zero_leaf is not None:
        if len(args.zero_leaf) != robot.nx:
            raise InvalidValueError(f"--zero-leaf: expected {robot.nx} values, got {len(args.zero_leaf)}")
        return np.asarray(args.zero_leaf, dtype=float)
    return polycrank.zero_leaf_point() if closed else region.center


def _print_text(summary: dict[str, Any], result: FoliationDesign | None) -> None:
    fol = summary["foliation"]
    leaves = (f"leaf {', '.join(f'x{j}' for j in fol['leaf'])}" if "leaf" in fol
              else f"direction {np.round(fol['direction'], 4).tolist()}")
    print(f"geometric design for robot {summary['robot']!r}, frame {summary['frame']!r}: {leaves}")
    print(f"zero-leaf  {np.round(fol['zero_leaf'], 4).tolist()}")
    if result is None:
        e = summary["error"]
        print(f"E(h)       {e['error']:.6g} on {e['points']} Gauss nodes (relative {e['relative_error']:.4g}; "
              f"distribution error {e['distribution_error']:.4g})")
    else:
        b, a = result.before, result.after
        print(f"E(h)       {b.error:.6g} -> {a.error:.6g} ({result.ratio:.3f}x) on {b.points} Gauss nodes; "
              f"distribution error {b.distribution_error:.4g} -> {a.distribution_error:.4g}")
        q = result.quadrature_error
        print(f"quadrature |E / E(finer rule) - 1| = {q['before']:.1e} (start), {q['after']:.1e} (optimum); "
              f"L-BFGS-B, {result.optimiser['evaluations']} evaluations, {result.wall_time:.1f} s")
    print(f"saved      {summary['out']}")
    print(f"extjac fit: region      {summary['choices']['region']}", file=sys.stderr)
