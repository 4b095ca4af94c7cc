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
inverted matrix (J, or [J; Dh]) crosses the inverse's ``cond_max``, and report where.
A start at a singular configuration is refused with a
:class:`~extjac.errors.SingularityError`.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_points
from .._validation import positive as _positive
from ..errors import ExtjacWarning, InvalidValueError
from ..inverses import RightInverse
from ..paths import ConstantTarget, TaskPath
from ..robot import JointLimits
from ..status import LimitViolation, Status
from ..task_maps import TaskMap
from .continuous import run_continuous
from .discrete import run_discrete
from .limit_checks import CLAMP_TOLERANCE, LIMIT_TOLERANCE, check_limit_mode, first_violation
from .system import IKSystem, Run
from .trajectory import Trajectory

__all__ = [
    "DEFAULT_GAMMA",
    "DEFAULT_MAX_STEPS",
    "DEFAULT_RTOL",
    "DEFAULT_STEP",
    "DEFAULT_THETA_MAX",
    "DEFAULT_TIME_BUDGET",
    "DEFAULT_TOLERANCE",
    "solve",
]

#: The defaults of :func:`solve`: the paper's γ = 1 and θmax = 10 (Table 1), Eq. 3's
#: Δθ = 1, the integrator's relative tolerance, and the limits that keep a solve from
#: hanging.
DEFAULT_GAMMA = 1.0
DEFAULT_THETA_MAX = 10.0
DEFAULT_STEP = 1.0
DEFAULT_RTOL = 1e-10
DEFAULT_MAX_STEPS = 100_000
DEFAULT_TIME_BUDGET = 600.0
#: The task error (m, and rad for the angles) a run must end within to have done
#: its job: 1 mm, 1 mrad. Eq. 2 divides the error by e^{γ θmax} (e^10 ≈ 2.2e4 with
#: the defaults), so runs that start within about 20 of the target end within it; a
#: tighter tolerance needs a longer run (or :func:`extjac.regulate.regulate`).
DEFAULT_TOLERANCE = 1e-3


def solve(
    task_map: TaskMap,
    inverse: RightInverse,
    x0: ArrayLike,
    target: ArrayLike | TaskPath,
    gamma: float = DEFAULT_GAMMA,
    theta_max: float = DEFAULT_THETA_MAX,
    *,
    discrete: bool = False,
    step: float = DEFAULT_STEP,
    rtol: float = DEFAULT_RTOL,
    atol: float = 1e-12,
    n_samples: int = 1001,
    max_steps: int = DEFAULT_MAX_STEPS,
    time_budget: float = DEFAULT_TIME_BUDGET,
    tolerance: float = DEFAULT_TOLERANCE,
    limits: str = "report",
    progress: Callable[[int, int], None] | None = None,
) -> Trajectory:
    """Solve an inverse-kinematics problem with a right inverse.

    Args:
        task_map: k(x) and J(x).
        inverse: The right inverse (``PseudoInverse()``, ``ExtendedJacobian(h)``, ...).
        x0: Initial configuration (rad), shape (n,).
        target: A task point y_d, shape (m,) (regulation), or a :class:`TaskPath`
            (tracking, e.g. a closed loop for a cyclic task).
        gamma: Convergence gain γ > 0: the task error decays as e^{−γθ}.
        theta_max: Length of the run in θ (> 0).
        discrete: Use the discrete algorithm (Eq. 3) instead of the ODE (Eq. 2).
        step: Δθ of the discrete algorithm (Eq. 3 has Δθ = 1).
        rtol, atol: Tolerances of the ODE integration.
        n_samples: Number of θ samples returned by the continuous solver.
        max_steps: Largest number of integrator (or discrete) steps.
        time_budget: Wall-clock budget in seconds.
        tolerance: Task error (m and rad) the run must end within.
        limits: The task's joint limits along the run: ``"report"`` (move freely;
            a motion that leaves them is ``OUTSIDE_LIMITS``), ``"clamp"`` (keep the
            motion inside: the discrete iterates are projected onto the limits, the
            continuous velocity loses the components that push a joint past its
            limit, which holds the motion inside to 1e-6, the integration's
            accuracy), or ``"ignore"``.
        progress: Called as ``progress(done, 100)`` with the percentage of θmax
            reached, after every step (e.g. a terminal's progress bar).

    Returns:
        The :class:`Trajectory`. Its status is ``COMPLETED`` (θmax reached, the final
        task error within ``tolerance``, inside the limits), ``NOT_CONVERGED`` (above
        ``tolerance`` at θmax), ``OUTSIDE_LIMITS`` (the motion left the limits, with
        which joint, at which θ and by how much), a singularity status if the inverse
        became singular on the way (the trajectory ends there), ``MAX_STEPS`` or
        ``TIMEOUT`` when a limit was hit, ``FAILED`` if the integrator failed for
        another reason.

    Raises:
        ShapeError, InvalidValueError: Bad x0, target, gamma, theta_max or step.
        SingularityError: x0 itself is a singular configuration of the inverse.
        AugmenterError: The inverse's augmenter was made for another task.
    """
    started = time.perf_counter()
    n = task_map.n
    x_start, _ = as_points(x0, n, "x0")
    x_start = x_start[0]
    path = target if isinstance(target, TaskPath) else ConstantTarget(target, task_map.m)
    if path.m != task_map.m:
        raise InvalidValueError(f"target path has dimension {path.m}, the task has {task_map.m}")
    gamma = _positive(gamma, "gamma")
    theta_max = _positive(theta_max, "theta_max")
    tolerance = _positive(tolerance, "tolerance")
    box = task_map.joint_limits if check_limit_mode(limits) != "ignore" else None
    inverse.check_task(task_map)
    problem = task_map.joint_limits.violation(x_start)
    if problem is not None and box is not None:
        raise InvalidValueError(f"x0 is outside the joint limits: {problem}")
    # the discrete iterates are clamped themselves; the continuous velocity is projected
    projected = box if limits == "clamp" and not discrete else None
    system = IKSystem(task_map, inverse, path, gamma, clamp=projected, progress=progress, theta_max=theta_max)

    y0, _ = path(0.0)
    J0 = task_map.jacobian(x_start, reference=y0)
    inverse.check(x_start, J0, theta=0.0)

    max_steps = int(_positive(max_steps, "max_steps"))
    time_budget = _positive(time_budget, "time_budget")
    if discrete:
        run = run_discrete(system, x_start, theta_max, _positive(step, "step"), max_steps, time_budget,
                           clamp=box if limits == "clamp" else None)
    else:
        run = run_continuous(system, x_start, theta_max, rtol, atol, int(n_samples), max_steps, time_budget)
    violation = None if box is None else _violation(box, run, limits == "clamp" and not discrete, rtol, atol)
    status, message = _verdict(run, violation, tolerance)
    outside = _outside_region(inverse, run)
    return Trajectory(
        method=inverse.name, theta=run.theta, x=run.x, dx=run.dx, task_error=run.task_error,
        velocity_norm=run.velocity_norm, status=status, message=message, gamma=gamma, theta_max=theta_max,
        discrete=discrete, singularity=run.singularity, n_evaluations=system.evaluations,
        wall_time=time.perf_counter() - started, outside_region=outside, tolerance=tolerance,
        limit_violation=violation,
    )


def _violation(box: JointLimits, run: Run, projected: bool, rtol: float, atol: float) -> LimitViolation | None:
    """Where the run leaves the joint limits, checked at its checkpoints. A projected
    (clamped) continuous motion may pass a limit by the integrator's local error
    before the projection stops the joint: that much is not counted."""
    theta, X = run.checkpoints if run.checkpoints is not None else (run.theta, run.x)
    slack = LIMIT_TOLERANCE
    if projected:
        slack = max(CLAMP_TOLERANCE, 100 * (rtol * float(np.max(np.abs(X), initial=1.0)) + atol))
    return first_violation(box, X, theta, slack)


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
