"""The result of a solve: a :class:`Trajectory` sampled on a θ grid."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..status import LimitClamp, LimitViolation, Singularity, Status

__all__ = ["Trajectory"]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A solution of the inverse-kinematics problem, sampled on a θ grid.

    Attributes:
        method: Name of the right inverse.
        theta: Samples of θ, shape (K,).
        x: Configurations x(θ) (rad), shape (K, n).
        dx: Joint velocities dx/dθ (rad per unit θ), shape (K, n).
        task_error: k(x(θ)) − y_d(θ), shape (K, m).
        velocity_norm: ∫₀^θend ‖dx/dθ‖² dθ.
        status: ``COMPLETED`` (reached θmax), a singularity status, ``MAX_STEPS``,
            ``TIMEOUT`` or ``FAILED`` (:class:`~extjac.status.Status`).
        message: A human-readable account of the status.
        gamma: The gain γ.
        theta_max: The requested θmax.
        discrete: Whether the discrete algorithm (Eq. 3) was used.
        singularity: Where it stopped, for the singularity statuses.
        n_evaluations: Number of right-hand-side evaluations (continuous) or steps.
        wall_time: Seconds from the instant the budget counted from (the call to
            :func:`~extjac.solver.solve`, or its ``started``) to its return.
        outside_region: Where the motion leaves most the region its augmenter was
            fitted on (``coordinate`` 0-based, ``by`` rad, ``theta``), or None.
        tolerance: The task error (m and rad) the run had to end within.
        limit_violation: Where the motion left the joint limits, or None.
        clamp: Where clamping (limits ``"clamp"``) first held a joint at a limit, or
            None (no clamping asked, or it never changed the motion).
    """

    method: str
    theta: np.ndarray
    x: np.ndarray
    dx: np.ndarray
    task_error: np.ndarray
    velocity_norm: float
    status: Status
    message: str
    gamma: float
    theta_max: float
    discrete: bool
    singularity: Singularity | None
    n_evaluations: int
    wall_time: float
    outside_region: dict[str, float] | None = None
    tolerance: float = float("inf")
    limit_violation: LimitViolation | None = None
    clamp: LimitClamp | None = None

    @property
    def x_final(self) -> np.ndarray:
        """x at the last sample."""
        return self.x[-1]

    @property
    def error_norm(self) -> np.ndarray:
        """‖k(x) − y_d‖ at each sample, shape (K,)."""
        return np.linalg.norm(self.task_error, axis=1)

    @property
    def initial_task_error(self) -> float:
        """‖k(x0) − y_d(0)‖."""
        return float(self.error_norm[0])

    @property
    def final_task_error(self) -> float:
        """‖k(x) − y_d‖ at the last sample."""
        return float(self.error_norm[-1])

    @property
    def speed_squared(self) -> np.ndarray:
        """‖dx/dθ‖² at each sample (the bottom-right panels of Figs 3–4), shape (K,)."""
        return np.sum(self.dx**2, axis=1)

    def to_dict(self) -> dict[str, Any]:
        """The scalar results, JSON-ready."""
        out: dict[str, Any] = {
            "method": self.method,
            "status": self.status.value,
            "message": self.message,
            "velocity_norm": float(self.velocity_norm),
            "initial_task_error": self.initial_task_error,
            "final_task_error": self.final_task_error,
            "x_final": self.x_final.tolist(),
            "theta_end": float(self.theta[-1]),
            "theta_max": float(self.theta_max),
            "gamma": float(self.gamma),
            "discrete": self.discrete,
            "n_evaluations": int(self.n_evaluations),
            "wall_time": float(self.wall_time),
        }
        out["tolerance"] = float(self.tolerance)
        if self.singularity is not None:
            out["singularity"] = self.singularity.to_dict()
        if self.limit_violation is not None:
            out["limit_violation"] = self.limit_violation.to_dict()
        if self.clamp is not None:
            out["clamp"] = self.clamp.to_dict()
        return out
