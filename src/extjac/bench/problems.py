"""Benchmark problems: seeded sets of reachable frame targets, and their verification.

Every target is the placement of the tool frame at a configuration drawn inside the
joint limits, so it is reachable; every answer of every solver is checked here with
Pinocchio (position error in m, orientation error as the angle of R_dᵀ R in rad,
joint limits), so a solver that "succeeds" with a wrong answer counts as a failure.

Two scenarios:

* ``local`` (tracking and regulation, what extjac is for): reaching configurations
  drawn uniformly in a working box, seeds drawn within ``seed_radius`` rad of them
  (each joint independently). The working box is the region the extended Jacobian's
  map was fitted on, kept ``seed_radius`` inside the joint limits so that every seed
  is a valid configuration.
* ``global`` (TRAC-IK's protocol): reaching configurations drawn uniformly within the
  joint limits, every solve started from the middle of the limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidValueError
from ..robot import Robot

__all__ = ["PANDA_LOCKED", "ProblemSet", "Verdict", "make_problems", "verify"]

#: The Panda's finger joints, locked in every benchmark: the task is the hand's
#: placement on the 7 arm joints.
PANDA_LOCKED = ("panda_finger_joint1", "panda_finger_joint2")


@dataclass(frozen=True, eq=False)
class ProblemSet:
    """Seeded IK problems for one robot frame.

    Attributes:
        name: ``"local"`` or ``"global"``.
        robot: The robot (Pinocchio model, joint limits).
        frame: The tool frame.
        targets: Placements of the frame, shape (N, 4, 4) (homogeneous, world frame).
        seeds: Start configurations q, shape (N, nq).
        reaching: The configurations the targets were made from, shape (N, nq).
        tolerance: Success bound on position (m) and orientation (rad).
        description: How the set was drawn, for the report.
    """

    name: str
    robot: Robot
    frame: str
    targets: np.ndarray
    seeds: np.ndarray
    reaching: np.ndarray
    tolerance: float
    description: str

    def __len__(self) -> int:
        return self.targets.shape[0]


class Verdict:
    """The Pinocchio check of one answer: errors, limits and whether it is a success."""

    __slots__ = ("orientation_error", "position_error", "reason", "success", "within_limits")

    def __init__(
        self, position_error: float, orientation_error: float, within_limits: bool, success: bool, reason: str
    ) -> None:
        self.position_error = position_error
        self.orientation_error = orientation_error
        self.within_limits = within_limits
        self.success = success
        self.reason = reason


def _placements(robot: Robot, frame_id: int, qs: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    data = robot.model.createData()
    out = np.empty((len(qs), 4, 4))
    for i, q in enumerate(qs):
        pin.framesForwardKinematics(robot.model, data, q)
        out[i] = data.oMf[frame_id].homogeneous
    return out


def make_problems(
    robot: Robot,
    frame: str,
    scenario: str,
    count: int = 200,
    seed: int = 0,
    tolerance: float = 1e-6,
    working_box: tuple[np.ndarray, np.ndarray] | None = None,
    seed_radius: float = 0.3,
) -> ProblemSet:
    """Draw a seeded problem set.

    Args:
        robot: A robot whose joints are all bounded (q = x coordinates).
        frame: The tool frame.
        scenario: ``"local"`` or ``"global"``.
        count: Number of problems (≥ 1).
        seed: Random seed: the same seed gives the same problems.
        tolerance: Success bound on position (m) and orientation (rad).
        working_box: (lower, upper) bounds on q for the local scenario (default:
            the joint limits); shrunk by ``seed_radius`` inside the limits.
        seed_radius: Largest per-joint distance (rad) of a local seed from the
            configuration that reaches its target.

    Raises:
        InvalidValueError: Unknown scenario, count < 1, unbounded joints, or a
            working box with nothing left inside the limits.
    """
    if scenario not in ("local", "global"):
        raise InvalidValueError(f"unknown scenario {scenario!r}: expected 'local' or 'global'")
    if int(count) < 1:
        raise InvalidValueError(f"count must be at least 1, got {count}")
    model = robot.model
    if robot.nq != robot.nx:
        raise InvalidValueError(f"the benchmark needs a robot without unbounded joints; {robot.name!r} has some")
    lo, hi = np.array(model.lowerPositionLimit, float), np.array(model.upperPositionLimit, float)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise InvalidValueError(f"the benchmark needs finite joint limits; {robot.name!r} has infinite ones")
    rng = np.random.default_rng(seed)
    fid = robot.frame_id(frame)
    if scenario == "global":
        reaching = rng.uniform(lo, hi, size=(int(count), robot.nq))
        seeds = np.repeat(((lo + hi) / 2)[None], int(count), axis=0)
        text = f"{count} targets from configurations uniform in the joint limits; every solve from mid-limits"
    else:
        if working_box is None:
            a, b = lo, hi
        else:
            a, b = np.asarray(working_box[0], float), np.asarray(working_box[1], float)
        a, b = np.maximum(a, lo + seed_radius), np.minimum(b, hi - seed_radius)
        if np.any(a >= b):
            j = int(np.argmax(a >= b))
            raise InvalidValueError(
                f"the working box has nothing {seed_radius} rad inside the limits of joint {robot.joint_names[j]!r}"
            )
        reaching = rng.uniform(a, b, size=(int(count), robot.nq))
        seeds = reaching + rng.uniform(-seed_radius, seed_radius, size=reaching.shape)
        text = (
            f"{count} targets from configurations uniform in the working box "
            f"[{', '.join(f'{u:.2f}..{v:.2f}' for u, v in zip(a, b, strict=True))}]; "
            f"seeds within {seed_radius} rad of them"
        )
    return ProblemSet(scenario, robot, frame, _placements(robot, fid, reaching), seeds, reaching,
                      float(tolerance), text)


def verify(
    robot: Robot, frame_id: int, q: ArrayLike | None, target: np.ndarray, tolerance: float, data: Any = None
) -> Verdict:
    """Check one answer with Pinocchio.

    Args:
        robot: The robot.
        frame_id: Pinocchio id of the tool frame.
        q: The answer (nq,), or None when the solver reported no solution.
        target: The target placement (4, 4).
        tolerance: Bound on position (m) and orientation (rad) errors.
        data: A Pinocchio Data to reuse (optional).

    Returns:
        A :class:`Verdict`; ``success`` needs both errors within tolerance, q finite
        and inside the joint limits (1e-9 rad slack).
    """
    import pinocchio as pin

    if q is None:
        return Verdict(math.inf, math.inf, False, False, "no solution reported")
    q = np.asarray(q, dtype=float).reshape(-1)
    if q.shape != (robot.nq,) or not np.all(np.isfinite(q)):
        return Verdict(math.inf, math.inf, False, False, f"malformed answer of shape {q.shape}")
    data = robot.model.createData() if data is None else data
    pin.framesForwardKinematics(robot.model, data, q)
    M = data.oMf[frame_id]
    pos = float(np.linalg.norm(M.translation - target[:3, 3]))
    ang = float(np.linalg.norm(pin.log3(target[:3, :3].T @ M.rotation)))
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    inside = bool(np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9))
    ok = pos <= tolerance and ang <= tolerance
    reason = "" if ok and inside else ("outside the joint limits" if ok else "error above tolerance")
    return Verdict(pos, ang, inside, ok and inside, reason)
