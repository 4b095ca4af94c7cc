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
faces of x_j. ω is evaluated in chunks of at most
:data:`~extjac.augmenters.region_singularities.MAX_FORMS_BYTES` and only
its finiteness, leaf determinant and norm are kept a point, so the memory stays
bounded too (one chunk, the results unchanged, up to 15 joints). A singular set
that crosses none of the lines is missed there; the quadrature's points then meet
it (a :class:`~extjac.errors.RegionError` "between the inspection grid points").

:func:`regular_codistribution` puts the inspection behind the leaf choice: it
tries the best leaf choices of :func:`~extjac.codistribution.choose_leaf` in turn
until one passes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .._validation import integer, positive
from ..codistribution import Codistribution, TaskCodistribution
from ..errors import InvalidValueError, NoRegularLeafError, RegionError
from ..leaf_choice import LEAF_SAMPLES, LeafChoice, choose_leaf, leaf_names
from ..quadrature import Region
from .inspection_design import full_grid, lines
from .region_singularities import face_growth, forms_summary, refuse_crossings, refuse_singular_points

if TYPE_CHECKING:
    from ..task_maps import TaskMap

__all__ = [
    "FULL_GRID_MAX_DEPENDENT",
    "LINE_SAMPLES",
    "MAX_CORNERS",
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
        design = full_grid(region, dep, grid)
    else:
        design = lines(region, dep, grid, samples, max_corners, seed)
    X = design.points
    finite, det, norms = forms_summary(codistribution, X)  # unchecked forms: the checks follow
    refuse_singular_points(codistribution, region, X, finite, det)
    refuse_crossings(codistribution, X, design.segments)
    graded, growth = face_growth(codistribution, region, X, norms, dep, growth_threshold, design.faces)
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
        RegionError: The region does not match the task.
        NoRegularLeafError: The inspection refused every choice tried (the best one's
            message, naming the others; each choice and its refusal in ``refused``).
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
    raise NoRegularLeafError(rejected[0][1] + (f" (other leaf choices tried: {others})" if others else ""), rejected)
