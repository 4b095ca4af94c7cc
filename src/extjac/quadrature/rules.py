r"""Quadrature rules over a :class:`~extjac.quadrature.region.Region`.

A :class:`QuadratureRule` produces points and weights over a region, restricted to
chosen coordinates (the others are integrated exactly by the caller), in chunks of
bounded size, so the memory of a fit does not grow with the number of points:

* :class:`SobolRule` — scrambled Sobol points (scipy.stats.qmc), equal weights;
* :class:`GaussRule` — tensor Gauss–Legendre, optionally composite;
* :class:`GradedGaussRule` — composite Gauss–Legendre graded geometrically toward
  chosen faces: subintervals shrink by ``ratio`` toward each face, which resolves
  integrands that are nearly singular there (POLYCRANK's ω on the boundary of D).

:func:`get_rule` makes one by name (:data:`RULE_NAMES`).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

from .._validation import describe, integer
from ..errors import InvalidValueError
from .gauss_legendre import MAX_GRADING_LAYERS, _check_axis_nodes, _order, _ratio, gauss_legendre, graded_gauss_legendre
from .region import Region, _coordinates

#: Largest number of points of any rule over a region: a tensor rule has
#: (points per axis)^d of them, which passes any budget of time within a few
#: coordinates (8 Gauss nodes over 13 coordinates: 5.5e10). The largest reference
#: fit so far had 9e8 points.
MAX_RULE_POINTS = 1 << 31
#: Largest ``chunk_size``: points evaluated at once.
_MAX_CHUNK = 1 << 24
#: The most 1-D rules a tensor rule keeps (regions x coordinates) for its chunks.
_AXIS_CACHE = 256
#: scipy's Sobol sequence has direction numbers for at most this many coordinates.
_SOBOL_MAX_DIM = 21201


class QuadratureRule(ABC):
    """Points and weights over a region, on chosen coordinates, in chunks."""

    name: str = ""

    @abstractmethod
    def size(self, region: Region, coords: Sequence[int]) -> int:
        """Number of points over ``coords`` of ``region`` (an exact Python int)."""

    def describe_size(self, region: Region, coords: Sequence[int]) -> str:
        """How the size comes about, for messages (e.g. ``"8 nodes per axis"``)."""
        return f"{self.name} rule"

    def check_size(self, region: Region, coords: Sequence[int]) -> int:
        """The size over ``coords``, or :class:`InvalidValueError` above :data:`MAX_RULE_POINTS`.

        Called before any point is made, so that a rule too large for the region
        (a tensor rule over many coordinates) is refused at once, not after hours
        or a MemoryError.
        """
        cols = _coordinates(coords, region.n)
        size = self.size(region, cols)
        if size > MAX_RULE_POINTS:
            raise InvalidValueError(
                f"the {self.name} rule would have {_count(size)} points over {len(cols)} coordinate(s) "
                f"({self.describe_size(region, cols)}), above the limit of {MAX_RULE_POINTS} (MAX_RULE_POINTS); "
                "use fewer points per axis, another rule (sobol), or a region over fewer coordinates"
            )
        return size

    @abstractmethod
    def chunk_count(self, region: Region, coords: Sequence[int], chunk_size: int = 1 << 16) -> int:
        """Number of chunks :meth:`chunks` yields for this ``chunk_size`` (1 over no coordinates)."""

    @abstractmethod
    def chunk(
        self, region: Region, coords: Sequence[int], chunk_size: int, index: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Chunk ``index`` (0-based, below :meth:`chunk_count`) of :meth:`chunks`, made on its own.

        A worker makes its points from the rule and the index alone: nothing but the
        rule travels, and the chunk is the same whoever makes it, in whatever order.

        Returns:
            (points (N, len(coords)), weights (N,)), N ≤ ``chunk_size``.
        """

    def chunks(
        self, region: Region, coords: Sequence[int], chunk_size: int = 1 << 16
    ) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        """Yield (points (N, len(coords)), weights (N,)) with N ≤ chunk_size: every
        :meth:`chunk` in order.

        The weights sum to the volume of the box restricted to ``coords``.
        """
        cols = _coordinates(coords, region.n)
        for index in range(self.chunk_count(region, cols, chunk_size)):
            yield self.chunk(region, cols, chunk_size, index)

    def to_dict(self) -> dict[str, Any]:
        """Parameters, JSON-ready."""
        return {"rule": self.name}


class _TensorRule(QuadratureRule):
    """A tensor product of 1-D rules, one per coordinate."""

    def one_dimensional(self, region: Region, j: int) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def axis_nodes(self, j: int) -> int:
        """Nodes of the 1-D rule along coordinate j."""
        raise NotImplementedError

    def size(self, region: Region, coords: Sequence[int]) -> int:
        return math.prod(self.axis_nodes(j) for j in coords)  # Python ints: no overflow

    def describe_size(self, region: Region, coords: Sequence[int]) -> str:
        counts = sorted({self.axis_nodes(j) for j in coords})
        return f"{'/'.join(map(str, counts))} nodes per coordinate"

    def chunk_count(self, region: Region, coords: Sequence[int], chunk_size: int = 1 << 16) -> int:
        cols = _coordinates(coords, region.n)
        return max(1, -(-self.check_size(region, cols) // _chunk(chunk_size))) if cols else 1

    def _axes(self, region: Region, cols: Sequence[int]) -> list[tuple[np.ndarray, np.ndarray]]:
        """The 1-D rules along ``cols``, made once per region and coordinate: every chunk
        reads them, and a graded rule's take longer to make than a small chunk to sum."""
        cache: dict[tuple[tuple[float, ...], tuple[float, ...], int], tuple[np.ndarray, np.ndarray]]
        cache = self.__dict__.setdefault("_axis_cache", {})
        box = (tuple(region.lower.tolist()), tuple(region.upper.tolist()))
        out = []
        for j in cols:
            key = (*box, int(j))
            if key not in cache:
                if len(cache) >= _AXIS_CACHE:
                    cache.clear()
                cache[key] = self.one_dimensional(region, j)
            out.append(cache[key])
        return out

    def chunk(
        self, region: Region, coords: Sequence[int], chunk_size: int, index: int
    ) -> tuple[np.ndarray, np.ndarray]:
        chunk_size = _chunk(chunk_size)
        cols = _coordinates(coords, region.n)
        index = _chunk_index(index, self.chunk_count(region, cols, chunk_size))
        if not cols:  # nothing to integrate over: one point of weight 1 (the empty product)
            return np.zeros((1, 0)), np.ones(1)
        rules = self._axes(region, cols)
        shape = tuple(r[0].size for r in rules)
        start = index * chunk_size
        flat = np.arange(start, min(math.prod(shape), start + chunk_size))
        idx = np.unravel_index(flat, shape)
        pts = np.stack([rules[d][0][idx[d]] for d in range(len(cols))], axis=1)
        w = np.ones(flat.size)
        for d in range(len(cols)):
            w = w * rules[d][1][idx[d]]
        return pts, w


class GaussRule(_TensorRule):
    """Tensor Gauss–Legendre: ``order`` nodes on each of ``pieces`` subintervals per coordinate."""

    name = "gauss"

    def __init__(self, order: int = 8, pieces: int = 1):
        self.order, self.pieces = _order(order), integer(pieces, "pieces", minimum=1)
        _check_axis_nodes(self.order * self.pieces, f"order {self.order} x {self.pieces} pieces")

    def axis_nodes(self, j: int) -> int:
        return self.order * self.pieces

    def one_dimensional(self, region: Region, j: int) -> tuple[np.ndarray, np.ndarray]:
        return gauss_legendre(region.lower[j], region.upper[j], self.order, self.pieces)

    def to_dict(self) -> dict[str, Any]:
        return {"rule": self.name, "order": self.order, "pieces": self.pieces}


class GradedGaussRule(_TensorRule):
    """Composite Gauss–Legendre graded geometrically toward chosen faces.

    Args:
        order: Gauss nodes per subinterval.
        layers: Number of geometrically shrinking subintervals toward each graded face.
        ratio: Ratio of neighbouring subinterval widths (0 < ratio < 1).
        pieces: Equal subintervals of the bulk of a graded coordinate.
        smooth_order: Gauss nodes for coordinates with no graded face (None: ``order``).
        faces: {coordinate (0-based): "lower" | "upper" | "both"}; the faces to grade
            toward. A fit left with ``faces=None`` detects the near-singular faces of
            its integrand and grades toward those.
    """

    name = "graded"

    # Defaults: an integrand ~ 1/(distance to a face + ε) has, on a subinterval
    # [σ^(k+1), σ^k] of the grading, its pole at relative distance (1+σ)/(1−σ) from
    # the centre; Gauss–Legendre then converges like ρ^(−2·order) with ρ ≈ 3.9 for
    # σ = 0.35, so 4 nodes give ~2e-5. Seven layers reach widths of ~6e-4 of the
    # range, below the ε = 1e-3 of POLYCRANK's region D. Measured on the Eq. 28 fit:
    # 4.7e6 points, coefficients within 3e-5 of a 9e8-point reference.
    def __init__(
        self,
        order: int = 4,
        layers: int = 7,
        ratio: float = 0.35,
        pieces: int = 1,
        faces: dict[int, str] | None = None,
        smooth_order: int | None = 6,
    ):
        self.order, self.pieces = _order(order), integer(pieces, "pieces", minimum=1)
        self.layers = integer(layers, "layers", minimum=0, maximum=MAX_GRADING_LAYERS)
        self.ratio = _ratio(ratio)
        self.faces = None if faces is None else _graded_faces(faces)
        self.smooth_order = self.order if smooth_order is None else _order(smooth_order, "smooth_order")
        _check_axis_nodes(2 * self.order * (self.layers + self.pieces),
                          f"order {self.order} x ({self.layers} layers + {self.pieces} pieces), both faces")

    def axis_nodes(self, j: int) -> int:
        side = (self.faces or {}).get(j)
        if side is None:
            return self.smooth_order
        return (2 if side == "both" else 1) * self.order * (self.layers + self.pieces)

    def with_faces(self, faces: dict[int, str]) -> GradedGaussRule:
        """The same rule grading toward ``faces``."""
        return GradedGaussRule(self.order, self.layers, self.ratio, self.pieces, faces, self.smooth_order)

    def one_dimensional(self, region: Region, j: int) -> tuple[np.ndarray, np.ndarray]:
        side = (self.faces or {}).get(j)
        if side is None:
            return gauss_legendre(region.lower[j], region.upper[j], self.smooth_order)
        return graded_gauss_legendre(
            region.lower[j], region.upper[j], self.order, self.layers, self.ratio, side, self.pieces
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "rule": self.name,
            "order": self.order,
            "layers": self.layers,
            "ratio": self.ratio,
            "pieces": self.pieces,
            "smooth_order": self.smooth_order,
            "faces": None if self.faces is None else {f"x{j + 1}": s for j, s in sorted(self.faces.items())},
        }


class SobolRule(QuadratureRule):
    """Scrambled Sobol points with equal weights (quasi-Monte Carlo).

    Args:
        points: Number of points (rounded up to a power of two, as Sobol needs).
        seed: Scrambling seed.
    """

    name = "sobol"

    def __init__(self, points: int = 1 << 16, seed: int = 0):
        count = integer(points, "points", minimum=2, maximum=MAX_RULE_POINTS)
        self.points = 1 << (count - 1).bit_length()  # the power of two at or above it
        self.seed = integer(seed, "seed", minimum=0)

    def size(self, region: Region, coords: Sequence[int]) -> int:
        return self.points

    def describe_size(self, region: Region, coords: Sequence[int]) -> str:
        return f"{self.points} Sobol points"

    def check_size(self, region: Region, coords: Sequence[int]) -> int:
        size = super().check_size(region, coords)
        if len(coords) > _SOBOL_MAX_DIM:
            raise InvalidValueError(
                f"the sobol rule supports at most {_SOBOL_MAX_DIM} coordinates, got {len(coords)}"
            )
        return size

    def chunk_count(self, region: Region, coords: Sequence[int], chunk_size: int = 1 << 16) -> int:
        cols = _coordinates(coords, region.n)
        self.check_size(region, cols)
        return -(-self.points // _sobol_step(chunk_size)) if cols else 1

    def chunk(
        self, region: Region, coords: Sequence[int], chunk_size: int, index: int
    ) -> tuple[np.ndarray, np.ndarray]:
        from scipy.stats import qmc

        cols = _coordinates(coords, region.n)
        index = _chunk_index(index, self.chunk_count(region, cols, chunk_size))
        if not cols:  # nothing to integrate over: one point of weight 1 (the empty product)
            return np.zeros((1, 0)), np.ones(1)
        lo, hi = region.lower[cols], region.upper[cols]
        volume = float(np.prod(hi - lo))
        step = _sobol_step(chunk_size)
        sampler = qmc.Sobol(d=len(cols), scramble=True, seed=self.seed)
        if index:
            sampler.fast_forward(index * step)  # the same points as drawing the chunks before it
        count = min(step, self.points - index * step)
        return lo + (hi - lo) * sampler.random(count), np.full(count, volume / self.points)

    def to_dict(self) -> dict[str, Any]:
        return {"rule": self.name, "points": self.points, "seed": self.seed}


def _count(size: int) -> str:
    """A point count for messages, also for counts beyond a float's range."""
    return f"{float(size):.3g}" if size < 1e300 else f"about 10^{int(math.log10(size))}"


def _chunk(chunk_size: object) -> int:
    return integer(chunk_size, "chunk_size", minimum=1, maximum=_MAX_CHUNK)


def _chunk_index(index: object, count: int) -> int:
    return integer(index, "chunk index", minimum=0, maximum=count - 1)


def _sobol_step(chunk_size: object) -> int:
    """Sobol points a chunk: the power of two at or below ``chunk_size`` (Sobol's
    balance properties hold for blocks of 2^k points)."""
    return 1 << (_chunk(chunk_size).bit_length() - 1)


def _graded_faces(faces: object) -> dict[int, str]:
    """{0-based coordinate: "lower" | "upper" | "both"}, checked."""
    if not isinstance(faces, dict):
        raise InvalidValueError(f"faces must be a dict {{coordinate: 'lower' | 'upper' | 'both'}}, "
                                f"got {describe(faces)}")
    out: dict[int, str] = {}
    for j, side in faces.items():
        if side not in ("lower", "upper", "both"):
            raise InvalidValueError(f"faces: the side of coordinate {describe(j)} must be 'lower', 'upper' or 'both', "
                                    f"got {describe(side)}")
        out[integer(j, "faces coordinate", minimum=0)] = side
    return out


#: Names accepted by :func:`get_rule`.
RULE_NAMES = ("graded", "gauss", "sobol")


def get_rule(name: str, points: int | None = None) -> QuadratureRule:
    """A rule by name, with defaults suited to a degree-2 fit.

    ``points`` sets the Sobol point count, or the Gauss order per coordinate is
    chosen so that the tensor rule has about ``points`` points over 5 coordinates.

    Raises:
        InvalidValueError: An unknown name, or ``points`` not an integer in
            2..:data:`MAX_RULE_POINTS`.
    """
    if points is not None:
        points = integer(points, "points", minimum=2, maximum=MAX_RULE_POINTS)
    if name == "graded":
        return GradedGaussRule()
    if name == "gauss":
        order = 8 if points is None else max(2, round(points ** (1 / 5)))
        return GaussRule(order)
    if name == "sobol":
        return SobolRule(1 << 16 if points is None else points)
    raise InvalidValueError(f"unknown quadrature rule {describe(name)}; valid rules: {', '.join(RULE_NAMES)}")
