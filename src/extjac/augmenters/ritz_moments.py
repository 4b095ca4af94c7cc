r"""The map-reduce of a variational fit: the moments of ω over chunks of a quadrature rule.

The load vector of the Ritz equations needs, for every dependent factor F_a of the
basis gradients (a monomial, or a product of scaled Legendre polynomials and their
derivatives, over the coordinates ω depends on),

.. math::  G_a = \int F_a(x_{dep})\, \omega(x)\, dx_{dep},\qquad
           S = \int \lVert \omega(x) \rVert^2\, dx_{dep}.

Both are sums over quadrature points, so a :class:`MomentJob` splits them into
chunks that anyone can compute from the job and the chunk's index alone (the rule
makes the chunk's points: nothing but the job travels to a worker). The sums are
added in the order of the chunks' indices wherever they were computed, so a fit's
result does not depend on who computed which chunk.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..codistribution import Codistribution
from ..errors import CodistributionError, RegionError
from ..quadrature import QuadratureRule, Region

__all__ = ["ChunkSums", "GradientTerms", "MomentJob", "monomial_values"]

#: The values of the dependent factors at points: (points (N, d), factors (A, d)) → (N, A).
FactorValues = Callable[[np.ndarray, np.ndarray], np.ndarray]


class GradientTerms(NamedTuple):
    r"""The nonzero terms of the basis gradients ∂φ_k/∂x_j, each split into a factor in
    the independent coordinates (integrated exactly) and a dependent factor F_a (a
    moment of ω by quadrature, shared by equal factors), so that

    .. math::  N_{ik} = \\sum_{\text{terms } (k, j)} \text{coefficient} \\cdot
               \text{ind\\_moment} \\cdot G_{\text{which}, i, j}.
    """

    k: np.ndarray  #: (T,) basis function of each term
    j: np.ndarray  #: (T,) coordinate it is differentiated along
    coefficient: np.ndarray  #: (T,) the term's constant factor
    ind_moment: np.ndarray  #: (T,) exact integral of its independent part
    dep_alphas: np.ndarray  #: (A, len(dep)) distinct dependent factors (monomial exponents or Legendre codes)
    which: np.ndarray  #: (T,) row of ``dep_alphas`` of each term


class ChunkSums(NamedTuple):
    """The sums of one chunk (or of several, added in order).

    Attributes:
        moments: Σ_p w_p F_a(x_p) ω(x_p), shape (A, r, n).
        omega_norm_sq: Σ_p w_p ‖ω(x_p)‖².
        points: How many points were summed.
    """

    moments: np.ndarray
    omega_norm_sq: float
    points: int

    def plus(self, other: ChunkSums) -> ChunkSums:
        """The sums of this chunk followed by ``other``."""
        return ChunkSums(self.moments + other.moments, self.omega_norm_sq + other.omega_norm_sq,
                         self.points + other.points)


def monomial_values(pts: np.ndarray, alphas: np.ndarray) -> np.ndarray:
    """Π_k pts[:, k]^alphas[a, k], shape (N, A), one coordinate at a time.

    The products of ``np.prod(pts[:, None] ** alphas, axis=2)`` (integer powers by
    repeated multiplication) without its (N, A, d) intermediate (for a 100-joint
    chain, gigabytes a chunk).
    """
    # factor-major (A, N), and only the monomials containing each coordinate: rows gathered whole
    P = np.ones((alphas.shape[0], pts.shape[0]))
    for k in range(alphas.shape[1]):
        e = alphas[:, k]
        nonzero = np.flatnonzero(e)
        if nonzero.size == 0:
            continue
        # the powers 1, x, x², ... by repeated products and picked per monomial: one
        # multiplication each instead of a call to pow per entry
        powers = np.empty((int(e.max()) + 1, pts.shape[0]))
        powers[0] = 1.0
        for p in range(1, powers.shape[0]):
            powers[p] = powers[p - 1] * pts[:, k]
        P[nonzero] *= powers[e[nonzero]]
    return P.T


@dataclass(frozen=True, eq=False)
class MomentJob:
    """The moments G and S of ω over a rule, as independent chunks.

    Attributes:
        codistribution: ω.
        region: The box D.
        rule: The quadrature over the dependent coordinates.
        dependent: The coordinates ω depends on (0-based), the rule's coordinates.
        factors: The dependent factors' parameters, shape (A, d), read by ``values``.
        chunk_size: Points a chunk.
        values: The factors' values at points (e.g. :func:`monomial_values`).
    """

    codistribution: Codistribution
    region: Region
    rule: QuadratureRule
    dependent: tuple[int, ...]
    factors: np.ndarray
    chunk_size: int
    values: FactorValues = monomial_values

    @property
    def chunks(self) -> int:
        """Number of chunks."""
        return self.rule.chunk_count(self.region, self.dependent, self.chunk_size)

    @property
    def points(self) -> int:
        """Number of points over all chunks."""
        return self.rule.size(self.region, self.dependent) if self.dependent else 1

    def empty(self) -> ChunkSums:
        """The sums of no chunk."""
        return ChunkSums(np.zeros((self.factors.shape[0], self.codistribution.r, self.codistribution.n)), 0.0, 0)

    def chunk(self, index: int) -> ChunkSums:
        """The sums of chunk ``index`` (0-based, below :attr:`chunks`).

        Raises:
            RegionError: ω is singular at a point of the chunk (between the points of
                the region's inspection).
        """
        pts, w = self.rule.chunk(self.region, self.dependent, self.chunk_size, index)
        X = self.region.embed(list(self.dependent), pts)
        try:
            W = self.codistribution.value(X)
        except CodistributionError as exc:
            raise RegionError(f"{exc} (inside the region, between the inspection grid points)") from None
        F = self.values(pts, self.factors) * w[:, None]  # (N, A)
        # one matrix product (BLAS) rather than einsum's loops: the step that grows with A
        moments = (F.T @ W.reshape(W.shape[0], -1)).reshape(F.shape[1], *W.shape[1:])
        return ChunkSums(moments, float(np.sum(w * np.sum(W**2, axis=(1, 2)))), int(pts.shape[0]))
