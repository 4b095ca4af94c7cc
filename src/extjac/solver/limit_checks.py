r"""The joint limits along a run: where a motion leaves them (:func:`first_violation`),
and the velocity that keeps a continuous motion inside them (:class:`VelocityProjection`).

Limits are a box on the joint displacements v = T⁻¹ (x − c)
(:class:`~extjac.robot.JointLimits`); both functions work in v and answer in x.
"""

from __future__ import annotations

import numpy as np

from .._validation import describe
from ..robot import JointLimits
from ..status import LimitViolation

__all__ = [
    "CLAMP_TOLERANCE",
    "LIMIT_MODES",
    "LIMIT_TOLERANCE",
    "VelocityProjection",
    "check_limit_mode",
    "first_violation",
]

#: What a run does with the joint limits: ``"report"`` (move freely, then report a
#: motion that left them as ``outside_limits``), ``"clamp"`` (keep the motion inside),
#: ``"ignore"``.
LIMIT_MODES = ("report", "clamp", "ignore")

#: How far past a limit (rad or m) still counts as inside: rounding, not motion.
LIMIT_TOLERANCE = 1e-9
#: The same for a clamped continuous motion: the integrator steps a little past a limit
#: before the projected velocity stops the joint, by its local error (DOP853, rtol 1e-10).
CLAMP_TOLERANCE = 1e-6


def check_limit_mode(limits: str) -> str:
    """``limits`` itself if it is one of :data:`LIMIT_MODES`.

    Raises:
        InvalidValueError: Anything else.
    """
    if limits in LIMIT_MODES:
        return limits
    from ..errors import InvalidValueError

    if limits not in LIMIT_MODES:
        raise InvalidValueError(f"limits must be 'report', 'clamp' or 'ignore', got {describe(limits)}")
    return limits


def first_violation(
    limits: JointLimits, X: np.ndarray, theta: np.ndarray | None = None, tol: float = LIMIT_TOLERANCE
) -> LimitViolation | None:
    """Where the configurations X (K, n) (at θ, shape (K,)) leave the limits, or None.

    Returns:
        The joint that goes furthest outside, the θ where it first leaves its limits,
        its largest excursion and by how much it passes the limit.
    """
    V = limits.displacements(np.atleast_2d(X))
    below = limits.v_lower - V
    above = V - limits.v_upper
    excess = np.maximum(np.maximum(below, above), 0.0)
    if not np.max(excess, initial=0.0) > tol:
        return None
    k, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
    first = int(np.argmax(excess[:, j] > tol))
    high = above[k, j] > 0
    return LimitViolation(
        joint=limits.joint_name(int(j)),
        coordinate=int(j),
        theta=None if theta is None else float(np.asarray(theta)[first]),
        value=float(V[k, j]),
        bound=float(limits.v_upper[j] if high else limits.v_lower[j]),
        by=float(excess[k, j]),
    )


class VelocityProjection:
    """dx/dθ with the components that push a joint further past its limit removed.

    The projected system keeps a continuous motion inside the limits: a joint at (or
    past) its upper limit may only move down, one at its lower limit only up; the
    others move as before. Computed in v: dv = T⁻¹ dx. The joint map is looked at once
    here, not at every evaluation of the right-hand side.
    """

    def __init__(self, limits: JointLimits):
        jm = limits.joint_map
        self._identity = jm.is_identity
        self._T, self._T_inv, self._c = jm.matrix, jm.inverse_matrix, jm.offset
        self._lower, self._upper = limits.v_lower, limits.v_upper

    def __call__(self, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
        v = x if self._identity else self._T_inv @ (x - self._c)
        dv = dx if self._identity else self._T_inv @ dx
        stop = ((v >= self._upper) & (dv > 0)) | ((v <= self._lower) & (dv < 0))
        if not stop.any():
            return dx
        dv = np.where(stop, 0.0, dv)
        return dv if self._identity else self._T @ dv
