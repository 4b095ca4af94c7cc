r"""The variational design: a Ritz fit of the augmenting map (paper, Sections 4, 5.2, 6).

Minimise the approximation error over a region D,

.. math::  E(h) = \sum_{i=1}^{r} \int_D \lVert Dh_i(x) - \omega_i(x) \rVert^2\, dx,

over h_i = Σ_k f_ik φ_k with a monomial basis φ. The minimiser solves the Ritz
(normal) equations M f_i = N_i with

.. math::  M_{kl} = \int_D \nabla\varphi_k \cdot \nabla\varphi_l\, dx,\qquad
           N_{ik} = \int_D \nabla\varphi_k \cdot \omega_i\, dx,

and E(h) = Σ_i (f_iᵀ M f_i − 2 f_iᵀ N_i) + ∫_D ‖ω‖².

How the integrals are done (accuracy is the whole difficulty, see PAPER_NOTES):

* M is a polynomial integral: computed exactly from monomial moments.
* ω usually depends on only some coordinates (POLYCRANK's not on x6, x7). Those it
  does not depend on are detected numerically and integrated exactly too: every
  ∂φ_k/∂x_j is a monomial, so it factors into a part in the independent
  coordinates (an exact moment) and a part in the dependent ones, and the
  quadrature rule runs only over the dependent coordinates, accumulating the
  moments G_a = ∫ x_dep^{α_a} ω dx_dep in chunks (memory bounded).
* Before integrating, the region is inspected on a grid that includes its faces:
  a singular normalisation of ω on the region (non-finite ω, or ω flipping sign
  between neighbouring grid points) is an error naming where; faces toward which ω
  grows sharply are reported, and a :class:`~extjac.quadrature.GradedGaussRule`
  with ``faces=None`` grades toward exactly those.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from ..codistribution import Codistribution, TaskCodistribution, coordinate_dependence
from ..errors import CodistributionError, FitError, RegionError
from ..quadrature import GradedGaussRule, QuadratureRule, Region
from .base import DesignInfo
from .polynomial import MonomialBasis, PolynomialAugmenter

__all__ = [
    "RegionReport",
    "RitzSystem",
    "VariationalFit",
    "inspect_region",
    "assemble_ritz",
    "fit_variational",
    "box_moments",
    "approximation_error",
    "ApproximationError",
]


def box_moments(exponents: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """∫_box Π_j x_j^{a_j} dx for exponent rows a (..., n) ≥ 0, exactly."""
    a = np.asarray(exponents, dtype=float)
    p = a + 1.0
    return np.prod((upper**p - lower**p) / p, axis=-1)


@dataclass(frozen=True)
class RegionReport:
    """What the inspection of a region found.

    Attributes:
        dependent: Coordinates ω depends on, 0-based.
        graded_faces: {coordinate: "lower" | "upper" | "both"} where ω grows sharply.
        face_growth: {"x5 upper": ratio of ‖ω‖ on the face to ‖ω‖ 10 % inside}.
        min_leaf_determinant: Smallest leaf |det| seen on the inspection grid (1 is
            best, 0 singular) and where.
    """

    dependent: tuple[int, ...]
    graded_faces: dict[int, str]
    face_growth: dict[str, float]
    min_leaf_determinant: float
    min_leaf_determinant_at: tuple[float, ...]

    def to_dict(self) -> dict:
        return {
            "dependent": [f"x{j + 1}" for j in self.dependent],
            "graded_faces": {f"x{j + 1}": s for j, s in sorted(self.graded_faces.items())},
            "face_growth": self.face_growth,
            "min_leaf_determinant": self.min_leaf_determinant,
            "min_leaf_determinant_at": list(self.min_leaf_determinant_at),
        }


def inspect_region(
    codistribution: Codistribution,
    region: Region,
    grid: int = 5,
    growth_threshold: float = 3.0,
) -> RegionReport:
    """Check that ω is regular on the region and find its near-singular faces.

    Args:
        codistribution: ω.
        region: The box.
        grid: Grid points per dependent coordinate (faces included).
        growth_threshold: A face is near-singular if ‖ω‖ there exceeds ‖ω‖ at the
            same points moved 10 % of the width inward by this factor.

    Raises:
        RegionError: ω is not finite, or its leaf block singular, somewhere on the
            grid; or ω flips sign between neighbouring grid points, so that a
            singular configuration lies inside the region.
    """
    n = codistribution.n
    if region.n != n:
        raise RegionError(f"region has {region.n} coordinates, the robot {n}")
    dep = np.flatnonzero(codistribution.depends_on(region.lower, region.upper))
    axes = [np.linspace(region.lower[j], region.upper[j], grid) for j in dep]
    mesh = np.meshgrid(*axes, indexing="ij") if len(dep) else []
    X = np.repeat(region.center[None], int(np.prod([grid] * len(dep))), axis=0)
    for d, j in enumerate(dep):
        X[:, j] = mesh[d].ravel()
    W = codistribution._evaluate(X)  # (G, r, n), unchecked: the checks follow
    det = codistribution.leaf_determinant(X)
    finite = np.all(np.isfinite(W), axis=(1, 2))
    bad = (~finite) | (det < codistribution.singular_tol)
    if np.any(bad):
        i = int(np.argmax(bad))
        faces = [region.face(j, "lower") for j in range(n) if X[i, j] == region.lower[j]]
        faces += [region.face(j, "upper") for j in range(n) if X[i, j] == region.upper[j]]
        where = f" on {', '.join(faces)}" if faces else " inside the region"
        raise RegionError(
            f"the region touches a singularity of omega{where}: at x = {np.round(X[i], 6).tolist()} "
            f"the leaf block of the null space is singular (|det| = {det[i]:.2e}, smallest seen "
            f"{det.min():.2e}); shrink the region or choose other leaf coordinates"
        )
    # A singular set inside the region: ω blows up there and comes back with all its
    # non-leaf components flipped. Where the unit forms of grid neighbours point apart,
    # bisect; a continuous turn of ω ends the bisection, a jump persists to the end.
    shape = (grid,) * len(dep)
    for d, j in enumerate(dep):
        flat = np.arange(X.shape[0]).reshape(shape)
        a_idx = np.take(flat, range(grid - 1), axis=d).ravel()
        b_idx = np.take(flat, range(1, grid), axis=d).ravel()
        hit = _jump_between(codistribution, X[a_idx], X[b_idx])
        if hit is not None:
            raise RegionError(
                f"the region contains a singular configuration of omega near x = {np.round(hit, 6).tolist()} "
                f"(crossed along x{j + 1}): the normalisation on leaf coordinate(s) "
                f"{[f'x{c + 1}' for c in codistribution.leaf]} is singular there; shrink the region"
            )
    # near-singular faces: growth of ‖ω‖ toward each face
    graded: dict[int, str] = {}
    growth: dict[str, float] = {}
    norms = np.linalg.norm(W, axis=(1, 2))
    for j in dep:
        for side, value, inward in (
            ("lower", region.lower[j], region.lower[j] + 0.1 * region.widths[j]),
            ("upper", region.upper[j], region.upper[j] - 0.1 * region.widths[j]),
        ):
            on_face = X[:, j] == value
            Y = X[on_face].copy()
            Y[:, j] = inward
            ratio = float(np.max(norms[on_face] / np.linalg.norm(codistribution._evaluate(Y), axis=(1, 2))))
            growth[f"x{j + 1} {side}"] = ratio
            if ratio > growth_threshold:
                graded[j] = "both" if graded.get(j) not in (None, side) else side
    i = int(np.argmin(det))
    return RegionReport(tuple(int(j) for j in dep), graded, growth, float(det[i]), tuple(float(v) for v in X[i]))


def _unit(W: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):  # inf forms at a singularity
        return (W / np.linalg.norm(W, axis=2, keepdims=True)).reshape(W.shape[0], -1)


def _jump_between(codistribution: Codistribution, A: np.ndarray, B: np.ndarray, steps: int = 60):
    """A point where ω jumps (flips) on a segment A_i–B_i, or None."""
    ua, ub = _unit(codistribution._evaluate(A)), _unit(codistribution._evaluate(B))
    live = np.sum(ua * ub, axis=1) < 0
    A, B, ua, ub = A[live], B[live], ua[live], ub[live]
    for _ in range(steps):
        if A.shape[0] == 0:
            return None
        mid = 0.5 * (A + B)
        um = _unit(codistribution._evaluate(mid))
        left = np.sum(ua * um, axis=1) < 0
        right = np.sum(um * ub, axis=1) < 0
        keep = left | right  # a continuous turn makes both halves agree: dropped
        go_left = left[keep]
        A, B, ua, ub, mid, um = A[keep], B[keep], ua[keep], ub[keep], mid[keep], um[keep]
        B = np.where(go_left[:, None], mid, B)
        ub = np.where(go_left[:, None], um, ub)
        A = np.where(go_left[:, None], A, mid)
        ua = np.where(go_left[:, None], ua, um)
    if A.shape[0] == 0:
        return None
    det = codistribution.leaf_determinant(0.5 * (A + B))
    i = int(np.argmin(det))
    return 0.5 * (A[i] + B[i]) if det[i] < 1e-6 else None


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
    """

    basis: MonomialBasis
    M: np.ndarray
    N: np.ndarray
    omega_norm_sq: float
    region: Region
    rule: dict
    n_points: int
    report: RegionReport

    @property
    def condition(self) -> float:
        """Condition number of M."""
        return float(np.linalg.cond(self.M))

    def error(self, coefficients: np.ndarray) -> float:
        """E(h) for h = F φ over this basis, F of shape (r, K) or (K,)."""
        F = np.atleast_2d(np.asarray(coefficients, dtype=float))
        quad = np.einsum("ik,kl,il->", F, self.M, F)
        return float(quad - 2.0 * np.sum(F * self.N) + self.omega_norm_sq)

    def solve(self, cond_max: float = 1e12) -> np.ndarray:
        """f_i* = M⁻¹ N_i, shape (r, K).

        Raises:
            FitError: M is singular or its condition number exceeds ``cond_max``
                (e.g. a repeated monomial, or a constant, which has Dφ = 0).
        """
        cond = self.condition
        if not np.isfinite(cond) or cond > cond_max:
            zero = [self.basis.names[k] for k in np.flatnonzero(np.abs(np.diag(self.M)) == 0)]
            hint = f"; monomials with zero gradient: {zero}" if zero else "; is a monomial repeated?"
            raise FitError(f"the Ritz matrix M is singular (condition number {cond:.3g} > {cond_max:.3g}){hint}")
        return scipy.linalg.solve(self.M, self.N.T, assume_a="pos").T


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

    def summary(self) -> dict[str, Any]:
        """The numbers, JSON-ready."""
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


def _stderr_progress(min_seconds: float = 2.0) -> Callable[[int, int], None] | None:
    """A progress bar on a terminal's stderr, shown once a fit has run ``min_seconds``.

    None when stderr is not a terminal (logs and pipes stay clean).
    """
    if not (hasattr(sys.stderr, "isatty") and sys.stderr.isatty()):
        return None
    started = time.perf_counter()
    shown = {"any": False}

    def report(done: int, total: int) -> None:
        if time.perf_counter() - started < min_seconds and done < total:
            return
        if done >= total and not shown["any"]:
            return
        shown["any"] = True
        width = 30
        filled = int(width * done / max(1, total))
        end = "\n" if done >= total else ""
        sys.stderr.write(f"\rfit [{'#' * filled}{'.' * (width - filled)}] {done}/{total} points{end}")
        sys.stderr.flush()

    return report


def assemble_ritz(
    codistribution: Codistribution,
    region: Region,
    basis: MonomialBasis,
    rule: QuadratureRule,
    *,
    chunk_size: int = 1 << 16,
    progress: Callable[[int, int], None] | None = None,
) -> RitzSystem:
    """Assemble M (exact), N and ∫‖ω‖² (quadrature over the dependent coordinates).

    Raises:
        RegionError: The region does not match, or touches a singularity of ω.
        FitError: The basis is for another number of coordinates.
    """
    n = codistribution.n
    if basis.n != n:
        raise FitError(f"the basis is in {basis.n} coordinates, the robot has {n}")
    report = inspect_region(codistribution, region)
    if isinstance(rule, GradedGaussRule) and rule.faces is None:
        rule = rule.with_faces(report.graded_faces)
    dep = list(report.dependent)
    ind = [j for j in range(n) if j not in dep]
    lo, hi = region.lower, region.upper

    E = basis.exponents  # (K, n)
    K = len(basis)
    # M exactly: Σ_j E_kj E_lj ∫ x^(E_k + E_l − 2 e_j)
    M = np.zeros((K, K))
    for j in range(n):
        c = E[:, j].astype(float)
        lowered = E.copy()
        lowered[:, j] = np.maximum(lowered[:, j] - 1, 0)
        pair = lowered[:, None, :] + lowered[None, :, :]
        M += np.outer(c, c) * box_moments(pair, lo, hi)

    # gradient terms (k, j): coefficient E_kj, monomial x^(E_k − e_j), split dep / ind
    terms_k, terms_j = np.nonzero(E > 0)
    alphas = E[terms_k].copy()
    alphas[np.arange(terms_k.size), terms_j] -= 1
    ind_moment = box_moments(alphas[:, ind], lo[ind], hi[ind]) if ind else np.ones(terms_k.size)
    dep_alphas, which = np.unique(alphas[:, dep], axis=0, return_inverse=True)
    which = np.asarray(which).reshape(-1)

    r = codistribution.r
    G = np.zeros((dep_alphas.shape[0], r, n))
    omega_sq = 0.0
    total = rule.size(region, dep)
    done = 0
    base = np.repeat(region.center[None], 1, axis=0)
    for pts, w in rule.chunks(region, dep, chunk_size):
        X = np.repeat(base, pts.shape[0], axis=0)
        X[:, dep] = pts
        try:
            W = codistribution.value(X)
        except CodistributionError as exc:
            raise RegionError(f"{exc} (inside the region, between the inspection grid points)") from None
        P = np.prod(pts[:, None, :] ** dep_alphas[None, :, :], axis=2) * w[:, None]  # (N, A)
        G += np.einsum("na,nrj->arj", P, W)
        omega_sq += float(np.sum(w * np.sum(W**2, axis=(1, 2))))
        done += pts.shape[0]
        if progress is not None:
            progress(done, total)
    vol_ind = float(np.prod(hi[ind] - lo[ind])) if ind else 1.0

    N = np.zeros((r, K))
    contrib = E[terms_k, terms_j][:, None] * ind_moment[:, None] * G[which, :, terms_j]  # (T, r)
    np.add.at(N.T, terms_k, contrib)
    return RitzSystem(basis, M, N, omega_sq * vol_ind, region, rule.describe(), done, report)


def fit_variational(
    task_map,
    region: Region,
    basis: MonomialBasis,
    rule: QuadratureRule | None = None,
    *,
    codistribution: Codistribution | None = None,
    leaf=None,
    chunk_size: int = 1 << 16,
    progress: Callable[[int, int], None] | bool | None = None,
    cond_max: float = 1e12,
    label: str = "variational",
) -> VariationalFit:
    """Fit the augmenting map of least approximation error E(h) over ``region``.

    Args:
        task_map: The task (its robot and frame are recorded in the augmenter).
        region: The box D of joint space.
        basis: The monomial basis (e.g. ``MonomialBasis.full(n, 2)``).
        rule: Quadrature over the dependent coordinates (default: graded
            Gauss–Legendre toward the near-singular faces it finds).
        codistribution: ω (default: from the task map's Jacobian, normalised on
            ``leaf``); e.g. :func:`extjac.polycrank.codistribution` for Eq. 26.
        leaf: 0-based leaf coordinates for the default codistribution.
        chunk_size: Points evaluated at once (bounds the memory).
        progress: A callable (done, total), ``True`` for a bar on stderr after 2 s,
            or None.
        cond_max: Largest acceptable condition number of M.
        label: Name of the augmenter.

    Returns:
        :class:`VariationalFit`.

    Raises:
        RegionError, FitError, CodistributionError: see :func:`assemble_ritz`.
    """
    started = time.perf_counter()
    if codistribution is None:
        codistribution = TaskCodistribution(task_map, leaf=leaf)
    if codistribution.r != task_map.redundancy or codistribution.n != task_map.n:
        raise FitError(
            f"the codistribution has r = {codistribution.r}, n = {codistribution.n}; "
            f"the task r = {task_map.redundancy}, n = {task_map.n}"
        )
    if progress is True:
        progress = _stderr_progress()
    system = assemble_ritz(
        codistribution, region, basis, rule or GradedGaussRule(), chunk_size=chunk_size, progress=progress or None
    )
    F = system.solve(cond_max)
    error = system.error(F)
    info = DesignInfo(
        getattr(getattr(task_map, "robot", None), "name", ""),
        getattr(task_map, "frame", ""),
        getattr(getattr(task_map, "chart", None), "name", ""),
    )
    wall = time.perf_counter() - started
    aug = PolynomialAugmenter(
        basis,
        F,
        info,
        label=label,
        metadata={
            "design": "variational",
            "region": region.to_dict(),
            "rule": system.rule,
            "points": system.n_points,
            "leaf": [j + 1 for j in codistribution.leaf],
            "error": error,
            "relative_error": error / system.omega_norm_sq,
        },
    )
    return VariationalFit(aug, error, error / system.omega_norm_sq, system, system.condition, wall)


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
    rule: dict
    points: int
    wall_time: float


def approximation_error(
    augmenter,
    codistribution: Codistribution,
    region: Region,
    rule: QuadratureRule | None = None,
    *,
    chunk_size: int = 1 << 13,
) -> ApproximationError:
    """The variational functional E(h) for any augmenter (e.g. the geometric design),
    so that designs can be compared on one number.

    The rule runs over the coordinates that ω or Dh depend on (both detected
    numerically); the others contribute their width exactly. With a
    :class:`~extjac.quadrature.GradedGaussRule` without faces, it grades toward the
    near-singular faces of ω. The default rule is a small graded one (about 6e4
    points on POLYCRANK's D): a geometric design evaluates Dh by integrating an ODE
    at every point.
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
    dh_dep = coordinate_dependence(lambda X: augmenter.differential(X), region.lower, region.upper, samples=8)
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
    return ApproximationError(total, total / omega_sq, omega_sq, rule.describe(), count, time.perf_counter() - started)
