r"""The box :class:`Region` of joint space, and :func:`probe_points`, a seeded set of its points.

A :class:`Region` is a box ∏ [lower_j, upper_j] of the x coordinates (rad).
:func:`probe_points` is a small, seeded set of points of a region, faces and
corners included, for the checks that must look at a whole box without a tensor
grid (the leaf choice, the region inspection of many coordinates).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_point, as_points, describe, integer, positive
from ..errors import ExtjacError, InvalidValueError, RegionError, ShapeError

#: Largest ``samples`` of :func:`probe_points` (it returns 1 + 2d + 2·samples points).
MAX_PROBE_SAMPLES = 1_000_000
#: Largest magnitude of a joint coordinate in a region or a zero-leaf (rad or m): far
#: beyond any real joint, and small enough that monomials and Gram matrices of a fit
#: stay finite (a bound of 1e200 overflows them). Joint limits beyond it (e.g. ±1e16
#: for "unlimited") are clipped to it by :meth:`Region.around`.
MAX_COORDINATE = 1e3


@dataclass(frozen=True, eq=False)
class Region:
    """A box of joint space, lower ≤ x ≤ upper (rad or m), within ±:data:`MAX_COORDINATE`.

    Raises:
        RegionError: Bounds of different lengths, not finite, beyond ±:data:`MAX_COORDINATE`,
            or lower ≥ upper somewhere (an inverted or empty box), naming the coordinates.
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
        check_coordinate_bound(np.stack([lo, hi], axis=1), "region bounds", RegionError)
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
        """The box center ± half_width, clipped to joint limits if given and to ±:data:`MAX_COORDINATE`.

        Args:
            center: The centre, shape (n,), finite, within ±:data:`MAX_COORDINATE`.
            half_width: A positive number, or one per coordinate (n,).
            lower_limits, upper_limits: Limits of the n coordinates (may be ±inf, or
                ±1e16 meaning unlimited: both are clipped to ±:data:`MAX_COORDINATE`).

        Raises:
            ShapeError: An argument whose length is not n (that of ``center``).
            InvalidValueError: A non-finite centre or one beyond ±:data:`MAX_COORDINATE`,
                a half-width not positive and finite.
            RegionError: The clipped box is empty (the centre outside the limits).
        """
        try:
            shape = np.shape(center)
        except ValueError:  # ragged nesting
            shape = (-1, -1)
        if len(shape) != 1 or shape[0] < 1:
            raise ShapeError("center", "one value per coordinate, shape (n,)", shape)
        n = shape[0]
        c = check_coordinate_bound(as_point(center, n, "center"), "center")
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
        # a wide box or unlimited joints: the box stops at the bound the region accepts
        return cls(np.maximum(lo, -MAX_COORDINATE), np.minimum(hi, MAX_COORDINATE))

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

    def embed(self, coords: Sequence[int], pts: np.ndarray) -> np.ndarray:
        """Points of the box with ``coords`` from ``pts`` (N, len(coords)) and every other
        coordinate at the centre, shape (N, n): a rule over some coordinates, in full."""
        X = np.repeat(self.center[None], pts.shape[0], axis=0)
        X[:, list(coords)] = pts
        return X

    def contains(self, x: ArrayLike) -> np.ndarray | bool:
        """Whether points (n,) or (N, n) lie in the box (inclusive)."""
        pts, single = as_points(x, self.n, "x")
        inside = np.all((pts >= self.lower) & (pts <= self.upper), axis=-1)
        return bool(inside[0]) if single else inside

    def face(self, j: int, side: str) -> str:
        """A readable name of a face, e.g. ``"x5 = 3.14059 (upper face)"``."""
        j = integer(j, "j", minimum=0, maximum=self.n - 1)
        if side not in ("lower", "upper"):
            raise InvalidValueError(f"side must be 'lower' or 'upper', got {describe(side)}")
        value = self.lower[j] if side == "lower" else self.upper[j]
        return f"x{j + 1} = {value:.6g} ({side} face)"

    def to_dict(self) -> dict[str, Any]:
        return {"lower": self.lower.tolist(), "upper": self.upper.tolist()}

    def __repr__(self) -> str:
        pairs = ", ".join(f"[{a:.4g}, {b:.4g}]" for a, b in zip(self.lower, self.upper, strict=True))
        return f"Region({pairs})"


def check_coordinate_bound(
    values: np.ndarray, name: str, error: type[ExtjacError] = InvalidValueError
) -> np.ndarray:
    """``values`` (finite; shape (n,), or (n, k) for k values of each coordinate) if
    every one is within ±:data:`MAX_COORDINATE`, else ``error`` naming the first coordinate beyond it.

    Raises:
        InvalidValueError (or ``error``): A value of magnitude above :data:`MAX_COORDINATE`.
    """
    beyond = np.flatnonzero(np.any(np.abs(values.reshape(values.shape[0], -1)) > MAX_COORDINATE, axis=1))
    if beyond.size:
        j = int(beyond[0])
        shown = ", ".join(f"{v:.6g}" for v in np.atleast_1d(values[j]))
        raise error(
            f"{name} must be within ±{MAX_COORDINATE:g} (MAX_COORDINATE; joint coordinates in rad or m): "
            f"x{j + 1} has {shown if values.ndim == 1 else f'[{shown}]'}"
            + (f" ({beyond.size} coordinates affected)" if beyond.size > 1 else "")
        )
    return values


def _limits(value: ArrayLike, n: int, name: str) -> np.ndarray:
    """Joint limits of n coordinates: real, not NaN (±inf allowed: an unbounded side)."""
    if np.iscomplexobj(value):
        raise InvalidValueError(f"{name}: expected real numbers, got complex values")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InvalidValueError(f"{name}: expected numbers, got {describe(value)}") from None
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
        raise InvalidValueError(f"coords must be a list of 0-based coordinates, got {describe(coords)}")
    try:
        items = list(coords)
    except TypeError:
        raise InvalidValueError(f"coords must be a list of 0-based coordinates, got {describe(coords)}") from None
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

