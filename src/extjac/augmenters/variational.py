r"""The variational design: a Ritz fit of the augmenting map (paper, Sections 4, 5.2, 6).

Minimise the approximation error over a region D,

.. math::  E(h) = \sum_{i=1}^{r} \int_D \lVert Dh_i(x) - \omega_i(x) \rVert^2\, dx,

over h_i = Σ_k f_ik φ_k with a monomial basis φ: the minimiser solves the Ritz
(normal) equations M f_i = N_i (:mod:`~extjac.augmenters.ritz`).

How the integrals are done (accuracy is the whole difficulty: ω grows sharply toward
some faces of D, e.g. POLYCRANK's x5 = π):

* M is a polynomial integral: computed exactly from monomial moments.
* ω usually depends on only some coordinates (POLYCRANK's not on x6, x7). Those it
  does not depend on are detected numerically and integrated exactly too: every
  ∂φ_k/∂x_j is a monomial, so it factors into a part in the independent
  coordinates (an exact moment) and a part in the dependent ones, and the
  quadrature rule runs only over the dependent coordinates, accumulating the
  moments G_a = ∫ x_dep^{α_a} ω dx_dep in chunks (memory bounded).
* Before integrating, the region is inspected
  (:func:`~extjac.augmenters.region_check.inspect_region`): a singular
  normalisation of ω on it is an error naming where, and a
  :class:`~extjac.quadrature.GradedGaussRule` with ``faces=None`` grades toward the
  faces where ω grows sharply.
* Without a codistribution or leaf coordinates, the leaf coordinates are chosen
  over the region (:func:`~extjac.codistribution.choose_leaf`: the choice whose
  leaf block stays best conditioned on a seeded sample of D, faces included) and
  the first of the best choices the inspection accepts is kept
  (:func:`~extjac.augmenters.region_check.regular_codistribution`).

E(h) of any other augmenter, by direct quadrature, is
:func:`~extjac.augmenters.approximation.approximation_error`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .._progress import stderr_progress
from .._validation import describe
from ..codistribution import Codistribution
from ..errors import FitError, InvalidValueError
from ..quadrature import GradedGaussRule, QuadratureRule, Region
from ..task_maps import TaskMap
from .base import DesignInfo
from .fit_cost import MIN_FIT_CHUNK, fit_cost
from .fit_options import FitOptions
from .monomials import MonomialBasis
from .polynomial import PolynomialAugmenter
from .region_check import RegularCodistribution, regular_codistribution
from .ritz import RitzSystem, assemble_ritz, check_fit_arguments, gradient_exponents
from .ritz_moments import ChunkRunner

__all__ = ["VariationalFit", "fit_variational"]


@dataclass(frozen=True, eq=False)
class VariationalFit:
    """A fitted augmenting map and how good it is.

    Attributes:
        augmenter: h, a :class:`PolynomialAugmenter`.
        error: E(h) = Σ_i ∫ ‖Dh_i − ω_i‖².
        relative_error: E(h) / ∫ ‖ω‖².
        system: The assembled :class:`RitzSystem` (M, N, region report).
        condition: Condition number of M.
        wall_time: Seconds.
    """

    augmenter: PolynomialAugmenter
    error: float
    relative_error: float
    system: RitzSystem
    condition: float
    wall_time: float

    def to_dict(self) -> dict[str, Any]:
        """The numbers, JSON-ready (wall time included)."""
        return {
            "coefficients": self.augmenter.coefficients_by_name(),
            "error": self.error,
            "relative_error": self.relative_error,
            "omega_norm_sq": self.system.omega_norm_sq,
            "condition": self.condition,
            "rule": self.system.rule,
            "points": self.system.n_points,
            "region": self.system.region.to_dict(),
            "inspection": self.system.report.to_dict(),
            "wall_time": self.wall_time,
        }


def fit_variational(
    task_map: TaskMap,
    region: Region,
    basis: MonomialBasis,
    rule: QuadratureRule | None = None,
    *,
    codistribution: Codistribution | RegularCodistribution | None = None,
    options: FitOptions | None = None,
    progress: Callable[[int, int], None] | bool | None = None,
    runner: ChunkRunner | None = None,
) -> VariationalFit:
    """Fit the augmenting map of least approximation error E(h) over ``region``.

    Args:
        task_map: The task (its robot and frame are recorded in the augmenter).
        region: The box D of joint space.
        basis: The monomial basis (e.g. ``MonomialBasis.full(n, 2)``).
        rule: Quadrature over the dependent coordinates (default: graded
            Gauss–Legendre toward the near-singular faces it finds).
        codistribution: ω (default: from the task map's Jacobian, normalised on
            ``options.leaf``); e.g. :func:`extjac.paper.polycrank.codistribution` for
            Eq. 26; or ω with its inspection over ``region`` (a
            :class:`~extjac.augmenters.region_check.RegularCodistribution`), which is
            then not run again.
        options: Chunks, memory, polynomials, leaf, the largest condition number of M
            and the map's label (default :class:`~extjac.augmenters.fit_options.FitOptions` ``()``).
        progress: A callable (done, total), ``True`` for a bar on stderr after 2 s,
            or None.
        runner: Who computes the chunks (:func:`extjac.cluster.open_runner`; default
            this process). The coefficients do not depend on it.

    Returns:
        :class:`VariationalFit`.

    Raises:
        RegionError, FitError, CodistributionError: see :func:`~extjac.augmenters.ritz.assemble_ritz`;
            CodistributionError also when no leaf choice is regular over the region.
        InvalidValueError: An argument of the wrong type.
    """
    started = time.perf_counter()
    options = FitOptions() if options is None else options
    omega = _checked_arguments(task_map, region, basis, rule, codistribution, options, progress)
    if omega is None:
        omega = regular_codistribution(task_map, region, options.leaf)
    cod = omega.codistribution if isinstance(omega, RegularCodistribution) else omega
    if cod.r != task_map.redundancy or cod.n != task_map.n:
        raise FitError(f"the codistribution has r = {cod.r}, n = {cod.n}; "
                       f"the task r = {task_map.redundancy}, n = {task_map.n}")
    report = stderr_progress() if progress is True else progress if callable(progress) else None
    system = assemble_ritz(omega, region, basis, rule or GradedGaussRule(), options, progress=report, runner=runner)
    solved = system.solve(options.cond_max)
    error = system.error(solved)
    metadata = {
        "design": "variational",
        "region": region.to_dict(),
        "rule": system.rule,
        "points": system.n_points,
        "leaf": [j + 1 for j in cod.leaf],
        "polynomials": system.polynomials,
        "condition": system.condition,
        "error": error,
        "relative_error": error / system.omega_norm_sq,
    }
    aug = PolynomialAugmenter(basis, system.monomial_coefficients(solved), DesignInfo.of_task(task_map),
                              label=options.label, metadata=metadata)
    wall = time.perf_counter() - started
    return VariationalFit(aug, error, error / system.omega_norm_sq, system, system.condition, wall)


def _checked_arguments(
    task_map: TaskMap,
    region: Region,
    basis: MonomialBasis,
    rule: QuadratureRule | None,
    codistribution: Codistribution | RegularCodistribution | None,
    options: FitOptions,
    progress: object,
) -> Codistribution | RegularCodistribution | None:
    """Refuse a fit's arguments before any work; ω as given.

    The memory bound is checked here too: A over every coordinate bounds A over the
    dependent ones, so a basis whose M alone does not fit is refused now.

    Raises:
        InvalidValueError: An argument of the wrong type.
        FitError: A basis for another number of coordinates, or one that does not fit ``memory``.
    """
    if not isinstance(options, FitOptions):
        raise InvalidValueError(f"options must be a FitOptions or None, got {type(options).__name__}")
    omega = codistribution.codistribution if isinstance(codistribution, RegularCodistribution) else codistribution
    check_fit_arguments(omega, region, basis, rule)
    if not (progress is None or isinstance(progress, bool) or callable(progress)):
        raise InvalidValueError(f"progress must be a callable, True, False or None, got {describe(progress)}")
    if basis.n != task_map.n:
        raise FitError(f"the basis is in {basis.n} coordinates, the robot has {task_map.n}")
    fit_cost(basis_size=len(basis), factors=gradient_exponents(basis.exponents), forms=task_map.redundancy,
             coordinates=task_map.n, dependent=task_map.n, points=MIN_FIT_CHUNK, memory=options.memory,
             chunk_size=options.chunk_size)
    return codistribution
