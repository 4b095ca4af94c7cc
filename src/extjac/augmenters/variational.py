r"""The variational design: a Ritz fit of the augmenting map (paper, Sections 4, 5.2, 6).

Minimise the approximation error over a region D,

.. math::  E(h) = \sum_{i=1}^{r} \int_D \lVert Dh_i(x) - \omega_i(x) \rVert^2\, dx,

over h_i = Σ_k f_ik φ_k with a monomial basis φ. The minimiser solves the Ritz
(normal) equations M f_i = N_i with

.. math::  M_{kl} = \int_D \nabla\varphi_k \cdot \nabla\varphi_l\, dx,\qquad
           N_{ik} = \int_D \nabla\varphi_k \cdot \omega_i\, dx,

and E(h) = Σ_i (f_iᵀ M f_i − 2 f_iᵀ N_i) + ∫_D ‖ω‖².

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

import functools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np
import scipy.linalg

from .._progress import stderr_progress
from .._validation import describe, integer, real
from ..codistribution import Codistribution
from ..errors import FitError, InvalidValueError, RegionError
from ..quadrature import GradedGaussRule, QuadratureRule, Region
from ..task_maps import TaskMap
from .base import DesignInfo
from .fit_cost import DEFAULT_FIT_MEMORY, MAX_CHUNK, MIN_FIT_CHUNK, FitCost, fit_cost
from .legendre import (
    check_lower_set,
    legendre_dependent_values,
    legendre_gradient_terms,
    legendre_stiffness,
    legendre_to_monomials,
)
from .polynomial import MonomialBasis, PolynomialAugmenter
from .region_check import RegionReport, inspect_region, regular_codistribution
from .ritz_moments import ChunkRunner, FactorValues, GradientTerms, InProcess, MomentJob, monomial_values

#: Largest ``chunk_size`` of a fit.
_MAX_CHUNK = 1 << 24
#: The polynomials a fit solves in: ``legendre`` (tensor Legendre polynomials scaled
#: to the region, :mod:`~extjac.augmenters.legendre`: a well-conditioned M at any
#: degree), ``monomial`` (the basis's own monomials, as the paper), or ``auto``
#: (Legendre where the basis is a lower set, as every full basis is; else monomials).
#: The fitted map is saved in monomials either way.
POLYNOMIALS = ("auto", "legendre", "monomial")

__all__ = [
    "RitzPlan",
    "RitzSystem",
    "VariationalFit",
    "assemble_ritz",
    "box_moments",
    "fit_variational",
    "plan_ritz",
]


def _gradient_exponents(E: np.ndarray) -> int:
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
        """Condition number of M in the 1-norm, LAPACK's estimate (dpocon) from the
        Cholesky factor the solve uses; inf when M is not positive definite.

        An estimate within a small factor of the exact number, in O(K²) once M is
        factored: an SVD of a two-arm degree-4 M (K = 3059) takes longer than the fit.
        """
        chol = self._cholesky
        if chol is None:
            return float("inf")
        uplo = "L" if chol[1] else "U"
        rcond, info = scipy.linalg.lapack.dpocon(chol[0], float(np.linalg.norm(self.M, 1)), uplo=uplo)
        return float("inf") if info != 0 or rcond <= 0 else float(1.0 / rcond)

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

    def solve(self, cond_max: float = 1e12) -> np.ndarray:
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
    codistribution: Codistribution,
    region: Region,
    basis: MonomialBasis,
    rule: QuadratureRule,
    *,
    memory: int = DEFAULT_FIT_MEMORY,
    chunk_size: int = MAX_CHUNK,
    inspection: RegionReport | None = None,
    polynomials: str = "monomial",
) -> RitzPlan:
    """The plan of :func:`assemble_ritz`: the inspection, the rule, the chunks and the cost.

    Args:
        codistribution, region, basis, rule, inspection: As for :func:`assemble_ritz`.
        memory: Budget of the working set (bytes): chunks are sized to it.
        chunk_size: The largest chunk (points).
        polynomials: One of :data:`POLYNOMIALS` (default the monomials themselves, so
            that :meth:`RitzSystem.error` takes the basis's own coefficients).

    Raises:
        RegionError: The region does not match, or touches a singularity of ω.
        FitError: The basis is for another number of coordinates, the fit exceeds
            ``memory`` even with the smallest chunks, or Legendre polynomials were
            asked for a basis that is not a lower set.
    """
    _check_fit_arguments(codistribution, region, basis, rule)
    chunk_size = integer(chunk_size, "chunk_size", minimum=1, maximum=_MAX_CHUNK)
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
    kind = _polynomials(basis, polynomials)
    lo, hi = region.lower, region.upper
    values: FactorValues = monomial_values
    if kind == "legendre":
        terms = legendre_gradient_terms(basis.exponents, list(dep), ind, lo, hi)
        values = functools.partial(legendre_dependent_values, lo_dep=lo[list(dep)], hi_dep=hi[list(dep)])
    else:
        terms = _gradient_terms(basis.exponents, list(dep), ind, lo, hi)
    cost = fit_cost(basis_size=len(basis), factors=terms.dep_alphas.shape[0], forms=codistribution.r,
                    coordinates=n, dependent=len(dep), points=points, memory=memory, chunk_size=chunk_size)
    job = MomentJob(codistribution, region, rule, dep, terms.dep_alphas, cost.chunk_size, values)
    # the rule's own count: a Sobol rule rounds its chunks down to a power of two
    return RitzPlan(report, terms, job, cost._replace(chunks=job.chunks), kind)


def _polynomials(basis: MonomialBasis, polynomials: str) -> str:
    """``legendre`` or ``monomial`` for this basis and the choice asked for.

    Raises:
        InvalidValueError: Not one of :data:`POLYNOMIALS`.
        FitError: ``legendre`` for a basis that is not a lower set (named by
            :func:`~extjac.augmenters.legendre.check_lower_set`).
    """
    if polynomials not in POLYNOMIALS:
        raise InvalidValueError(f"polynomials must be one of {', '.join(POLYNOMIALS)}, got {describe(polynomials)}")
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
    codistribution: Codistribution,
    region: Region,
    basis: MonomialBasis,
    rule: QuadratureRule,
    *,
    chunk_size: int = MAX_CHUNK,
    memory: int = DEFAULT_FIT_MEMORY,
    progress: Callable[[int, int], None] | None = None,
    inspection: RegionReport | None = None,
    runner: ChunkRunner | None = None,
    polynomials: str = "monomial",
) -> RitzSystem:
    """Assemble M (exact), N and ∫‖ω‖² (quadrature over the dependent coordinates).

    Args:
        codistribution: ω.
        region: The box D.
        basis: The monomials φ, in ω's n coordinates.
        rule: Quadrature over the coordinates ω depends on; a
            :class:`~extjac.quadrature.GradedGaussRule` without faces grades toward
            the near-singular faces the inspection finds.
        chunk_size: The most points evaluated at once.
        memory: Budget of the working set (bytes): the chunks are made smaller to fit.
        progress: Called with (points done, total) after every chunk, or None.
        inspection: :func:`~extjac.augmenters.region_check.inspect_region` of this
            codistribution over this region when it has been run already (e.g. by
            :func:`~extjac.augmenters.region_check.regular_codistribution`), or None
            to run it.
        runner: Who computes the chunks (default: this process); the result does
            not depend on it.
        polynomials: One of :data:`POLYNOMIALS` (default the monomials themselves:
            :meth:`RitzSystem.error` then takes the basis's own coefficients).

    Returns:
        The :class:`RitzSystem`.

    Raises:
        RegionError: The region does not match, or touches a singularity of ω.
        FitError: The basis is for another number of coordinates, or the fit exceeds ``memory``.
        ClusterError: The runner's workers failed.
    """
    plan = plan_ritz(codistribution, region, basis, rule, memory=memory, chunk_size=chunk_size,
                     inspection=inspection, polynomials=polynomials)
    lo, hi = region.lower, region.upper
    stiffness = legendre_stiffness if plan.polynomials == "legendre" else _exact_stiffness
    M = stiffness(basis.exponents, lo, hi)
    sums = (runner or InProcess()).run(plan.job, progress)
    ind = [j for j in range(codistribution.n) if j not in plan.job.dependent]
    vol_ind = float(np.prod(hi[ind] - lo[ind])) if ind else 1.0
    N = _load_vector(plan.terms, sums.moments, codistribution.r, len(basis))
    return RitzSystem(basis, M, N, sums.omega_norm_sq * vol_ind, region, plan.job.rule.to_dict(), sums.points,
                      plan.report, plan.polynomials)


def _check_fit_arguments(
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


def fit_variational(
    task_map: TaskMap,
    region: Region,
    basis: MonomialBasis,
    rule: QuadratureRule | None = None,
    *,
    codistribution: Codistribution | None = None,
    leaf: Sequence[int] | None = None,
    chunk_size: int = MAX_CHUNK,
    memory: int = DEFAULT_FIT_MEMORY,
    progress: Callable[[int, int], None] | bool | None = None,
    cond_max: float = 1e12,
    label: str = "variational",
    inspection: RegionReport | None = None,
    runner: ChunkRunner | None = None,
    polynomials: str = "auto",
) -> VariationalFit:
    """Fit the augmenting map of least approximation error E(h) over ``region``.

    Args:
        task_map: The task (its robot and frame are recorded in the augmenter).
        region: The box D of joint space.
        basis: The monomial basis (e.g. ``MonomialBasis.full(n, 2)``).
        rule: Quadrature over the dependent coordinates (default: graded
            Gauss–Legendre toward the near-singular faces it finds).
        codistribution: ω (default: from the task map's Jacobian, normalised on
            ``leaf``); e.g. :func:`extjac.paper.polycrank.codistribution` for Eq. 26.
        leaf: 0-based leaf coordinates for the default codistribution (default:
            chosen over the region, see
            :func:`~extjac.augmenters.region_check.regular_codistribution`).
        chunk_size: The most points evaluated at once.
        memory: Budget of the working set (bytes; see
            :mod:`~extjac.augmenters.fit_cost`): the chunks are made smaller to fit,
            and a basis whose M alone does not fit is refused before any work.
        progress: A callable (done, total), ``True`` for a bar on stderr after 2 s,
            or None.
        cond_max: Largest acceptable condition number of M (in the 1-norm, see
            :attr:`RitzSystem.condition`).
        label: Name of the augmenter.
        inspection: The region's inspection for ``codistribution`` when already run
            (see :func:`assemble_ritz`).
        runner: Who computes the chunks (:func:`extjac.cluster.open_runner`; default
            this process). The coefficients do not depend on it.
        polynomials: What the Ritz system is solved over (:data:`POLYNOMIALS`); the
            map is saved in monomials either way.

    Returns:
        :class:`VariationalFit`.

    Raises:
        RegionError, FitError, CodistributionError: see :func:`assemble_ritz`;
            CodistributionError also when no leaf choice is regular over the region.
    """
    started = time.perf_counter()
    _check_fit_arguments(codistribution, region, basis, rule)
    chunk_size = integer(chunk_size, "chunk_size", minimum=1, maximum=_MAX_CHUNK)
    cond_max = real(cond_max, "cond_max", minimum=1.0)
    if not isinstance(label, str) or not label:
        raise InvalidValueError(f"label must be a non-empty string, got {describe(label)}")
    if not (progress is None or isinstance(progress, bool) or callable(progress)):
        raise InvalidValueError(f"progress must be a callable, True, False or None, got {describe(progress)}")
    if basis.n != task_map.n:
        raise FitError(f"the basis is in {basis.n} coordinates, the robot has {task_map.n}")
    # the memory bound before any work: A over every coordinate bounds A over the dependent ones
    fit_cost(basis_size=len(basis), factors=_gradient_exponents(basis.exponents), forms=task_map.redundancy,
             coordinates=task_map.n, dependent=task_map.n, points=MIN_FIT_CHUNK, memory=memory, chunk_size=chunk_size)
    if codistribution is None:
        chosen = regular_codistribution(task_map, region, leaf)
        codistribution, inspection = chosen.codistribution, chosen.report
    if codistribution.r != task_map.redundancy or codistribution.n != task_map.n:
        raise FitError(
            f"the codistribution has r = {codistribution.r}, n = {codistribution.n}; "
            f"the task r = {task_map.redundancy}, n = {task_map.n}"
        )
    report = stderr_progress() if progress is True else progress if callable(progress) else None
    rule = rule or GradedGaussRule()
    system = assemble_ritz(
        codistribution, region, basis, rule, chunk_size=chunk_size, memory=memory, progress=report,
        inspection=inspection, runner=runner, polynomials=polynomials,
    )
    solved = system.solve(cond_max)
    error = system.error(solved)
    F = system.monomial_coefficients(solved)
    info = DesignInfo.of_task(task_map)
    wall = time.perf_counter() - started
    metadata = {
        "design": "variational",
        "region": region.to_dict(),
        "rule": system.rule,
        "points": system.n_points,
        "leaf": [j + 1 for j in codistribution.leaf],
        "polynomials": system.polynomials,
        "condition": system.condition,
        "error": error,
        "relative_error": error / system.omega_norm_sq,
    }
    aug = PolynomialAugmenter(basis, F, info, label=label, metadata=metadata)
    return VariationalFit(aug, error, error / system.omega_norm_sq, system, system.condition, wall)

