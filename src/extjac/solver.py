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
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._validation import as_points
from ._validation import positive as _positive
from .errors import ChartError, ExtjacWarning, InvalidValueError
from .inverses import OneStep, RightInverse
from .paths import ConstantTarget, TaskPath
from .task_maps import TaskMap

__all__ = ["Trajectory", "Singularity", "solve"]


@dataclass(frozen=True)
class Singularity:
    """Where a trajectory stopped at a singularity.

    Attributes:
        theta: The value of θ.
        x: The configuration (rad).
        condition: Condition number of the inverted matrix there.
        kind: ``"kinematic"``, ``"algorithmic"`` or ``"chart"``.
    """

    theta: float
    x: np.ndarray
    condition: float
    kind: str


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
        status: ``"completed"`` (reached θmax), ``"kinematic_singularity"``,
            ``"algorithmic_singularity"``, ``"chart_singularity"``, ``"max_steps"``,
            ``"timeout"`` or ``"failed"``.
        message: A human-readable account of the status.
        gamma: The gain γ.
        theta_max: The requested θmax.
        discrete: Whether the discrete algorithm (Eq. 3) was used.
        singularity: Where it stopped, for the singularity statuses.
        n_evaluations: Number of right-hand-side evaluations (continuous) or steps.
        wall_time: Seconds spent in :func:`solve`.
    """

    method: str
    theta: np.ndarray
    x: np.ndarray
    dx: np.ndarray
    task_error: np.ndarray
    velocity_norm: float
    status: str
    message: str
    gamma: float
    theta_max: float
    discrete: bool = False
    singularity: Singularity | None = None
    n_evaluations: int = 0
    wall_time: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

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

    def summary(self) -> dict[str, Any]:
        """The scalar results, JSON-ready."""
        out = {
            "method": self.method,
            "status": self.status,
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
        if self.singularity is not None:
            s = self.singularity
            out["singularity"] = {"theta": s.theta, "x": s.x.tolist(), "condition": s.condition, "kind": s.kind}
        return out


class _System:
    """The right-hand side, shared by the continuous and discrete algorithms."""

    def __init__(self, task_map: TaskMap, inverse: RightInverse, path: TaskPath, gamma: float):
        self.task_map, self.inverse, self.path, self.gamma = task_map, inverse, path, gamma
        self.evaluations = 0

    def velocity(self, theta: float, x: np.ndarray) -> tuple[OneStep, np.ndarray, np.ndarray]:
        """(the step dx/dθ with its condition, J, task error) at one configuration."""
        self.evaluations += 1
        y, dy = self.path(theta)
        k, J = self.task_map.value_and_jacobian_one(x, y)
        e = k - y
        try:
            step = self.inverse.apply_one(x, J, dy - self.gamma * e)
        except np.linalg.LinAlgError:
            step = OneStep(np.full(x.shape, np.nan), float("inf"), None)
        return step, J, e

    def condition(self, theta: float, x: np.ndarray) -> float:
        y, _ = self.path(theta)
        J = self.task_map.jacobian(x, reference=y)
        return float(self.inverse.condition(x, J))

    def trajectory(self, theta, x, dx, task_error, velocity_norm, status, message, theta_max, discrete,
                   singularity) -> Trajectory:
        """The :class:`Trajectory` of this system's inverse, gain and evaluation count."""
        return Trajectory(
            method=self.inverse.name, theta=theta, x=x, dx=dx, task_error=task_error,
            velocity_norm=velocity_norm, status=status, message=message, gamma=self.gamma,
            theta_max=theta_max, discrete=discrete, singularity=singularity, n_evaluations=self.evaluations,
        )

    def sample(self, theta: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """dx/dθ and task errors at many samples, batched."""
        Y, dY = self.path.sample(theta)
        K, J = self.task_map.value_and_jacobian(X, reference=Y)
        E = K - Y
        return self.inverse.apply(X, J, dY - self.gamma * E), E


def solve(
    task_map: TaskMap,
    inverse: RightInverse,
    x0: ArrayLike,
    target: ArrayLike | TaskPath,
    gamma: float = 1.0,
    theta_max: float = 10.0,
    *,
    discrete: bool = False,
    step: float = 1.0,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    n_samples: int = 1001,
    max_steps: int = 100_000,
    time_budget: float = 600.0,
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

    Returns:
        The :class:`Trajectory`. Its status is ``"completed"``, or
        ``"kinematic_singularity"`` / ``"algorithmic_singularity"`` /
        ``"chart_singularity"`` if the inverse became singular on the way (the
        trajectory ends there), ``"max_steps"`` or ``"timeout"`` when a limit was hit,
        ``"failed"`` if the integrator failed for another reason.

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
    inverse.check_task(task_map)
    robot = getattr(task_map, "robot", None)
    if robot is not None:
        robot.check_limits(x_start, "x0")
    system = _System(task_map, inverse, path, gamma)

    y0, _ = path(0.0)
    J0 = task_map.jacobian(x_start, reference=y0)
    inverse.check(x_start, J0, theta=0.0)

    max_steps = int(_positive(max_steps, "max_steps"))
    time_budget = _positive(time_budget, "time_budget")
    if discrete:
        traj = _solve_discrete(system, x_start, theta_max, _positive(step, "step"), max_steps, time_budget)
    else:
        traj = _solve_continuous(system, x_start, theta_max, rtol, atol, int(n_samples), max_steps, time_budget)
    object.__setattr__(traj, "wall_time", time.perf_counter() - started)
    _warn_outside_region(inverse, traj)
    return traj


def _warn_outside_region(inverse: RightInverse, traj: Trajectory) -> None:
    """Warn once if the motion leaves the region its augmenter was fitted on."""
    region = getattr(getattr(inverse, "augmenter", None), "metadata", {}).get("region")
    if not region:
        return
    lo, hi = np.asarray(region["lower"], float), np.asarray(region["upper"], float)
    if lo.shape != (traj.x.shape[1],):
        return
    below = np.maximum(lo - traj.x, 0.0)
    above = np.maximum(traj.x - hi, 0.0)
    excess = np.maximum(below, above)
    if np.max(excess) <= 1e-9:
        return
    i, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
    side = "below its lower" if below[i, j] > 0 else "above its upper"
    bound = lo[j] if below[i, j] > 0 else hi[j]
    message = (
        f"the motion leaves the region {inverse.name} was fitted on: x{j + 1} = {traj.x[i, j]:.6g} at theta = "
        f"{traj.theta[i]:.4g}, {side} bound {bound:.6g} by {excess[i, j]:.3g} rad; the map is an extrapolation there"
    )
    traj.extra["outside_region"] = {"coordinate": int(j + 1), "by": float(excess[i, j]), "theta": float(traj.theta[i])}
    warnings.warn(message, ExtjacWarning, stacklevel=3)


def _singularity_at(system: _System, theta: float, x: np.ndarray) -> Singularity:
    y, _ = system.path(theta)
    try:
        J = system.task_map.jacobian(x, reference=y)
    except ChartError:
        return Singularity(float(theta), x.copy(), float("inf"), "chart")
    cond = float(system.inverse.condition(x, J))
    return Singularity(float(theta), x.copy(), cond, system.inverse.classify(x, J))


def _limit_reached(steps: int, started: float, max_steps: int, time_budget: float) -> str | None:
    """``"max_steps"`` or ``"timeout"`` once a solve has used up a limit, else None."""
    if steps >= max_steps:
        return "max_steps"
    if time.perf_counter() - started > time_budget:
        return "timeout"
    return None


def _status_of(singularity: Singularity) -> str:
    return f"{singularity.kind}_singularity"


def _solve_continuous(system: _System, x0, theta_max, rtol, atol, n_samples, max_steps, time_budget) -> Trajectory:
    """DOP853 stepped by hand: after every step the conditioning is checked (and a
    crossing of ``cond_max`` located on the step's dense output), and the step count
    and wall-clock budget are enforced, so a solve never hangs."""
    from scipy.integrate import DOP853

    n = x0.shape[0]
    inverse = system.inverse
    log_limit = np.log(inverse.cond_max)

    def rhs(theta, z):
        dx = system.velocity(theta, z[:n])[0].dx
        return np.append(dx, dx @ dx)

    def margin(theta, x):
        """log(cond_max) − log(cond): negative past the limit."""
        try:
            cond = system.condition(theta, x)
        except ChartError:
            return -1.0
        return log_limit - np.log(cond) if np.isfinite(cond) and cond > 0 else -1.0

    started = time.perf_counter()
    stepper = DOP853(rhs, 0.0, np.append(x0, 0.0), theta_max, rtol=rtol, atol=atol)
    knots, pieces = [0.0], []
    status, singularity, message = "completed", None, ""
    steps = 0
    while stepper.status == "running":
        limit = _limit_reached(steps, started, max_steps, time_budget)
        if limit:
            status = limit
            break
        t_old = stepper.t
        stepper.step()
        steps += 1
        if stepper.status == "failed" or not np.all(np.isfinite(stepper.y)):
            status = "failed"
            message = stepper.message or "the integration produced non-finite values"
            break
        dense = stepper.dense_output()
        if margin(stepper.t, stepper.y[:n]) < 0:
            # locate the crossing on this step's dense output (bisection)
            lo, hi = t_old, stepper.t
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if margin(mid, dense(mid)[:n]) >= 0 else (lo, mid)
            knots.append(hi)
            pieces.append(dense)
            singularity = _singularity_at(system, hi, dense(hi)[:n])
            status = _status_of(singularity)
            break
        knots.append(stepper.t)
        pieces.append(dense)
    if status == "failed":
        s = _singularity_at(system, knots[-1], (pieces[-1](knots[-1]) if pieces else np.append(x0, 0.0))[:n])
        if not s.condition <= inverse.cond_max:
            singularity, status = s, _status_of(s)

    theta_end = knots[-1]
    knots_arr = np.array(knots)

    def evaluate(theta):
        if not pieces:
            return np.repeat(np.append(x0, 0.0)[:, None], np.size(theta), axis=1)
        idx = np.clip(np.searchsorted(knots_arr, theta, side="right") - 1, 0, len(pieces) - 1)
        out = np.empty((n + 1, np.size(theta)))
        for k in np.unique(idx):
            mask = idx == k
            out[:, mask] = pieces[k](theta[mask])
        return out

    theta = np.linspace(0.0, theta_end, max(2, n_samples)) if theta_end > 0 else np.zeros(1)
    Z = evaluate(theta)
    X = Z[:n].T.copy()
    dX, E = system.sample(theta, X)
    velocity_norm = float(evaluate(np.array([theta_end]))[n, 0])
    if status == "completed":
        message = f"reached theta = {theta_max:g}"
    elif singularity is not None:
        s = singularity
        message = (
            f"stopped at theta = {s.theta:.6g}: {s.kind} singularity at x = {np.round(s.x, 6).tolist()} "
            f"(condition number {s.condition:.3g}, limit {inverse.cond_max:.3g})"
        )
    elif status == "max_steps":
        message = f"stopped at theta = {theta_end:.6g} after the maximum of {max_steps} steps"
    elif status == "timeout":
        message = f"stopped at theta = {theta_end:.6g}: the wall-clock budget of {time_budget:g} s ran out"
    else:
        message = f"integration failed at theta = {theta_end:.6g}: {message}"
    return system.trajectory(theta, X, dX, E, velocity_norm, status, message, theta_max, False, singularity)


def _solve_discrete(system: _System, x0, theta_max, step, max_steps, time_budget) -> Trajectory:
    started = time.perf_counter()
    n_steps = int(np.ceil(theta_max / step - 1e-12))
    inverse = system.inverse
    xs, dxs, errs, thetas = [x0.copy()], [], [], [0.0]
    x = x0.copy()
    status, singularity = "completed", None
    sign = None
    crossed = False
    for k in range(n_steps):
        limit = _limit_reached(k, started, max_steps, time_budget)
        if limit:
            status = limit
            break
        theta = k * step
        one, J, e = system.velocity(theta, x)
        dx, cond, new_sign = one
        crossed = sign is not None and new_sign is not None and new_sign != sign
        if crossed or not cond <= inverse.cond_max or not np.all(np.isfinite(dx)):
            singularity = Singularity(theta, x.copy(), cond, inverse.classify(x, J))
            status = _status_of(singularity)
            break
        sign = new_sign
        dxs.append(dx)
        errs.append(e)
        x = x + step * dx
        xs.append(x.copy())
        thetas.append((k + 1) * step)
    # velocity and error at the last point
    last, _, e_last = system.velocity(thetas[-1], xs[-1])
    dx_last = last.dx
    dxs.append(dx_last if singularity is None else np.full(x0.shape, np.nan))
    errs.append(e_last)
    dX = np.array(dxs)
    steps = dX[:-1]
    velocity_norm = float(np.sum(steps**2) * step)
    if singularity is None:
        message = (
            f"reached theta = {thetas[-1]:g} in {len(steps)} steps of {step:g}" if status == "completed"
            else f"stopped at theta = {thetas[-1]:g} ({status}) after {len(steps)} steps"
        )
        dX_out = dX
    else:
        s = singularity
        why = (
            f"the determinant of the inverted matrix changed sign in the last step of {step:g}"
            if crossed
            else f"condition number {s.condition:.3g} > {inverse.cond_max:.3g}"
        )
        message = (
            f"stopped at step {len(steps)} (theta = {s.theta:g}): {s.kind} singularity at x = "
            f"{np.round(s.x, 6).tolist()} ({why})"
        )
        dX_out = np.vstack([steps, np.zeros((1, x0.shape[0]))]) if len(steps) else np.zeros((1, x0.shape[0]))
    return system.trajectory(
        np.array(thetas), np.array(xs), dX_out, np.array(errs), velocity_norm, status, message, theta_max, True,
        singularity,
    )
