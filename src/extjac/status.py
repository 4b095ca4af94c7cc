"""How a run ended: one :class:`Status` vocabulary for solve, regulate and repeat, the
:class:`Singularity` record of where a run met a singularity, the
:class:`LimitViolation` record of where it left the joint limits, the
:class:`LimitClamp` record of where clamping held a joint at a limit, and the
:class:`TrackingCheck` of a path's task error at every sample."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

__all__ = ["SINGULARITY_KINDS", "LimitClamp", "LimitViolation", "Singularity", "Status", "TrackingCheck"]


class Status(str, Enum):
    """How a solve, a regulation or a cyclic task ended.

    A ``str`` enum: a status compares equal to its value (``Status.CONVERGED ==
    "converged"``) and is written as that value in JSON and text.
    """

    #: A trajectory (solve, repeat) reached its θmax.
    COMPLETED = "completed"
    #: A regulation reached its tolerance, inside the joint limits.
    CONVERGED = "converged"
    #: The run ended (θmax, or the iteration limit of a regulation) with the task
    #: error above its tolerance.
    NOT_CONVERGED = "not_converged"
    #: The integrator's step limit was used up before θmax.
    MAX_STEPS = "max_steps"
    #: The wall-clock budget ran out first.
    TIMEOUT = "timeout"
    #: J lost rank: the task Jacobian is singular.
    KINEMATIC_SINGULARITY = "kinematic_singularity"
    #: J has full rank but the extended Jacobian [J; Dh] is singular.
    ALGORITHMIC_SINGULARITY = "algorithmic_singularity"
    #: The orientation chart is singular (e.g. an Euler gimbal lock).
    CHART_SINGULARITY = "chart_singularity"
    #: The motion or the answer left the joint limits.
    OUTSIDE_LIMITS = "outside_limits"
    #: A path (repeat) reached its θmax, but its task error passed the tolerance at a
    #: sample on the way: the motion did not follow the path there.
    NOT_TRACKING = "not_tracking"
    #: Clamping (limits ``"clamp"``) held a joint at a limit: the motion, and a loop's
    #: drift, are no longer the design's.
    CLAMPED = "clamped"
    #: The integrator failed for another reason.
    FAILED = "failed"

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)

    @property
    def success(self) -> bool:
        """Whether the run did what was asked (completed, or converged)."""
        return self in (Status.COMPLETED, Status.CONVERGED)

    @property
    def stopped_early(self) -> bool:
        """Whether the run was cut short (a singularity, a step or time limit, a failed
        integration) rather than run to its end."""
        return self not in (Status.COMPLETED, Status.CONVERGED, Status.NOT_CONVERGED, Status.OUTSIDE_LIMITS,
                            Status.NOT_TRACKING, Status.CLAMPED)

    @classmethod
    def of_singularity(cls, kind: str) -> Status:
        """The status of a singularity of ``kind`` (one of :data:`SINGULARITY_KINDS`)."""
        return cls(f"{kind}_singularity")


#: What a singularity can be: of J, of the extended Jacobian, or of the chart.
SINGULARITY_KINDS = ("kinematic", "algorithmic", "chart")


@dataclass(frozen=True, eq=False)
class Singularity:
    """Where a run met a singularity.

    Attributes:
        kind: ``"kinematic"`` (J loses rank), ``"algorithmic"`` (J has full rank but
            [J; Dh] is singular) or ``"chart"`` (the orientation chart is singular).
        condition: Condition number of the inverted matrix there (inf if singular).
        x: The configuration (rad), shape (n,).
        limit: The condition number counted as singular.
        theta: Where along a trajectory (θ), or None.
    """

    kind: str
    condition: float
    x: np.ndarray
    limit: float
    theta: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in SINGULARITY_KINDS:
            raise ValueError(f"singularity kind must be one of {SINGULARITY_KINDS}, got {self.kind!r}")
        x = np.array(self.x, dtype=float)
        x.setflags(write=False)
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "condition", float(self.condition))

    @property
    def status(self) -> Status:
        """The run's status: ``Status.<KIND>_SINGULARITY``."""
        return Status.of_singularity(self.kind)

    def __str__(self) -> str:
        """One sentence: what, where, and the condition number against the limit."""
        what = {"kinematic": "J", "algorithmic": "the extended Jacobian [J; Dh]", "chart": "the chart"}[self.kind]
        when = "" if self.theta is None else f" (theta = {self.theta:.6g})"
        return (
            f"{self.kind} singularity at x = {np.round(self.x, 6).tolist()}{when}: condition number of {what} "
            f"is {self.condition:.3g}, above the limit {self.limit:.3g}"
        )

    def to_dict(self) -> dict[str, Any]:
        """The record, JSON-ready."""
        return {"theta": self.theta, "x": self.x.tolist(), "condition": self.condition, "kind": self.kind}


@dataclass(frozen=True)
class LimitViolation:
    """Where a motion left the joint limits.

    Attributes:
        joint: The joint that went furthest outside.
        coordinate: Its 0-based coordinate.
        theta: Where along the run it first left its limits (θ), or None for one
            configuration.
        value: Its largest excursion, in Pinocchio's joint displacement v (rad or m).
        bound: The limit it passed.
        by: How far past the limit it went, at most (rad or m).
    """

    joint: str
    coordinate: int
    theta: float | None
    value: float
    bound: float
    by: float

    def __str__(self) -> str:
        side = "above its upper" if self.value > self.bound else "below its lower"
        when = "" if self.theta is None else f" at theta = {self.theta:.6g}"
        return (
            f"joint {self.joint!r} leaves its limits{when}: it reaches {self.value:.6g}, {side} limit "
            f"{self.bound:.6g} by {self.by:.3g}"
        )

    def to_dict(self) -> dict[str, Any]:
        """The record, JSON-ready."""
        return {"joint": self.joint, "coordinate": self.coordinate, "theta": self.theta, "value": self.value,
                "bound": self.bound, "by": self.by}


@dataclass(frozen=True)
class LimitClamp:
    """Where clamping (limits ``"clamp"``) first held a joint at one of its limits: the
    joint was at the limit and the design's velocity pushed it further.

    Attributes:
        joint: The joint held.
        coordinate: Its 0-based coordinate.
        theta: Where along the run it was first held (θ).
        bound: The limit it was held at, in Pinocchio's joint displacement v (rad or m).
        held: At how many of the run's checkpoints a joint was held.
    """

    joint: str
    coordinate: int
    theta: float
    bound: float
    held: int

    def __str__(self) -> str:
        return (f"joint {self.joint!r} was held at its limit {self.bound:.6g} from theta = {self.theta:.6g} "
                f"(clamping engaged at {self.held} checkpoint{'' if self.held == 1 else 's'})")

    def to_dict(self) -> dict[str, Any]:
        """The record, JSON-ready."""
        return {"joint": self.joint, "coordinate": self.coordinate, "theta": self.theta, "bound": self.bound,
                "held": self.held}


@dataclass(frozen=True)
class TrackingCheck:
    """A path's task error checked at every sample of a run, position and orientation
    apart (each frame's position error ‖p − p_d‖ in m, its chart-angle error in rad; the
    largest over the frames), against one tolerance.

    Attributes:
        tolerance: The task error (m, and rad) every sample must be within.
        position_error: The largest position error (m).
        position_theta: Where (θ) it is largest.
        position_sample: At which sample (0-based).
        orientation_error: The largest orientation error (rad; 0 for a task without angles).
        orientation_theta: Where (θ) it is largest.
        orientation_sample: At which sample (0-based).
        samples_above: How many samples are above the tolerance.
        first_theta: The first θ above the tolerance, or None.
    """

    tolerance: float
    position_error: float
    position_theta: float
    position_sample: int
    orientation_error: float
    orientation_theta: float
    orientation_sample: int
    samples_above: int
    first_theta: float | None

    @property
    def within(self) -> bool:
        """Whether every sample is within the tolerance."""
        return self.samples_above == 0

    def __str__(self) -> str:
        words = (f"the tracking error reaches {self.position_error:.3g} m at theta = {self.position_theta:.6g} "
                 f"(sample {self.position_sample}) and {self.orientation_error:.3g} rad at theta = "
                 f"{self.orientation_theta:.6g} (sample {self.orientation_sample})")
        if self.within:
            return f"{words}, within the tolerance {self.tolerance:g}"
        return (f"{words}: above the tolerance {self.tolerance:g} at {self.samples_above} "
                f"sample{'' if self.samples_above == 1 else 's'}, first at theta = {self.first_theta:.6g}")

    def to_dict(self) -> dict[str, Any]:
        """The record, JSON-ready."""
        return {"tolerance": self.tolerance, "within": self.within,
                "max_position_error": self.position_error, "position_theta": self.position_theta,
                "position_sample": self.position_sample, "max_orientation_error": self.orientation_error,
                "orientation_theta": self.orientation_theta, "orientation_sample": self.orientation_sample,
                "samples_above": self.samples_above, "first_theta": self.first_theta}
