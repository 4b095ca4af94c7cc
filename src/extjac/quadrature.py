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

import math
from abc import ABC, abstractmethod
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._validation import as_point, as_points, integer, positive, real
from .errors import InvalidValueError, RegionError, ShapeError

__all__ = [
    "MAX_AXIS_NODES",
    "MAX_GAUSS_ORDER",
    "MAX_GRADING_LAYERS",
    "MAX_PROBE_SAMPLES",
    "MAX_RULE_POINTS",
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

#: Largest number of points of any rule over a region: a tensor rule has
#: (points per axis)^d of them, which passes any budget of time within a few
#: coordinates (8 Gauss nodes over 13 coordinates: 5.5e10). The largest reference
#: fit so far had 9e8 points.
MAX_RULE_POINTS = 1 << 31
#: Largest Gauss order (nodes per subinterval): the nodes come from an eigenvalue
#: problem of this size.
MAX_GAUSS_ORDER = 1000
#: Largest number of nodes of a 1-D rule (order × subintervals).
MAX_AXIS_NODES = 1_000_000
#: Largest number of geometric layers toward a graded face (the smallest layer is
#: ratio^layers of the range: beyond ~50 it is below the resolution of a float).
MAX_GRADING_LAYERS = 100
#: Largest ``samples`` of :func:`probe_points` (it returns 1 + 2d + 2·samples points).
MAX_PROBE_SAMPLES = 1_000_000
#: Largest ``chunk_size``: points evaluated at once.
_MAX_CHUNK = 1 << 24
#: scipy's Sobol sequence has direction numbers for at most this many coordinates.
_SOBOL_MAX_DIM = 21201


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
        if np.iscomplexobj(self.lower) or np.iscomplexobj(self.upper):
            raise RegionError("region bounds must be real numbers, got complex values")
        try:
            lo = np.array(self.lower, dtype=float).reshape(-1)
            hi = np.array(self.upper, dtype=float).reshape(-1)
        except (TypeError, ValueError, OverflowError) as exc:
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
        """The box center ± half_width, clipped to joint limits if given.

        Args:
            center: The centre, shape (n,), finite.
            half_width: A positive number, or one per coordinate (n,).
            lower_limits, upper_limits: Limits of the n coordinates (may be ±inf).

        Raises:
            ShapeError: An argument whose length is not n (that of ``center``).
            InvalidValueError: A non-finite centre, a half-width not positive and finite.
            RegionError: The clipped box is empty (the centre outside the limits).
        """
        try:
            shape = np.shape(center)
        except ValueError:  # ragged nesting
            shape = (-1, -1)
        if len(shape) != 1 or shape[0] < 1:
            raise ShapeError("center", "one value per coordinate, shape (n,)", shape)
        n = shape[0]
        c = as_point(center, n, "center")
        if np.ndim(half_width) == 0:
            w = np.full(n, positive(half_width, "half_width"))
        else:
            w = as_point(half_width, n, "half_width")
            if not np.all(w > 0):
                raise InvalidValueError(f"half_width must be positive, got {w.tolist()}")
        lo, hi = c - w, c + w
        if lower_limits is not None:
            lo = np.maximum(lo, _limits(lower_limits, n, "lower_limits"))
        if upper_limits is not None:
            hi = np.minimum(hi, _limits(upper_limits, n, "upper_limits"))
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
        """Whether points (n,) or (N, n) lie in the box (inclusive)."""
        pts, single = as_points(x, self.n, "x")
        inside = np.all((pts >= self.lower) & (pts <= self.upper), axis=-1)
        return bool(inside[0]) if single else inside

    def face(self, j: int, side: str) -> str:
        """A readable name of a face, e.g. ``"x5 = 3.14059 (upper face)"``."""
        j = integer(j, "j", minimum=0, maximum=self.n - 1)
        if side not in ("lower", "upper"):
            raise InvalidValueError(f"side must be 'lower' or 'upper', got {side!r}")
        value = self.lower[j] if side == "lower" else self.upper[j]
        return f"x{j + 1} = {value:.6g} ({side} face)"

    def to_dict(self) -> dict[str, Any]:
        return {"lower": self.lower.tolist(), "upper": self.upper.tolist()}

    def __repr__(self) -> str:
        pairs = ", ".join(f"[{a:.4g}, {b:.4g}]" for a, b in zip(self.lower, self.upper, strict=True))
        return f"Region({pairs})"


def _limits(value: ArrayLike, n: int, name: str) -> np.ndarray:
    """Joint limits of n coordinates: real, not NaN (±inf allowed: an unbounded side)."""
    if np.iscomplexobj(value):
        raise InvalidValueError(f"{name}: expected real numbers, got complex values")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InvalidValueError(f"{name}: expected numbers, got {value!r}") from None
    if arr.ndim != 1:
        raise ShapeError(name, "one value per coordinate, shape (n,)", arr.shape)
    if arr.shape != (n,):  # the centre and the limits disagree: name the centre, as given first
        raise ShapeError("center", f"{arr.size} values (as many as {name})", (n,))
    if np.any(np.isnan(arr)):
        raise InvalidValueError(f"{name}: must not hold NaN, got {arr.tolist()}")
    return arr


def _coordinates(coords: Sequence[int] | None, n: int) -> list[int]:
    """Distinct 0-based coordinates in 0..n−1 (default all of them)."""
    if coords is None:
        return list(range(n))
    if isinstance(coords, (str, bytes)):
        raise InvalidValueError(f"coords must be a list of 0-based coordinates, got {coords!r}")
    try:
        items = list(coords)
    except TypeError:
        raise InvalidValueError(f"coords must be a list of 0-based coordinates, got {coords!r}") from None
    cols = [integer(j, "coords", minimum=0, maximum=n - 1) for j in items]
    if len(set(cols)) != len(cols):
        raise InvalidValueError(f"coords must be distinct, got {cols}")
    return cols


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
        samples: Uniform points, and as many corners (0 to :data:`MAX_PROBE_SAMPLES`).
        seed: Seed of both (≥ 0).
        coords: Distinct 0-based coordinates to vary (default: all).

    Returns:
        The points (rad), shape (1 + 2d + 2·samples, n).

    Raises:
        InvalidValueError: A bad ``samples``, ``seed`` or ``coords``.
    """
    if not isinstance(region, Region):
        raise InvalidValueError(f"region must be a Region, got {type(region).__name__}")
    cols = _coordinates(coords, region.n)
    k = integer(samples, "samples", minimum=0, maximum=MAX_PROBE_SAMPLES)
    seed = integer(seed, "seed", minimum=0)
    d = len(cols)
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
    """Composite Gauss–Legendre on [a, b]: ``pieces`` equal subintervals, ``order`` nodes each.

    Raises:
        InvalidValueError: ``order`` not in 1..:data:`MAX_GAUSS_ORDER`, ``pieces`` < 1,
            more than :data:`MAX_AXIS_NODES` nodes, or a, b not finite with a < b.
    """
    a, b = _interval(a, b)
    order, pieces = _order(order), integer(pieces, "pieces", minimum=1)
    _check_axis_nodes(order * pieces, f"order {order} x {pieces} pieces")
    edges = np.linspace(a, b, pieces + 1)
    return _composite(edges, order)


def _interval(a: object, b: object) -> tuple[float, float]:
    """The ends of a 1-D rule: finite numbers with a < b."""
    lo, hi = real(a, "a"), real(b, "b")
    if not lo < hi:
        raise InvalidValueError(f"the interval [a, b] must have a < b, got [{lo}, {hi}]")
    return lo, hi


def _order(order: object, name: str = "order") -> int:
    return integer(order, name, minimum=1, maximum=MAX_GAUSS_ORDER)


def _check_axis_nodes(count: int, what: str) -> None:
    if count > MAX_AXIS_NODES:
        raise InvalidValueError(
            f"a 1-D rule of {count} nodes ({what}) exceeds the limit of {MAX_AXIS_NODES} nodes per coordinate; "
            "use a lower order or fewer pieces"
        )


def graded_gauss_legendre(
    a: float, b: float, order: int, layers: int, ratio: float, toward: str, pieces: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss–Legendre on [a, b] graded geometrically toward an end.

    Toward ``"lower"`` the breakpoints are a + (b − a)·ratio^k, k = 1..layers: each
    subinterval is ``ratio`` times its neighbour, the smallest (b − a)·ratio^layers
    wide at a. ``"both"`` grades each half toward its own end. The remaining bulk
    subinterval is split into ``pieces`` equal parts.
    """
    a, b = _interval(a, b)
    order, pieces = _order(order), integer(pieces, "pieces", minimum=1)
    layers = integer(layers, "layers", minimum=0, maximum=MAX_GRADING_LAYERS)
    ratio = _ratio(ratio)
    sides = 2 if toward == "both" else 1
    _check_axis_nodes(sides * order * (layers + pieces), f"order {order} x ({layers} layers + {pieces} pieces)")
    if toward == "both":
        mid = 0.5 * (a + b)
        n1, w1 = graded_gauss_legendre(a, mid, order, layers, ratio, "lower", pieces)
        n2, w2 = graded_gauss_legendre(mid, b, order, layers, ratio, "upper", pieces)
        return np.concatenate([n1, n2]), np.concatenate([w1, w2])
    if toward not in ("lower", "upper"):
        raise InvalidValueError(f"toward must be 'lower', 'upper' or 'both', got {toward!r}")
    t = ratio ** np.arange(int(layers), 0, -1)  # small to large, all < 1
    bulk = np.linspace(ratio if layers else 0.0, 1.0, int(pieces) + 1)
    s = np.concatenate([[0.0], t, bulk[1:]]) if layers else bulk
    edges = a + (b - a) * s if toward == "lower" else b - (b - a) * s[::-1]
    return _composite(np.asarray(edges), int(order))


def _ratio(ratio: object) -> float:
    """A grading ratio: a number strictly between 0 and 1."""
    try:
        v = real(ratio, "ratio")
    except InvalidValueError:
        v = float("nan")  # one message for every bad value: what is valid
    if not 0 < v < 1:
        raise InvalidValueError(f"grading ratio must be in (0, 1), got {ratio!r}")
    return v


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

    def axis_nodes(self, j: int) -> int:
        """Nodes of the 1-D rule along coordinate j."""
        raise NotImplementedError

    def size(self, region: Region, coords: Sequence[int]) -> int:
        return math.prod(self.axis_nodes(j) for j in coords)  # Python ints: no overflow

    def describe_size(self, region: Region, coords: Sequence[int]) -> str:
        counts = sorted({self.axis_nodes(j) for j in coords})
        return f"{'/'.join(map(str, counts))} nodes per coordinate"

    def chunks(
        self, region: Region, coords: Sequence[int], chunk_size: int = 1 << 16
    ) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        chunk_size = _chunk(chunk_size)
        coords = _coordinates(coords, region.n)
        self.check_size(region, coords)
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

    def chunks(
        self, region: Region, coords: Sequence[int], chunk_size: int = 1 << 16
    ) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        from scipy.stats import qmc

        chunk_size = _chunk(chunk_size)
        cols = _coordinates(coords, region.n)
        self.check_size(region, cols)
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


def _count(size: int) -> str:
    """A point count for messages, also for counts beyond a float's range."""
    return f"{float(size):.3g}" if size < 1e300 else f"about 10^{int(math.log10(size))}"


def _chunk(chunk_size: object) -> int:
    return integer(chunk_size, "chunk_size", minimum=1, maximum=_MAX_CHUNK)


def _graded_faces(faces: object) -> dict[int, str]:
    """{0-based coordinate: "lower" | "upper" | "both"}, checked."""
    if not isinstance(faces, dict):
        raise InvalidValueError(f"faces must be a dict {{coordinate: 'lower' | 'upper' | 'both'}}, got {faces!r}")
    out: dict[int, str] = {}
    for j, side in faces.items():
        if side not in ("lower", "upper", "both"):
            raise InvalidValueError(f"faces: the side of coordinate {j!r} must be 'lower', 'upper' or 'both', "
                                    f"got {side!r}")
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
    raise InvalidValueError(f"unknown quadrature rule {name!r}; valid rules: {', '.join(RULE_NAMES)}")
