"""A design fitted for one loop: the variational fit over the neighbourhood of the joint
trajectory the loop asks for, checked along the loop before it is kept.

The box is that of the pseudo-inverse's run of one loop from x0, widened by
:data:`LOOP_MARGIN` on every side (and clipped to the joint limits); ω, its leaf
coordinates and the rule are :func:`~extjac.augmenters.fit_plan.plan_fit`'s on that box.
The fitted design then runs the loop: it must complete it, come back to x0 and stay
inside the box (else the box is widened to hold its own run and the fit is made again,
once). The design's metadata records the loop (``metadata["loop"]``), which
:func:`loop_mismatch` compares with the loop a design is run on.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from .augmenters import MonomialBasis, VariationalFit, fit_variational
from .augmenters.fit_plan import PlanOptions, plan_fit
from .augmenters.polynomial import PolynomialAugmenter
from .cyclic import RepeatOptions, RepeatResult, repeat
from .errors import FitError
from .inverses import ExtendedJacobian, PseudoInverse
from .paths import TaskPath
from .quadrature import Region
from .task_maps import RobotTask

__all__ = ["LOOP_MARGIN", "LOOP_REPEATABLE", "fit_for_loop", "loop_mismatch"]

#: How far the fitted box reaches past the loop's joint trajectory on every side (rad or m).
LOOP_MARGIN = 0.1
#: The largest drift after the check loop (rad) a design fitted for the loop may have.
LOOP_REPEATABLE = 1e-6


def _box(task: RobotTask, X: np.ndarray) -> Region:
    limits = task.joint_limits
    lower = np.maximum(X.min(axis=0) - LOOP_MARGIN, limits.lower)
    upper = np.minimum(X.max(axis=0) + LOOP_MARGIN, limits.upper)
    return Region(lower, upper)


def _fit(task: RobotTask, region: Region | None, options: PlanOptions) -> VariationalFit:
    plan = plan_fit(task, options if region is None else replace(options, region=region, center=None,
                                                                 half_width=None))
    assert plan.rule is not None and plan.degree is not None  # a variational plan
    basis = MonomialBasis.full(task.n, plan.degree)
    return fit_variational(task, plan.region, basis, plan.rule, codistribution=plan.fit_codistribution)


def _run(task: RobotTask, fit: VariationalFit, x0: np.ndarray, path: TaskPath, run: RepeatOptions) -> RepeatResult:
    import warnings

    with warnings.catch_warnings():  # leaving the box is checked here, not warned of
        warnings.simplefilter("ignore")
        return repeat(task, ExtendedJacobian(fit.augmenter), x0, path, 1, run)


def fit_for_loop(task: RobotTask, x0: np.ndarray, path: TaskPath, loop: dict[str, Any],
                 options: PlanOptions | None = None, run: RepeatOptions | None = None) -> VariationalFit:
    """The variational design fitted for ``path`` from x0 (see the module's docstring).

    Args:
        task: The task.
        x0: The loop's start (rad), shape (n,).
        path: The closed path.
        loop: What the loop is (JSON-ready: its shape, size, plane, x0, ...), recorded
            in the design's ``metadata["loop"]``.
        options: The fit's other choices (degree, rule, leaf; its region is the loop's).
        run: How the loops are tracked.

    Raises:
        FitError: The pseudo-inverse cannot track the loop, or the fitted design does
            not complete it, does not come back or leaves its box twice (one line, with
            the status).
    """
    opts = PlanOptions() if options is None else options
    first = _first_trajectory(task, x0, path, opts, run or RepeatOptions())
    region = _box(task, first)
    for attempt in range(2):
        fit = _fit(task, region, opts)
        check = _run(task, fit, x0, path, run or RepeatOptions())
        X = check.trajectory.x
        inside = bool(np.all(region.contains(X))) if X.size else False
        if check.status.success and check.largest_drift <= LOOP_REPEATABLE and inside:
            a = fit.augmenter
            recorded = PolynomialAugmenter(a.basis, a.coefficients, a.info, a.label, dict(a.metadata, loop=loop))
            return replace(fit, augmenter=recorded)
        if not check.status.success or attempt == 1:
            what = check.status.value if not check.status.success else (
                f"drifts {check.largest_drift:.2g} rad" if inside else "leaves its box")
            raise FitError(f"the design fitted for the loop {what} along it ({check.trajectory.message}): not "
                           f"saved; try a smaller loop, another start or --degree")
        region = _box(task, np.vstack((first, X)))
    raise AssertionError("unreachable")


def _first_trajectory(task: RobotTask, x0: np.ndarray, path: TaskPath, options: PlanOptions,
                      run: RepeatOptions) -> np.ndarray:
    """The joint trajectory to fit around first: the loop run by the design fitted on the
    default box about x0 (a repeatable design's motion, near its own leaf), else by the
    pseudo-inverse.

    Raises:
        FitError: Neither can track the loop.
    """
    try:
        check = _run(task, _fit(task, None, replace(options, center=tuple(x0))), x0, path, run)
        if check.status.success:
            return check.trajectory.x
    except (FitError, ValueError):  # no regular default box about x0: the pseudo-inverse's run then
        pass
    pinv = repeat(task, PseudoInverse(), x0, path, 1, run)
    if not pinv.status.success:
        raise FitError(f"the pseudo-inverse cannot track the loop from x0 ({pinv.status}: {pinv.trajectory.message}): "
                       f"no joint trajectory to fit a design around; try a smaller loop or another start")
    return pinv.trajectory.x


def loop_mismatch(design_loop: dict[str, Any] | None, loop: dict[str, Any]) -> str | None:
    """What differs between the loop a design was fitted for and the loop it runs (one
    phrase), or None where they are the same (or the design records none)."""
    if design_loop is None:
        return None
    for key in sorted(set(design_loop) | set(loop)):
        a, b = design_loop.get(key), loop.get(key)
        same = (np.allclose(a, b, rtol=0.0, atol=1e-9) if isinstance(a, (list, float, int)) and
                isinstance(b, (list, float, int)) and np.shape(a) == np.shape(b) else a == b)
        if not same:
            return f"its {key} was {a}, this loop's is {b}"
    return None
