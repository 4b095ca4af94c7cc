r"""A regular reference configuration for a task.

A task's reference configuration must be *regular*: the designs centre their
regions on it, choose their leaf coordinates around it, and runs start there.
With the condition number of the spatial Jacobian (σ over its m singular values)
and its largest value on the box of half-width ρ around x, within the limits,

.. math::  \kappa(x) = \sigma_{\max}(J_s(x)) / \sigma_{\min}(J_s(x)),\qquad
           \kappa_\rho(x) = \max_{\lVert y - x \rVert_\infty \le \rho} \kappa(y)
           \ \text{(on probe points)},

:func:`regular_reference` keeps the robot's reference where κ_ρ ≤
:data:`REFERENCE_COND_MAX` (ρ = :data:`REFERENCE_RADIUS`), brought
:data:`REFERENCE_MARGIN` inside the joint limits; elsewhere (a straight elbow,
aligned wrist axes, a posture outside the limits) it searches a fixed, seeded set of
configurations inside the limits for the nearest with κ_ρ ≤
:data:`REFERENCE_COND_TARGET`, refining the best one if none has it.
:attr:`FrameTaskMap.reference <extjac.task_maps.FrameTaskMap.reference>` is that
configuration, computed once per task map.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable, Sequence
from functools import cached_property
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_point, as_points, integer, positive, real
from ..quadrature import Region, probe_points
from .base import TaskMap

if TYPE_CHECKING:
    from ..robot import JointLimits, JointMap, Robot

__all__ = [
    "REFERENCE_COND_MAX",
    "REFERENCE_COND_TARGET",
    "REFERENCE_MARGIN",
    "REFERENCE_RADIUS",
    "ReferenceChoice",
    "RobotTaskMap",
    "neighbourhood_condition",
    "regular_reference",
    "spatial_condition",
]


#: The neighbourhood a reference configuration must be regular on: the box x ± this
#: (rad, or m), clipped to the joint limits. A point is not enough: κ stays moderate
#: up to a few tenths of a radian from a singular set (xArm7: κ = 19 at 0.18 rad from
#: its straight, singular zero posture), and the designs work on boxes around the
#: reference (the CLI's default half-width is 0.5 rad).
REFERENCE_RADIUS = 0.25
#: Largest κ_ρ, the condition number σ_max/σ_min of the spatial Jacobian over the
#: neighbourhood (:func:`neighbourhood_condition`), at which a reference counts as
#: regular. The rows mix m/rad (position) and 1 (rotation): at the home postures of
#: the arms in example-robot-data κ_ρ is 3 to 10 (Bravo 7's position task 3.2,
#: Kinova's 5.3, SO-100's 7.7, Z1's 8.5, Panda's hand 9.2, UR5's position task 9.4);
#: near a singularity it is large (Baxter's arm with its offset elbow nearly straight:
#: 807, Tiago's arm at zero: 1e13, xArm7's zero posture: 3e16, POLYCRANK's: inf).
#: 100 keeps the first and moves the others.
REFERENCE_COND_MAX = 1e2
#: Where the robot's reference is not regular, the search for another aims lower:
#: the nearest candidate with κ_ρ at most this (a posture nearly as good as the home
#: postures above), else the best one, improved until it gets there.
REFERENCE_COND_TARGET = 20.0
#: How far inside each joint's limits a reference configuration is kept (rad, or m
#: for a prismatic joint), at most a quarter of the joint's range: far enough that a
#: box around it is not cut to nothing on that side, and that a motion from it has
#: some room before a limit.
REFERENCE_MARGIN = 0.2
# the search for a regular reference: steps toward mid-limits, then seeded
# perturbations of these radii (rad), _SEARCH_SAMPLES each, then a pattern search
# from the best with these steps (rad), at most _PATTERN_MOVES moves a step; the
# neighbourhood is probed at its centre, face centres, _PROBES points and _PROBES corners
_SEARCH_STEPS = (0.25, 0.5, 0.75, 1.0)
_SEARCH_RADII = (0.1, 0.2, 0.4, 0.8, 1.6)
_SEARCH_SAMPLES = 16
_PATTERN_STEPS = (0.4, 0.2, 0.1)
_PATTERN_MOVES = 10
_PROBES = 4


class ReferenceChoice(NamedTuple):
    """A regular reference configuration and how it was found.

    Attributes:
        x: The configuration (rad, or m for prismatic joints), shape (n,).
        condition: κ_ρ(x), the largest condition number of the spatial Jacobian
            on the neighbourhood x ± ρ (:func:`neighbourhood_condition`).
        start: The configuration the search started from (the robot's reference).
        start_condition: κ_ρ at ``start`` (κ at the point itself where ``start``
            lies outside the limits; inf where J_s is rank deficient).
        moved: Whether ``x`` differs from ``start``.
        reason: Why it is this configuration, one line.
    """

    x: np.ndarray
    condition: float
    start: np.ndarray
    start_condition: float
    moved: bool
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """The choice, JSON-ready."""
        return {
            "x": self.x.tolist(),
            "condition": self.condition,
            "start": self.start.tolist(),
            "start_condition": self.start_condition,
            "moved": self.moved,
            "reason": self.reason,
        }


def spatial_condition(task: TaskMap, x: ArrayLike) -> np.ndarray:
    r"""κ(x) = σ_max / σ_min of the task's spatial Jacobian, shape (N,) (or a float for
    one configuration); inf where it is rank deficient (σ over its m singular values).

    Args:
        task: The task map.
        x: Configurations, shape (n,) or (N, n).
    """
    pts, single = as_points(x, task.n, "x")
    J = task.spatial_jacobian(pts)
    s = np.linalg.svd(J, compute_uv=False)  # (N, m), descending
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = np.where(s[:, -1] > 0, s[:, 0] / s[:, -1], np.inf)
    cond[~np.isfinite(cond)] = np.inf
    return cond[0] if single else cond


def neighbourhood_condition(
    task: TaskMap,
    x: ArrayLike,
    radius: float = REFERENCE_RADIUS,
    coords: Sequence[int] | None = None,
    seed: int = 0,
) -> np.ndarray:
    r"""κ_ρ(x) = max κ over the neighbourhood box x ± ρ ∩ joint limits, shape (N,).

    The box is probed at x itself and at :func:`~extjac.quadrature.probe_points`
    (its centre, the centres of its faces along ``coords``, 4 seeded points and 4
    corners): 10 + 2d Jacobians a configuration.

    Args:
        task: The task map.
        x: Configurations, shape (n,) or (N, n).
        radius: ρ (rad, or m).
        coords: The coordinates to vary (default all; those the task does not move
            change nothing).
        seed: Seed of the probe points.
    """
    pts, _ = as_points(x, task.n, "x")
    radius = positive(radius, "radius")
    seed = integer(seed, "seed", minimum=0)
    limits = task.joint_limits
    probes = [
        np.vstack([p[None], probe_points(Region.around(p, radius, limits.lower, limits.upper), _PROBES, seed, coords)])
        for p in pts
    ]
    count = probes[0].shape[0]
    return np.asarray(spatial_condition(task, np.vstack(probes))).reshape(pts.shape[0], count).max(axis=1)


def regular_reference(
    task: TaskMap,
    start: ArrayLike | None = None,
    *,
    cond_max: float = REFERENCE_COND_MAX,
    cond_target: float = REFERENCE_COND_TARGET,
    radius: float = REFERENCE_RADIUS,
    margin: float = REFERENCE_MARGIN,
    seed: int = 0,
) -> ReferenceChoice:
    r"""A regular configuration inside the joint limits, at or near ``start``.

    Regular means κ_ρ ≤ ``cond_max``: the spatial Jacobian is well conditioned on
    the whole box x ± ρ (:func:`neighbourhood_condition`). ``start`` pulled
    ``margin`` inside the limits (in the joint displacements v, where the limits
    are a box; a joint's margin is at most a quarter of its range, none for an
    unbounded side) is kept if it is regular. Otherwise a fixed set of candidates,
    every one pulled inside the limits the same way, is searched for
    κ_ρ ≤ ``cond_target``: the steps v₀ + t (v_mid − v₀), t = 1/4, 1/2, 3/4, 1,
    toward the middle of the limits (unbounded joints keep v₀), then 16
    perturbations v₀ + s u, u uniform in [−1, 1]^n from ``seed``, for each radius
    s = 0.1, 0.2, 0.4, 0.8, 1.6 rad. The nearest that reaches the target is kept
    (max-norm distance from v₀; the first on ties), else the best conditioned,
    which a pattern search then improves until it does: of the 2n moves ±s along
    each coordinate it takes the best while that lowers κ_ρ, at most 10 moves for
    each s = 0.4, 0.2, 0.1 rad. Only coordinates the task moves are perturbed and
    probed. The result is deterministic; it costs (10 + 2d)(84 + 60 d) Jacobians at
    most for d moving coordinates (0.1 to 0.5 s for 7), and nothing beyond one
    neighbourhood where ``start`` is regular. If nothing reaches
    κ_ρ ≤ ``cond_max`` the best found is returned all the same (its ``condition``
    says so; the leaf choice over a region then refuses it with a clear error).

    Args:
        task: The task map (its ``spatial_jacobian`` and ``joint_limits`` are used).
        start: Where to start, shape (n,) (default: the task's ``reference``).
        cond_max: Largest κ_ρ counted as regular (default :data:`REFERENCE_COND_MAX`).
        cond_target: κ_ρ the search aims for where ``start`` is not regular (default
            :data:`REFERENCE_COND_TARGET`).
        radius: ρ, the half-width of the neighbourhood (rad, or m; default
            :data:`REFERENCE_RADIUS`).
        margin: Distance kept inside the limits (rad or m, default
            :data:`REFERENCE_MARGIN`).
        seed: Seed of the perturbations and of the probe points.

    Returns:
        The :class:`ReferenceChoice` (its conditions are κ_ρ).
    """
    x_start = _checked_start(task, start)
    cond_max, cond_target = real(cond_max, "cond_max", minimum=1.0), real(cond_target, "cond_target", minimum=1.0)
    radius, margin = positive(radius, "radius"), real(margin, "margin", minimum=0.0)
    seed = integer(seed, "seed", minimum=0)
    limits = task.joint_limits
    jm = limits.joint_map
    lo, hi = limits.v_lower, limits.v_upper
    bounded = np.isfinite(hi - lo)
    inside = _inside_limits(lo, hi, margin)
    v_start = jm.to_v(x_start)
    v0 = inside(v_start)
    x0 = x_start if np.array_equal(v0, v_start) else jm.to_x(v0)
    rng = np.random.default_rng(seed)
    moving = _moving_coordinates(task, jm, x0, v0, inside, rng)

    def kappa(V: np.ndarray) -> np.ndarray:
        return neighbourhood_condition(task, jm.to_x(V), radius, moving, seed)

    cond_x0 = float(kappa(v0[None])[0])
    cond0 = _start_condition(task, limits, x_start, v_start, x0, cond_x0, kappa)
    pulled = "" if x0 is x_start else f" brought inside the joint limits (margin {margin:g})"
    if cond_x0 <= cond_max:
        reason = f"the robot's reference{pulled}, cond {cond_x0:.3g} <= {cond_max:.3g} within {radius:g} of it"
        return ReferenceChoice(x0, cond_x0, x_start, cond0, x0 is not x_start, reason)
    V = inside(_search_candidates(task.n, v0, lo, hi, bounded, moving, rng))
    cond = kappa(V)
    i = _nearest_reaching(V, cond, v0, cond_target)
    how = "toward mid-limits" if i < len(_SEARCH_STEPS) else "by a seeded perturbation"
    v, best, refined = _pattern_search(task.n, V[i], float(cond[i]), moving, inside, kappa, cond_target)
    how += f" and {refined} pattern-search move(s)" if refined else ""
    verdict = "regular" if best <= cond_max else f"the best found, above {cond_max:.3g}"
    reason = (
        f"the robot's reference{pulled} has cond {cond_x0:.3g} > {cond_max:.3g} within {radius:g} of it: moved "
        f"{float(np.max(np.abs(v - v_start))):.3g} rad {how}, cond {best:.3g} ({verdict})"
    )
    return ReferenceChoice(jm.to_x(v), best, x_start, cond0, True, reason)


def _checked_start(task: TaskMap, start: ArrayLike | None) -> np.ndarray:
    """The start configuration (default the task's reference), a fresh array checked for shape and finiteness."""
    return np.array(as_point(task.reference if start is None else start, task.n, "start"))


def _inside_limits(lo: np.ndarray, hi: np.ndarray, margin: float) -> Callable[[np.ndarray], np.ndarray]:
    """Clipping of joint displacements to the limits pulled in by ``margin`` (at most a quarter of the range)."""
    width = hi - lo
    bounded = np.isfinite(width)
    pad = np.where(bounded, np.minimum(margin, 0.25 * np.where(bounded, width, 0.0)), margin)
    inner_lo, inner_hi = lo + pad, hi - pad  # ±inf stay ±inf

    def inside(v: np.ndarray) -> np.ndarray:
        return np.clip(v, inner_lo, inner_hi)

    return inside


def _moving_coordinates(
    task: TaskMap, jm: JointMap, x0: np.ndarray, v0: np.ndarray, inside: Callable[[np.ndarray], np.ndarray],
    rng: np.random.Generator,
) -> list[int]:
    """The coordinates the task moves: a nonzero Jacobian column at x0 or near it (4 draws from ``rng``)."""
    near = np.vstack([x0[None], jm.to_x(inside(v0 + 0.5 * rng.uniform(-1.0, 1.0, size=(4, task.n))))])
    column = np.linalg.norm(np.asarray(task.spatial_jacobian(near)), axis=1).max(axis=0)
    return [int(j) for j in np.flatnonzero(column > 1e-12 * max(float(column.max()), np.finfo(float).tiny))]


def _start_condition(
    task: TaskMap, limits: JointLimits, x_start: np.ndarray, v_start: np.ndarray, x0: np.ndarray,
    cond_x0: float, kappa: Callable[[np.ndarray], np.ndarray],
) -> float:
    """κ_ρ at the start (that of x0 if it is the start; κ at the point where it lies outside the limits)."""
    if x0 is x_start:
        return cond_x0
    if limits.contains(x_start):
        return float(kappa(v_start[None])[0])
    # outside the limits there is no neighbourhood inside them: κ at the point
    return float(spatial_condition(task, x_start))


def _search_candidates(
    n: int, v0: np.ndarray, lo: np.ndarray, hi: np.ndarray, bounded: np.ndarray, moving: list[int],
    rng: np.random.Generator,
) -> np.ndarray:
    """The steps from v0 toward mid-limits, then the seeded perturbations of the moving coordinates (unclipped)."""
    middle = v0.copy()
    middle[bounded] = 0.5 * (lo[bounded] + hi[bounded])
    mask = np.zeros(n)
    mask[moving] = 1.0
    candidates = [v0 + t * (middle - v0) for t in _SEARCH_STEPS]
    for size in _SEARCH_RADII:
        candidates.extend(v0 + size * mask * rng.uniform(-1.0, 1.0, size=(_SEARCH_SAMPLES, n)))
    return np.array(candidates)


def _nearest_reaching(V: np.ndarray, cond: np.ndarray, v0: np.ndarray, cond_target: float) -> int:
    """The index of the nearest candidate that reaches the target, else of the best conditioned (first of equals)."""
    reached = np.flatnonzero(cond <= cond_target)
    distance = np.max(np.abs(V - v0), axis=1)
    return int(reached[np.argmin(distance[reached])]) if reached.size else int(np.argmin(cond))


def _pattern_search(
    n: int, v: np.ndarray, best: float, moving: list[int], inside: Callable[[np.ndarray], np.ndarray],
    kappa: Callable[[np.ndarray], np.ndarray], cond_target: float,
) -> tuple[np.ndarray, float, int]:
    """Best-of-±s moves along the moving coordinates while they lower κ_ρ: (v, κ_ρ, moves taken)."""
    moves = np.vstack([np.eye(n)[moving], -np.eye(n)[moving]])
    refined = 0
    for step in _PATTERN_STEPS:
        for _ in range(_PATTERN_MOVES if best > cond_target else 0):
            W = inside(v + step * moves)
            c = kappa(W)
            k = int(np.argmin(c))
            if not c[k] < best:
                break
            v, best, refined = W[k], float(c[k]), refined + 1
            if best <= cond_target:
                break
    return v, best, refined


class RobotTaskMap(TaskMap):
    """A task of a robot's frames: the robot's joint limits, and a regular reference
    configuration chosen once by :func:`regular_reference` (the map is frozen and the
    robot immutable, so nothing it depends on changes).

    Subclasses set ``robot`` and implement the task map's values, with
    :meth:`value_and_jacobian_one` for one point and :meth:`_batch_value_and_jacobian`
    for the rest.
    """

    robot: Robot

    @property
    def joint_limits(self) -> JointLimits:
        """The robot's joint limits, in x."""
        return self.robot.joint_limits

    @property
    def reference(self) -> np.ndarray:
        """A regular reference configuration x inside the joint limits, shape (n,).

        The robot's reference where the spatial Jacobian is well conditioned there
        (κ ≤ :data:`REFERENCE_COND_MAX`) and it lies :data:`REFERENCE_MARGIN` inside
        the limits, else the nearby configuration :func:`regular_reference` finds
        (see :attr:`reference_choice` for which and why). Computed once per task map;
        each call returns a fresh copy.
        """
        return self.reference_choice.x.copy()

    @cached_property
    def reference_choice(self) -> ReferenceChoice:
        """How :attr:`reference` was chosen (:class:`ReferenceChoice`), computed once."""
        choice = regular_reference(self, self.robot.x_reference)
        choice.x.setflags(write=False)
        return choice

    def value_and_jacobian(
        self, x: ArrayLike, reference: ArrayLike | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """k(x) and J(x) of configurations (n,) or (N, n), checked here: one point goes
        on to :meth:`value_and_jacobian_one` (with a reference of shape (m,)), a batch to
        the batched evaluation."""
        if np.ndim(x) == 1:
            point = as_point(x, self.n, "x")
            return self.value_and_jacobian_one(point, None if reference is None else
                                               as_point(reference, self.m, "reference"))
        return self._batch_value_and_jacobian(x, reference)

    @abstractmethod
    def _batch_value_and_jacobian(
        self, x: ArrayLike, reference: ArrayLike | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """k(x), J(x) at configurations (n,) or (N, n), checked here."""
