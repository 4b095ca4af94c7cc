"""The points a region inspection looks at (:mod:`~extjac.augmenters.region_check`) and
how they neighbour one another: the full tensor grid over the coordinates ω depends
on, or, beyond a few of them, lines through sampled base points from face to face."""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np

from ..quadrature import Region

__all__ = ["InspectionDesign", "full_grid", "lines"]


class InspectionDesign(NamedTuple):
    """The points an inspection looks at and how they neighbour one another."""

    points: np.ndarray  #: (G, n)
    #: (coordinate, a, b): the segments X[a_i]–X[b_i] along that coordinate, for the crossings
    segments: list[tuple[int, np.ndarray, np.ndarray]]
    #: {(coordinate, side): indices of the points on that face compared with 10 % inside},
    #: or None: every point lying on the face
    faces: dict[tuple[int, str], np.ndarray] | None
    kind: str  #: "grid" or "lines"


def _grid(region: Region, dep: list[int], grid: int) -> np.ndarray:
    """The tensor grid over the dependent coordinates, the others at the centre, (G, n)."""
    axes = [np.linspace(region.lower[j], region.upper[j], grid) for j in dep]
    mesh = np.meshgrid(*axes, indexing="ij") if len(dep) else []
    X = np.repeat(region.center[None], int(np.prod([grid] * len(dep))), axis=0)
    for d, j in enumerate(dep):
        X[:, j] = mesh[d].ravel()
    return X


def full_grid(region: Region, dep: list[int], grid: int) -> InspectionDesign:
    """The full tensor grid, grid^d points, neighbours along every dependent coordinate."""
    X = _grid(region, dep, grid)
    shape = (grid,) * len(dep)
    flat = np.arange(X.shape[0]).reshape(shape)
    segments = [
        (j, np.take(flat, range(grid - 1), axis=d).ravel(), np.take(flat, range(1, grid), axis=d).ravel())
        for d, j in enumerate(dep)
    ]
    return InspectionDesign(X, segments, None, "grid")


def lines(region: Region, dep: list[int], grid: int, samples: int, max_corners: int, seed: int) -> InspectionDesign:
    """Lines of ``grid`` points along each dependent coordinate, face to face, through
    the centre, the corners (all up to ``max_corners``, else seeded ones) and
    ``samples`` seeded uniform points of the dependent box; the others at the centre."""
    rng = np.random.default_rng(seed)
    d = len(dep)
    lo, hi = region.lower[dep], region.upper[dep]
    if 2**d <= max_corners:
        signs = np.array(list(itertools.product((False, True), repeat=d)), dtype=bool)
    else:
        signs = rng.integers(0, 2, size=(max_corners, d)).astype(bool)
    base = np.vstack([0.5 * (lo + hi)[None], np.where(signs, hi, lo), lo + (hi - lo) * rng.uniform(size=(samples, d))])
    B = base.shape[0]
    X = np.repeat(region.center[None], d * B * grid, axis=0)
    segments: list[tuple[int, np.ndarray, np.ndarray]] = []
    faces: dict[tuple[int, str], np.ndarray] = {}
    starts = np.arange(B) * grid
    for k, j in enumerate(dep):
        block = X[k * B * grid : (k + 1) * B * grid]  # a view: written through
        block[:, dep] = np.repeat(base, grid, axis=0)
        block[:, j] = np.tile(np.linspace(region.lower[j], region.upper[j], grid), B)
        offset = k * B * grid
        a = (offset + starts[:, None] + np.arange(grid - 1)[None]).ravel()
        segments.append((j, a, a + 1))
        faces[(j, "lower")] = offset + starts
        faces[(j, "upper")] = offset + starts + grid - 1
    return InspectionDesign(X, segments, faces, "lines")
