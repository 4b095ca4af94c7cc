r"""What a variational fit costs before it runs: memory, chunks, flops and time.

The fit is a map-reduce over the quadrature points (see
:mod:`~extjac.augmenters.ritz_moments`): each chunk of points adds its moments of ω to
G (A × r × n numbers), and the client solves the K × K Ritz system. With K basis
functions, A distinct dependent factors of their gradients, r forms over n
coordinates, P points over the d coordinates ω depends on, and m = n − r:

.. math::

    \text{memory} &= 8\,(3K^2 + A r n) + 8\,c\,(2A + 4n^2) \text{ bytes, for chunks of } c \text{ points},\\
    \text{flops}  &= P\,\bigl(\underbrace{\tfrac23 m^3 + 2 m^2 n}_{\omega}
                     + \underbrace{A d}_{\text{factors}} + \underbrace{2 A r n}_{\text{moments}}\bigr)
                     + \underbrace{2 K^2 n + \tfrac13 K^3}_{M \text{ and its solve}}.

The three K × K matrices are M, its Cholesky factor and, for Legendre polynomials,
the map back to monomials (for monomials, M's assembly's temporaries, kept as
large). The chunk c is the largest that keeps the memory within the budget (at most
:data:`MAX_CHUNK` points); below :data:`MIN_FIT_CHUNK` points the fit is refused
before any work. The time is estimated from measurements on this machine, not
from the flop count: the seconds a point of the sample chunk took, and the rate of
a dense matrix product for M's solve.
"""

from __future__ import annotations

import time
from typing import Any, NamedTuple

import numpy as np

from .._validation import integer
from ..errors import FitError

__all__ = ["DEFAULT_FIT_MEMORY", "MAX_CHUNK", "MAX_FIT_MEMORY", "MIN_FIT_CHUNK", "FitCost", "fit_cost",
           "matrix_flop_rate"]

#: The default memory budget of a fit's working set (bytes): M, the moments and one
#: chunk of points. The process itself (Python, Pinocchio, the robot) comes on top.
DEFAULT_FIT_MEMORY = 512 << 20
#: The largest budget accepted (bytes).
MAX_FIT_MEMORY = 1 << 40
#: The smallest chunk of points a fit is made to evaluate at once to fit its budget
#: (fewer would cost more in overhead than in arithmetic).
MIN_FIT_CHUNK = 1024
#: The largest chunk: beyond it a chunk's arrays stop paying off in speed.
MAX_CHUNK = 1 << 16


class FitCost(NamedTuple):
    """The cost of a fit, from its sizes (see the module's formulas).

    Attributes:
        points: P, quadrature points over the dependent coordinates.
        basis_size: K. factors: A. forms: r. coordinates: n. dependent: d.
        chunk_size: c, points a chunk. chunks: ⌈P / c⌉.
        fixed_bytes: 8 (3K² + A r n): M, its factor (and the map to monomials) and the moments.
        chunk_bytes: 8 c (2A + 4n²): one chunk's factors and forms.
        memory: The budget (bytes).
        flops: The module's flop count.
        seconds_per_point: Measured on a sample chunk (s), or None before it is.
        matrix_rate: Measured flops per second of a dense product, or None.
    """

    points: int
    basis_size: int
    factors: int
    forms: int
    coordinates: int
    dependent: int
    chunk_size: int
    chunks: int
    fixed_bytes: int
    chunk_bytes: int
    memory: int
    flops: float
    seconds_per_point: float | None = None
    matrix_rate: float | None = None

    @property
    def total_bytes(self) -> int:
        """The working set of the process that holds M (bytes), the largest of: M with its
    factor and the moments, plus one chunk."""
        return self.fixed_bytes + self.chunk_bytes

    def seconds(self, workers: int) -> float | None:
        """Estimated wall time (s) on ``workers`` processes: the points shared among them,
        M's assembly and solve on the client; None before the measurements."""
        if self.seconds_per_point is None or self.matrix_rate is None:
            return None
        K, n = self.basis_size, self.coordinates
        solve = (2.0 * K * K * n + K**3 / 3.0) / self.matrix_rate
        return self.points * self.seconds_per_point / max(1, workers) + solve

    def measured(self, seconds_per_point: float, matrix_rate: float) -> FitCost:
        """This cost with the time measurements."""
        return self._replace(seconds_per_point=float(seconds_per_point), matrix_rate=float(matrix_rate))

    def to_dict(self, workers: tuple[int, ...] = (1,)) -> dict[str, Any]:
        """The numbers, JSON-ready, with the estimated seconds for each worker count."""
        out: dict[str, Any] = self._asdict()
        out["total_bytes"] = self.total_bytes
        out["seconds"] = {str(w): self.seconds(w) for w in workers}
        return out


def fit_cost(
    *, basis_size: int, factors: int, forms: int, coordinates: int, dependent: int, points: int,
    memory: int = DEFAULT_FIT_MEMORY, chunk_size: int = MAX_CHUNK,
) -> FitCost:
    """The cost of a fit of these sizes, its chunk sized to the memory budget.

    Args:
        basis_size: K. factors: A. forms: r. coordinates: n. dependent: d.
        points: P.
        memory: The budget of the working set (bytes).
        chunk_size: The largest chunk wanted (points).

    Raises:
        FitError: M and the moments with :data:`MIN_FIT_CHUNK` points (or all P, if
            fewer) exceed the budget: the message gives the sizes, the budget and
            what to change.
    """
    memory = integer(memory, "memory", minimum=1, maximum=MAX_FIT_MEMORY)
    K, A, r, n = basis_size, max(1, factors), forms, coordinates
    fixed = 8 * (3 * K * K + A * r * n)
    per_point = 8 * (2 * A + 4 * n * n)
    smallest = max(1, min(points, MIN_FIT_CHUNK))
    room = (memory - fixed) // per_point
    if room < smallest:
        need = fixed + smallest * per_point
        raise FitError(
            f"the fit needs {_gib(need)} (M is K x K with K = {K} basis functions: {_gib(8 * K * K)}, three "
            f"times over with its factor; "
            f"{smallest} points at once: {_gib(smallest * per_point)}), above the memory budget of {_gib(memory)}; "
            "lower --degree, use fewer --basis-coordinates, or raise --memory"
        )
    chunk = int(max(1, min(chunk_size, room, points)))
    m = n - r
    per = 2.0 / 3.0 * m**3 + 2.0 * m * m * n + A * dependent + 2.0 * A * r * n
    flops = points * per + 2.0 * K * K * n + K**3 / 3.0
    return FitCost(points, K, A, r, n, dependent, chunk, -(-points // chunk), fixed, chunk * per_point, memory,
                   flops)


def matrix_flop_rate(size: int = 256, repeats: int = 3) -> float:
    """Flops per second of a dense ``size`` × ``size`` product on this machine (the
    fastest of ``repeats``): the rate M's solve is estimated with."""
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((2, size, size))
    best = float("inf")
    for _ in range(max(1, repeats)):
        started = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - started)
    return 2.0 * size**3 / max(best, 1e-9)


def _gib(nbytes: float) -> str:
    return f"{nbytes / 2**30:.3g} GiB" if nbytes >= 2**30 else f"{nbytes / 2**20:.3g} MiB"
