r"""A fixed-base robot: its Pinocchio models and the map to the coordinates x.

.. math::  x = T\, v(q) + c,

where :math:`v(q)` is the displacement of ``q`` from the model's neutral
configuration (``pinocchio.difference``; for revolute and prismatic joints simply
``q``, for unbounded revolute joints the angle). ``T`` is the identity unless the
robot's description says otherwise (POLYCRANK's is the paper's absolute-angle map).

Frame names. Pinocchio names a frame after every link (type BODY) and every joint
(JOINT, or FIXED_JOINT for fixed joints), so a joint and a link of the same name
(example-robot-data's so100 has a joint and a link called ``gripper``) give two
frames of that name. :meth:`Robot.frame_id` resolves a name unambiguously by
preferring the frame types in the order of :data:`FRAME_TYPE_PREFERENCE`: the link
first, then an operational frame, a joint, a fixed joint, a sensor.

The reference configuration. ``q_reference`` is kept as given (an SRDF posture or
the neutral configuration); ``x_reference``, the reference everything uses (the
task map's reference, the default start, the default fit region), is inside the
joint limits: each joint outside its limits is moved, the rule being, in order,

1. a revolute joint is turned by whole turns (2πk, the same posture) if that puts
   it inside its limits;
2. otherwise it is moved to the middle of its limits (to its finite limit when the
   other one is infinite).

:attr:`Robot.reference_adjusted` names the joints so moved.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_points
from ..errors import ShapeError, UnknownFrameError, UnsupportedJointError
from .floating import MIMIC_ADVICE
from .joint_map import JointMap
from .limits import JointLimits

__all__ = ["FRAME_TYPE_PREFERENCE", "Robot", "find_frame", "reference_inside_limits"]

#: The order in which frame types are preferred when several frames share a name.
FRAME_TYPE_PREFERENCE = ("BODY", "OP_FRAME", "JOINT", "FIXED_JOINT", "SENSOR")

#: How far outside its limits (rad or m) a reference joint may be and still count as inside.
_LIMIT_TOLERANCE = 1e-9


def find_frame(model: Any, name: str) -> int | None:
    """Pinocchio id of the frame called ``name``, or None.

    When several frames have that name (a joint and a link of the same name), the
    one whose type comes first in :data:`FRAME_TYPE_PREFERENCE` is chosen (the link's),
    and among frames of one type the first.

    Args:
        model: A ``pinocchio.Model``.
        name: The frame's name.
    """
    matches = [i for i, f in enumerate(model.frames) if f.name == name]
    if len(matches) <= 1:
        return matches[0] if matches else None
    rank = {kind: k for k, kind in enumerate(FRAME_TYPE_PREFERENCE)}
    return min(matches, key=lambda i: (rank.get(str(model.frames[i].type.name), len(rank)), i))


def _into_limits(value: float, lower: float, upper: float, revolute: bool) -> float:
    """A joint value moved inside [lower, upper] by the rule of the module docstring."""
    if revolute:
        turn = 2 * np.pi
        k = np.ceil((lower - value) / turn) if value < lower else np.floor((upper - value) / turn)
        turned = value + turn * k
        if lower - _LIMIT_TOLERANCE <= turned <= upper + _LIMIT_TOLERANCE:
            return float(turned)
    if np.isfinite(lower) and np.isfinite(upper):
        return 0.5 * (lower + upper)
    return float(lower if np.isfinite(lower) else upper)


def reference_inside_limits(model: Any, q: ArrayLike) -> tuple[np.ndarray, tuple[str, ...]]:
    """A configuration inside the joint limits made from ``q``.

    Joints inside their limits keep their value; each joint outside is moved by the
    rule of this module's docstring (whole turns for a revolute joint if that is
    enough, else the middle of its limits). Unbounded revolute joints (stored as
    cos, sin) have no limits and are kept.

    Args:
        model: A ``pinocchio.Model``.
        q: A configuration, shape (nq,).

    Returns:
        (the configuration inside the limits (nq,), the names of the joints moved).
    """
    q_in = np.array(q, dtype=float)
    lower, upper = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    moved = []
    for jid in range(1, model.njoints):
        joint = model.joints[jid]
        if joint.nq != 1:
            continue
        i = joint.idx_q
        if lower[i] - _LIMIT_TOLERANCE <= q_in[i] <= upper[i] + _LIMIT_TOLERANCE:
            continue
        revolute = joint.shortname().startswith(("JointModelR", "JointModelRevolute"))
        q_in[i] = _into_limits(float(q_in[i]), float(lower[i]), float(upper[i]), revolute)
        moved.append(str(model.names[jid]))
    return q_in, tuple(moved)


@dataclass(frozen=True, eq=False)
class Robot:
    """A fixed-base robot: Pinocchio models and the joint-coordinate map.

    Attributes:
        name: A short name ("polycrank", "panda", or the URDF's robot name).
        model: The Pinocchio model (locked joints already removed).
        visual_model: Pinocchio geometry model for display.
        collision_model: Pinocchio geometry model for collisions.
        joint_map: x = T v(q) + c.
        source: Where the model came from (a URDF path, or a description).
        package_dirs: Directories searched for ``package://`` resources.
        q_reference: A reference configuration (SRDF posture or neutral), shape (nq,),
            as given (possibly outside the joint limits; see :attr:`x_reference`).
        locked_joints: Names of the joints locked when loading (those of
            ``excluded_joints`` included).
        tip: The frame the robot was cut at when loading (``load_robot(tip=...)``),
            a tuple of frames where it was cut at several, or None; the (first) tip is
            then the :attr:`default_frame`.
        excluded_joints: The joints :func:`~extjac.robot.keep_moving_joints` locked
            because they move none of the task's frames (empty otherwise).
        fixed_base_joints: The floating root joints (free flyer, planar) ``load_robot``
            fixed at the reference configuration because the caller did not lock them
            (also in ``locked_joints``; see :mod:`~extjac.robot.floating`).
        reference_adjusted: Names of the joints :attr:`x_reference` moves to bring
            ``q_reference`` inside the joint limits (empty when it is inside).

    Raises:
        UnsupportedJointError: The model has a joint other than a 1-dof one (a mimic
            joint of Pinocchio's ``mimic=True`` included).
        ShapeError: ``joint_map`` is not of the model's dimension.
        InvalidValueError: A joint's limits are NaN or inverted (lower > upper).
    """

    name: str
    model: Any
    visual_model: Any
    collision_model: Any
    joint_map: JointMap
    source: str = ""
    package_dirs: tuple[str, ...] = ()
    q_reference: np.ndarray | None = None
    locked_joints: tuple[str, ...] = ()
    tip: str | tuple[str, ...] | None = None
    excluded_joints: tuple[str, ...] = ()
    fixed_base_joints: tuple[str, ...] = ()
    reference_adjusted: tuple[str, ...] = field(init=False, default=())
    _x_reference: np.ndarray = field(init=False, repr=False)
    _q_index: np.ndarray = field(init=False, repr=False)
    _v_index: np.ndarray = field(init=False, repr=False)
    _unbounded: np.ndarray = field(init=False, repr=False)
    _neutral: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        import pinocchio as pin

        model = self.model
        q_index, v_index, unbounded = [], [], []
        for jid in range(1, model.njoints):
            joint = model.joints[jid]
            if joint.nv != 1 or joint.nq not in (1, 2):
                kind = joint.shortname()
                raise UnsupportedJointError(model.names[jid], kind, MIMIC_ADVICE if kind == "JointModelMimic" else None)
            q_index.append(joint.idx_q)
            v_index.append(joint.idx_v)
            unbounded.append(joint.nq == 2)
        if self.joint_map.n != model.nv:
            raise ShapeError(
                "JointMap", f"{model.nv} coordinates (the model's velocity dimension)", (self.joint_map.n,)
            )
        neutral = pin.neutral(model)
        q_ref = neutral if self.q_reference is None else np.asarray(self.q_reference, float)
        for name, value in (
            ("_q_index", np.array(q_index, dtype=int)),
            ("_v_index", np.array(v_index, dtype=int)),
            ("_unbounded", np.array(unbounded, dtype=bool)),
            ("_neutral", neutral),
            ("q_reference", q_ref),
        ):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        self.joint_limits  # noqa: B018  (checks the model's limits now, not at first use)
        q_inside, moved = reference_inside_limits(model, q_ref)
        x_ref = self.x_from_q(q_inside)
        x_ref.setflags(write=False)
        object.__setattr__(self, "_x_reference", x_ref)
        object.__setattr__(self, "reference_adjusted", moved)

    # ------------------------------------------------------------------ sizes and names
    @property
    def nx(self) -> int:
        """Dimension n of the joint coordinates x (= the model's nv)."""
        return self.model.nv

    @property
    def nq(self) -> int:
        """Dimension of Pinocchio's configuration vector."""
        return self.model.nq

    @property
    def joint_names(self) -> list[str]:
        """Names of the joints, in the order of the coordinates x."""
        order = np.argsort(self._v_index)
        names = [self.model.names[j] for j in range(1, self.model.njoints)]
        return [names[i] for i in order]

    @property
    def frame_names(self) -> list[str]:
        """Names of all the model's frames."""
        return [f.name for f in self.model.frames]

    @property
    def tips(self) -> tuple[str, ...]:
        """The frames the robot was cut at when loading (:attr:`tip` as a tuple; empty for none)."""
        if self.tip is None:
            return ()
        return (self.tip,) if isinstance(self.tip, str) else tuple(self.tip)

    @property
    def default_frame(self) -> str:
        """The frame used when none is given: the (first) :attr:`tip` if the robot was
        cut at one, else ``tool`` if it exists, else the last frame."""
        if self.tips:
            return self.tips[0]
        names = self.frame_names
        return "tool" if "tool" in names else names[-1]

    def frame_id(self, frame: str) -> int:
        """Pinocchio id of a frame.

        A name that several frames share (a joint and a link of the same name)
        resolves to the link's frame, then to the other types in the order of
        :data:`FRAME_TYPE_PREFERENCE`.

        Raises:
            UnknownFrameError: No frame has that name (the message lists the frames).
        """
        fid = find_frame(self.model, frame) if isinstance(frame, str) else None
        if fid is None:
            raise UnknownFrameError(str(frame), self.frame_names, self.name)
        return fid

    @property
    def x_reference(self) -> np.ndarray:
        """The reference configuration in x coordinates, inside the joint limits, shape (n,).

        It is ``q_reference`` when that is inside the limits; otherwise the joints
        named in :attr:`reference_adjusted` are moved inside (whole turns for a
        revolute joint if that is enough, else the middle of their limits).
        """
        return self._x_reference

    @property
    def q_neutral(self) -> np.ndarray:
        """Pinocchio's neutral configuration, shape (nq,): v(q) is measured from it."""
        return self._neutral

    @property
    def q_is_affine_in_x(self) -> bool:
        """Whether q = q_neutral + T⁻¹ (x − c) exactly: every joint has one angle or
        length coordinate (no unbounded joint stored as cos, sin) in x's order."""
        return not np.any(self._unbounded) and bool(np.array_equal(self._q_index, self._v_index))

    @cached_property
    def joint_limits(self) -> JointLimits:
        """The joint limits, asked about in x (see :class:`JointLimits`)."""
        return JointLimits(
            self.joint_map,
            self._v_limits(self.model.lowerPositionLimit, -np.inf),
            self._v_limits(self.model.upperPositionLimit, np.inf),
            tuple(self.joint_names),
        )

    @cached_property
    def velocity_limits(self) -> np.ndarray:
        """The largest joint speeds |dv/dt| the description allows (rad/s or m/s), one per
        coordinate, shape (n,); inf where it states none (a zero or missing URDF velocity)."""
        limit = np.array(self.model.velocityLimit, dtype=float)  # indexed by v, as the coordinates are
        limit[~(limit > 0) | ~np.isfinite(limit)] = np.inf
        limit.setflags(write=False)
        return limit

    @property
    def lower_limits(self) -> np.ndarray:
        """Lower corner of the smallest x box containing the joint limits, shape (n,)
        (−inf for unbounded joints; the limits themselves when x = v)."""
        return self.joint_limits.lower

    @property
    def upper_limits(self) -> np.ndarray:
        """Upper corner of the smallest x box containing the joint limits, shape (n,)."""
        return self.joint_limits.upper

    def _v_limits(self, q_limits: np.ndarray, unbounded_value: float) -> np.ndarray:
        lim = np.full(self.nx, unbounded_value)
        bounded = ~self._unbounded
        lim[self._v_index[bounded]] = np.asarray(q_limits)[self._q_index[bounded]] - self._neutral[
            self._q_index[bounded]
        ]
        return lim

    # -------------------------------------------------------------- coordinate changes
    def q_from_x(self, x: ArrayLike) -> np.ndarray:
        """Pinocchio configurations q for joint coordinates x.

        Args:
            x: Shape (n,) or (N, n).

        Returns:
            Shape (nq,) or (N, nq).
        """
        pts, single = as_points(x, self.nx, "x")
        v = self.joint_map.to_v(pts)
        q = np.repeat(self._neutral[None, :], pts.shape[0], axis=0)
        vi, qi, ub = self._v_index, self._q_index, self._unbounded
        q[:, qi[~ub]] += v[:, vi[~ub]]
        q[:, qi[ub]] = np.cos(v[:, vi[ub]])
        q[:, qi[ub] + 1] = np.sin(v[:, vi[ub]])
        return q[0] if single else q

    def x_from_q(self, q: ArrayLike) -> np.ndarray:
        """Joint coordinates x of Pinocchio configurations q, shape (nq,) or (N, nq)."""
        pts, single = as_points(q, self.nq, "q")
        v = np.empty((pts.shape[0], self.nx))
        vi, qi, ub = self._v_index, self._q_index, self._unbounded
        v[:, vi[~ub]] = pts[:, qi[~ub]] - self._neutral[qi[~ub]]
        v[:, vi[ub]] = np.arctan2(pts[:, qi[ub] + 1], pts[:, qi[ub]])
        x = self.joint_map.to_x(v)
        return x[0] if single else x

    @property
    def q_layout(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Where each joint lives in q and v: (q index, v index, unbounded) per joint,
        an unbounded revolute joint taking two q entries (cos, sin)."""
        return self._q_index, self._v_index, self._unbounded

    @cached_property
    def serialized_model(self) -> str:
        """The model in Pinocchio's own text serialization (what the compiled core loads)."""
        return str(self.model.saveToString())

    def __repr__(self) -> str:
        return f"Robot(name={self.name!r}, nx={self.nx}, source={self.source!r})"
