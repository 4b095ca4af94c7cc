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

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..codistribution import Codistribution
from ..errors import CodistributionError, RegionError
from ..quadrature import QuadratureRule, Region

__all__ = ["ChunkRunner", "ChunkSums", "GradientTerms", "InProcess", "MomentJob", "factor_products",
           "monomial_values"]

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


def factor_products(
    points: int, codes: np.ndarray, table: Callable[[int, int], np.ndarray]
) -> np.ndarray:
    """Π_c table(c)[codes[a, c]]: the factors' values, shape (points, A), one coordinate at a time.

    Factor-major (A, points) inside, and along each coordinate only the factors with a
    nonzero code (a degree-d factor has at most d of them), whole rows gathered: no
    (points, A, d) intermediate (for a 100-joint chain, gigabytes a chunk), and several
    times faster than gathering every column.

    Args:
        points: N.
        codes: Integer codes (A, d); code 0 is the factor 1 along that coordinate.
        table: ``table(c, top)``, the values along coordinate c of every code up to
            ``top``, shape (≥ top + 1, N).
    """
    F = np.ones((codes.shape[0], points))
    for c in range(codes.shape[1]):
        nonzero = np.flatnonzero(codes[:, c])
        if nonzero.size:
            F[nonzero] *= table(c, int(codes[:, c].max()))[codes[nonzero, c]]
    return F.T


def monomial_values(pts: np.ndarray, alphas: np.ndarray) -> np.ndarray:
    """Π_k pts[:, k]^alphas[a, k], shape (N, A): :func:`factor_products` of the powers
    1, x, x², … made by repeated products (one multiplication each, no pow)."""

    def powers(c: int, top: int) -> np.ndarray:
        out = np.empty((top + 1, pts.shape[0]))
        out[0] = 1.0
        for p in range(1, top + 1):
            out[p] = out[p - 1] * pts[:, c]
        return out

    return factor_products(pts.shape[0], np.asarray(alphas), powers)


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


#: Called with (points summed, total points) as a runner adds chunks.
Progress = Callable[[int, int], None]


class ChunkRunner(ABC):
    """Computes every chunk of a job and adds the sums in index order."""

    @property
    @abstractmethod
    def workers(self) -> int:
        """Processes computing chunks (for the cost model's estimate)."""

    @abstractmethod
    def run(self, job: MomentJob, progress: Progress | None = None) -> ChunkSums:
        """The sums of all of ``job``'s chunks, added in index order.

        Args:
            job: The chunks.
            progress: Called with (points summed, total points) as chunks are added.
        """


class InProcess(ChunkRunner):
    """Every chunk in this process, one after the other."""

    @property
    def workers(self) -> int:
        return 1

    def run(self, job: MomentJob, progress: Progress | None = None) -> ChunkSums:
        total = job.empty()
        for index in range(job.chunks):
            total = total.plus(job.chunk(index))
            if progress is not None:
                progress(total.points, job.points)
        return total
