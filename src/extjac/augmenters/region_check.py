r"""Inspection of a region D before integrating over it: is ω regular there, and where
does it grow?

The variational functional E(h) = Σ_i ∫_D ‖Dh_i − ω_i‖² dx is only meaningful where ω
is finite. ω is normalised on leaf coordinates L (ω[:, L] = I), which is singular
where the leaf block of the null space degenerates: there ‖ω‖ → ∞, and on the far
side of that set ω comes back with its non-leaf components flipped. So, on a grid
over the coordinates ω depends on (faces included):

* a grid point where ω is not finite, or its leaf determinant is below the
  codistribution's ``singular_tol``, is an error naming the face it lies on;
* neighbouring grid points whose unit forms point apart are bisected: a continuous
  turn of ω ends the bisection, a jump persists to a point of vanishing leaf
  determinant, an error naming where;
* a face where ‖ω‖ exceeds ‖ω‖ at the same points moved 10 % of the width inward by
  ``growth_threshold`` is reported: :class:`~extjac.quadrature.GradedGaussRule`
  with ``faces=None`` grades toward exactly those.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..codistribution import Codistribution
from ..errors import RegionError
from ..quadrature import Region

__all__ = ["RegionReport", "inspect_region"]


@dataclass(frozen=True)
class RegionReport:
    """What the inspection of a region found.

    Attributes:
        dependent: Coordinates ω depends on, 0-based.
        graded_faces: {coordinate: "lower" | "upper" | "both"} where ω grows sharply.
        face_growth: {"x5 upper": ratio of ‖ω‖ on the face to ‖ω‖ 10 % inside}.
        min_leaf_determinant: Smallest leaf |det| seen on the inspection grid (1 is
            best, 0 singular).
        min_leaf_determinant_at: The grid point where it was seen.
    """

    dependent: tuple[int, ...]
    graded_faces: dict[int, str]
    face_growth: dict[str, float]
    min_leaf_determinant: float
    min_leaf_determinant_at: tuple[float, ...]

    def to_dict(self) -> dict[str, Any]:
        """The findings, JSON-ready, with 1-based coordinate names."""
        return {
            "dependent": [f"x{j + 1}" for j in self.dependent],
            "graded_faces": {f"x{j + 1}": s for j, s in sorted(self.graded_faces.items())},
            "face_growth": self.face_growth,
            "min_leaf_determinant": self.min_leaf_determinant,
            "min_leaf_determinant_at": list(self.min_leaf_determinant_at),
        }


def inspect_region(
    codistribution: Codistribution,
    region: Region,
    grid: int = 5,
    growth_threshold: float = 3.0,
) -> RegionReport:
    """Check that ω is regular on the region and find its near-singular faces.

    Args:
        codistribution: ω.
        region: The box.
        grid: Grid points per dependent coordinate (faces included).
        growth_threshold: A face is near-singular if ‖ω‖ there exceeds ‖ω‖ at the
            same points moved 10 % of the width inward by this factor.

    Returns:
        The :class:`RegionReport`.

    Raises:
        RegionError: ω is not finite, or its leaf block singular, somewhere on the
            grid; or ω flips sign between neighbouring grid points, so that a
            singular configuration lies inside the region.
    """
    n = codistribution.n
    if region.n != n:
        raise RegionError(f"region has {region.n} coordinates, the robot {n}")
    dep = [int(j) for j in np.flatnonzero(codistribution.depends_on(region.lower, region.upper))]
    X = _grid(region, dep, grid)
    W = codistribution.evaluate_unchecked(X)  # (G, r, n), unchecked: the checks follow
    det = codistribution.leaf_determinant(X)
    _refuse_singular_points(codistribution, region, X, W, det)
    _refuse_crossings(codistribution, X, dep, grid)
    graded, growth = _face_growth(codistribution, region, X, W, dep, growth_threshold)
    i = int(np.argmin(det))
    return RegionReport(tuple(dep), graded, growth, float(det[i]), tuple(float(v) for v in X[i]))


def _grid(region: Region, dep: list[int], grid: int) -> np.ndarray:
    """The tensor grid over the dependent coordinates, the others at the centre, (G, n)."""
    axes = [np.linspace(region.lower[j], region.upper[j], grid) for j in dep]
    mesh = np.meshgrid(*axes, indexing="ij") if len(dep) else []
    X = np.repeat(region.center[None], int(np.prod([grid] * len(dep))), axis=0)
    for d, j in enumerate(dep):
        X[:, j] = mesh[d].ravel()
    return X


def _refuse_singular_points(
    codistribution: Codistribution, region: Region, X: np.ndarray, W: np.ndarray, det: np.ndarray
) -> None:
    """Raise at the first grid point where ω is not finite or its leaf block singular."""
    finite = np.all(np.isfinite(W), axis=(1, 2))
    bad = (~finite) | (det < codistribution.singular_tol)
    if not np.any(bad):
        return
    i = int(np.argmax(bad))
    faces = [region.face(j, "lower") for j in range(region.n) if X[i, j] == region.lower[j]]
    faces += [region.face(j, "upper") for j in range(region.n) if X[i, j] == region.upper[j]]
    where = f" on {', '.join(faces)}" if faces else " inside the region"
    raise RegionError(
        f"the region touches a singularity of omega{where}: at x = {np.round(X[i], 6).tolist()} "
        f"the leaf block of the null space is singular (|det| = {det[i]:.2e}, smallest seen "
        f"{det.min():.2e}); shrink the region or choose other leaf coordinates"
    )


def _refuse_crossings(codistribution: Codistribution, X: np.ndarray, dep: list[int], grid: int) -> None:
    """Raise where a singular set of ω lies between grid neighbours.

    Across such a set ω blows up and comes back with all its non-leaf components
    flipped; where the unit forms of neighbours point apart, :func:`_jump_between`
    tells a jump from a continuous turn.
    """
    shape = (grid,) * len(dep)
    for d, j in enumerate(dep):
        flat = np.arange(X.shape[0]).reshape(shape)
        a_idx = np.take(flat, range(grid - 1), axis=d).ravel()
        b_idx = np.take(flat, range(1, grid), axis=d).ravel()
        hit = _jump_between(codistribution, X[a_idx], X[b_idx])
        if hit is not None:
            raise RegionError(
                f"the region contains a singular configuration of omega near x = {np.round(hit, 6).tolist()} "
                f"(crossed along x{j + 1}): the normalisation on leaf coordinate(s) "
                f"{[f'x{c + 1}' for c in codistribution.leaf]} is singular there; shrink the region"
            )


def _face_growth(
    codistribution: Codistribution,
    region: Region,
    X: np.ndarray,
    W: np.ndarray,
    dep: list[int],
    growth_threshold: float,
) -> tuple[dict[int, str], dict[str, float]]:
    """The growth of ‖ω‖ toward each face, max over the face of ‖ω‖(face) / ‖ω‖(10 % inside).

    Returns:
        ({coordinate: graded side(s)} for ratios above ``growth_threshold``,
        {"x5 upper": ratio} for every face of a dependent coordinate).
    """
    graded: dict[int, str] = {}
    growth: dict[str, float] = {}
    norms = np.linalg.norm(W, axis=(1, 2))
    for j in dep:
        for side, value, inward in (
            ("lower", region.lower[j], region.lower[j] + 0.1 * region.widths[j]),
            ("upper", region.upper[j], region.upper[j] - 0.1 * region.widths[j]),
        ):
            on_face = X[:, j] == value
            Y = X[on_face].copy()
            Y[:, j] = inward
            inside = np.linalg.norm(codistribution.evaluate_unchecked(Y), axis=(1, 2))
            ratio = float(np.max(norms[on_face] / inside))
            growth[f"x{j + 1} {side}"] = ratio
            if ratio > growth_threshold:
                graded[j] = "both" if graded.get(j) not in (None, side) else side
    return graded, growth


def _unit(W: np.ndarray) -> np.ndarray:
    """The forms (N, r, n) scaled to unit rows, flattened to (N, r n)."""
    with np.errstate(invalid="ignore", divide="ignore"):  # inf forms at a singularity
        return (W / np.linalg.norm(W, axis=2, keepdims=True)).reshape(W.shape[0], -1)


def _jump_between(codistribution: Codistribution, A: np.ndarray, B: np.ndarray, steps: int = 60) -> np.ndarray | None:
    """A point where ω jumps (flips) on one of the segments A_i–B_i, or None.

    Bisects every segment whose end forms point apart, keeping a half whose end forms
    still do (the left one first); a continuous turn of ω makes both halves agree and
    is dropped. A segment left after ``steps`` halvings is a jump if the leaf
    determinant at its middle is below 1e-6.
    """
    ua, ub = _unit(codistribution.evaluate_unchecked(A)), _unit(codistribution.evaluate_unchecked(B))
    live = np.sum(ua * ub, axis=1) < 0
    A, B, ua, ub = A[live], B[live], ua[live], ub[live]
    for _ in range(steps):
        if A.shape[0] == 0:
            return None
        mid = 0.5 * (A + B)
        um = _unit(codistribution.evaluate_unchecked(mid))
        left = np.sum(ua * um, axis=1) < 0
        right = np.sum(um * ub, axis=1) < 0
        keep = left | right  # a continuous turn makes both halves agree: dropped
        go_left = left[keep]
        A, B, ua, ub, mid, um = A[keep], B[keep], ua[keep], ub[keep], mid[keep], um[keep]
        B = np.where(go_left[:, None], mid, B)
        ub = np.where(go_left[:, None], um, ub)
        A = np.where(go_left[:, None], A, mid)
        ua = np.where(go_left[:, None], ua, um)
    if A.shape[0] == 0:
        return None
    det = codistribution.leaf_determinant(0.5 * (A + B))
    i = int(np.argmin(det))
    return 0.5 * (A[i] + B[i]) if det[i] < 1e-6 else None
