r"""What a variational fit will take on this machine: time and peak memory, before it runs.

The model (:class:`~extjac.augmenters.fit_cost.FitCost` evaluates it). With P points in
chunks of c, K basis functions and w workers, a fit takes

.. math::

    t_{fit}(w) = t_{set-up} + \bigl(\lceil P/c \rceil\, t_{chunk} + P\, t_{point}\bigr) / w + t_K,
    \qquad t_K = \alpha K^2 + \beta K^3 + \gamma K \;(+\, \sigma S \text{ for monomials}),

and the whole command :math:`t_{so\,far}\,(1 + \varepsilon) + t_{fit}(1)`. Its peak
resident set is the larger of the peak so far and the resident set now plus M's working
set and one chunk: :math:`8\,(3K^2 + A r n) + c\, b_{point}` bytes.

Measured by :func:`measure_times` when ``--plan`` runs, on this robot, basis and rule:

* :math:`t_{so\,far}`: the process's age: the interpreter, the imports, the robot, the
  region's inspection and the leaf choice, which the fit repeats before its first point;
* :math:`t_{point}` and :math:`t_{chunk}`: the line through two sample chunks of
  :data:`SAMPLE_SIZES` points, the fastest of :data:`SAMPLE_REPEATS` timings each
  (see :func:`sample_line`). A point's cost is ω's (the kinematics, which grow with the
  chain and the frames), its factors' (with A) and the moments' (with A r n); a
  chunk's, the Python around them. Both are the machine's as it is while the plan
  runs: on a loaded one, a threaded matrix product (the moments', or M's factor and
  eigenvalues) can take many times its arithmetic (its threads wait for cores at every
  block), as the larger sample then shows, and the fit meets it or not as the load
  comes and goes;
* :math:`t_{set-up}`: the first sample chunk's excess over the line (caches the first
  chunk fills);
* :math:`b_{point}`: the peak of the arrays a sample chunk allocates (traced), a point,
  plus the 8 r n bytes of ω the compiled core allocates outside Python's tracing.

Stored, measured once (``OPENBLAS_NUM_THREADS=1 python scripts/plan_accuracy.py
--calibrate``, on a shared 2-core x86-64 machine, medians of 3: the arithmetic, without
the waits of a loaded machine's threads): α, β, γ from M's assembly, its Cholesky factor,
its eigenvalues (the condition number the fit reports), the solve and the map back to
monomials for full bases of degree 2 to 5 in 7 to 14 coordinates (K = 35 to 3059);
σ per element S = n Σ_j |k_j|² of the monomial assembly's pair arrays (|k_j| monomials
contain x_j); ε the interpreter's tear-down after the fit over the time so far.
"""

from __future__ import annotations

import dataclasses
import time
import tracemalloc
from typing import NamedTuple

import numpy as np

from .._process import process_seconds, resident_bytes
from .ritz_moments import MomentJob

__all__ = ["EXIT_FRACTION", "K_SECONDS", "MONOMIAL_STIFFNESS_SECONDS", "SAMPLE_REPEATS", "SAMPLE_SIZES", "FitTimes",
           "k_seconds", "measure_times", "sample_line", "stiffness_elements"]

#: Points of the two sample chunks ``--plan`` times (no more than a fit's chunk).
SAMPLE_SIZES = (512, 4096)
#: Timings of each sample chunk; the fastest counts (a loaded machine's pauses are not the fit's arithmetic).
SAMPLE_REPEATS = 2
#: (α, β, γ): seconds per K², K³ and K of M's assembly, factor, eigenvalues and solve.
K_SECONDS = (0.0, 1.0e-10, 5.5e-5)
#: σ: seconds per element of the exact monomial assembly's pair arrays.
MONOMIAL_STIFFNESS_SECONDS = 6.5e-8
#: ε: the interpreter's tear-down after a fit, as a fraction of the time before it.
EXIT_FRACTION = 0.052


class FitTimes(NamedTuple):
    """What :func:`measure_times` measured (the module's model says how each counts).

    Attributes:
        seconds_per_point: t_point (s).
        seconds_per_chunk: t_chunk (s).
        setup_seconds: t_set-up (s).
        bytes_per_point: b_point (bytes), or None where it was not measured.
        so_far_seconds: The process's age (s), or None where the system does not say.
        resident_bytes: The resident set now (bytes), or None.
        peak_resident_bytes: Its peak so far (bytes), or None.
        sample_seconds: How long the measurement took (s): what ``--plan`` adds to the
            work the fit repeats.
    """

    seconds_per_point: float
    seconds_per_chunk: float = 0.0
    setup_seconds: float = 0.0
    bytes_per_point: float | None = None
    so_far_seconds: float | None = None
    resident_bytes: int | None = None
    peak_resident_bytes: int | None = None
    sample_seconds: float = 0.0


def k_seconds(basis_size: int, monomial_elements: int = 0) -> float:
    """t_K (s): α K² + β K³ + γ K, plus σ S for a fit over monomials (S = ``monomial_elements``)."""
    K = float(basis_size)
    alpha, beta, gamma = K_SECONDS
    return alpha * K * K + beta * K**3 + gamma * K + MONOMIAL_STIFFNESS_SECONDS * float(monomial_elements)


def stiffness_elements(exponents: np.ndarray) -> int:
    """S = n Σ_j |k_j|²: elements of the exact monomial assembly's pair arrays (|k_j| rows
    with a nonzero exponent of x_j), for exponent rows of shape (K, n)."""
    E = np.asarray(exponents)
    counts = np.count_nonzero(E > 0, axis=0).astype(np.int64)
    return int(E.shape[1] * np.sum(counts * counts))


def measure_times(job: MomentJob, chunk_size: int) -> FitTimes:
    """Time sample chunks of ``job`` and read this process's age and memory.

    Args:
        job: The fit's chunks (its rule, ω and factors).
        chunk_size: The fit's chunk (points); the samples are no larger.
    """
    started = time.perf_counter()
    so_far = process_seconds()
    resident, peak = resident_bytes()
    small, large = (dataclasses.replace(job, chunk_size=min(chunk_size, s)) for s in SAMPLE_SIZES)
    warm, warm_points = _timed(small, 0)  # the first call fills the caches of the fit's first chunk
    bytes_per_point = _traced_bytes_per_point(large)
    (t1, n1), (t2, n2) = (min(_timed(j, min(1, j.chunks - 1)) for _ in range(SAMPLE_REPEATS)) for j in (small, large))
    intercept, per_point = sample_line(t1, n1, t2, n2)
    setup = max(0.0, warm - intercept - per_point * warm_points)
    if bytes_per_point is not None:
        bytes_per_point += 8.0 * job.codistribution.r * job.codistribution.n  # ω from the core, untraced
    return FitTimes(per_point, intercept, setup, bytes_per_point, so_far, resident, peak,
                    time.perf_counter() - started)


def sample_line(t1: float, n1: int, t2: float, n2: int) -> tuple[float, float]:
    """(t_chunk, t_point): the line t = t_chunk + n t_point through two sample chunks of
    n1 < n2 points taking t1 and t2 seconds, through (n2, t2) always: the larger sample
    is the nearer the fit's chunks (the same matrix products' threading, the same
    memory traffic).

    Its intercept is kept within [0, min(t1, t2 / 2)]: a negative one (a point costing
    more in the larger chunk) leaves the points at the larger sample's time a point;
    one above the small sample is noise; and where it would be most of the larger
    sample, the samples cannot tell a chunk's overhead from its points', counted then
    as half of it each (the side that grows with P). The larger sample alone (no
    intercept) when n2 ≤ n1.
    """
    intercept = min(t1, t2 / 2, max(0.0, (t1 * n2 - t2 * n1) / (n2 - n1))) if n2 > n1 else 0.0
    return intercept, (t2 - intercept) / max(1, n2)


def _timed(job: MomentJob, index: int) -> tuple[float, int]:
    """(seconds, points) of chunk ``index``."""
    started = time.perf_counter()
    sums = job.chunk(index)
    return time.perf_counter() - started, max(1, sums.points)


def _traced_bytes_per_point(job: MomentJob) -> float | None:
    """The peak of the arrays one chunk allocates, a point (bytes); None when Python's
    allocations are traced already (by a caller whose peak this would reset)."""
    if tracemalloc.is_tracing():
        return None
    tracemalloc.start()
    try:
        before, _ = tracemalloc.get_traced_memory()
        sums = job.chunk(min(1, job.chunks - 1))
        _, top = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return max(0, top - before) / max(1, sums.points)
