r"""Task maps k(x) and their Jacobians J(x) = Dk(x) in the algorithm's coordinates x.

The contract (:class:`TaskMap`) is what the solvers, the null-space forms, the
designs and the reports rely on: ``value`` and ``jacobian`` (batched over N
configurations, and at one point), the sizes ``m`` (task) and ``n`` (joints), the
joint limits in x, a reference configuration, a chart-free Jacobian with J's null
space, and the task's identity (robot, frame, chart).

:class:`FrameTaskMap` realises it for any robot through Pinocchio: the placement of
one frame, its position (m) followed by the angles of an orientation chart (rad),

.. math::  k(x) = (p(q),\ \mathrm{angles}(R(q))),\qquad
           J(x) = \begin{bmatrix} J_p(q) \\ E\,J_\omega(q) \end{bmatrix} T^{-1},

with q = q(x) through the robot's :class:`~extjac.robot.JointMap`, J_p and J_ω the
frame's linear and angular Jacobians in world axes, and E the chart's rate matrix.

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
:attr:`FrameTaskMap.reference` is that configuration, computed once per task map.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ._validation import as_points, check_finite, plain_vector
from .charts import Chart, get_chart
from .errors import InvalidValueError, ShapeError
from .quadrature import Region, probe_points
from .robot import JointLimits, Robot

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = [
    "REFERENCE_COND_MAX",
    "REFERENCE_COND_TARGET",
    "REFERENCE_MARGIN",
    "REFERENCE_RADIUS",
    "FrameKinematics",
    "FrameTaskMap",
    "ReferenceChoice",
    "TaskIdentity",
    "TaskMap",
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


class TaskIdentity(NamedTuple):
    """What a task is: the robot, the frame and the chart ("" where a map has none).

    Augmenters record it when they are designed and refuse to serve another task.
    """

    robot: str = ""
    frame: str = ""
    chart: str = ""


class TaskMap(ABC):
    """A task map k: R^n → R^m with Jacobian J = Dk, batched over configurations.

    The contract every design, solver and report relies on. Subclasses set ``n`` and
    ``m`` and implement :meth:`value` and :meth:`jacobian`; they override the rest
    where they know better (a robot's task knows its limits, reference configuration,
    identity, and a chart-free Jacobian).

    Attributes:
        n: Joint-space dimension.
        m: Task-space dimension.
        identity: What the task is (robot, frame, chart); empty by default.
    """

    n: int
    m: int
    identity: TaskIdentity = TaskIdentity()

    @property
    def redundancy(self) -> int:
        """r = n − m."""
        return self.n - self.m

    @property
    def joint_limits(self) -> JointLimits:
        """The joint limits, in x (default: none)."""
        return JointLimits.unbounded(self.n)

    @property
    def reference(self) -> np.ndarray:
        """A regular reference configuration x (rad), shape (n,) (default: zeros)."""
        return np.zeros(self.n)

    def spatial_jacobian(self, x: ArrayLike) -> np.ndarray:
        """A Jacobian with the null space of J that is defined wherever k is regular
        (no chart singularity), shape (m, n) or (N, m, n): the null-space forms use it.

        By default :meth:`jacobian` itself.
        """
        return self.jacobian(x)

    @abstractmethod
    def value(self, x: ArrayLike, reference: ArrayLike | None = None) -> np.ndarray:
        """k(x), shape (m,) or (N, m).

        Args:
            x: Configurations, shape (n,) or (N, n).
            reference: A task point (m,) or points (N, m) whose angle branch the angles
                should follow; ignored by maps without angles.
        """

    @abstractmethod
    def jacobian(self, x: ArrayLike, reference: ArrayLike | None = None) -> np.ndarray:
        """J(x) = Dk(x), shape (m, n) or (N, m, n), on the branch chosen by ``reference``."""

    def value_and_jacobian(
        self, x: ArrayLike, reference: ArrayLike | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """k(x) and J(x) together (subclasses may share the work)."""
        return self.value(x, reference), self.jacobian(x, reference)

    def value_and_jacobian_one(
        self, x: np.ndarray, reference: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """k(x), J(x) at one validated configuration (n,): the solvers' hot path.

        Maps may answer it without their batch checks; by default it is
        :meth:`value_and_jacobian`.
        """
        return self.value_and_jacobian(x, reference)

    def error(self, x: ArrayLike, target: ArrayLike) -> np.ndarray:
        """k(x) − y_d with the angles of k(x) on the branch nearest the target."""
        target = self._check_target(target)
        return self.value(x, reference=target) - target

    def _check_target(self, target: ArrayLike) -> np.ndarray:
        arr, single = as_points(target, self.m, "target")
        return arr[0] if single else arr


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
    single = np.ndim(x) == 1
    J = task.spatial_jacobian(np.atleast_2d(np.asarray(x, dtype=float)))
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
    pts = np.atleast_2d(np.asarray(x, dtype=float))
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
    x_start = np.array(task.reference if start is None else start, dtype=float)
    if x_start.shape != (task.n,):
        raise ShapeError("start", f"{task.n} values", x_start.shape)
    check_finite(x_start, "start")
    limits = task.joint_limits
    jm = limits.joint_map
    lo, hi = limits.v_lower, limits.v_upper
    width = hi - lo
    bounded = np.isfinite(width)
    pad = np.where(bounded, np.minimum(margin, 0.25 * np.where(bounded, width, 0.0)), margin)
    inner_lo, inner_hi = lo + pad, hi - pad  # ±inf stay ±inf

    def inside(v: np.ndarray) -> np.ndarray:
        return np.clip(v, inner_lo, inner_hi)

    v_start = jm.to_v(x_start)
    v0 = inside(v_start)
    x0 = x_start if np.array_equal(v0, v_start) else jm.to_x(v0)
    rng = np.random.default_rng(seed)
    # the coordinates the task moves: a nonzero Jacobian column at x0 or near it
    near = np.vstack([x0[None], jm.to_x(inside(v0 + 0.5 * rng.uniform(-1.0, 1.0, size=(4, task.n))))])
    column = np.linalg.norm(np.asarray(task.spatial_jacobian(near)), axis=1).max(axis=0)
    moving = [int(j) for j in np.flatnonzero(column > 1e-12 * max(float(column.max()), np.finfo(float).tiny))]

    def kappa(V: np.ndarray) -> np.ndarray:
        return neighbourhood_condition(task, jm.to_x(V), radius, moving, seed)

    cond_x0 = float(kappa(v0[None])[0])
    if x0 is x_start:
        cond0 = cond_x0
    elif limits.contains(x_start):
        cond0 = float(kappa(v_start[None])[0])
    else:  # outside the limits there is no neighbourhood inside them: κ at the point
        cond0 = float(spatial_condition(task, x_start))
    pulled = "" if x0 is x_start else f" brought inside the joint limits (margin {margin:g})"
    if cond_x0 <= cond_max:
        reason = f"the robot's reference{pulled}, cond {cond_x0:.3g} <= {cond_max:.3g} within {radius:g} of it"
        return ReferenceChoice(x0, cond_x0, x_start, cond0, x0 is not x_start, reason)
    middle = v0.copy()
    middle[bounded] = 0.5 * (lo[bounded] + hi[bounded])
    mask = np.zeros(task.n)
    mask[moving] = 1.0
    candidates = [v0 + t * (middle - v0) for t in _SEARCH_STEPS]
    for size in _SEARCH_RADII:
        candidates.extend(v0 + size * mask * rng.uniform(-1.0, 1.0, size=(_SEARCH_SAMPLES, task.n)))
    V = inside(np.array(candidates))
    cond = kappa(V)
    reached = np.flatnonzero(cond <= cond_target)
    distance = np.max(np.abs(V - v0), axis=1)
    # the nearest that reaches the target, else the best conditioned (the first of equals)
    i = int(reached[np.argmin(distance[reached])]) if reached.size else int(np.argmin(cond))
    how = "toward mid-limits" if i < len(_SEARCH_STEPS) else "by a seeded perturbation"
    v, best = V[i], float(cond[i])
    moves = np.vstack([np.eye(task.n)[moving], -np.eye(task.n)[moving]])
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
    how += f" and {refined} pattern-search move(s)" if refined else ""
    verdict = "regular" if best <= cond_max else f"the best found, above {cond_max:.3g}"
    reason = (
        f"the robot's reference{pulled} has cond {cond_x0:.3g} > {cond_max:.3g} within {radius:g} of it: moved "
        f"{float(np.max(np.abs(v - v_start))):.3g} rad {how}, cond {best:.3g} ({verdict})"
    )
    return ReferenceChoice(jm.to_x(v), best, x_start, cond0, True, reason)


class FrameKinematics(NamedTuple):
    """Placement and Jacobians of a frame at N configurations.

    Attributes:
        position: Frame origin in world coordinates (m), shape (N, 3).
        rotation: Frame orientation in world coordinates, shape (N, 3, 3).
        linear: ∂position/∂x (m/rad), shape (N, 3, n).
        angular: World angular velocity per unit dx, shape (N, 3, n).
    """

    position: np.ndarray
    rotation: np.ndarray
    linear: np.ndarray
    angular: np.ndarray


class FrameTaskMap(TaskMap):
    """Position and chart angles of one frame of a robot, through Pinocchio.

    Args:
        robot: The robot.
        frame: The frame's name (default: the robot's ``default_frame``).
        chart: Orientation chart: ``"position"``, ``"zxz"`` (the paper's), any other
            intrinsic Euler sequence, or a :class:`~extjac.charts.Chart`.

    Raises:
        UnknownFrameError: ``frame`` is not in the model (the message lists the frames).
        ChartError: ``chart`` is unknown (the message lists the charts).
    """

    def __init__(self, robot: Robot, frame: str | None = None, chart: str | Chart = "zxz"):
        import pinocchio as pin

        self.robot = robot
        self.frame = robot.default_frame if frame is None else frame
        self.frame_id = robot.frame_id(self.frame)
        self.chart = get_chart(chart)
        self.n = robot.nx
        self.m = 3 + self.chart.n_angles
        if robot.model.frames[self.frame_id].parentJoint == 0:
            moving = [f.name for f in robot.model.frames if f.parentJoint != 0]
            raise InvalidValueError(
                f"frame {self.frame!r} is fixed to the base of {robot.name!r}: no joint moves it; "
                f"frames that move: {', '.join(moving[-8:])}"
            )
        if self.m > self.n:
            raise InvalidValueError(
                f"the task has dimension {self.m} ({self.chart.name} chart) but {robot.name!r} has only "
                f"{self.n} joints: it cannot be tracked; use a smaller task (e.g. --chart position)"
            )
        self.identity = TaskIdentity(robot.name, self.frame, self.chart.name)
        self._data = robot.model.createData()
        self._pin = pin
        # one-point hot path: q = q_neutral + T⁻¹ (x − c) when every joint has one
        # angle coordinate (no unbounded joints stored as cos/sin)
        jm = robot.joint_map
        self._linear_q = robot.q_is_affine_in_x
        self._identity_map = jm.is_identity
        self._Tinv, self._c, self._q0 = jm.inverse_matrix, jm.offset, np.array(robot.q_neutral)
        self._q0_zero, self._c_zero = not np.any(self._q0), not np.any(self._c)
        # looked up once: attribute chains cost a visible share of a step
        self._model, self._oMf = robot.model, self._data.oMf
        self._frame_jacobian, self._rf = pin.computeFrameJacobian, pin.LOCAL_WORLD_ALIGNED
        self._reference_choice: ReferenceChoice | None = None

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
        (see :attr:`reference_choice` for which and why). Computed once per task map
        (the robot is immutable); each call returns a fresh copy.
        """
        return self.reference_choice.x.copy()

    @property
    def reference_choice(self) -> ReferenceChoice:
        """How :attr:`reference` was chosen (:class:`ReferenceChoice`), computed once."""
        if self._reference_choice is None:
            choice = regular_reference(self, self.robot.x_reference)
            choice.x.setflags(write=False)
            self._reference_choice = choice
        return self._reference_choice

    def __repr__(self) -> str:
        return f"FrameTaskMap(robot={self.robot.name!r}, frame={self.frame!r}, chart={self.chart.name!r})"

    def kinematics(self, x: ArrayLike) -> FrameKinematics:
        """Frame placement and world Jacobians (in x coordinates) at configurations x.

        Args:
            x: Shape (n,) or (N, n).

        Returns:
            :class:`FrameKinematics` with leading dimension N (1 for a single x).
        """
        pts, _ = as_points(x, self.n, "x")
        q_all = self.robot.q_from_x(pts)
        pin, model, data, fid = self._pin, self.robot.model, self._data, self.frame_id
        N = pts.shape[0]
        position = np.empty((N, 3))
        rotation = np.empty((N, 3, 3))
        J6 = np.empty((N, 6, self.n))
        rf = pin.LOCAL_WORLD_ALIGNED
        # Pinocchio has no batched kinematics: one call a point
        for i in range(N):
            J6[i] = pin.computeFrameJacobian(model, data, q_all[i], fid, rf)
            placement = pin.updateFramePlacement(model, data, fid)
            position[i] = placement.translation
            rotation[i] = placement.rotation
        J6 = J6 @ self.robot.joint_map.inverse_matrix  # J_x = J_v T^-1
        return FrameKinematics(position, rotation, J6[:, :3], J6[:, 3:])

    def spatial_jacobian(self, x: ArrayLike) -> np.ndarray:
        """The chart-free Jacobian: position rows, then world angular velocity rows.

        Its null space equals that of :meth:`jacobian` wherever the chart is regular,
        and it is defined everywhere (no gimbal lock): the null-space forms use it.

        Returns:
            Shape (m, n) or (N, m, n).
        """
        single = np.ndim(x) == 1
        kin = self.kinematics(x)
        J = kin.linear if self.chart.n_angles == 0 else np.concatenate([kin.linear, kin.angular], axis=1)
        return J[0] if single else J

    def _reference_angles(self, reference: ArrayLike | None, N: int) -> np.ndarray | None:
        if reference is None or self.chart.n_angles == 0:
            return None
        ref = np.asarray(reference, dtype=float)
        if ref.shape[-1] != self.m or ref.ndim > 2 or (ref.ndim == 2 and ref.shape[0] not in (1, N)):
            raise ShapeError("reference", f"shape ({self.m},) or ({N}, {self.m})", ref.shape)
        return ref[..., 3:]

    def value_and_jacobian_one(
        self, x: np.ndarray, reference: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """k(x) and J(x) at one configuration: one Pinocchio call, no batch machinery.

        The solvers' hot path. ``x`` must be a finite float array of shape (n,) and
        ``reference`` None or of shape (m,): nothing is checked here (the public
        :meth:`value_and_jacobian` checks, then comes here for one point).
        pin.computeFrameJacobian runs the forward kinematics and updates the frame's
        placement too, so nothing else is asked of Pinocchio.
        """
        if not self._linear_q:
            q = self.robot.q_from_x(x)
        elif self._identity_map:
            q = x if self._q0_zero else self._q0 + x
        elif self._q0_zero and self._c_zero:
            q = self._Tinv @ x
        else:
            q = self._q0 + self._Tinv @ (x - self._c)
        J6 = self._frame_jacobian(self._model, self._data, q, self.frame_id, self._rf)
        if not self._identity_map:
            J6 = J6 @ self._Tinv
        placement = self._oMf[self.frame_id]
        if self.m == 3:
            return placement.translation.copy(), J6[:3]
        a, rows = self.chart.one(placement.rotation, J6[3:], None if reference is None else reference[3:])
        J6[3:] = rows  # J6 is Pinocchio's fresh copy: its angular rows become the chart's
        return np.concatenate((placement.translation, a)), J6

    def target(self, placement: pin.SE3 | ArrayLike) -> np.ndarray:
        """The task point y_d of a frame placement: position, then chart angles.

        Args:
            placement: A ``pinocchio.SE3`` or a 4 × 4 homogeneous matrix (world frame).

        Returns:
            Shape (m,). With the ``log`` chart the angles are the rotation vector.
        """
        H = placement.homogeneous if isinstance(placement, self._pin.SE3) else np.asarray(placement, dtype=float)
        if H.shape != (4, 4):
            raise ShapeError("placement", "a pinocchio.SE3 or a 4 x 4 matrix", np.shape(H))
        check_finite(H, "placement")
        R = H[:3, :3]
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) <= 0:
            raise InvalidValueError("placement: the rotation block is not a rotation matrix")
        return np.concatenate([H[:3, 3], self.chart.angles(R[None])[0]])

    def value_and_jacobian(
        self, x: ArrayLike, reference: ArrayLike | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        point = plain_vector(x, self.n)
        if point is not None:
            # the solvers' hot path: skip the batch machinery for one finite point
            if reference is not None and np.shape(reference) != (self.m,):
                raise ShapeError("reference", f"shape ({self.m},)", np.shape(reference))
            return self.value_and_jacobian_one(point, None if reference is None else np.asarray(reference, dtype=float))
        single = np.ndim(x) == 1
        kin = self.kinematics(x)
        N = kin.position.shape[0]
        ref = self._reference_angles(reference, N)
        angles = self.chart.angles(kin.rotation, ref)
        k = np.concatenate([kin.position, angles], axis=1)
        if self.chart.n_angles:
            E = self.chart.rate_matrix(angles, kin.rotation, ref)
            J = np.concatenate([kin.linear, E @ kin.angular], axis=1)
        else:
            J = kin.linear
        return (k[0], J[0]) if single else (k, J)

    def value(self, x: ArrayLike, reference: ArrayLike | None = None) -> np.ndarray:
        single = np.ndim(x) == 1
        kin = self.kinematics(x)
        N = kin.position.shape[0]
        angles = self.chart.angles(kin.rotation, self._reference_angles(reference, N))
        k = np.concatenate([kin.position, angles], axis=1)
        return k[0] if single else k

    def jacobian(self, x: ArrayLike, reference: ArrayLike | None = None) -> np.ndarray:
        return self.value_and_jacobian(x, reference)[1]
