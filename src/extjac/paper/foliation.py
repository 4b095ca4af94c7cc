"""Beyond the paper on POLYCRANK: its foliation, the optimised one and the variational design.

The paper's closing open problem is how to choose the foliation of the geometric design.
:func:`foliation_comparison` answers it on the paper's own robot: it optimises the
zero-leaf (also the homotopy's centre) over the middle half of D
(:func:`~extjac.augmenters.foliation_design.optimise_foliation`) and sets the
optimised design beside the paper's (a = π/4, b = c = 3π/4) and the variational fit,
each by the same numbers:

* E(h) on the middle half of D (Gauss 6 per coordinate ω depends on; the optimiser's
  own Gauss 3 beside it) and the normalisation-free distribution error there;
* E(h) over all of D (the geometric designs with adaptive characteristics,
  :func:`~extjac.augmenters.approximation.geometric_approximation_error`, on two graded
  rules so that its quadrature error shows: ω's own ∫‖ω‖² on the fit's rule, the rest
  on the graded rules; the variational fit's own value);
* Table 1's velocity norms and ‖Δω‖ = ‖ω(x(θmax)) − ω(x0)‖ for Problems 1 and 2;
* the largest drift and the velocity norm on the repeatability circle.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ..augmenters import GeometricAugmenter, VariationalFit, approximation_error
from ..augmenters.approximation import geometric_approximation_error
from ..augmenters.base import Augmenter
from ..augmenters.foliation_design import FoliationDesign, foliation_error, foliation_parameters, optimise_foliation
from ..cyclic import RepeatResult
from ..inverses import ExtendedJacobian, RightInverse
from ..quadrature import GaussRule, GradedGaussRule, Region
from ..solver import SolveOptions, solve
from ..task_maps import TaskMap
from . import polycrank as pc

__all__ = ["DESIGNS", "E_OVER_D_RULES", "OPTIMISATION_ORDER", "foliation_comparison"]

#: The designs compared, in the report's order.
DESIGNS = ("paper_foliation", "optimised_foliation", "variational")
#: The two graded rules of E(h) over D for the geometric designs: E from the second, and its change from the
#: first (one layer fewer toward each face) as the quadrature's error estimate (one layer more changes E by
#: 3e-4 on the paper's design, at twice the cost).
E_OVER_D_RULES = (GradedGaussRule(order=3, layers=2, ratio=0.3, smooth_order=3),
                  GradedGaussRule(order=3, layers=3, ratio=0.3, smooth_order=3))
#: Gauss nodes per coordinate of the optimisation's objective (Gauss 3 and 4 give the same optimum to 1e-5 in
#: E on the Gauss-6 nodes; the optimiser's own check runs on two more).
OPTIMISATION_ORDER = 3
#: Tolerance of the adaptive characteristics for E(h) over D (rtol 1e-8 moves E by 3e-9 relative).
E_OVER_D_RTOL = 1e-6

Say = Callable[[str], None]


def foliation_comparison(
    task: TaskMap,
    fit: VariationalFit,
    paper: GeometricAugmenter,
    pinv_table: Mapping[str, float],
    repeatability: Callable[[Mapping[str, RightInverse]], dict[str, RepeatResult]],
    say: Say,
) -> dict[str, Any]:
    """Optimise the foliation and compare the three designs (module docstring).

    Args:
        task: POLYCRANK's tool task.
        fit: The variational fit over D.
        paper: The paper's geometric design (Section 5.1).
        pinv_table: The pseudo-inverse's Table 1 velocity norms by problem, for reference.
        repeatability: inverses by label ↦ their runs on the repeatability circle.
        say: Progress messages.

    Returns:
        Every number, JSON-ready: ``optimisation`` and one entry per design in :data:`DESIGNS`.
    """
    middle = pc.middle_of_d()
    say("optimising the foliation (zero-leaf) over the middle half of D (L-BFGS-B)")
    opt = optimise_foliation(paper, middle, order=OPTIMISATION_ORDER)
    designs: dict[str, Augmenter] = {"paper_foliation": paper, "optimised_foliation": opt.augmenter,
                                     "variational": fit.augmenter}
    inverses = {k: ExtendedJacobian(a, name=k) for k, a in designs.items()}
    say("the three designs on Problems 1 and 2 and the repeatability circle")
    rep = repeatability(inverses)
    out: dict[str, Any] = {"optimisation": opt.to_dict(), "pinv_velocity_norm": dict(pinv_table)}
    for label, aug in designs.items():
        say(f"E(h) of the {label.replace('_', ' ')} design")
        entry = _errors(aug, fit, middle, opt) | _problems(task, inverses[label])
        entry["repeatability"] = {"largest_drift": float(np.max(rep[label].drift)),
                                  "velocity_norm": rep[label].velocity_norm, "status": rep[label].status.value}
        if isinstance(aug, GeometricAugmenter):
            entry["foliation"] = foliation_parameters(aug)
        out[label] = entry
    return out


def _errors(aug: Augmenter, fit: VariationalFit, middle: Region, opt: FoliationDesign) -> dict[str, Any]:
    """E(h) on the middle half (Gauss 6; the optimiser's Gauss 4 too) and over D."""
    codist = pc.codistribution()
    fine = approximation_error(aug, codist, middle, GaussRule(6))
    entry: dict[str, Any] = {"middle_of_D": {"error": fine.error, "relative_error": fine.relative_error,
                                             "points": fine.points, "rule": "Gauss 6 per coordinate"}}
    if not isinstance(aug, GeometricAugmenter):
        entry["middle_of_D"]["distribution_error"] = None
        entry["over_D"] = {"error": fit.error, "relative_error": fit.relative_error, "points": fit.system.n_points,
                           "rule": fit.system.rule, "excluded_fraction": 0.0}
        return entry
    entry["middle_of_D"]["distribution_error"] = foliation_error(aug, middle, 6).distribution_error
    entry["middle_of_D"]["optimiser_nodes_error"] = (opt.before if aug is opt.initial else opt.after).error
    entry["middle_of_D"]["optimiser_rule"] = f"Gauss {OPTIMISATION_ORDER} per coordinate"
    by_rule = [geometric_approximation_error(aug, pc.region_d(), rule, rtol=E_OVER_D_RTOL) for rule in E_OVER_D_RULES]
    last = by_rule[-1]
    entry["over_D"] = {
        "error": last.error, "relative_error": last.relative_error, "points": last.points,
        "excluded_fraction": last.excluded_fraction, "excluded_points": last.excluded_points,
        "by_rule": [{"rule": e.rule, "points": e.points, "error": e.error} for e in by_rule],
        "quadrature_difference": abs(by_rule[0].error / last.error - 1),
        "integration": last.integration,
    }
    return entry


def _problems(task: TaskMap, inverse: RightInverse) -> dict[str, Any]:
    """Table 1's velocity norm and ‖Δω‖ (Eq. 26) for Problems 1 and 2."""
    codist = pc.codistribution()
    rows: dict[str, Any] = {}
    table1 = SolveOptions(gamma=pc.TABLE1_GAMMA, theta_max=pc.TABLE1_THETA_MAX)
    for problem in pc.PROBLEMS.values():
        traj = solve(task, inverse, problem.x0, problem.target, table1)
        w = codist.value(traj.x[[0, -1]])
        rows[problem.name] = {"velocity_norm": traj.velocity_norm, "status": traj.status.value,
                              "final_task_error": traj.final_task_error,
                              "delta_omega_norm": float(np.linalg.norm(w[1] - w[0]))}
    return {"table1": rows}
