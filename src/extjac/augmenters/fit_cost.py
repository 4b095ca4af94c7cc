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
before any work. This memory is the budget's bound on the fit's own arrays; the time
and the process's peak resident set are estimated from measurements on this machine,
not from the flop count (:mod:`~extjac.augmenters.fit_timing`).
"""

from __future__ import annotations

from typing import Any, NamedTuple

from .._validation import integer
from ..errors import FitError
from .fit_timing import EXIT_FRACTION, FitTimes, k_seconds

__all__ = ["DEFAULT_FIT_MEMORY", "MAX_CHUNK", "MAX_FIT_MEMORY", "MIN_FIT_CHUNK", "FitCost", "fit_cost"]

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
    """The cost of a fit, from its sizes (see the module's formulas), and once measured
    its time and peak memory (the model of :mod:`~extjac.augmenters.fit_timing`).

    Attributes:
        points: P, quadrature points over the dependent coordinates.
        basis_size: K. factors: A. forms: r. coordinates: n. dependent: d.
        chunk_size: c, points a chunk. chunks: ⌈P / c⌉.
        fixed_bytes: 8 (3K² + A r n): M, its factor (and the map to monomials) and the moments.
        chunk_bytes: 8 c (2A + 4n²): one chunk's factors and forms.
        memory: The budget (bytes).
        flops: The module's flop count.
        monomial_elements: S of a fit over monomials, for M's exact assembly
            (:func:`~extjac.augmenters.fit_timing.stiffness_elements`), else 0.
        times: The measurements (:func:`~extjac.augmenters.fit_timing.measure_times`), or None before.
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
    monomial_elements: int = 0
    times: FitTimes | None = None

    @property
    def total_bytes(self) -> int:
        """The working set of the process that holds M (bytes), the largest of: M with its
    factor and the moments, plus one chunk."""
        return self.fixed_bytes + self.chunk_bytes

    @property
    def k_seconds(self) -> float:
        """t_K (s): M's assembly, factor, eigenvalues and solve, on the client."""
        return k_seconds(self.basis_size, self.monomial_elements)

    def seconds(self, workers: int) -> float | None:
        """Estimated wall time of the fit itself (s) on ``workers`` processes: the first
        chunk's set-up, the chunks shared among them, t_K on the client; None before the
        measurements. Starting a cluster is not counted."""
        t = self.times
        if t is None:
            return None
        shared = self.chunks * t.seconds_per_chunk + self.points * t.seconds_per_point
        return t.setup_seconds + shared / max(1, workers) + self.k_seconds

    @property
    def command_seconds(self) -> float | None:
        """Estimated wall time of the whole command in this process (s): the time so far
        (which the fit spends again before its first point), the fit, the tear-down;
        None before the measurements or where the time so far is unknown."""
        fit = self.seconds(1)
        if fit is None or self.times is None or self.times.so_far_seconds is None:
            return None
        return self.times.so_far_seconds * (1.0 + EXIT_FRACTION) + fit

    @property
    def peak_bytes(self) -> int | None:
        """Estimated peak resident set of the fit in this process (bytes): the larger of
        the peak so far and the resident set now plus M's working set and one chunk at
        the measured bytes a point (the modelled ones where unmeasured); None before."""
        t = self.times
        if t is None or t.resident_bytes is None:
            return None
        per_point = t.bytes_per_point if t.bytes_per_point is not None else self.chunk_bytes / self.chunk_size
        during = t.resident_bytes + self.fixed_bytes + int(self.chunk_size * per_point)
        return max(during, t.peak_resident_bytes or 0)

    def measured(self, times: FitTimes) -> FitCost:
        """This cost with the measurements."""
        return self._replace(times=times)

    def to_dict(self, workers: tuple[int, ...] = (1,)) -> dict[str, Any]:
        """The numbers, JSON-ready: the sizes, the measurements, the fit's estimated
        seconds for each worker count, the whole command's and its peak resident set."""
        out: dict[str, Any] = self._asdict()
        out["times"] = None if self.times is None else self.times._asdict()
        out["total_bytes"] = self.total_bytes
        out["k_seconds"] = self.k_seconds
        out["seconds"] = {str(w): self.seconds(w) for w in workers}
        out["command_seconds"] = self.command_seconds
        out["peak_rss_bytes"] = self.peak_bytes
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


def _gib(nbytes: float) -> str:
    return f"{nbytes / 2**30:.3g} GiB" if nbytes >= 2**30 else f"{nbytes / 2**20:.3g} MiB"
