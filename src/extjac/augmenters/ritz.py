r"""The Ritz (normal) equations of the variational design, assembled over a region.

For h_i = Σ_k f_ik φ_k with a monomial basis φ, the minimiser of
E(h) = Σ_i ∫_D ‖Dh_i − ω_i‖² dx solves M f_i = N_i with

.. math::  M_{kl} = \int_D \nabla\varphi_k \cdot \nabla\varphi_l\, dx,\qquad
           N_{ik} = \int_D \nabla\varphi_k \cdot \omega_i\, dx,

and E(h) = Σ_i (f_iᵀ M f_i − 2 f_iᵀ N_i) + ∫_D ‖ω‖². M is exact (monomial or
Legendre moments); N and ∫‖ω‖² come from the map-reduce of
:mod:`~extjac.augmenters.ritz_moments` over the coordinates ω depends on (how and why:
:mod:`~extjac.augmenters.variational`). :func:`plan_ritz` says what an assembly
will do before it does it; :func:`assemble_ritz` does it.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np
import scipy.linalg

from ..codistribution import Codistribution
from ..errors import FitError, InvalidValueError, RegionError
from ..quadrature import GradedGaussRule, QuadratureRule, Region
from .fit_cost import FitCost, fit_cost
from .fit_options import DEFAULT_COND_MAX, FitOptions
from .fit_timing import stiffness_elements
from .legendre import (
    check_lower_set,
    legendre_dependent_values,
    legendre_gradient_terms,
    legendre_stiffness,
    legendre_to_monomials,
)
from .monomials import MonomialBasis
from .region_check import RegionReport, RegularCodistribution, inspect_region
from .ritz_moments import ChunkRunner, FactorValues, GradientTerms, InProcess, MomentJob, monomial_values

__all__ = ["ASSEMBLY_OPTIONS", "RitzPlan", "RitzSystem", "assemble_ritz", "box_moments", "check_fit_arguments",
           "gradient_exponents", "plan_ritz"]

#: The options of an assembly given none: the basis's own monomials (so that
#: :meth:`RitzSystem.error` takes its coefficients), the default chunks and memory.
ASSEMBLY_OPTIONS = FitOptions(polynomials="monomial")


def gradient_exponents(E: np.ndarray) -> int:
    """Distinct exponents of the basis gradients' terms: an upper bound of A for any
    split into dependent and independent coordinates (projecting rows merges them)."""
    k, j = np.nonzero(E > 0)
    alphas = E[k].copy()
    alphas[np.arange(k.size), j] -= 1
    return max(1, int(np.unique(alphas, axis=0).shape[0]))


def box_moments(exponents: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    r"""Exact monomial moments over a box, :math:`\int_{[l, u]} \prod_j x_j^{a_j}\, dx
    = \prod_j (u_j^{a_j + 1} - l_j^{a_j + 1}) / (a_j + 1)`.

    Args:
        exponents: Exponent rows a ≥ 0, shape (..., n).
        lower, upper: The box, shape (n,).

    Returns:
        The moments, shape (...).
    """
    a = np.asarray(exponents, dtype=float)
    p = a + 1.0
    return np.prod((upper**p - lower**p) / p, axis=-1)


@dataclass(frozen=True, eq=False)
class RitzSystem:
    """The assembled normal equations of the Ritz method.

    Attributes:
        basis: The monomials φ.
        M: ∫ Dφ Dφᵀ, shape (K, K), exact.
        N: ∫ Dφ ω_iᵀ, shape (r, K).
        omega_norm_sq: ∫ ‖ω‖².
        region: The region D.
        rule: Description of the quadrature rule over the dependent coordinates.
        n_points: Number of quadrature points evaluated.
        report: The region inspection.
        polynomials: ``"legendre"`` or ``"monomial"``: the functions M and N are over
            (the basis's exponents as Legendre products, or as monomials).
    """

    basis: MonomialBasis
    M: np.ndarray
    N: np.ndarray
    omega_norm_sq: float
    region: Region
    rule: dict[str, Any]
    n_points: int
    report: RegionReport
    polynomials: str = "monomial"

    @cached_property
    def _cholesky(self) -> tuple[np.ndarray, bool] | None:
        """M's Cholesky factor (scipy's cho_factor), None when M is not positive definite."""
        try:
            return scipy.linalg.cho_factor(self.M)
        except np.linalg.LinAlgError:
            return None

    @cached_property
    def condition(self) -> float:
        """The exact condition number of M in the 2-norm, λ_max / λ_min of the symmetric
        M (its eigenvalues); inf when M is not positive definite.

        About how many digits the solve M f = N loses (log10 of it): :meth:`solve`
        refuses M above ``cond_max`` and a fit reports it (e.g. a monomial basis of
        high degree on a small box, where the Legendre polynomials stay well conditioned).
        """
        if self._cholesky is None:
            return float("inf")
        eigenvalues = np.linalg.eigvalsh(self.M)  # ascending
        return float("inf") if eigenvalues[0] <= 0 else float(eigenvalues[-1] / eigenvalues[0])

    def error(self, coefficients: np.ndarray) -> float:
        """E(h) for h = F φ, F of shape (r, K) or (K,) over this system's polynomials
        (:attr:`polynomials`: the basis's monomials, or its Legendre products)."""
        F = np.atleast_2d(np.asarray(coefficients, dtype=float))
        quad = np.einsum("ik,kl,il->", F, self.M, F)
        return float(quad - 2.0 * np.sum(F * self.N) + self.omega_norm_sq)

    def monomial_coefficients(self, coefficients: np.ndarray) -> np.ndarray:
        """Coefficients over this system's polynomials as coefficients of the basis's
        monomials (the same Dh), shape (r, K)."""
        F = np.atleast_2d(np.asarray(coefficients, dtype=float))
        if self.polynomials == "monomial":
            return F
        return legendre_to_monomials(self.basis.exponents, F, self.region.lower, self.region.upper)

    def solve(self, cond_max: float = DEFAULT_COND_MAX) -> np.ndarray:
        """f_i* = M⁻¹ N_i over this system's polynomials, shape (r, K).

        Raises:
            FitError: M is singular or its condition number exceeds ``cond_max``
                (e.g. a repeated monomial, or a constant, which has Dφ = 0).
        """
        cond = self.condition
        if not np.isfinite(cond) or cond > cond_max:
            zero = [self.basis.names[k] for k in np.flatnonzero(np.abs(np.diag(self.M)) == 0)]
            if zero:
                hint = f"; monomials with zero gradient: {zero}"
            elif self.polynomials == "monomial" and np.isfinite(cond) and self.basis.degree > 2:
                hint = (f"; monomials of degree {self.basis.degree} are ill-conditioned on this box: solve over "
                        "Legendre polynomials (polynomials='legendre', --polynomials legendre)")
            else:
                hint = "; is a monomial repeated?"
            raise FitError(f"the Ritz matrix M is singular (condition number {cond:.3g} > {cond_max:.3g}){hint}")
        assert self._cholesky is not None  # a finite condition number: M was factored
        return scipy.linalg.cho_solve(self._cholesky, self.N.T).T


class RitzPlan(NamedTuple):
    """What assembling a Ritz system will do, before it does it.

    Attributes:
        report: The region's inspection.
        terms: The basis gradients' terms, split into dependent and independent parts.
        job: The chunks of the moments of ω (over the rule graded toward the faces the
            inspection found, on the coordinates ω depends on).
        cost: Memory, chunks and flops (:func:`~extjac.augmenters.fit_cost.fit_cost`).
        polynomials: ``"legendre"`` or ``"monomial"``.
    """

    report: RegionReport
    terms: GradientTerms
    job: MomentJob
    cost: FitCost
    polynomials: str


def plan_ritz(
    codistribution: Codistribution | RegularCodistribution,
    region: Region,
    basis: MonomialBasis,
    rule: QuadratureRule,
    options: FitOptions | None = None,
) -> RitzPlan:
    """The plan of :func:`assemble_ritz`: the inspection, the rule, the chunks and the cost.

    Args:
        codistribution, region, basis, rule: As for :func:`assemble_ritz`.
        options: Its ``memory`` (the chunks are sized to it), ``chunk_size`` (the
            largest chunk) and ``polynomials`` count (default :data:`ASSEMBLY_OPTIONS`:
            the monomials themselves, so that :meth:`RitzSystem.error` takes the
            basis's own coefficients).

    Raises:
        RegionError: The region does not match, or touches a singularity of ω.
        FitError: The basis is for another number of coordinates, the fit exceeds
            ``memory`` even with the smallest chunks, or Legendre polynomials were
            asked for a basis that is not a lower set.
    """
    codistribution, inspection = _inspected(codistribution)
    options = _options(options, ASSEMBLY_OPTIONS)
    check_fit_arguments(codistribution, region, basis, rule)
    n = codistribution.n
    if basis.n != n:
        raise FitError(f"the basis is in {basis.n} coordinates, the robot has {n}")
    if region.n != n:
        raise RegionError(f"region has {region.n} coordinates, the robot {n}")
    report = inspect_region(codistribution, region) if inspection is None else inspection
    if isinstance(rule, GradedGaussRule) and rule.faces is None:
        rule = rule.with_faces(report.graded_faces)
    dep = tuple(report.dependent)
    ind = [j for j in range(n) if j not in dep]
    points = rule.check_size(region, dep) if dep else 1  # before any work: a rule too large is refused
    kind = _polynomials(basis, options.polynomials)
    lo, hi = region.lower, region.upper
    values: FactorValues = monomial_values
    if kind == "legendre":
        terms = legendre_gradient_terms(basis.exponents, list(dep), ind, lo, hi)
        values = functools.partial(legendre_dependent_values, lo_dep=lo[list(dep)], hi_dep=hi[list(dep)])
    else:
        terms = _gradient_terms(basis.exponents, list(dep), ind, lo, hi)
    cost = fit_cost(basis_size=len(basis), factors=terms.dep_alphas.shape[0], forms=codistribution.r,
                    coordinates=n, dependent=len(dep), points=points, memory=options.memory,
                    chunk_size=options.chunk_size)
    job = MomentJob(codistribution, region, rule, dep, terms.dep_alphas, cost.chunk_size, values)
    # the rule's own count: a Sobol rule rounds its chunks down to a power of two
    elements = 0 if kind == "legendre" else stiffness_elements(basis.exponents)
    return RitzPlan(report, terms, job, cost._replace(chunks=job.chunks, monomial_elements=elements), kind)


def _polynomials(basis: MonomialBasis, polynomials: str) -> str:
    """``legendre`` or ``monomial`` for this basis and the choice asked for (one of
    :data:`~extjac.augmenters.fit_options.POLYNOMIALS`).

    Raises:
        FitError: ``legendre`` for a basis that is not a lower set (named by
            :func:`~extjac.augmenters.legendre.check_lower_set`).
    """
    if polynomials == "monomial":
        return "monomial"
    try:
        check_lower_set(basis.exponents)
    except FitError:
        if polynomials == "legendre":
            raise
        return "monomial"
    return "legendre"


def assemble_ritz(
    codistribution: Codistribution | RegularCodistribution,
    region: Region,
    basis: MonomialBasis,
    rule: QuadratureRule,
    options: FitOptions | None = None,
    *,
    progress: Callable[[int, int], None] | None = None,
    runner: ChunkRunner | None = None,
) -> RitzSystem:
    """Assemble M (exact), N and ∫‖ω‖² (quadrature over the dependent coordinates).

    Args:
        codistribution: ω, or ω with its inspection over this region (a
            :class:`~extjac.augmenters.region_check.RegularCodistribution`, e.g. from
            :func:`~extjac.augmenters.region_check.regular_codistribution`), which is
            then not run again.
        region: The box D.
        basis: The monomials φ, in ω's n coordinates.
        rule: Quadrature over the coordinates ω depends on; a
            :class:`~extjac.quadrature.GradedGaussRule` without faces grades toward
            the near-singular faces the inspection finds.
        options: Its ``chunk_size`` (the most points evaluated at once), ``memory``
            (the chunks are made smaller to fit) and ``polynomials`` count (default
            :data:`ASSEMBLY_OPTIONS`: the monomials themselves, so that
            :meth:`RitzSystem.error` takes the basis's own coefficients).
        progress: Called with (points done, total) after every chunk, or None.
        runner: Who computes the chunks (default: this process); the result does
            not depend on it.

    Returns:
        The :class:`RitzSystem`.

    Raises:
        RegionError: The region does not match, or touches a singularity of ω.
        FitError: The basis is for another number of coordinates, or the fit exceeds ``memory``.
        ClusterError: The runner's workers failed.
    """
    plan = plan_ritz(codistribution, region, basis, rule, options)
    lo, hi = region.lower, region.upper
    stiffness = legendre_stiffness if plan.polynomials == "legendre" else _exact_stiffness
    M = stiffness(basis.exponents, lo, hi)
    sums = (runner or InProcess()).run(plan.job, progress)
    n = plan.job.codistribution.n
    ind = [j for j in range(n) if j not in plan.job.dependent]
    vol_ind = float(np.prod(hi[ind] - lo[ind])) if ind else 1.0
    N = _load_vector(plan.terms, sums.moments, plan.job.codistribution.r, len(basis))
    return RitzSystem(basis, M, N, sums.omega_norm_sq * vol_ind, region, plan.job.rule.to_dict(), sums.points,
                      plan.report, plan.polynomials)


def check_fit_arguments(
    codistribution: Codistribution | None, region: Region, basis: MonomialBasis, rule: QuadratureRule | None
) -> None:
    """Refuse arguments of the wrong type (the shapes are checked by the callers)."""
    checks: tuple[tuple[object, type, str, bool], ...] = (
        (region, Region, "region", False),
        (basis, MonomialBasis, "basis", False),
        (codistribution, Codistribution, "codistribution", True),
        (rule, QuadratureRule, "rule", True),
    )
    for value, kind, name, optional in checks:
        if not (isinstance(value, kind) or (optional and value is None)):
            raise InvalidValueError(
                f"{name} must be a {kind.__name__}{' or None' if optional else ''}, got {type(value).__name__}"
            )


def _exact_stiffness(E: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """M_kl = ∫ ∇φ_k·∇φ_l = Σ_j E_kj E_lj ∫ x^(E_k + E_l − 2 e_j), exactly, shape (K, K).

    Args:
        E: The basis exponents, shape (K, n).
        lo, hi: The box.
    """
    K, n = E.shape
    M = np.zeros((K, K))
    for j in range(n):
        # only the monomials containing x_j have a term (c_k = E_kj = 0 elsewhere): for a
        # degree-d basis in n coordinates O(n^(d-1)) of the K, so the cost is not K² n²
        k = np.flatnonzero(E[:, j] > 0)
        c = E[k, j].astype(float)
        lowered = E[k].copy()
        lowered[:, j] -= 1
        # rows in blocks: the pairs' exponents and moments take a few (rows, |k|, n)
        # arrays, kept near one K x K matrix in all (the memory model counts 3 of them)
        rows = max(1, (K * K) // (6 * max(1, k.size) * n))
        for start in range(0, k.size, rows):
            b = slice(start, start + rows)
            pair = lowered[b, None, :] + lowered[None, :, :]
            M[np.ix_(k[b], k)] += np.outer(c[b], c) * box_moments(pair, lo, hi)
    return M


def _gradient_terms(
    E: np.ndarray, dep: Sequence[int], ind: Sequence[int], lo: np.ndarray, hi: np.ndarray
) -> GradientTerms:
    """The gradient terms of the basis with exponents E (K, n), split dep / ind."""
    terms_k, terms_j = np.nonzero(E > 0)
    alphas = E[terms_k].copy()
    alphas[np.arange(terms_k.size), terms_j] -= 1
    ind_moment = box_moments(alphas[:, ind], lo[ind], hi[ind]) if ind else np.ones(terms_k.size)
    dep_alphas, which = np.unique(alphas[:, dep], axis=0, return_inverse=True)
    which = np.asarray(which).reshape(-1)
    return GradientTerms(terms_k, terms_j, E[terms_k, terms_j], ind_moment, dep_alphas, which)


def _load_vector(terms: GradientTerms, G: np.ndarray, r: int, K: int) -> np.ndarray:
    """N_ik = ∫ ∇φ_k·ω_i = Σ_j E_kj (∫ x_ind^{α_ind}) G_{a(k, j), i, j}, shape (r, K).

    Args:
        terms: The gradient terms.
        G: The dependent moments of ω, shape (A, r, n).
        r, K: Forms and basis size.
    """
    N = np.zeros((r, K))
    contrib = terms.coefficient[:, None] * terms.ind_moment[:, None] * G[terms.which, :, terms.j]  # (T, r)
    np.add.at(N.T, terms.k, contrib)
    return N


def _inspected(codistribution: Codistribution | RegularCodistribution) -> tuple[Codistribution, RegionReport | None]:
    """ω and its inspection when given one (a :class:`RegularCodistribution`), else None."""
    if isinstance(codistribution, RegularCodistribution):
        return codistribution.codistribution, codistribution.report
    return codistribution, None


def _options(options: FitOptions | None, default: FitOptions) -> FitOptions:
    """``options``, or ``default`` for None.

    Raises:
        InvalidValueError: Not a :class:`FitOptions`.
    """
    if options is None:
        return default
    if not isinstance(options, FitOptions):
        raise InvalidValueError(f"options must be a FitOptions or None, got {type(options).__name__}")
    return options
