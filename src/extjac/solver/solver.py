r"""The inverse-kinematics solver: one loop for every right inverse.

Continuous system (Eq. 2), integrated with scipy's DOP853 stepper (tight
tolerances, dense output):

.. math::  \frac{dx}{d\theta} = J^{\#}(x)\Big(\frac{dy_d}{d\theta} - \gamma\,(k(x) - y_d(\theta))\Big),

which for a constant target is dx/dθ = −γ J#(x)(k(x) − y_d). The velocity norm
∫₀^θmax ‖dx/dθ‖² dθ (Table 1) is integrated as one more state of the same ODE, so it
is as accurate as the trajectory itself.

Discrete algorithm (Eq. 3): x_{k+1} = x_k + Δθ J#(x_k)(dy_d/dθ − γ (k(x_k) − y_d(θ_k))),
Δθ = 1 by default, with velocity norm Σ ‖Δx/Δθ‖² Δθ.

Both stop with status ``"kinematic_singularity"`` or ``"algorithmic_singularity"``
— not NaN — when the condition number of the
inverted matrix (J, or [J; Dh]) crosses the inverse's ``cond_max`` (``"chart_singularity"``
where the orientation chart is singular), and report where; a failed integration is
``"failed"``, with scipy's reason, and keeps the motion up to there. A start at a
singular configuration is refused with a :class:`~extjac.errors.SingularityError`.
Every setting is checked when its :class:`~extjac.solver.options.SolveOptions` are
made, against a range that keeps the arithmetic finite (:data:`~extjac.solver.options.MAX_GAMMA`,
:data:`~extjac.solver.options.THETA_MAX_RANGE`, ...).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from .._deadline import deadline
from .._validation import as_point, describe, real
from ..errors import ExtjacWarning, InvalidValueError, OutOfTime
from ..inverses import RightInverse
from ..paths import ConstantTarget, TaskPath
from ..robot import JointLimits
from ..status import LimitViolation, Status
from ..task_maps import TaskMap
from .continuous import run_continuous
from .discrete import run_discrete
from .limit_checks import CLAMP_TOLERANCE, LIMIT_TOLERANCE, first_violation
from .options import SolveOptions
from .system import Budget, IKSystem, Run, check_operands
from .tracking_checks import first_clamp
from .trajectory import Trajectory

__all__ = ["solve"]


def solve(
    task_map: TaskMap,
    inverse: RightInverse,
    x0: ArrayLike,
    target: ArrayLike | TaskPath,
    options: SolveOptions | None = None,
    *,
    progress: Callable[[int, int], None] | None = None,
    started: float | None = None,
) -> Trajectory:
    """Solve an inverse-kinematics problem with a right inverse.

    Args:
        task_map: k(x) and J(x).
        inverse: The right inverse (``PseudoInverse()``, ``ExtendedJacobian(h)``, ...).
        x0: Initial configuration (rad), one point of shape (n,), inside the joint
            limits unless ``options.limits`` is ``"ignore"``.
        target: A task point y_d, shape (m,) (regulation), every |value| ≤
            :data:`~extjac.paths.MAX_TASK_VALUE`, or a :class:`TaskPath` (tracking,
            e.g. a closed loop for a cyclic task).
        options: How the run goes (:class:`~extjac.solver.options.SolveOptions`: γ,
            θmax, the discrete algorithm and its Δθ, the integrator's tolerances and
            limits, the task tolerance, what to do with the joint limits); default
            ``SolveOptions()``: the paper's γ = 1 and θmax = 10, the ODE (Eq. 2).
        progress: Called as ``progress(done, 100)`` with the percentage of θmax
            reached, after every step (e.g. a terminal's progress bar).
        started: The :func:`time.monotonic` instant the budget counts from (default:
            this call), e.g. when the caller's set-up (building an inverse) counts too;
            not later than now. ``options.time_budget`` counts from there.

    Returns:
        The :class:`Trajectory`. Its status is ``COMPLETED`` (θmax reached, the final
        task error within ``options.tolerance``, inside the limits), ``NOT_CONVERGED``
        (above that tolerance at θmax), ``OUTSIDE_LIMITS`` (the motion left the limits, with
        which joint, at which θ and by how much), a singularity status if the inverse
        became singular on the way (the trajectory ends there), ``MAX_STEPS`` or
        ``TIMEOUT`` when a limit was hit, ``FAILED`` if the integrator failed for
        another reason. With ``limits="clamp"`` its ``clamp`` says where clamping first
        held a joint at a limit (the status stays: a regulation may reach its target
        with a joint held; :func:`~extjac.cyclic.repeat` says ``CLAMPED``).

    Raises:
        ShapeError, InvalidValueError: A bad x0, target, options or progress (the
            options' own fields are checked when they are made: the message names
            the field, its value and the range).
        SingularityError: x0 itself is a singular configuration of the inverse.
        ChartError: The orientation chart is singular at x0.
        AugmenterError: The inverse's augmenter was made for another task.
    """
    now = time.monotonic()
    begin = now if started is None else real(started, "started (a time.monotonic() instant)", maximum=now)
    check_operands(task_map, inverse)
    x_start = as_point(x0, task_map.n, "x0")
    path = target if isinstance(target, TaskPath) else ConstantTarget(target, task_map.m)
    if path.m != task_map.m:
        raise InvalidValueError(f"target path has dimension {path.m}, the task has {task_map.m}")
    p = _options(options, progress)
    limits, discrete = p.limits, p.discrete
    box = task_map.joint_limits if limits != "ignore" else None
    inverse.check_task(task_map)
    problem = None if box is None else box.violation(x_start)
    if problem is not None:
        raise InvalidValueError(f"x0 is outside the joint limits: {problem}")
    # the discrete iterates are clamped themselves; the continuous velocity is projected
    projected = box if limits == "clamp" and not discrete else None
    system = IKSystem(task_map, inverse, path, p.gamma, clamp=projected, progress=progress, theta_max=p.theta_max)

    y0, _ = path(0.0)
    J0 = task_map.jacobian(x_start, reference=y0)
    budget = Budget(p.max_steps, p.time_budget, begin + p.time_budget)
    try:
        with deadline(budget.deadline):
            inverse.check(x_start, J0, theta=0.0)
    except OutOfTime:
        pass  # x0 not checked: the run itself stops at once, with status TIMEOUT
    if discrete:
        run = run_discrete(system, x_start, p.theta_max, p.step, budget, clamp=box if limits == "clamp" else None)
    else:
        run = run_continuous(system, x_start, p.theta_max, p.rtol, p.atol, p.n_samples, budget)
    violation = None if box is None else _violation(box, run, limits == "clamp" and not discrete, p.rtol, p.atol)
    held = None if box is None or limits != "clamp" else first_clamp(system, box, *_checkpoints(run))
    status, message = _verdict(run, violation, p.tolerance)
    outside = _outside_region(inverse, run)
    return Trajectory(
        method=inverse.name, theta=run.theta, x=run.x, dx=run.dx, task_error=run.task_error,
        velocity_norm=run.velocity_norm, status=status, message=message, gamma=p.gamma, theta_max=p.theta_max,
        discrete=bool(discrete), singularity=run.singularity, n_evaluations=system.evaluations,
        wall_time=time.monotonic() - begin, outside_region=outside, tolerance=p.tolerance,
        limit_violation=violation, clamp=held,
    )


def _options(options: object, progress: object) -> SolveOptions:
    """``options`` (default ``SolveOptions()``), once ``progress`` is known to be a callable or None."""
    if progress is not None and not callable(progress):
        raise InvalidValueError(f"progress must be a callable progress(done, total) or None, got {describe(progress)}")
    if options is None:
        return _DEFAULT_OPTIONS
    if not isinstance(options, SolveOptions):
        raise InvalidValueError(f"options must be SolveOptions(...) or None, got {describe(options)}")
    return options


_DEFAULT_OPTIONS = SolveOptions()


def _violation(box: JointLimits, run: Run, projected: bool, rtol: float, atol: float) -> LimitViolation | None:
    """Where the run leaves the joint limits, checked at its checkpoints. A projected
    (clamped) continuous motion may pass a limit by the integrator's local error
    before the projection stops the joint: that much is not counted."""
    theta, X = _checkpoints(run)
    slack = LIMIT_TOLERANCE
    if projected:
        slack = max(CLAMP_TOLERANCE, 100 * (rtol * float(np.max(np.abs(X), initial=1.0)) + atol))
    return first_violation(box, X, theta, slack)


def _checkpoints(run: Run) -> tuple[np.ndarray, np.ndarray]:
    """θ and x where the joint limits are checked: the continuous run's checkpoints, or the samples."""
    return run.checkpoints if run.checkpoints is not None else (run.theta, run.x)


def _verdict(run: Run, violation: LimitViolation | None, tolerance: float) -> tuple[Status, str]:
    """The run's status and message once the joint limits and the final task error are
    checked: a run cut short keeps its own status, one that left the limits is
    ``OUTSIDE_LIMITS``, one that ends above the tolerance ``NOT_CONVERGED``."""
    if run.status is not Status.COMPLETED:
        return run.status, run.message + (f"; {violation}" if violation is not None else "")
    error = float(np.linalg.norm(run.task_error[-1]))
    above = "" if error <= tolerance else f"the task error ends at {error:.3g}, above the tolerance {tolerance:g}"
    if violation is not None:
        return Status.OUTSIDE_LIMITS, f"{run.message}, but {violation}" + (f"; {above}" if above else "")
    if above:
        return Status.NOT_CONVERGED, f"{run.message}, but {above}"
    return Status.COMPLETED, run.message


def _outside_region(inverse: RightInverse, run: Run) -> dict[str, float] | None:
    """Where the motion leaves most the region its augmenter was fitted on (and a
    warning, once), or None if it stays inside or the map has no such region."""
    region = inverse.fitted_region
    if region is None:
        return None
    lo, hi = region
    if lo.shape != (run.x.shape[1],):
        return None
    below = np.maximum(lo - run.x, 0.0)
    above = np.maximum(run.x - hi, 0.0)
    excess = np.maximum(below, above)
    if np.max(excess) <= 1e-9:
        return None
    i, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
    side = "below its lower" if below[i, j] > 0 else "above its upper"
    bound = lo[j] if below[i, j] > 0 else hi[j]
    message = (
        f"the motion leaves the region {inverse.name} was fitted on: x{j + 1} = {run.x[i, j]:.6g} at theta = "
        f"{run.theta[i]:.4g}, {side} bound {bound:.6g} by {excess[i, j]:.3g} rad; the map is an extrapolation there"
    )
    warnings.warn(message, ExtjacWarning, stacklevel=3)
    return {"coordinate": int(j), "by": float(excess[i, j]), "theta": float(run.theta[i])}
