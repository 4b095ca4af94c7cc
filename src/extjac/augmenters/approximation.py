r"""The approximation error of any augmenter, so that designs compare on one number.

The variational functional (paper, Section 4) measures how far an augmenting map's
differential is from the pseudo-inverse's null-space forms over a region D,

.. math::  E(h) = \sum_{i=1}^{r} \int_D \lVert Dh_i(x) - \omega_i(x) \rVert^2\, dx,

here by direct quadrature, for any :class:`~extjac.augmenters.base.Augmenter` (the
variational fit computes it from its normal equations instead).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..codistribution import Codistribution, coordinate_dependence
from ..errors import FitError
from ..quadrature import GradedGaussRule, QuadratureRule, Region
from .base import Augmenter
from .region_check import inspect_region

__all__ = ["ApproximationError", "approximation_error"]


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
    """

    error: float
    relative_error: float
    omega_norm_sq: float
    rule: dict[str, Any]
    points: int
    wall_time: float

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
    total = omega_sq = 0.0
    count = 0
    for pts, w in rule.chunks(region, dep, chunk_size):
        X = np.repeat(region.center[None], pts.shape[0], axis=0)
        X[:, dep] = pts
        W = codistribution.value(X)
        D = augmenter.differential(X)
        total += float(np.sum(w * np.sum((D - W) ** 2, axis=(1, 2))))
        omega_sq += float(np.sum(w * np.sum(W**2, axis=(1, 2))))
        count += pts.shape[0]
    total *= vol_ind
    omega_sq *= vol_ind
    return ApproximationError(total, total / omega_sq, omega_sq, rule.to_dict(), count, time.perf_counter() - started)
