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
Every parameter is checked at the call, against a range that keeps the arithmetic
finite (:data:`MAX_GAMMA`, :data:`THETA_MAX_RANGE`, :data:`RTOL_RANGE`, ...).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .._deadline import deadline
from .._validation import as_point, describe, integer, real
from .._validation import positive as _positive
from ..errors import ExtjacWarning, InvalidValueError, OutOfTime
from ..inverses import RightInverse
from ..paths import ConstantTarget, TaskPath, bounded
from ..robot import JointLimits
from ..status import LimitViolation, Status
from ..task_maps import TaskMap
from .continuous import run_continuous
from .discrete import run_discrete
from .limit_checks import CLAMP_TOLERANCE, LIMIT_TOLERANCE, check_limit_mode, first_violation
from .system import Budget, IKSystem, Run, check_operands
from .trajectory import Trajectory

__all__ = [
    "ATOL_RANGE",
    "DEFAULT_ATOL",
    "DEFAULT_GAMMA",
    "DEFAULT_MAX_STEPS",
    "DEFAULT_RTOL",
    "DEFAULT_STEP",
    "DEFAULT_THETA_MAX",
    "DEFAULT_TIME_BUDGET",
    "DEFAULT_TOLERANCE",
    "MAX_DISCRETE_GAIN",
    "MAX_GAMMA",
    "MAX_N_SAMPLES",
    "MAX_STEPS_LIMIT",
    "RTOL_RANGE",
    "THETA_MAX_RANGE",
    "solve",
]

#: The defaults of :func:`solve`: the paper's γ = 1 and θmax = 10 (Table 1), Eq. 3's
#: Δθ = 1, the integrator's relative tolerance, and the limits that keep a solve from
#: hanging.
DEFAULT_GAMMA = 1.0
DEFAULT_THETA_MAX = 10.0
DEFAULT_STEP = 1.0
DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-12
DEFAULT_MAX_STEPS = 100_000
DEFAULT_TIME_BUDGET = 600.0
#: The task error (m, and rad for the angles) a run must end within to have done
#: its job: 1 mm, 1 mrad. Eq. 2 divides the error by e^{γ θmax} (e^10 ≈ 2.2e4 with
#: the defaults), so runs that start within about 20 of the target end within it; a
#: tighter tolerance needs a longer run (or :func:`extjac.regulate.regulate`).
DEFAULT_TOLERANCE = 1e-3

#: The valid ranges of :func:`solve`'s numeric parameters. γ: the error falls as
#: e^{−γθ}, to rounding level within θ = 40/γ, so a larger gain only makes Eq. 2 stiffer
#: (and γ (k − y_d) closer to overflow).
MAX_GAMMA = 1e6
#: θmax: below, no step is taken; above, no run ends in a sane number of steps.
THETA_MAX_RANGE = (1e-6, 1e6)
#: The integrator's tolerances: scipy raises a relative tolerance below 100 ε itself
#: (with a warning), and one of 1 or more controls nothing (the upper end is open);
#: atol is absolute (rad).
RTOL_RANGE = (100 * float(np.finfo(float).eps), 1.0)
ATOL_RANGE = (0.0, 1.0)
#: The discrete algorithm multiplies the task error by (1 − γΔθ) per step (to first
#: order), so it converges only for 0 < γΔθ < 2 (γΔθ = 1: Newton's step).
MAX_DISCRETE_GAIN = 2.0
#: The most samples a trajectory has (10,000 cycles of :func:`~extjac.cyclic.repeat`
#: at 100 samples each), and steps a run may be allowed.
MAX_N_SAMPLES = 1_000_001
MAX_STEPS_LIMIT = 100_000_000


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
    atol: float = DEFAULT_ATOL,
    n_samples: int = 1001,
    max_steps: int = DEFAULT_MAX_STEPS,
    time_budget: float = DEFAULT_TIME_BUDGET,
    tolerance: float = DEFAULT_TOLERANCE,
    limits: str = "report",
    progress: Callable[[int, int], None] | None = None,
    started: float | None = None,
) -> Trajectory:
    """Solve an inverse-kinematics problem with a right inverse.

    Args:
        task_map: k(x) and J(x).
        inverse: The right inverse (``PseudoInverse()``, ``ExtendedJacobian(h)``, ...).
        x0: Initial configuration (rad), one point of shape (n,), inside the joint
            limits unless ``limits="ignore"``.
        target: A task point y_d, shape (m,) (regulation), every |value| ≤
            :data:`~extjac.paths.MAX_TASK_VALUE`, or a :class:`TaskPath` (tracking,
            e.g. a closed loop for a cyclic task).
        gamma: Convergence gain γ in (0, :data:`MAX_GAMMA`]: the task error decays as
            e^{−γθ}. The discrete algorithm needs γ Δθ < :data:`MAX_DISCRETE_GAIN`.
        theta_max: Length of the run in θ, in :data:`THETA_MAX_RANGE`.
        discrete: Use the discrete algorithm (Eq. 3) instead of the ODE (Eq. 2).
        step: Δθ of the discrete algorithm (Eq. 3 has Δθ = 1), at most θmax and at
            least θmax / ``max_steps`` (so that the steps can reach θmax).
        rtol, atol: Tolerances of the ODE integration, in :data:`RTOL_RANGE` and
            :data:`ATOL_RANGE`.
        n_samples: Number of θ samples returned by the continuous solver, 2 to
            :data:`MAX_N_SAMPLES`.
        max_steps: Largest number of integrator (or discrete) steps, 1 to
            :data:`MAX_STEPS_LIMIT`.
        time_budget: Wall-clock budget in seconds (> 0), counted from ``started``.
            Everything in the call counts, the sampling of the result too: when it
            runs out the run stops with status ``TIMEOUT`` and what it computed (the
            samples left are then interpolated between the integrator's steps).
        tolerance: Task error (m and rad) the run must end within (> 0).
        limits: The task's joint limits along the run: ``"report"`` (move freely;
            a motion that leaves them is ``OUTSIDE_LIMITS``), ``"clamp"`` (keep the
            motion inside: the discrete iterates are projected onto the limits, the
            continuous velocity loses the components that push a joint past its
            limit, which holds the motion inside to 1e-6, the integration's
            accuracy), or ``"ignore"``.
        progress: Called as ``progress(done, 100)`` with the percentage of θmax
            reached, after every step (e.g. a terminal's progress bar).
        started: The :func:`time.monotonic` instant the budget counts from (default:
            this call), e.g. when the caller's set-up (building an inverse) counts too;
            not later than now.

    Returns:
        The :class:`Trajectory`. Its status is ``COMPLETED`` (θmax reached, the final
        task error within ``tolerance``, inside the limits), ``NOT_CONVERGED`` (above
        ``tolerance`` at θmax), ``OUTSIDE_LIMITS`` (the motion left the limits, with
        which joint, at which θ and by how much), a singularity status if the inverse
        became singular on the way (the trajectory ends there), ``MAX_STEPS`` or
        ``TIMEOUT`` when a limit was hit, ``FAILED`` if the integrator failed for
        another reason.

    Raises:
        ShapeError, InvalidValueError: A bad x0 or target, a parameter out of its
            range (the message names it, its value and the range).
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
    p = _parameters(gamma, theta_max, discrete, step, rtol, atol, n_samples, max_steps, time_budget, tolerance,
                    progress)
    box = task_map.joint_limits if check_limit_mode(limits) != "ignore" else None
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
    status, message = _verdict(run, violation, p.tolerance)
    outside = _outside_region(inverse, run)
    return Trajectory(
        method=inverse.name, theta=run.theta, x=run.x, dx=run.dx, task_error=run.task_error,
        velocity_norm=run.velocity_norm, status=status, message=message, gamma=p.gamma, theta_max=p.theta_max,
        discrete=bool(discrete), singularity=run.singularity, n_evaluations=system.evaluations,
        wall_time=time.monotonic() - begin, outside_region=outside, tolerance=p.tolerance,
        limit_violation=violation,
    )


class _Parameters(NamedTuple):
    """:func:`solve`'s numeric parameters, checked."""

    gamma: float
    theta_max: float
    step: float
    rtol: float
    atol: float
    n_samples: int
    max_steps: int
    time_budget: float
    tolerance: float


def _parameters(gamma: object, theta_max: object, discrete: object, step: object, rtol: object, atol: object,
                n_samples: object, max_steps: object, time_budget: object, tolerance: object,
                progress: object) -> _Parameters:
    """Every numeric parameter of :func:`solve` in its range, or one
    :class:`InvalidValueError` naming the parameter, its value and the range."""
    if not isinstance(discrete, (bool, np.bool_)):
        raise InvalidValueError(f"discrete must be True or False, got {describe(discrete)}")
    if progress is not None and not callable(progress):
        raise InvalidValueError(f"progress must be a callable progress(done, total) or None, got {describe(progress)}")
    p = _Parameters(
        gamma=bounded(gamma, "gamma", 0.0, MAX_GAMMA),
        theta_max=bounded(theta_max, "theta_max", *THETA_MAX_RANGE),
        step=_positive(step, "step"),
        rtol=_rtol(rtol),
        atol=real(atol, "atol", minimum=ATOL_RANGE[0], maximum=ATOL_RANGE[1]),
        n_samples=integer(n_samples, "n_samples", minimum=2, maximum=MAX_N_SAMPLES),
        max_steps=integer(max_steps, "max_steps", minimum=1, maximum=MAX_STEPS_LIMIT),
        time_budget=_positive(time_budget, "time_budget"),
        tolerance=_positive(tolerance, "tolerance"),
    )
    if discrete:
        _check_discrete_step(p)
    return p


def _rtol(rtol: object) -> float:
    """The relative tolerance, in [100 ε, 1)."""
    low, high = RTOL_RANGE
    text = f"rtol must be a finite number in [{low:.3g}, {high:g})"
    try:
        v = real(rtol, "rtol")
    except InvalidValueError:
        raise InvalidValueError(f"{text}, got {describe(rtol)}") from None
    if not low <= v < high:
        raise InvalidValueError(f"{text}, got {v:g}")
    return v


def _check_discrete_step(p: _Parameters) -> None:
    """Δθ of the discrete algorithm: γΔθ < 2 (else the error grows), Δθ ≤ θmax, and
    few enough steps to θmax for ``max_steps``."""
    if not p.gamma * p.step < MAX_DISCRETE_GAIN:
        raise InvalidValueError(
            f"gamma * step must be below {MAX_DISCRETE_GAIN:g} for the discrete algorithm to converge, got "
            f"{p.gamma:g} * {p.step:g} = {p.gamma * p.step:g}"
        )
    if p.step > p.theta_max:
        raise InvalidValueError(f"step must be at most theta_max = {p.theta_max:g}, got {p.step:g}")
    needed = p.theta_max / p.step
    if needed > p.max_steps * (1 + 1e-9):  # inf, for a subnormal step, too
        raise InvalidValueError(
            f"step {p.step:g} is too small: reaching theta_max = {p.theta_max:g} takes {needed:.3g} steps, more than "
            f"max_steps = {p.max_steps}; use step >= theta_max / max_steps = {p.theta_max / p.max_steps:.3g} "
            "or raise max_steps"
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
