r"""What a run did with its path, checked after it: the task error at every sample
against the tolerance (:func:`tracking_check`), and where clamping the joint limits
held a joint (:func:`first_clamp`).

A right inverse tracks a path exactly in exact arithmetic (J J# = I gives
d(k − y_d)/dθ = −γ (k − y_d)), so a run that starts on its path stays on it to the
integrator's accuracy. What breaks that is a start off the path, a velocity that is
not the design's (a joint held at a limit), or an inverse that gives up J J# = I
(damped least squares): the check sees all three.
"""

from __future__ import annotations

import numpy as np

from ..errors import ChartError
from ..robot import JointLimits
from ..status import LimitClamp, TrackingCheck
from ..task_maps import FrameTaskMap, MultiFrameTaskMap, TaskMap
from .limit_checks import LIMIT_TOLERANCE
from .system import IKSystem

__all__ = ["error_blocks", "first_clamp", "frame_errors", "tracking_check"]


def error_blocks(task_map: TaskMap) -> tuple[list[slice], list[slice]]:
    """The rows of the task point that are each frame's position, and each frame's
    chart angles: one frame (:class:`~extjac.task_maps.FrameTaskMap`, partial or not)
    is its position rows, then its angles; several
    (:class:`~extjac.task_maps.MultiFrameTaskMap`) a pair a block; a map of another
    kind is one block of m rows counted as position (no angles known)."""
    if isinstance(task_map, MultiFrameTaskMap):
        pairs = [(b.start, b.start + t.position_rows, b.stop) for t, b in zip(task_map.tasks, task_map.blocks,
                                                                              strict=True)]
    elif isinstance(task_map, FrameTaskMap):
        pairs = [(0, task_map.position_rows, task_map.m)]
    else:
        return [slice(0, task_map.m)], []
    return ([slice(a, b) for a, b, _ in pairs if b > a], [slice(b, c) for _, b, c in pairs if c > b])


def frame_errors(task_map: TaskMap, task_error: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The position error (m) and the orientation error (rad) at each sample, each the
    largest over the frames of ‖rows of the frame‖, shape (K,) each (orientation 0 for
    a task without angles); a non-finite error counts as infinite."""
    E = np.atleast_2d(np.asarray(task_error, dtype=float))
    positions, angles = error_blocks(task_map)

    def largest(blocks: list[slice]) -> np.ndarray:
        if not blocks:
            return np.zeros(E.shape[0])
        norms = np.max([np.linalg.norm(E[:, b], axis=1) for b in blocks], axis=0)
        return np.where(np.isfinite(norms), norms, np.inf)

    return largest(positions), largest(angles)


def tracking_check(task_map: TaskMap, theta: np.ndarray, task_error: np.ndarray, tolerance: float) -> TrackingCheck:
    """The run's task error at every sample θ (shape (K,)) against ``tolerance`` (m for
    the positions, rad for the angles), each frame's position and orientation apart."""
    position, orientation = frame_errors(task_map, task_error)
    theta = np.asarray(theta, dtype=float)
    above = (position > tolerance) | (orientation > tolerance)
    i, j = int(np.argmax(position)), int(np.argmax(orientation))
    first = float(theta[int(np.argmax(above))]) if np.any(above) else None
    return TrackingCheck(
        tolerance=float(tolerance), position_error=float(position[i]), position_theta=float(theta[i]),
        position_sample=i, orientation_error=float(orientation[j]), orientation_theta=float(theta[j]),
        orientation_sample=j,
        samples_above=int(np.sum(above)), first_theta=first,
    )


def first_clamp(system: IKSystem, limits: JointLimits, theta: np.ndarray, X: np.ndarray) -> LimitClamp | None:
    """Where clamping first held a joint along a run through the configurations X (K, n)
    at θ (K,): a joint at one of its limits (to :data:`~extjac.solver.limit_checks.LIMIT_TOLERANCE`)
    whose velocity from the design, dx/dθ before the limits' projection, pushes it
    further out. None where that never happens: the clamp never changed the motion.

    Only the configurations at a limit are evaluated (one batch); where the chart fails
    there, the joint at its limit counts as held.
    """
    v = limits.displacements(X)
    high = v >= limits.v_upper - LIMIT_TOLERANCE
    low = v <= limits.v_lower + LIMIT_TOLERANCE
    at = np.flatnonzero(np.any(high | low, axis=1))
    if not at.size:
        return None
    try:
        dX = system.free_velocities(theta[at], X[at])
    except ChartError:
        dX = np.full((at.size, X.shape[1]), np.nan)
    jm = limits.joint_map
    dv = dX if jm.is_identity else dX @ jm.inverse_matrix.T
    unknown = ~np.isfinite(dv)
    held = (high[at] & ((dv > 0) | unknown)) | (low[at] & ((dv < 0) | unknown))
    rows = np.flatnonzero(np.any(held, axis=1))
    if not rows.size:
        return None
    k = int(rows[0])
    j = int(np.flatnonzero(held[k])[0])
    bound = limits.v_upper[j] if high[at[k], j] else limits.v_lower[j]
    return LimitClamp(joint=limits.joint_name(j), coordinate=j, theta=float(theta[at[k]]), bound=float(bound),
                      held=int(rows.size))
