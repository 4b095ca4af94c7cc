r"""Boxes in joint space and quadrature rules over them.

A :class:`Region` is a box ∏ [lower_j, upper_j] of the x coordinates (rad). A
:class:`QuadratureRule` produces points and weights over a region, restricted to
chosen coordinates (the others are integrated exactly by the caller), in chunks of
bounded size, so the memory of a fit does not grow with the number of points:

* :class:`SobolRule` — scrambled Sobol points (scipy.stats.qmc), equal weights;
* :class:`GaussRule` — tensor Gauss–Legendre, optionally composite;
* :class:`GradedGaussRule` — composite Gauss–Legendre graded geometrically toward
  chosen faces: subintervals shrink by ``ratio`` toward each face, which resolves
  integrands that are nearly singular there (POLYCRANK's ω on the boundary of D).

:func:`probe_points` is a small, seeded set of points of a region, faces and
corners included, for the checks that must look at a whole box without a tensor
grid (the leaf choice, the region inspection of many coordinates).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .errors import InvalidValueError, RegionError

__all__ = [
    "RULE_NAMES",
    "GaussRule",
    "GradedGaussRule",
    "QuadratureRule",
    "Region",
    "SobolRule",
    "gauss_legendre",
    "get_rule",
    "graded_gauss_legendre",
    "probe_points",
]


@dataclass(frozen=True, eq=False)
class Region:
    """A box of joint space, lower ≤ x ≤ upper (rad).

    Raises:
        RegionError: Bounds of different lengths, not finite, or lower ≥ upper
            somewhere (an inverted or empty box), naming the coordinates.
    """

    lower: np.ndarray
    upper: np.ndarray
    _: None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        try:
            lo = np.array(self.lower, dtype=float).reshape(-1)
            hi = np.array(self.upper, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise RegionError(f"region bounds must be numbers ({exc})") from None
        if lo.shape != hi.shape or lo.size == 0:
            raise RegionError(f"region bounds must have the same length, got {lo.size} lower and {hi.size} upper")
        bad = np.flatnonzero(~(np.isfinite(lo) & np.isfinite(hi)))
        if bad.size:
            j = int(bad[0])
            raise RegionError(f"region bounds must be finite: x{j + 1} has [{lo[j]}, {hi[j]}]")
        bad = np.flatnonzero(~(lo < hi))
        if bad.size:
            j = int(bad[0])
            kind = "empty" if lo[j] == hi[j] else "inverted"
            raise RegionError(
                f"region is {kind} in x{j + 1}: lower {lo[j]:.6g} must be below upper {hi[j]:.6g}"
                + (f" ({bad.size} coordinates affected)" if bad.size > 1 else "")
            )
        for name, value in (("lower", lo), ("upper", hi)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @classmethod
    def around(
        cls,
        center: ArrayLike,
        half_width: float | ArrayLike,
        lower_limits: ArrayLike | None = None,
        upper_limits: ArrayLike | None = None,
    ) -> Region:
        """The box center ± half_width, clipped to joint limits if given."""
        c = np.asarray(center, dtype=float)
        lo, hi = c - half_width, c + half_width
        if lower_limits is not None:
            lo = np.maximum(lo, np.asarray(lower_limits, float))
        if upper_limits is not None:
            hi = np.minimum(hi, np.asarray(upper_limits, float))
        return cls(lo, hi)

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return self.lower.size

    @property
    def widths(self) -> np.ndarray:
        """upper − lower."""
        return self.upper - self.lower

    @property
    def volume(self) -> float:
        """Product of the widths."""
        return float(np.prod(self.widths))

    @property
    def center(self) -> np.ndarray:
        """Midpoint."""
        return 0.5 * (self.lower + self.upper)

    def contains(self, x: ArrayLike) -> np.ndarray | bool:
        """Whether points lie in the box (inclusive)."""
        pts = np.asarray(x, float)
        inside = np.all((pts >= self.lower) & (pts <= self.upper), axis=-1)
        return bool(inside) if np.ndim(inside) == 0 else inside

    def face(self, j: int, side: str) -> str:
        """A readable name of a face, e.g. ``"x5 = 3.14059 (upper face)"``."""
        value = self.lower[j] if side == "lower" else self.upper[j]
        return f"x{j + 1} = {value:.6g} ({side} face)"

    def to_dict(self) -> dict[str, Any]:
        return {"lower": self.lower.tolist(), "upper": self.upper.tolist()}

    def __repr__(self) -> str:
        pairs = ", ".join(f"[{a:.4g}, {b:.4g}]" for a, b in zip(self.lower, self.upper, strict=True))
        return f"Region({pairs})"


def probe_points(
    region: Region, samples: int = 64, seed: int = 0, coords: Sequence[int] | None = None
) -> np.ndarray:
    """A seeded set of points of a region that sees its faces and corners, (1 + 2d + 2 samples, n).

    In this order: the centre; the centres of the 2d faces of the coordinates
    ``coords`` (d of them: the centre with x_j at its lower, then at its upper
    bound, for each j); ``samples`` uniform points; ``samples`` random corners.
    Points and corners vary ``coords`` only, the other coordinates stay at the
    centre. The count is linear in d, unlike a grid.

    Args:
        region: The box.
        samples: Uniform points, and as many corners (≥ 0).
        seed: Seed of both.
        coords: 0-based coordinates to vary (default: all).

    Returns:
        The points (rad), shape (1 + 2d + 2·samples, n).
    """
    cols = list(range(region.n)) if coords is None else [int(j) for j in coords]
    d, k = len(cols), max(0, int(samples))
    rng = np.random.default_rng(seed)
    lo, hi = region.lower[cols], region.upper[cols]
    X = np.repeat(region.center[None], 1 + 2 * d + 2 * k, axis=0)
    faces = X[1 : 1 + 2 * d].reshape(d, 2, region.n)  # a view: written through
    for i, j in enumerate(cols):
        faces[i, 0, j], faces[i, 1, j] = region.lower[j], region.upper[j]
    X[1 + 2 * d : 1 + 2 * d + k, cols] = lo + (hi - lo) * rng.uniform(size=(k, d))
    X[1 + 2 * d + k :, cols] = np.where(rng.integers(0, 2, size=(k, d)).astype(bool), hi, lo)
    return X


# ------------------------------------------------------------------------- 1-D rules
def gauss_legendre(a: float, b: float, order: int, pieces: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss–Legendre on [a, b]: ``pieces`` equal subintervals, ``order`` nodes each."""
    if int(order) < 1 or int(pieces) < 1:
        raise InvalidValueError(f"Gauss-Legendre order and pieces must be at least 1, got {order}, {pieces}")
    edges = np.linspace(a, b, int(pieces) + 1)
    return _composite(edges, int(order))


def graded_gauss_legendre(
    a: float, b: float, order: int, layers: int, ratio: float, toward: str, pieces: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss–Legendre on [a, b] graded geometrically toward an end.

    Toward ``"lower"`` the breakpoints are a + (b − a)·ratio^k, k = 1..layers: each
    subinterval is ``ratio`` times its neighbour, the smallest (b − a)·ratio^layers
    wide at a. ``"both"`` grades each half toward its own end. The remaining bulk
    subinterval is split into ``pieces`` equal parts.
    """
    if toward == "both":
        mid = 0.5 * (a + b)
        n1, w1 = graded_gauss_legendre(a, mid, order, layers, ratio, "lower", pieces)
        n2, w2 = graded_gauss_legendre(mid, b, order, layers, ratio, "upper", pieces)
        return np.concatenate([n1, n2]), np.concatenate([w1, w2])
    if toward not in ("lower", "upper"):
        raise InvalidValueError(f"toward must be 'lower', 'upper' or 'both', got {toward!r}")
    if not 0 < ratio < 1:
        raise InvalidValueError(f"grading ratio must be in (0, 1), got {ratio}")
    if int(layers) < 0:
        raise InvalidValueError(f"layers must be non-negative, got {layers}")
    t = ratio ** np.arange(int(layers), 0, -1)  # small to large, all < 1
    bulk = np.linspace(ratio if layers else 0.0, 1.0, int(pieces) + 1)
    s = np.concatenate([[0.0], t, bulk[1:]]) if layers else bulk
    edges = a + (b - a) * s if toward == "lower" else b - (b - a) * s[::-1]
    return _composite(np.asarray(edges), int(order))


def _composite(edges: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(order)
    left, right = edges[:-1, None], edges[1:, None]
    half = 0.5 * (right - left)
    nodes = (left + half * (x[None, :] + 1.0)).ravel()
    weights = (half * w[None, :]).ravel()
    return nodes, weights


# --------------------------------------------------------------------------- rules
class QuadratureRule(ABC):
    """Points and weights over a region, on chosen coordinates, in chunks."""

    name: str = ""

    @abstractmethod
    def size(self, region: Region, coords: Sequence[int]) -> int:
        """Number of points over ``coords`` of ``region``."""

    @abstractmethod
    def chunks(
        self, region: Region, coords: Sequence[int], chunk_size: int = 1 << 16
    ) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        """Yield (points (N, len(coords)), weights (N,)) with N ≤ chunk_size.

        The weights sum to the volume of the box restricted to ``coords``.
        """

    def to_dict(self) -> dict[str, Any]:
        """Parameters, JSON-ready."""
        return {"rule": self.name}


class _TensorRule(QuadratureRule):
    """A tensor product of 1-D rules, one per coordinate."""

    def one_dimensional(self, region: Region, j: int) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def size(self, region: Region, coords: Sequence[int]) -> int:
        return int(np.prod([self.one_dimensional(region, j)[0].size for j in coords]))

    def chunks(
        self, region: Region, coords: Sequence[int], chunk_size: int = 1 << 16
    ) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        if not len(coords):  # nothing to integrate over: one point of weight 1 (the empty product)
            yield np.zeros((1, 0)), np.ones(1)
            return
        rules = [self.one_dimensional(region, j) for j in coords]
        shape = tuple(r[0].size for r in rules)
        total = int(np.prod(shape))
        for start in range(0, total, int(chunk_size)):
            flat = np.arange(start, min(total, start + int(chunk_size)))
            idx = np.unravel_index(flat, shape)
            pts = np.stack([rules[d][0][idx[d]] for d in range(len(coords))], axis=1)
            w = np.ones(flat.size)
            for d in range(len(coords)):
                w = w * rules[d][1][idx[d]]
            yield pts, w


class GaussRule(_TensorRule):
    """Tensor Gauss–Legendre: ``order`` nodes on each of ``pieces`` subintervals per coordinate."""

    name = "gauss"

    def __init__(self, order: int = 8, pieces: int = 1):
        if int(order) < 1 or int(pieces) < 1:
            raise InvalidValueError(f"order and pieces must be at least 1, got {order}, {pieces}")
        self.order, self.pieces = int(order), int(pieces)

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
        if int(order) < 1 or int(pieces) < 1 or int(layers) < 0:
            raise InvalidValueError(f"order, pieces >= 1 and layers >= 0 required, got {order}, {pieces}, {layers}")
        if not 0 < float(ratio) < 1:
            raise InvalidValueError(f"grading ratio must be in (0, 1), got {ratio}")
        self.order, self.layers, self.ratio, self.pieces = int(order), int(layers), float(ratio), int(pieces)
        self.faces = None if faces is None else {int(j): str(side) for j, side in faces.items()}
        self.smooth_order = self.order if smooth_order is None else int(smooth_order)
        if self.smooth_order < 1:
            raise InvalidValueError(f"smooth_order must be at least 1, got {smooth_order}")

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
        if int(points) < 2:
            raise InvalidValueError(f"points must be at least 2, got {points}")
        self.points = 1 << int(np.ceil(np.log2(int(points))))
        self.seed = int(seed)

    def size(self, region: Region, coords: Sequence[int]) -> int:
        return self.points

    def chunks(
        self, region: Region, coords: Sequence[int], chunk_size: int = 1 << 16
    ) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        from scipy.stats import qmc

        cols = list(coords)
        if not cols:  # nothing to integrate over: one point of weight 1 (the empty product)
            yield np.zeros((1, 0)), np.ones(1)
            return
        lo, hi = region.lower[cols], region.upper[cols]
        volume = float(np.prod(hi - lo))
        sampler = qmc.Sobol(d=len(cols), scramble=True, seed=self.seed)
        done = 0
        step = 1 << max(0, int(np.floor(np.log2(max(1, int(chunk_size))))))
        while done < self.points:
            count = min(step, self.points - done)
            u = sampler.random(count)
            yield lo + (hi - lo) * u, np.full(count, volume / self.points)
            done += count

    def to_dict(self) -> dict[str, Any]:
        return {"rule": self.name, "points": self.points, "seed": self.seed}


#: Names accepted by :func:`get_rule`.
RULE_NAMES = ("graded", "gauss", "sobol")


def get_rule(name: str, points: int | None = None) -> QuadratureRule:
    """A rule by name, with defaults suited to a degree-2 fit.

    ``points`` sets the Sobol point count, or the Gauss order per coordinate is
    chosen so that the tensor rule has about ``points`` points over 5 coordinates.
    """
    if name == "graded":
        return GradedGaussRule()
    if name == "gauss":
        order = 8 if points is None else max(2, round(points ** (1 / 5)))
        return GaussRule(order)
    if name == "sobol":
        return SobolRule(1 << 16 if points is None else points)
    raise InvalidValueError(f"unknown quadrature rule {name!r}; valid rules: {', '.join(RULE_NAMES)}")
