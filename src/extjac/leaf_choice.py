r"""Choosing the leaf coordinates of the null-space forms over a region.

Which leaf coordinates? The leaf determinant (|det| of the leaf block of an
orthonormal basis of the null space, 1 at best, 0 where ω blows up) is, by the
complementary minors of an orthogonal matrix,

.. math::  d_L(x) = \frac{\lvert\det J_O(x)\rvert}{\sqrt{\det J(x) J(x)^T}},
           \qquad \sum_{|L| = r} d_L(x)^2 = 1 \quad\text{(Cauchy–Binet)},

so every choice of L is scored from one Jacobian per point. :func:`choose_leaf`
keeps the choice whose smallest d_L over a seeded sample of a region (faces and
corners included) is largest; :class:`TaskCodistribution` alone chooses greedily
at one configuration.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .codistribution import greedy_leaf
from .errors import CodistributionError, RegionError
from .quadrature import probe_points

if TYPE_CHECKING:
    from .quadrature import Region
    from .task_maps import TaskMap

__all__ = ["LEAF_SAMPLES", "MAX_LEAF_SUBSETS", "LeafChoice", "choose_leaf", "leaf_names"]

#: Uniform points of the region :func:`choose_leaf` scores on, and as many corners
#: (with the centre and the 2n face centres: 1 + 2n + 128 Jacobians, ~5 ms for 7 joints).
LEAF_SAMPLES = 64
#: Up to this many leaf choices :func:`choose_leaf` compares them all (C(7, 6) = 7 for a
#: 7-dof arm's 6-D task, C(7, 3) = 35 for its position task, C(15, 6) = 5005 would not);
#: beyond it, the greedy choices at the probe points and their single swaps.
MAX_LEAF_SUBSETS = 2000
# smallest leaf determinants within this relative distance of the best count as equal,
# and the largest mean leaf determinant over the points decides among them: near-ties
# at one worst point (POLYCRANK's x4 and x5 at a corner of D, 9.6e-7 both) then go
# to the choice that is better on the whole region (x4: mean 0.47 against 0.45)
_TIE_RTOL = 1e-3
# rounds of single swaps from the best greedy choice when not every choice is compared
_SWAP_ROUNDS = 4
# a Jacobian column this small, relative to the largest, at every probe point: the
# task does not depend on that coordinate, which must then be a leaf coordinate
_FIXED_TOL = 1e-12



class LeafChoice(NamedTuple):
    """The leaf coordinates :func:`choose_leaf` kept, and the evidence.

    Attributes:
        leaf: 0-based leaf coordinates, sorted.
        min_leaf_determinant: Smallest leaf |det| d_L over the probe points (1 is
            best, 0 singular).
        worst_at: The probe point where it was seen.
        points: Probe points scored.
        compared: Leaf choices scored.
        exhaustive: Whether every admissible choice was scored.
        fixed: Coordinates the task does not depend on (they are always leaves).
        ranking: Up to eight (leaf, smallest d_L) pairs, the kept one first, then by
            score: the alternatives to try if the kept one fails a finer check.
    """

    leaf: tuple[int, ...]
    min_leaf_determinant: float
    worst_at: tuple[float, ...]
    points: int
    compared: int
    exhaustive: bool
    fixed: tuple[int, ...]
    ranking: tuple[tuple[tuple[int, ...], float], ...]

    @property
    def reason(self) -> str:
        """Why this leaf, one line (1-based names)."""
        how = f"the best of all {self.compared}" if self.exhaustive else f"the best of {self.compared} greedy/swapped"
        fixed = f"; {len(self.fixed)} coordinate(s) the task does not move are leaves" if self.fixed else ""
        return (
            f"{how} leaf choice(s) over {self.points} points of the region (centre, faces, corners, "
            f"seeded samples): smallest leaf |det| {self.min_leaf_determinant:.3g}{fixed}"
        )

    def to_dict(self) -> dict[str, Any]:
        """The choice, JSON-ready, with 1-based coordinates."""
        return {
            "leaf": [j + 1 for j in self.leaf],
            "min_leaf_determinant": self.min_leaf_determinant,
            "worst_at": list(self.worst_at),
            "points": self.points,
            "compared": self.compared,
            "exhaustive": self.exhaustive,
            "fixed": [j + 1 for j in self.fixed],
            "ranking": [{"leaf": [j + 1 for j in leaf], "min_leaf_determinant": d} for leaf, d in self.ranking],
            "reason": self.reason,
        }


def choose_leaf(
    task: TaskMap,
    region: Region,
    samples: int = LEAF_SAMPLES,
    seed: int = 0,
    *,
    max_subsets: int = MAX_LEAF_SUBSETS,
    singular_tol: float = 1e-9,
) -> LeafChoice:
    r"""The leaf coordinates whose normalisation of ω stays best conditioned over a region.

    Scores every admissible choice L of r = n − m leaf coordinates by its smallest
    leaf determinant d_L = |det J_O| / √det(J Jᵀ) over :func:`~extjac.quadrature.probe_points`
    (the centre, the 2n face centres, ``samples`` seeded uniform points and as many
    random corners) and keeps the largest; smallest determinants within 0.1 % of the
    best count as equal, and the largest mean d_L over the points decides among them
    (then the earliest candidate: the greedy choice at the centre comes first).
    Coordinates the task does not move (a zero Jacobian column at every point) are
    leaves in every admissible choice; of the others, all C(n_moving, m) choices
    are scored when there are at most ``max_subsets``, else the greedy choices
    (:func:`greedy_leaf`) at the centre and the face centres and up to four rounds
    of single swaps (one leaf for one other coordinate) from the best.

    Args:
        task: The task map (its chart-free ``spatial_jacobian`` is used).
        region: The box of joint space.
        samples: Uniform probe points, and as many corners.
        seed: Seed of the probe points.
        max_subsets: Largest number of choices scored exhaustively.
        singular_tol: A best smallest d_L below this is no regular choice (the
            codistributions' ``singular_tol``).

    Returns:
        The :class:`LeafChoice`.

    Raises:
        CodistributionError: The task has no redundancy, its Jacobian has rank < m
            everywhere, or no choice is regular over the region (naming the best
            one, its score and where it fails).
        RegionError: The region has another number of coordinates.
    """
    n, m, r = task.n, task.m, task.redundancy
    _check_task_and_region(task, region)
    X = probe_points(region, samples, seed)
    J = np.asarray(task.spatial_jacobian(X), dtype=float)  # (N, m, n)
    fixed, moving = _fixed_coordinates(J, n, m)
    scored: dict[tuple[int, ...], tuple[float, int, float]] = {}  # others O -> (min d_L, worst point, mean d_L)
    score = _leaf_scorer(J, scored)
    exhaustive = math.comb(len(moving), m) <= max_subsets
    starts = _greedy_starts(J, n, r, fixed, 1 if exhaustive else 1 + 2 * n)
    if exhaustive:
        for o in starts + list(itertools.combinations(moving, m)):
            score(o)
    else:
        _swap_search(score, scored, starts, moving, m)
    kept = _kept_choice(scored)
    value, worst, _ = scored[kept]
    if value < singular_tol:
        raise _no_regular_choice(kept, value, X[worst], X.shape[0], n, r, len(scored), singular_tol)
    return LeafChoice(
        _leaf_of(kept, n), value, tuple(float(v) for v in X[worst]), X.shape[0], len(scored), exhaustive,
        tuple(int(j) for j in np.flatnonzero(fixed)), _ranking(scored, kept, n),
    )


def _check_task_and_region(task: TaskMap, region: Region) -> None:
    """Refuse a task without redundancy and a region of another dimension."""
    n, m, r = task.n, task.m, task.redundancy
    if r < 1:
        raise CodistributionError(f"the task has no redundancy (n = {n}, m = {m}): no null space")
    if region.n != n:
        raise RegionError(f"region has {region.n} coordinates, the robot {n}")


def _fixed_coordinates(J: np.ndarray, n: int, m: int) -> tuple[np.ndarray, list[int]]:
    """The coordinates the task does not move (a mask) and those it moves, from J (N, m, n)."""
    column = np.linalg.norm(J, axis=1).max(axis=0)  # (n,)
    fixed = column <= _FIXED_TOL * max(float(column.max()), np.finfo(float).tiny)
    moving = [int(j) for j in np.flatnonzero(~fixed)]
    if len(moving) < m:
        raise CodistributionError(
            f"the task has dimension {m} but moves only {len(moving)} of the {n} coordinates over the region: "
            "its Jacobian has rank < m everywhere, no leaf coordinates normalise omega"
        )
    return fixed, moving


def _leaf_scorer(
    J: np.ndarray, scored: dict[tuple[int, ...], tuple[float, int, float]]
) -> Callable[[tuple[int, ...]], float]:
    """The smallest d_L of a choice (given by its other coordinates O), memoised in ``scored``."""
    with np.errstate(invalid="ignore", over="ignore"):
        root_gram = np.sqrt(np.abs(np.linalg.det(J @ np.swapaxes(J, 1, 2))))  # (N,)

    def score(others: tuple[int, ...]) -> float:
        if others not in scored:
            with np.errstate(invalid="ignore", divide="ignore"):
                d = np.abs(np.linalg.det(J[:, :, list(others)])) / root_gram
            d[~np.isfinite(d)] = 0.0
            i = int(np.argmin(d))
            scored[others] = (float(d[i]), i, float(np.mean(d)))
        return scored[others][0]

    return score


def _greedy_starts(J: np.ndarray, n: int, r: int, fixed: np.ndarray, count: int) -> list[tuple[int, ...]]:
    """The other coordinates of the greedy leaves at the first ``count`` probe points, distinct and admissible."""

    def others_of(leaf: tuple[int, ...]) -> tuple[int, ...] | None:
        others = tuple(j for j in range(n) if j not in leaf)
        return others if all(not fixed[j] for j in others) else None

    greedy = [greedy_leaf(J[i], r) for i in range(count)]
    return [o for o in dict.fromkeys(others_of(leaf) for leaf in greedy) if o is not None]


def _swap_search(
    score: Callable[[tuple[int, ...]], float],
    scored: dict[tuple[int, ...], tuple[float, int, float]],
    starts: list[tuple[int, ...]],
    moving: list[int],
    m: int,
) -> None:
    """Score the greedy starts, then rounds of single swaps from the best while it improves."""
    for o in starts:
        score(o)
    best = max(scored, key=lambda o: scored[o][0]) if scored else tuple(moving[:m])
    score(best)
    for _ in range(_SWAP_ROUNDS):
        rest = [j for j in moving if j not in best]
        for k, a in itertools.product(range(m), rest):
            score(tuple(sorted(best[:k] + (a,) + best[k + 1 :])))
        better = max(scored, key=lambda o: scored[o][0])
        if scored[better][0] <= scored[best][0]:
            break
        best = better


def _kept_choice(scored: dict[tuple[int, ...], tuple[float, int, float]]) -> tuple[int, ...]:
    """The best smallest d_L, near-ties going to the largest mean (then the earliest scored)."""
    order = list(scored)  # insertion order: the greedy choice at the centre first
    top = max(scored[o][0] for o in order)
    tied = [o for o in order if scored[o][0] >= (1.0 - _TIE_RTOL) * top]
    return max(tied, key=lambda o: scored[o][2])  # the first of equal means


def _leaf_of(others: tuple[int, ...], n: int) -> tuple[int, ...]:
    """The leaf coordinates of a choice given by its other coordinates."""
    return tuple(j for j in range(n) if j not in others)


def _no_regular_choice(
    kept: tuple[int, ...], value: float, x_worst: np.ndarray, points: int,
    n: int, r: int, compared: int, singular_tol: float,
) -> CodistributionError:
    """The error for a best choice whose smallest d_L is below ``singular_tol``."""
    return CodistributionError(
        f"no choice of {r} leaf coordinate(s) normalises omega over the region: the best, "
        f"{[f'x{j + 1}' for j in _leaf_of(kept, n)]}, has leaf |det| {value:.2e} < {singular_tol:.0e} at "
        f"x = {np.round(x_worst, 6).tolist()} ({compared} choices compared at {points} points); "
        "shrink the region or move it away from the singular configurations"
    )


def _ranking(
    scored: dict[tuple[int, ...], tuple[float, int, float]], kept: tuple[int, ...], n: int
) -> tuple[tuple[tuple[int, ...], float], ...]:
    """The kept choice and up to seven others by smallest d_L, as (leaf, smallest d_L)."""
    ranked = sorted((o for o in scored if o != kept), key=lambda o: -scored[o][0])[:7]
    return tuple((_leaf_of(o, n), scored[o][0]) for o in [kept, *ranked])


def leaf_names(leaf: Sequence[int]) -> str:
    """1-based names of coordinates for messages, e.g. "x2, x5"."""
    return ", ".join(f"x{j + 1}" for j in leaf)
