r"""Foliation design by optimisation: the zero-leaf (and leaf directions) of least E(h).

The paper closes with an open problem: the geometric design's quality "depends on the
choice of the joint space foliation ... It is an open problem how to increase the
quality of approximation by a proper definition of this foliation." The geometric
design is a family (:class:`~extjac.augmenters.geometric.GeometricAugmenter`): leaves
along orthonormal directions V (the paper: the coordinate x4), and a zero-leaf through
c, also the centre of the homotopy (the paper: a = π/4, b = c = 3π/4). This module
chooses (c, V) to minimise the variational functional

.. math::  E(h_{c,V}) = \sum_i \int_R \lVert Dh_i - \omega_i \rVert^2\,dx

over a region R, with ω normalised on the design's own leaves (ω V = I_r) and a fixed
tensor Gauss rule, so the objective is one smooth function of (c, V).

Method: L-BFGS-B (``scipy.optimize.minimize``), because the objective is smooth (the
characteristics depend smoothly on c and V and the nodes are fixed), has few variables
(the entries of c and of a perturbation U of V on the coordinates ω depends on), and
natural box bounds: c stays in R, so every characteristic's transverse part (a segment
to c) stays in a convex R; U stays small enough that ω V cannot become singular on the
nodes (|Σ_j ω_ij U_ja| ≤ 1/2). Gradients are central differences of the objective
(scipy's "3-point"): with forward differences the line search finds no decrease near
the optimum and stops "ABNORMAL" after twice the evaluations. The run is deterministic:
the starts are the given design and, if asked, more starts drawn from a seeded generator.
Where a trial design meets a singular ω the objective is a finite wall (ten times the
start's), which the line search backs off from.

Changing V changes the normalisation of ω (ω V = I), hence the scale of E: tilting the
leaves can shrink E by shrinking ω alone. E is therefore always measured in the start's
normalisation, on its leaf directions V₀: with M = (ω V₀)⁻¹ (r × r, pointwise),

.. math::  E_0(h) = \sum_i \int_R \lVert M (Dh - \omega) \rVert_i^2\,dx,

the same pointwise change of basis applied to Dh and ω, which changes neither the
extended Jacobian (its null space is Dh's) nor the pseudo-inverse's; E₀ = E while V = V₀.
The optimiser minimises E₀, and the design's E in its own normalisation is reported
beside it, as is the normalisation-free distribution error (:func:`distribution_error`):
the mean over R of Σ sin² of the principal angles between the rows of Dh and of ω,
i.e. between the extended Jacobian's null space and the pseudo-inverse's. The quadrature
error is measured by the same functional on a finer rule (two more Gauss nodes per
coordinate) at the start and at the optimum, and the characteristics' RK4 error by the
optimum's E with twice the steps.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize

from .._validation import integer
from ..errors import AugmenterError, CodistributionError, FitError
from ..quadrature import GaussRule, Region
from ..status import Status
from .geometric import GeometricAugmenter
from .region_check import inspect_region

__all__ = ["FREE_PARAMETERS", "QUADRATURE_TOLERANCE", "FoliationDesign", "FoliationError", "distribution_error",
           "foliation_error", "foliation_parameters", "optimise_foliation", "resolution_status", "resolved_error"]

#: What an optimisation may change.
FREE_PARAMETERS = ("zero_leaf", "direction")
#: The wall where a trial design meets a singular ω, relative to the start's E(h).
_WALL = 10.0
#: Largest |E_rule / E_finer − 1| at which E(h) counts as resolved by the quadrature.
QUADRATURE_TOLERANCE = 0.05
#: The most Gauss nodes E(h) of a geometric design is measured on: every node integrates
#: a characteristic, and the rule is a tensor one over the coordinates ω depends on
#: (6 nodes over 7 coordinates pass it; a two-arm task's 10 do not).
MAX_NODES = 1 << 18


@dataclass(frozen=True)
class FoliationError:
    """E(h) of one geometric design on fixed nodes.

    Attributes:
        error: E(h) = Σ_i ∫ ‖M (Dh − ω)‖²_i in the reference normalisation (module
            docstring; the design's own when its leaves are the reference's).
        relative_error: E(h) / ∫ ‖M ω‖².
        own_error: E(h) with ω normalised on the design's own leaves.
        distribution_error: Mean over the region of Σ sin² of the principal angles
            between the rows of Dh and of ω (0: the same null space; normalisation-free).
        points: Nodes evaluated.
    """

    error: float
    relative_error: float
    own_error: float
    distribution_error: float
    points: int

    def to_dict(self) -> dict[str, Any]:
        """The numbers, JSON-ready."""
        return {"error": self.error, "relative_error": self.relative_error, "own_error": self.own_error,
                "distribution_error": self.distribution_error, "points": self.points}


@dataclass(frozen=True)
class FoliationDesign:
    """The result of :func:`optimise_foliation`, built complete.

    Attributes:
        augmenter: The optimised design.
        initial: The design it started from.
        before: E(h) of ``initial`` on the rule's nodes.
        after: E(h) of ``augmenter`` on the same nodes.
        quadrature_error: |E_rule / E_finer − 1| at the start and at the optimum, and the
            optimum's change with twice the RK4 steps (``rk4_steps``).
        region: Where E(h) was minimised.
        free: What was optimised (:data:`FREE_PARAMETERS`).
        optimiser: Method, starts, seed, iterations, evaluations, success and message.
        status: ``CONVERGED``; ``NOT_CONVERGED`` where the quadrature does not resolve
            E(h) (``quadrature_error`` above :data:`QUADRATURE_TOLERANCE`: the numbers
            mean nothing, e.g. characteristics that run off over the region); ``MAX_STEPS``
            where L-BFGS-B used its iterations.
        reason: Why, in one line.
        wall_time: Seconds.
    """

    augmenter: GeometricAugmenter
    initial: GeometricAugmenter
    before: FoliationError
    after: FoliationError
    quadrature_error: dict[str, float]
    region: Region
    free: tuple[str, ...]
    optimiser: dict[str, Any]
    status: Status
    reason: str
    wall_time: float

    @property
    def ratio(self) -> float:
        """E(h) after / before (same nodes)."""
        return self.after.error / self.before.error

    def to_dict(self) -> dict[str, Any]:
        """The numbers and both foliations, JSON-ready."""
        return {
            "before": self.before.to_dict(), "after": self.after.to_dict(), "ratio": self.ratio,
            "quadrature_error": dict(self.quadrature_error), "region": self.region.to_dict(), "free": list(self.free),
            "initial_foliation": foliation_parameters(self.initial),
            "optimised_foliation": foliation_parameters(self.augmenter),
            "optimiser": dict(self.optimiser), "status": self.status.value, "reason": self.reason,
            "wall_time": self.wall_time,
        }


def foliation_parameters(design: GeometricAugmenter) -> dict[str, Any]:
    """The foliation of a design: leaf coordinates (1-based) or directions, and the zero-leaf."""
    leaves: dict[str, Any] = (
        {"leaf": [j + 1 for j in design.leaf]} if design.direction is None
        else {"direction": design.direction.T.tolist()}
    )
    return {**leaves, "zero_leaf": design.zero_leaf.tolist()}


class _Nodes:
    """A tensor Gauss rule over the coordinates ω depends on, fixed once for a region."""

    def __init__(self, design: GeometricAugmenter, region: Region, order: int) -> None:
        report = inspect_region(design.codistribution, region)
        self.dependent = list(report.dependent)
        rest = [j for j in range(region.n) if j not in self.dependent]
        rule = GaussRule(order)
        size = rule.check_size(region, self.dependent)  # refuses a rule too large to hold
        if size > MAX_NODES:
            raise FitError(
                f"E(h) of the geometric design needs Gauss {order} nodes over the {len(self.dependent)} coordinates "
                f"omega depends on: {order}^{len(self.dependent)} = {size:.3g} characteristics, above the limit of "
                f"{MAX_NODES} (MAX_NODES); the geometric method itself needs no fit: solve or repeat with "
                "--method geometric"
            )
        pts, w = (np.concatenate(a) for a in zip(*rule.chunks(region, self.dependent, 1 << 16), strict=True))
        self.X = region.embed(self.dependent, pts)
        self.w = w * (float(np.prod(region.widths[rest])) if rest else 1.0)
        self.volume = region.volume

    def error(self, design: GeometricAugmenter, reference: np.ndarray | None = None) -> FoliationError:
        """E(h) and the distribution error of ``design`` on these nodes, E in the normalisation
        on the ``reference`` leaf directions V₀ (n, r) (None: the design's own)."""
        D = design.differential(self.X)  # (N, r, n)
        W = design.codistribution.value(self.X)
        own = float(np.sum(self.w * np.sum((D - W) ** 2, axis=(1, 2))))
        sines = float(np.sum(self.w * _sine_squares(D, W))) / self.volume
        if reference is not None:  # M = (ω V₀)⁻¹ on both: E in the reference normalisation
            M = np.linalg.inv(W @ reference)
            D, W = M @ D, M @ W
        e = float(np.sum(self.w * np.sum((D - W) ** 2, axis=(1, 2))))
        omega = float(np.sum(self.w * np.sum(W**2, axis=(1, 2))))
        return FoliationError(e, e / omega, own, sines, int(self.X.shape[0]))


def _sine_squares(D: np.ndarray, W: np.ndarray) -> np.ndarray:
    """Σ sin² of the principal angles between the row spaces of D and W, shape (N,):
    r − ‖Q_Dᵀ Q_W‖²_F with Q orthonormal bases of the rows."""
    QD = np.linalg.qr(np.swapaxes(D, 1, 2))[0]
    QW = np.linalg.qr(np.swapaxes(W, 1, 2))[0]
    C = np.swapaxes(QD, 1, 2) @ QW
    return np.maximum(D.shape[1] - np.sum(C**2, axis=(1, 2)), 0.0)


def foliation_error(design: GeometricAugmenter, region: Region, order: int = 4) -> FoliationError:
    """E(h) of a geometric design over ``region`` by a tensor Gauss rule of ``order`` nodes
    on each coordinate ω depends on (the others contribute their width exactly).

    Raises:
        RegionError: The region touches a singularity of ω.
        CodistributionError: ω is singular at a node or along a characteristic.
    """
    return _Nodes(design, region, integer(order, "order", minimum=1, maximum=32)).error(design)


def distribution_error(design: GeometricAugmenter, region: Region, order: int = 4) -> float:
    """The mean Σ sin² of the principal angles between Dh's and ω's rows over ``region``."""
    return foliation_error(design, region, order).distribution_error


class _Parameters:
    """θ ↦ design: c on the free coordinates, and V = orth(V₀ + U) with U on the coordinates ω depends on."""

    def __init__(self, design: GeometricAugmenter, nodes: _Nodes, region: Region, free: tuple[str, ...]) -> None:
        self.design = design
        n, r = design.n, design.r
        leaf = set(design.leaf) if design.direction is None else set()
        movable = [j for j in nodes.dependent if j not in leaf]  # a leaf coordinate's entry of c or U does nothing
        self.c_coords = movable if "zero_leaf" in free else []
        self.u_coords = movable if "direction" in free else []
        V0 = np.eye(n)[:, list(design.leaf)] if design.direction is None else np.array(design.direction)
        self.V0 = V0
        bounds = [(float(region.lower[j]), float(region.upper[j])) for j in self.c_coords]
        if self.u_coords:
            W = np.abs(design.codistribution.value(nodes.X))  # (N, r, n), normalised on V0
            peak = np.max(W[:, :, self.u_coords], axis=(0, 1))
            beta = 0.5 / (r * len(self.u_coords) * np.maximum(peak, 1e-12))
            bounds += [(-float(b), float(b)) for b in beta for _ in range(r)]
        self.bounds = bounds

    def start(self, c: np.ndarray) -> np.ndarray:
        """θ of a design through c with the initial directions."""
        return np.concatenate([c[self.c_coords], np.zeros(len(self.u_coords) * self.design.r)])

    def design_at(self, theta: np.ndarray) -> GeometricAugmenter:
        """The design θ describes."""
        c = np.array(self.design.zero_leaf)
        k = len(self.c_coords)
        c[self.c_coords] = theta[:k]
        if not self.u_coords:
            return self.design._replace(zero_leaf=c)
        U = np.zeros_like(self.V0)
        U[self.u_coords] = theta[k:].reshape(len(self.u_coords), self.design.r)
        return self.design._replace(zero_leaf=c, direction=self.V0 + U)


def optimise_foliation(
    design: GeometricAugmenter,
    region: Region,
    *,
    free: Sequence[str] = ("zero_leaf",),
    order: int = 4,
    starts: int = 1,
    seed: int = 0,
    max_iterations: int = 60,
) -> FoliationDesign:
    """The foliation of least E(h) over ``region``, starting from ``design`` (module docstring).

    Args:
        design: The geometric design to start from (its ω, steps and Dh method are kept).
        region: Where E(h) is minimised (inside the regular region of ω).
        free: What to optimise: ``"zero_leaf"`` (c on the coordinates ω depends on,
            within ``region``) and/or ``"direction"`` (the leaf directions).
        order: Gauss nodes per coordinate ω depends on (the finer check uses order + 2).
        starts: The design itself and ``starts − 1`` more, with c drawn uniformly in
            ``region`` by a generator seeded with ``seed``.
        seed: Seed of the extra starts (≥ 0).
        max_iterations: L-BFGS-B iterations per start.

    Returns:
        :class:`FoliationDesign`.

    Raises:
        AugmenterError: Nothing (or something unknown) to optimise.
        RegionError: The region touches a singularity of ω.
        CodistributionError: ω is singular at the start's nodes.
    """
    started = time.perf_counter()
    free_t = _check_free(free)
    order = integer(order, "order", minimum=1, maximum=30)
    starts = integer(starts, "starts", minimum=1, maximum=100)
    seed = integer(seed, "seed", minimum=0)
    max_iterations = integer(max_iterations, "max_iterations", minimum=1, maximum=10_000)
    if design.n != region.n:
        raise FitError(f"the design has n = {design.n} coordinates but the region has {region.n}")
    nodes = _Nodes(design, region, order)
    params = _Parameters(design, nodes, region, free_t)
    # E in the start's normalisation when the leaves move (module docstring); the same E otherwise
    ref = params.V0 if "direction" in free_t else None
    before = nodes.error(design, ref)
    objective = _Objective(params, nodes, before.error, ref)
    rng = np.random.default_rng(seed)
    points = [np.array(design.zero_leaf)]
    for _ in range(starts - 1):
        c = np.array(design.zero_leaf)
        c[params.c_coords] = region.lower[params.c_coords] + rng.random(len(params.c_coords)) * region.widths[
            params.c_coords]
        points.append(c)
    best, runs = None, []
    for c in points:
        # ftol: E's quadrature is good to ~1e-3, so relative progress below 1e-9 is noise
        res = scipy.optimize.minimize(objective, params.start(c), method="L-BFGS-B", jac="3-point",
                                      bounds=params.bounds, options={"maxiter": max_iterations, "ftol": 1e-9})
        runs.append({"fun": float(res.fun) * objective.scale, "iterations": int(res.nit), "evaluations": int(res.nfev),
                     "success": bool(res.success), "message": str(res.message),
                     "projected_gradient": _projected_gradient(res, params.bounds)})
        if best is None or res.fun < best.fun:
            best = res
    assert best is not None
    optimised = params.design_at(best.x)
    after = nodes.error(optimised, ref)
    finer = _Nodes(design, region, order + 2)
    quadrature = {"before": _change(before.error, finer.error(design, ref).error),
                  "after": _change(after.error, finer.error(optimised, ref).error),
                  "rk4_steps": _change(after.error,
                                       nodes.error(optimised.with_steps(2 * optimised.settings.steps), ref).error)}
    optimiser = {"method": "L-BFGS-B", "starts": starts, "seed": seed, "runs": runs,
                 "evaluations": objective.calls, "walls": objective.walls, "rule": f"Gauss {order} per coordinate",
                 "finer_rule": f"Gauss {order + 2} per coordinate", "nodes": before.points}
    status, reason = _status(quadrature, best, order, max_iterations, _projected_gradient(best, params.bounds))
    return FoliationDesign(optimised, design, before, after, quadrature, region, free_t, optimiser, status, reason,
                           time.perf_counter() - started)


#: Largest |projected gradient| of the scaled objective (E / E_start per rad) at a stop counted as stationary.
GRADIENT_TOLERANCE = 1e-4


def _status(quadrature: dict[str, float], best: Any, order: int, max_iterations: int,
            gradient: float) -> tuple[Status, str]:
    """CONVERGED, or why not (the quadrature first: without it the optimum means nothing).

    L-BFGS-B's line search may end "ABNORMAL" at the optimum, where the finite-difference
    gradient is no longer accurate enough to find a decrease: that counts as converged
    when the projected gradient is below :data:`GRADIENT_TOLERANCE`.
    """
    status, reason = resolution_status(max(quadrature.values()), order)
    if not status.success:
        return status, reason
    if best.success:
        return Status.CONVERGED, f"L-BFGS-B converged: {best.message}"
    if best.nit >= max_iterations:
        return Status.MAX_STEPS, f"L-BFGS-B used its {max_iterations} iterations (projected gradient {gradient:.1e})"
    if gradient <= GRADIENT_TOLERANCE:
        return Status.CONVERGED, (f"L-BFGS-B stopped at a stationary point (projected gradient {gradient:.1e}; "
                                  f"its line search: {best.message.strip()})")
    return Status.NOT_CONVERGED, f"L-BFGS-B stopped with projected gradient {gradient:.1e}: {best.message}"


def resolution_status(change: float, order: int) -> tuple[Status, str]:
    """Whether E(h) is resolved: CONVERGED when the finer rule (``order`` + 2 Gauss nodes)
    and twice the RK4 steps change it by at most :data:`QUADRATURE_TOLERANCE`
    (relative), else NOT_CONVERGED with the reason and what to do."""
    if change <= QUADRATURE_TOLERANCE:
        return Status.CONVERGED, ""
    return Status.NOT_CONVERGED, (
        f"E(h) is not resolved over this region (a finer rule, Gauss {order + 2} against {order}, or twice the RK4 "
        f"steps changes it by {100 * change:.3g} %, above {100 * QUADRATURE_TOLERANCE:g} %): h varies too fast "
        "(its characteristics run off); shrink the region or choose other leaf coordinates")


def resolved_error(design: GeometricAugmenter, region: Region, order: int) -> tuple[FoliationError, float]:
    """E(h) on Gauss ``order`` nodes and its relative change on Gauss ``order`` + 2 nodes or
    with twice the RK4 steps (the larger of the two)."""
    nodes = _Nodes(design, region, order)
    error = nodes.error(design)
    finer = _Nodes(design, region, order + 2).error(design).error
    return error, max(_change(error.error, finer),
                      _change(error.error, nodes.error(design.with_steps(2 * design.settings.steps)).error))


def _change(value: float, better: float) -> float:
    """|value / better − 1|, 0 when both vanish, inf when only ``better`` does."""
    if better == 0.0:
        return 0.0 if value == 0.0 else float("inf")
    return abs(value / better - 1)


def _projected_gradient(res: Any, bounds: list[tuple[float, float]]) -> float:
    """max |g| over the variables, g the gradient with its components pointing out of the box at an
    active bound dropped (0 without variables)."""
    g = np.asarray(res.jac, dtype=float)
    if g.size == 0:
        return 0.0
    x = np.asarray(res.x, dtype=float)
    lo, hi = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])
    g = np.where((x <= lo) & (g > 0), 0.0, np.where((x >= hi) & (g < 0), 0.0, g))
    return float(np.max(np.abs(g)))


class _Objective:
    """θ ↦ E(h_θ) on the fixed nodes; a finite wall where ω is singular for θ."""

    def __init__(self, params: _Parameters, nodes: _Nodes, start: float, reference: np.ndarray | None) -> None:
        self.params, self.nodes, self.reference = params, nodes, reference
        self.scale = start if start > 0 else 1.0
        self.wall = _WALL * self.scale
        self.calls = self.walls = 0

    def __call__(self, theta: np.ndarray) -> float:
        """E(h_θ) / E(h_start): scaled to 1 at the start, so that L-BFGS-B's absolute
        tolerances mean the same on every robot (E itself may be 1e-6 or 1e5)."""
        self.calls += 1
        try:
            value = self.nodes.error(self.params.design_at(np.asarray(theta, dtype=float)), self.reference).error
        except (CodistributionError, AugmenterError, np.linalg.LinAlgError):
            value = np.inf
        if not np.isfinite(value) or value > self.wall:
            self.walls += 1
            value = self.wall
        return float(value) / self.scale


def _check_free(free: Sequence[str]) -> tuple[str, ...]:
    """The parameters to optimise, checked."""
    items = (free,) if isinstance(free, str) else tuple(free)
    bad = [f for f in items if f not in FREE_PARAMETERS]
    if not items or bad:
        raise AugmenterError(f"free parameters must be some of {', '.join(FREE_PARAMETERS)}, got {list(items)}")
    return tuple(f for f in FREE_PARAMETERS if f in items)

