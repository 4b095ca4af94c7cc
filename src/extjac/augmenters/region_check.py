r"""Inspection of a region D before integrating over it: is ω regular there, and where
does it grow?

The variational functional E(h) = Σ_i ∫_D ‖Dh_i − ω_i‖² dx is only meaningful where ω
is finite. ω is normalised on leaf coordinates L (ω[:, L] = I), which is singular
where the leaf block of the null space degenerates: there ‖ω‖ → ∞, and on the far
side of that set ω comes back with its non-leaf components flipped. So, on a grid
over the d coordinates ω depends on (faces included):

* a grid point where ω is not finite, or its leaf determinant is below the
  codistribution's ``singular_tol``, is an error naming the face it lies on;
* neighbouring grid points whose unit forms point apart are bisected: a continuous
  turn of ω ends the bisection, a jump persists to a point of vanishing leaf
  determinant, an error naming where;
* a face where ‖ω‖ exceeds ‖ω‖ at the same points moved 10 % of the width inward by
  ``growth_threshold`` is reported: :class:`~extjac.quadrature.GradedGaussRule`
  with ``faces=None`` grades toward exactly those.

The grid is the full tensor grid of ``grid`` points a coordinate (faces included)
for d ≤ :data:`FULL_GRID_MAX_DEPENDENT` (5^6 = 15 625 points). Beyond it, where
that grid grows as 5^d (a 15-joint robot: 3·10^10 points), it is a set of *lines*
whose cost is polynomial in d: through each of a few base points (the centre, the
corners of the dependent box, all of them up to :data:`MAX_CORNERS`, else as many
seeded ones, and :data:`LINE_SAMPLES` seeded uniform points), ``grid`` points along
each dependent coordinate from face to face,

.. math::  G = d \cdot \mathrm{grid} \cdot (1 + \min(2^d, 128) + 32) \le 805\,d \text{ points},

on which the same checks run: the points for singular ones, consecutive points of
a line for crossings, the ends of the lines along x_j for the growth toward the
faces of x_j. ω is evaluated in chunks of at most :data:`MAX_FORMS_BYTES` and only
its finiteness, leaf determinant and norm are kept a point, so the memory stays
bounded too (one chunk, the results unchanged, up to 15 joints). A singular set
that crosses none of the lines is missed there; the quadrature's points then meet
it (a :class:`~extjac.errors.RegionError` "between the inspection grid points").

:func:`regular_codistribution` puts the inspection behind the leaf choice: it
tries the best leaf choices of :func:`~extjac.codistribution.choose_leaf` in turn
until one passes.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .._validation import integer, positive
from ..codistribution import Codistribution, TaskCodistribution
from ..errors import InvalidValueError, RegionError
from ..leaf_choice import LEAF_SAMPLES, LeafChoice, choose_leaf, leaf_names
from ..quadrature import Region

if TYPE_CHECKING:
    from ..task_maps import TaskMap

__all__ = [
    "FULL_GRID_MAX_DEPENDENT",
    "LINE_SAMPLES",
    "MAX_CORNERS",
    "MAX_FORMS_BYTES",
    "MAX_GRID",
    "MAX_GRID_POINTS",
    "MAX_LINE_BASES",
    "RegionReport",
    "RegularCodistribution",
    "inspect_region",
    "regular_codistribution",
]

#: Up to this many dependent coordinates the inspection runs on the full tensor grid.
FULL_GRID_MAX_DEPENDENT = 6
#: Beyond the full grid: corners of the dependent box used as base points of lines
#: (all of them up to this many, else this many seeded ones).
MAX_CORNERS = 128
#: Beyond the full grid: seeded uniform base points of lines.
LINE_SAMPLES = 32
#: Largest memory of the forms ω evaluated at once, with the temporaries of their
#: evaluation and norm (about 4 × N points × r × n × 8 bytes): the inspection
#: evaluates its points in chunks of at most this size and keeps only a few numbers
#: a point (a 100-joint chain: 78 890 points of 94 × 100 forms, 5.9 GB for ω alone
#: at once). Up to 15 joints every inspection is one chunk.
MAX_FORMS_BYTES = 1 << 27
#: Largest ``grid`` (points per dependent coordinate, faces included).
MAX_GRID = 65
#: Largest full tensor grid of an inspection (grid^d points; the default: 5^6 = 15 625).
MAX_GRID_POINTS = 1_000_000
#: Largest ``samples`` and ``max_corners`` of the lines design.
MAX_LINE_BASES = 100_000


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
        points: Points of the inspection grid (without the bisections).
        design: ``"grid"`` (the full tensor grid) or ``"lines"`` (lines through
            sampled points, beyond :data:`FULL_GRID_MAX_DEPENDENT` coordinates).
    """

    dependent: tuple[int, ...]
    graded_faces: dict[int, str]
    face_growth: dict[str, float]
    min_leaf_determinant: float
    min_leaf_determinant_at: tuple[float, ...]
    points: int = 0
    design: str = "grid"

    def to_dict(self) -> dict[str, Any]:
        """The findings, JSON-ready, with 1-based coordinate names."""
        return {
            "dependent": [f"x{j + 1}" for j in self.dependent],
            "graded_faces": {f"x{j + 1}": s for j, s in sorted(self.graded_faces.items())},
            "face_growth": self.face_growth,
            "min_leaf_determinant": self.min_leaf_determinant,
            "min_leaf_determinant_at": list(self.min_leaf_determinant_at),
            "points": self.points,
            "design": self.design,
        }


def inspect_region(
    codistribution: Codistribution,
    region: Region,
    grid: int = 5,
    growth_threshold: float = 3.0,
    *,
    full_grid_max: int = FULL_GRID_MAX_DEPENDENT,
    samples: int = LINE_SAMPLES,
    max_corners: int = MAX_CORNERS,
    seed: int = 0,
) -> RegionReport:
    """Check that ω is regular on the region and find its near-singular faces.

    Args:
        codistribution: ω.
        region: The box.
        grid: Grid points per dependent coordinate (faces included).
        growth_threshold: A face is near-singular if ‖ω‖ there exceeds ‖ω‖ at the
            same points moved 10 % of the width inward by this factor.
        full_grid_max: Up to this many dependent coordinates d the full tensor grid
            (grid^d points) is inspected; beyond it the lines of the module's
            docstring (at most grid·d·(1 + max_corners + samples) points).
        samples: Seeded uniform base points of the lines.
        max_corners: Corners of the dependent box as base points of the lines (all
            of them up to this many, else this many seeded ones).
        seed: Seed of the sampled base points.

    Returns:
        The :class:`RegionReport`.

    Raises:
        RegionError: ω is not finite, or its leaf block singular, somewhere on the
            grid; or ω flips sign between neighbouring grid points, so that a
            singular configuration lies inside the region.
        InvalidValueError: A parameter of the wrong type or outside its range.
    """
    n = codistribution.n
    if not isinstance(region, Region):
        raise InvalidValueError(f"region must be a Region, got {type(region).__name__}")
    if region.n != n:
        raise RegionError(f"region has {region.n} coordinates, the robot {n}")
    grid = integer(grid, "grid", minimum=2, maximum=MAX_GRID)
    growth_threshold = positive(growth_threshold, "growth_threshold")
    full_grid_max = integer(full_grid_max, "full_grid_max", minimum=0)
    samples = integer(samples, "samples", minimum=0, maximum=MAX_LINE_BASES)
    max_corners = integer(max_corners, "max_corners", minimum=0, maximum=MAX_LINE_BASES)
    seed = integer(seed, "seed", minimum=0)
    dep = [int(j) for j in np.flatnonzero(codistribution.depends_on(region.lower, region.upper))]
    if len(dep) <= full_grid_max:
        if grid ** len(dep) > MAX_GRID_POINTS:
            raise InvalidValueError(
                f"the inspection grid would have {grid}^{len(dep)} = {grid ** len(dep):.3g} points, above the limit "
                f"of {MAX_GRID_POINTS} (MAX_GRID_POINTS); use a smaller grid or full_grid_max"
            )
        design = _full_grid(region, dep, grid)
    else:
        design = _lines(region, dep, grid, samples, max_corners, seed)
    X = design.points
    finite, det, norms = _forms_summary(codistribution, X)  # unchecked forms: the checks follow
    _refuse_singular_points(codistribution, region, X, finite, det)
    _refuse_crossings(codistribution, X, design.segments)
    graded, growth = _face_growth(codistribution, region, X, norms, dep, growth_threshold, design.faces)
    i = int(np.argmin(det))
    return RegionReport(
        tuple(dep), graded, growth, float(det[i]), tuple(float(v) for v in X[i]), X.shape[0], design.kind
    )


class RegularCodistribution(NamedTuple):
    """ω with the inspection of a region it passed: what a fit needs to not inspect it again.

    Attributes:
        codistribution: ω (from :func:`regular_codistribution`: from the task's
            Jacobian, on the leaf coordinates that passed).
        report: Its :class:`RegionReport` over the region.
        choice: The :class:`~extjac.codistribution.LeafChoice` the leaf came from
            (None when the leaf or ω was given); its ``leaf`` is the best-scored choice,
            which is this one unless the inspection refused it (see ``rejected``).
        rejected: (leaf, the inspection's message) for the better-scored choices
            the inspection refused, in the order tried.
    """

    codistribution: Codistribution
    report: RegionReport
    choice: LeafChoice | None = None
    rejected: tuple[tuple[tuple[int, ...], str], ...] = ()


def regular_codistribution(
    task: TaskMap,
    region: Region,
    leaf: Sequence[int] | None = None,
    *,
    attempts: int = 3,
    samples: int = LEAF_SAMPLES,
    seed: int = 0,
) -> RegularCodistribution:
    """ω from the task's Jacobian on leaf coordinates that are regular over ``region``.

    With ``leaf`` given: ω on it, inspected (:func:`inspect_region`). Without: the
    leaf choices of :func:`~extjac.codistribution.choose_leaf` (scored on a seeded
    sample of the region), best first, are inspected in turn until one passes, at
    most ``attempts`` of them (the finer inspection grid can find a singularity
    the sample missed).

    Args:
        task: The task map.
        region: The box.
        leaf: 0-based leaf coordinates, or None to choose them.
        attempts: Leaf choices inspected at most.
        samples: Probe points of the leaf choice (and as many corners).
        seed: Seed of the leaf choice's probe points.

    Returns:
        The :class:`RegularCodistribution`.

    Raises:
        CodistributionError: Bad leaf coordinates, no redundancy, or no leaf choice
            regular on the sample.
        RegionError: The region does not match the task, or the inspection refused
            every choice tried (the best one's message, naming the others).
    """
    attempts = integer(attempts, "attempts", minimum=1)
    if leaf is not None:
        codistribution = TaskCodistribution(task, leaf=leaf)
        return RegularCodistribution(codistribution, inspect_region(codistribution, region), None, ())
    choice = choose_leaf(task, region, samples, seed)
    rejected: list[tuple[tuple[int, ...], str]] = []
    for candidate, score in choice.ranking[:attempts]:
        if rejected and score < choice.min_leaf_determinant * 1e-3:
            break  # far worse on the sample than the best: not worth an inspection
        codistribution = TaskCodistribution(task, leaf=candidate)
        try:
            report = inspect_region(codistribution, region)
        except RegionError as exc:
            rejected.append((candidate, str(exc)))
            continue
        return RegularCodistribution(codistribution, report, choice, tuple(rejected))
    others = "; ".join(f"leaf {leaf_names(c)}: {m}" for c, m in rejected[1:])
    raise RegionError(rejected[0][1] + (f" (other leaf choices tried: {others})" if others else ""))




class _Design(NamedTuple):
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


def _full_grid(region: Region, dep: list[int], grid: int) -> _Design:
    """The full tensor grid, grid^d points, neighbours along every dependent coordinate."""
    X = _grid(region, dep, grid)
    shape = (grid,) * len(dep)
    flat = np.arange(X.shape[0]).reshape(shape)
    segments = [
        (j, np.take(flat, range(grid - 1), axis=d).ravel(), np.take(flat, range(1, grid), axis=d).ravel())
        for d, j in enumerate(dep)
    ]
    return _Design(X, segments, None, "grid")


def _lines(region: Region, dep: list[int], grid: int, samples: int, max_corners: int, seed: int) -> _Design:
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
    return _Design(X, segments, faces, "lines")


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


def _forms_summary(codistribution: Codistribution, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
    return _forms_summary(codistribution, X)[2]


def _refuse_singular_points(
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


def _refuse_crossings(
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


def _face_growth(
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
