r"""The approximation error of any augmenter, so that designs compare on one number.

The variational functional (paper, Section 4) measures how far an augmenting map's
differential is from the pseudo-inverse's null-space forms over a region D,

.. math::  E(h) = \sum_{i=1}^{r} \int_D \lVert Dh_i(x) - \omega_i(x) \rVert^2\, dx,

here by direct quadrature, for any :class:`~extjac.augmenters.base.Augmenter` (the
variational fit computes it from its normal equations instead).

For the geometric design over a region reaching close to the singular faces,
:func:`geometric_approximation_error` integrates each characteristic adaptively
(:meth:`~extjac.augmenters.geometric.GeometricAugmenter.integrate_adaptive`): the
fixed-step RK4 of the design's own Dh is wrong where ω is large, which is what made
E(h) over POLYCRANK's whole D change with the step count. Points whose
characteristic leaves the regular region (or needs too many steps) are left out and
their measure is reported.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from ..codistribution import Codistribution, coordinate_dependence
from ..errors import FitError
from ..quadrature import GradedGaussRule, QuadratureRule, Region
from .base import Augmenter
from .geometric import GeometricAugmenter
from .region_check import inspect_region

__all__ = ["ApproximationError", "approximation_error", "geometric_approximation_error"]

#: Dh at a chunk of points, shape (N, r, n), and which of them count (None: all).
Differential = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray | None]]


@dataclass(frozen=True)
class ApproximationError:
    """E(h) = Σ_i ∫ ‖Dh_i − ω_i‖² of any augmenter, by direct quadrature.

    Attributes:
        error: E(h).
        relative_error: E(h) / ∫ ‖ω‖².
        omega_norm_sq: ∫ ‖ω‖² with the same rule.
        rule: The rule's description (with the faces it graded toward).
        points: Quadrature points evaluated.
        wall_time: Seconds.
        excluded_fraction: Measure of the points left out (characteristics that left
            the regular region or did not converge), as a fraction of the region's volume;
            E(h) and ∫ ‖ω‖² are over the rest.
        excluded_points: How many points were left out.
        integration: How Dh was computed (the augmenter's own, or the adaptive
            characteristics with their tolerance and step counts).
    """

    error: float
    relative_error: float
    omega_norm_sq: float
    rule: dict[str, Any]
    points: int
    wall_time: float
    excluded_fraction: float
    excluded_points: int
    integration: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """The numbers, JSON-ready."""
        return asdict(self)


def approximation_error(
    augmenter: Augmenter,
    codistribution: Codistribution,
    region: Region,
    rule: QuadratureRule | None = None,
    *,
    chunk_size: int = 1 << 13,
) -> ApproximationError:
    """The variational functional E(h) for any augmenter (e.g. the geometric design).

    The rule runs over the coordinates that ω or Dh depend on (both detected
    numerically); the others contribute their width exactly. With a
    :class:`~extjac.quadrature.GradedGaussRule` without faces, it grades toward the
    near-singular faces of ω. The default rule is a small graded one (about 6e4
    points on POLYCRANK's D): a geometric design evaluates Dh by integrating an ODE
    at every point.

    Args:
        augmenter: h, with n and r those of ω.
        codistribution: ω.
        region: The box D.
        rule: Quadrature over the dependent coordinates (default: see above).
        chunk_size: Points evaluated at once (bounds the memory).

    Returns:
        :class:`ApproximationError`.

    Raises:
        FitError: The augmenter and ω differ in n or r.
        RegionError: The region does not match, or touches a singularity of ω.
        CodistributionError: ω is singular at a quadrature point.
    """
    return _error(augmenter, codistribution, region, rule, chunk_size,
                  lambda X: (augmenter.differential(X), None), {"kind": "the augmenter's own Dh"})


def geometric_approximation_error(
    design: GeometricAugmenter,
    region: Region,
    rule: QuadratureRule | None = None,
    *,
    rtol: float = 1e-8,
    max_steps: int = 20_000,
    chunk_size: int = 1 << 12,
    omega_rule: QuadratureRule | None = None,
) -> ApproximationError:
    """E(h) of a geometric design with every characteristic integrated adaptively.

    ω is the design's own (normalised on its leaves). Each point's h and Dh come from
    :meth:`~extjac.augmenters.geometric.GeometricAugmenter.integrate_adaptive` with
    ``rtol``; points it cannot resolve are left out, and their measure is
    ``excluded_fraction``. The rule is as in :func:`approximation_error`.

    Near POLYCRANK's singular faces ‖ω‖² grows like 1/d² while Dh stays bounded, so
    E = ∫ ‖ω‖² + ∫ (‖Dh‖² − 2 Dh·ω) is split: the first term, ω alone and cheap, on the
    fine ``omega_rule`` (default: the variational fit's, graded 7 layers deep), the
    second (at most like 1/d) on ``rule``. Where points are left out, E(h) stays on
    ``rule`` alone (the fine ∫ ‖ω‖² is over the whole region).

    Raises:
        RegionError: The region does not match, or touches a singularity of ω.
        CodistributionError: ω is singular at a quadrature point.
        FitError: Every point was left out.
    """
    steps: list[np.ndarray] = []

    def differential(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = design.integrate_adaptive(X, rtol=rtol, max_steps=max_steps)
        steps.append(c.steps)
        return c.Dh, c.resolved

    info: dict[str, Any] = {"kind": "adaptive characteristics (Dormand-Prince 5(4))", "rtol": rtol,
                            "max_steps": max_steps}
    out = _error(design, design.codistribution, region, rule, chunk_size, differential, info)
    counts = np.concatenate(steps) if steps else np.zeros(1)
    info = {**info, "median_steps": float(np.median(counts)), "largest_steps": int(np.max(counts))}
    if out.excluded_points:
        # the fine rule's ∫ ‖ω‖² is over all of the region: with points left out, E stays on one rule
        return replace(out, integration={**info, "omega_rule": "the same rule (points were left out)"})
    fine_rule = omega_rule or GradedGaussRule()
    fine = _omega_norm_sq(design.codistribution, region, fine_rule, chunk_size)
    cross = out.error - out.omega_norm_sq  # E = ∫ ‖ω‖² on the fine rule + the cross terms on ``rule``
    return replace(out, error=cross + fine, relative_error=(cross + fine) / fine, omega_norm_sq=fine,
                   integration={**info, "omega_rule": fine_rule.to_dict(), "cross_terms": cross})


def _omega_norm_sq(codistribution: Codistribution, region: Region, rule: QuadratureRule, chunk_size: int) -> float:
    """∫ ‖ω‖² over the region on ``rule`` graded toward ω's near-singular faces."""
    report = inspect_region(codistribution, region)
    if isinstance(rule, GradedGaussRule) and rule.faces is None:
        rule = rule.with_faces(report.graded_faces)
    dep = list(report.dependent)
    ind = [j for j in range(region.n) if j not in dep]
    total = 0.0
    for pts, w in rule.chunks(region, dep, chunk_size):
        X = region.embed(dep, pts)
        total += float(np.sum(w * np.sum(codistribution.value(X) ** 2, axis=(1, 2))))
    return total * (float(np.prod(region.widths[ind])) if ind else 1.0)


def _error(
    augmenter: Augmenter,
    codistribution: Codistribution,
    region: Region,
    rule: QuadratureRule | None,
    chunk_size: int,
    differential: Differential,
    integration: dict[str, Any],
) -> ApproximationError:
    """The quadrature of ‖Dh − ω‖² and ‖ω‖² over the points ``differential`` keeps."""
    started = time.perf_counter()
    if augmenter.n != codistribution.n or augmenter.r != codistribution.r:
        raise FitError(
            f"augmenter (n = {augmenter.n}, r = {augmenter.r}) and omega (n = {codistribution.n}, "
            f"r = {codistribution.r}) do not match"
        )
    report = inspect_region(codistribution, region)
    rule = rule or GradedGaussRule(order=3, layers=3, ratio=0.3, smooth_order=3)
    if isinstance(rule, GradedGaussRule) and rule.faces is None:
        rule = rule.with_faces(report.graded_faces)
    dh_dep = coordinate_dependence(augmenter.differential, region.lower, region.upper, samples=8)
    dep = [j for j in range(region.n) if j in report.dependent or dh_dep[j]]
    ind = [j for j in range(region.n) if j not in dep]
    vol_ind = float(np.prod(region.widths[ind])) if ind else 1.0
    total = omega_sq = excluded = 0.0
    count = left_out = 0
    for pts, w in rule.chunks(region, dep, chunk_size):
        X = region.embed(dep, pts)
        W = codistribution.value(X)
        D, keep = differential(X)
        if keep is not None:
            excluded += float(np.sum(w[~keep]))
            left_out += int(np.count_nonzero(~keep))
            X, W, D, w = X[keep], W[keep], D[keep], w[keep]
        total += float(np.sum(w * np.sum((D - W) ** 2, axis=(1, 2))))
        omega_sq += float(np.sum(w * np.sum(W**2, axis=(1, 2))))
        count += pts.shape[0]
    if count and left_out == count:
        raise FitError(f"every one of the {count} quadrature points was left out (its characteristic left the "
                       "regular region or did not converge): E(h) is not defined on this region for this design")
    total *= vol_ind
    omega_sq *= vol_ind
    fraction = excluded * vol_ind / region.volume
    return ApproximationError(total, total / omega_sq, omega_sq, rule.to_dict(), count,
                              time.perf_counter() - started, fraction, left_out, integration)
