"""What a region inspection checks at its points (:mod:`~extjac.augmenters.region_check`):
ω finite with a regular leaf block at every point, no jump of ω between neighbours (a
singular set crossed), and the growth of ‖ω‖ toward each face. ω is evaluated in
chunks of at most :data:`MAX_FORMS_BYTES`, keeping only a few numbers a point."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..codistribution import Codistribution
from ..errors import RegionError
from ..quadrature import Region

__all__ = ["MAX_FORMS_BYTES", "face_growth", "forms_summary", "refuse_crossings", "refuse_singular_points"]

#: Largest memory of the forms ω evaluated at once, with the temporaries of their
#: evaluation and norm (about 4 × N points × r × n × 8 bytes): the inspection
#: evaluates its points in chunks of at most this size and keeps only a few numbers
#: a point (a 100-joint chain: 78 890 points of 94 × 100 forms, 5.9 GB for ω alone
#: at once). Up to 15 joints every inspection is one chunk.
MAX_FORMS_BYTES = 1 << 27


#: Values of a point or list shown in a message (a 100-joint configuration would fill a screen).
_SHOWN = 16


def _shown(values: list[Any]) -> str:
    """A list for a message: as Python prints it, cut after :data:`_SHOWN` values with a count of the rest."""
    if len(values) <= _SHOWN:
        return str(values)
    return str(values[:_SHOWN])[:-1] + f", ... ({len(values) - _SHOWN} more)]"


def _chunk_rows(codistribution: Codistribution) -> int:
    """Points whose forms, with the temporaries of their evaluation and norm (about
    four times ω), fit in :data:`MAX_FORMS_BYTES`."""
    return max(1, MAX_FORMS_BYTES // (4 * 8 * codistribution.r * codistribution.n))


def forms_summary(codistribution: Codistribution, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(finite, leaf |det|, ‖ω‖ (Frobenius)) at each point of X (G, n), ω evaluated in chunks."""
    G = X.shape[0]
    finite, det, norms = np.empty(G, dtype=bool), np.empty(G), np.empty(G)
    step = _chunk_rows(codistribution)
    for start in range(0, G, step):
        rows = slice(start, min(G, start + step))
        W = codistribution.evaluate_unchecked(X[rows])
        finite[rows] = np.all(np.isfinite(W), axis=(1, 2))
        det[rows] = codistribution.leaf_determinant_of(W)  # = leaf_determinant(X), without evaluating ω again
        norms[rows] = np.linalg.norm(W, axis=(1, 2))
    return finite, det, norms


def _norms(codistribution: Codistribution, X: np.ndarray) -> np.ndarray:
    """‖ω‖ (Frobenius) at each point of X, in chunks."""
    return forms_summary(codistribution, X)[2]


def refuse_singular_points(
    codistribution: Codistribution, region: Region, X: np.ndarray, finite: np.ndarray, det: np.ndarray
) -> None:
    """Raise at the first grid point where ω is not finite or its leaf block singular."""
    bad = (~finite) | (det < codistribution.singular_tol)
    if not np.any(bad):
        return
    i = int(np.argmax(bad))
    faces = [region.face(j, "lower") for j in range(region.n) if X[i, j] == region.lower[j]]
    faces += [region.face(j, "upper") for j in range(region.n) if X[i, j] == region.upper[j]]
    where = f" on {', '.join(faces)}" if faces else " inside the region"
    raise RegionError(
        f"the region touches a singularity of omega{where}: at x = {_shown(np.round(X[i], 6).tolist())} "
        f"the leaf block of the null space is singular (|det| = {det[i]:.2e}, smallest seen "
        f"{det.min():.2e}); shrink the region or choose other leaf coordinates"
    )


def refuse_crossings(
    codistribution: Codistribution, X: np.ndarray, segments: list[tuple[int, np.ndarray, np.ndarray]]
) -> None:
    """Raise where a singular set of ω lies between grid neighbours.

    Across such a set ω blows up and comes back with all its non-leaf components
    flipped; where the unit forms of neighbours point apart, :func:`_jump_between`
    tells a jump from a continuous turn.

    Args:
        codistribution: ω.
        X: The inspection's points, shape (G, n).
        segments: (coordinate, a, b): neighbours X[a_i]–X[b_i] along that coordinate.
    """
    step = max(1, _chunk_rows(codistribution) // 3)  # three forms a segment at once: its ends and middle
    for j, a_all, b_all in segments:
        hit = None
        for start in range(0, a_all.size, step):
            a_idx, b_idx = a_all[start : start + step], b_all[start : start + step]
            hit = _jump_between(codistribution, X[a_idx], X[b_idx])
            if hit is not None:
                break
        if hit is not None:
            raise RegionError(
                f"the region contains a singular configuration of omega near x = {_shown(np.round(hit, 6).tolist())} "
                f"(crossed along x{j + 1}): the normalisation on "
                f"{codistribution.normalisation()} is singular there; shrink the region"
            )


def face_growth(
    codistribution: Codistribution,
    region: Region,
    X: np.ndarray,
    norms: np.ndarray,
    dep: list[int],
    growth_threshold: float,
    faces: dict[tuple[int, str], np.ndarray] | None = None,
) -> tuple[dict[int, str], dict[str, float]]:
    """The growth of ‖ω‖ toward each face, max over the face of ‖ω‖(face) / ‖ω‖(10 % inside).

    ``norms`` is ‖ω‖ at the points X. ``faces`` gives the points compared on each
    face ((coordinate, side) ↦ indices into X); None compares every point of X lying
    on the face.

    Returns:
        ({coordinate: graded side(s)} for ratios above ``growth_threshold``,
        {"x5 upper": ratio} for every face of a dependent coordinate).
    """
    graded: dict[int, str] = {}
    growth: dict[str, float] = {}
    for j in dep:
        for side, value, inward in (
            ("lower", region.lower[j], region.lower[j] + 0.1 * region.widths[j]),
            ("upper", region.upper[j], region.upper[j] - 0.1 * region.widths[j]),
        ):
            on_face = X[:, j] == value if faces is None else faces[(j, side)]
            Y = X[on_face].copy()
            Y[:, j] = inward
            inside = _norms(codistribution, Y)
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
