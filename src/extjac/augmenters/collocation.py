r"""Chebyshev collocation of the characteristic equation of a geometric design (r = 1).

A solver step needs Dh at one configuration, i.e. the ODE at 2n + 1 points or with
its sensitivity: a small batch, where numpy's per-call overhead and not arithmetic
sets the cost. The collocation therefore puts all time nodes in one batch: z is
represented on M Chebyshev–Lobatto nodes of [0, 1] and the integral equation

.. math::  z(t_i) = z(1) - \sum_j S_{ij}\, f(t_j, z_j),\qquad
           f(t, z) = -\,\omega(\Phi_t(y, z))\cdot\tilde X(y),

(S the spectral integration matrix) is solved by Picard iteration, one batched ω
evaluation per sweep; the error decays exponentially in M and the sweeps converge
like L^k / k! (L the Lipschitz constant of f in z on [0, 1]). The variational
equation s_i = e_k − Σ_j S_ij (a_j s_j + g_j) is linear in s: one M × M solve per
point. Points whose sweeps do not converge are reported, for the caller to
integrate by RK4 (:class:`~extjac.augmenters.geometric.GeometricAugmenter` does).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ..codistribution import Codistribution

__all__ = ["ChebyshevNodes", "Collocation", "chebyshev_integration", "collocate"]


class ChebyshevNodes(NamedTuple):
    """Chebyshev–Lobatto nodes of [0, 1] and their integration matrix.

    Attributes:
        t: The nodes, ascending, t_0 = 0, t_{M−1} = 1, shape (M,).
        S: ∫_{t_i}^1 p(τ) dτ = Σ_j S_ij p(t_j) for every polynomial p of degree < M, shape (M, M).
    """

    t: np.ndarray
    S: np.ndarray


class Collocation(NamedTuple):
    """The collocated characteristics of a batch of B points.

    Attributes:
        h: z(0), shape (B,); meaningless where not ``converged``.
        Dh: s(0), shape (B, n), or None when not asked for.
        converged: (B,) bool: the Picard sweeps reached the nodes' accuracy.
    """

    h: np.ndarray
    Dh: np.ndarray | None
    converged: np.ndarray


def chebyshev_integration(M: int) -> ChebyshevNodes:
    """The M Chebyshev–Lobatto nodes of [0, 1] and their integration matrix (:class:`ChebyshevNodes`)."""
    from numpy.polynomial import chebyshev as C

    u = -np.cos(np.pi * np.arange(M) / (M - 1))  # nodes in [−1, 1], ascending
    coef = np.linalg.inv(C.chebvander(u, M - 1))  # column j: Chebyshev coefficients of ℓ_j
    anti = C.chebint(coef, axis=0)  # antiderivatives in u
    at_nodes = C.chebvander(u, M) @ anti
    at_one = C.chebvander(np.array([1.0]), M) @ anti
    return ChebyshevNodes((u + 1.0) / 2.0, 0.5 * (at_one - at_nodes))  # dt = du / 2


def collocate(
    codistribution: Codistribution,
    zero_leaf: np.ndarray,
    k: int,
    x: np.ndarray,
    nodes: ChebyshevNodes,
    max_sweeps: int,
    with_sensitivity: bool,
) -> Collocation:
    """h (and Dh) by collocation in t, leaves along the coordinate x_k (r = 1).

    Args:
        codistribution: ω, normalised so that ω_k = 1.
        zero_leaf: The point c (its entry k is 0), shape (n,).
        k: The leaf coordinate, 0-based.
        x: The points, shape (B, n).
        nodes: :func:`chebyshev_integration` of the design's M.
        max_sweeps: Picard sweeps at most.
        with_sensitivity: Whether to compute Dh too.
    """
    Xt = x - zero_leaf  # X̃(y) = (y − c, 0)
    Xt[:, k] = 0.0
    z1 = x[:, k].copy()
    t = nodes.t
    # Φ_t(y, ·) at every node: the transverse part does not depend on z
    P = t[:, None, None] * x[None] + (1.0 - t)[:, None, None] * zero_leaf[None, None]
    with np.errstate(all="ignore"):
        # only the leaf coordinate changes from sweep to sweep: a closed form
        # precomputes the rest (Eq. 26: four of its six sines)
        sweep = codistribution.leaf_sweep(P.reshape(-1, x.shape[1]), k)
    Z, converged = _picard(sweep, P.shape, Xt, z1, nodes.S, max_sweeps)
    h = Z[0].copy()
    P[:, :, k] = Z
    w = _checked_forms(codistribution, sweep, P, Z, converged)
    Dh = _sensitivity(codistribution, k, P, Xt, w, nodes) if with_sensitivity else None
    return Collocation(h, Dh, converged)


def _picard(
    sweep: Callable[[np.ndarray], np.ndarray],
    shape: tuple[int, ...],
    Xt: np.ndarray,
    z1: np.ndarray,
    S: np.ndarray,
    max_sweeps: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Picard sweeps of z(t_i) = z(1) − Σ_j S_ij f(t_j, z_j) on the nodes.

    Args:
        sweep: ω at the nodes with a new leaf coordinate (:meth:`Codistribution.leaf_sweep`).
        shape: (M, B, n), the nodes of every point.
        Xt: X̃(y), shape (B, n).
        z1: z(1) = x_k, shape (B,).
        S: The integration matrix, (M, M).
        max_sweeps: Sweeps at most.

    Returns:
        (Z, shape (M, B), node 0 is t = 0; converged, shape (B,) bool).
    """
    Z = np.repeat(z1[None], shape[0], axis=0)  # (M, B)
    tol = 1e-12 * (1.0 + np.abs(z1))  # the nodes' own accuracy
    limit = float(tol.min())
    previous = 0.0  # no ratio before the second sweep
    with np.errstate(all="ignore"):
        for _ in range(max_sweeps):
            # unchecked ω inside the sweeps: a non-finite sweep ends the loop and
            # those points go to RK4, which raises at a singularity; the converged
            # nodes are checked afterwards
            F = -np.einsum("mbn,bn->mb", sweep(Z.reshape(-1)).reshape(shape), Xt)
            Z_new = z1[None] - S @ F
            diff = np.abs(Z_new - Z)
            Z = Z_new
            worst = diff.max()
            # the sweeps contract faster and faster (like L^k / k!): the error left
            # after this sweep is about worst * (worst / previous), which saves the
            # last sweep when it is already below the nodes' accuracy
            rate = min(1.0, worst / previous) if previous > 0 else 1.0
            if worst * rate <= limit or not worst < np.inf:  # one reduction a sweep
                break
            previous = worst
    rate = min(1.0, worst / previous) if previous > 0 and worst < np.inf else 1.0
    converged = diff.max(axis=0) * rate <= tol  # NaN compares False
    return Z, converged


def _checked_forms(
    codistribution: Codistribution,
    sweep: Callable[[np.ndarray], np.ndarray],
    P: np.ndarray,
    Z: np.ndarray,
    converged: np.ndarray,
) -> np.ndarray:
    """ω at the nodes P (M, B, n) with leaf coordinate Z, shape (M, B, n); the
    converged points' nodes pass the singularity check."""
    n = P.shape[2]
    with np.errstate(all="ignore"):  # non-converged points are replaced by RK4's
        w = sweep(Z.reshape(-1)).reshape(P.shape)
    if np.any(converged):
        codistribution.check(P[:, converged].reshape(-1, n), w[:, converged].reshape(-1, 1, n))
    return w


def _sensitivity(
    codistribution: Codistribution, k: int, P: np.ndarray, Xt: np.ndarray, w: np.ndarray, nodes: ChebyshevNodes
) -> np.ndarray:
    """Dh = s(0) from the collocated variational equation, shape (B, n).

    s_i = e_k − Σ_j S_ij (a_j s_j + g_j) is linear in s: one M × M solve per point.

    Args:
        codistribution: ω.
        k: The leaf coordinate.
        P: The converged nodes Φ_t(y, z(t)), shape (M, B, n).
        Xt: X̃(y), shape (B, n).
        w: ω at the nodes, shape (M, B, n).
        nodes: The nodes and their integration matrix.
    """
    t, S = nodes
    M, B, n = P.shape
    with np.errstate(all="ignore"):
        Dw = codistribution.jacobian_unchecked(P.reshape(-1, n))[:, 0].reshape(M, B, n, n)
    wX = np.einsum("bj,mbjl->mbl", Xt, Dw)
    a = -wX[:, :, k]  # (M, B)
    g = -(t[:, None, None] * wX + w)
    g[:, :, k] = 0.0
    A = np.eye(M)[None] + S[None] * np.moveaxis(a, 0, 1)[:, None, :]  # (B, M, M)
    rhs = -np.einsum("ij,bjl->bil", S, np.moveaxis(g, 0, 1))
    rhs[:, :, k] += 1.0
    return np.linalg.solve(A, rhs)[:, 0, :]  # node 0 is t = 0
