r"""The continuous algorithm (Eq. 2), integrated with scipy's DOP853 stepper.

The stepper is driven by hand: after every step the conditioning is checked (and a
crossing of ``cond_max`` located on the step's dense output by bisection), and the
step count and wall-clock budget are enforced, so a solve never hangs. The velocity
norm ∫ ‖dx/dθ‖² dθ is one more state of the same ODE, as accurate as x itself.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import ChartError
from ..status import Singularity, Status
from .system import IKSystem, Run, limit_reached

__all__ = ["run_continuous"]

DenseOutput = Callable[[np.ndarray | float], np.ndarray]


@dataclass
class _Pieces:
    """The dense outputs of the accepted steps, and the θ where each one starts."""

    start: np.ndarray
    knots: list[float] = field(default_factory=lambda: [0.0])
    dense: list[DenseOutput] = field(default_factory=list)

    def add(self, theta_end: float, piece: DenseOutput) -> None:
        self.knots.append(theta_end)
        self.dense.append(piece)

    def at_end(self) -> np.ndarray:
        """The state (x, velocity norm) at the last knot."""
        return self.dense[-1](self.knots[-1]) if self.dense else self.start

    def checkpoints(self, per_step: int = 8) -> tuple[np.ndarray, np.ndarray]:
        """θ and x at every step's ends and ``per_step`` − 1 points inside each step:
        where a motion that leaves the joint limits and comes back is caught."""
        n = self.start.size - 1
        if not self.dense:
            return np.zeros(1), self.start[None, :n]
        knots = np.array(self.knots)
        inner = knots[:-1, None] + np.diff(knots)[:, None] * (np.arange(per_step) / per_step)[None, :]
        theta = np.append(inner.ravel(), knots[-1])
        return theta, self.evaluate(theta)[:n].T

    def evaluate(self, theta: np.ndarray) -> np.ndarray:
        """The state at each θ, shape (n + 1, K)."""
        if not self.dense:
            return np.repeat(self.start[:, None], np.size(theta), axis=1)
        knots = np.array(self.knots)
        idx = np.clip(np.searchsorted(knots, theta, side="right") - 1, 0, len(self.dense) - 1)
        out = np.empty((self.start.size, np.size(theta)))
        for k in np.unique(idx):
            mask = idx == k
            out[:, mask] = self.dense[k](theta[mask])
        return out


def _margin(system: IKSystem, log_limit: float, theta: float, x: np.ndarray) -> float:
    """log(cond_max) − log(cond): negative past the limit (and at a chart singularity)."""
    try:
        cond = system.condition(theta, x)
    except ChartError:
        return -1.0
    return log_limit - np.log(cond) if np.isfinite(cond) and cond > 0 else -1.0


def _crossing(system: IKSystem, log_limit: float, lo: float, hi: float, dense: DenseOutput, n: int) -> float:
    """The θ in [lo, hi] where the condition number crosses its limit (bisection)."""
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _margin(system, log_limit, mid, dense(mid)[:n]) >= 0 else (lo, mid)
    return hi


def run_continuous(
    system: IKSystem,
    x0: np.ndarray,
    theta_max: float,
    rtol: float,
    atol: float,
    n_samples: int,
    max_steps: int,
    time_budget: float,
) -> Run:
    """Integrate Eq. 2 from x0 over [0, θmax] and sample the solution ``n_samples`` times."""
    from scipy.integrate import DOP853

    n = x0.shape[0]
    log_limit = float(np.log(system.inverse.cond_max))

    def rhs(theta: float, z: np.ndarray) -> np.ndarray:
        dx = system.velocity(theta, z[:n])[0].dx
        return np.append(dx, dx @ dx)

    started = time.perf_counter()
    stepper = DOP853(rhs, 0.0, np.append(x0, 0.0), theta_max, rtol=rtol, atol=atol)
    pieces = _Pieces(np.append(x0, 0.0))
    status, singularity, failure = Status.COMPLETED, None, ""
    steps = 0
    while stepper.status == "running":
        limit = limit_reached(steps, started, max_steps, time_budget)
        if limit:
            status = limit
            break
        t_old = stepper.t
        stepper.step()
        steps += 1
        if stepper.status == "failed" or not np.all(np.isfinite(stepper.y)):
            status, failure = Status.FAILED, stepper.message or "the integration produced non-finite values"
            break
        dense = stepper.dense_output()
        if _margin(system, log_limit, stepper.t, stepper.y[:n]) < 0:
            hi = _crossing(system, log_limit, t_old, stepper.t, dense, n)
            pieces.add(hi, dense)
            singularity = system.singularity_at(hi, dense(hi)[:n])
            status = singularity.status
            break
        pieces.add(stepper.t, dense)
        system.reached(stepper.t)
    system.reached(theta_max)
    if status is Status.FAILED:
        s = system.singularity_at(pieces.knots[-1], pieces.at_end()[:n])
        if not s.condition <= system.inverse.cond_max:
            singularity, status = s, s.status
    return _sampled(system, pieces, n_samples, status, singularity, _message(
        status, singularity, pieces.knots[-1], theta_max, max_steps, time_budget, failure))


def _sampled(system: IKSystem, pieces: _Pieces, n_samples: int, status: Status, singularity: Singularity | None,
             message: str) -> Run:
    """The run sampled at ``n_samples`` evenly spaced θ from 0 to where it ended."""
    n = pieces.start.size - 1
    theta_end = pieces.knots[-1]
    theta = np.linspace(0.0, theta_end, max(2, n_samples)) if theta_end > 0 else np.zeros(1)
    X = pieces.evaluate(theta)[:n].T.copy()
    dX, E = system.sample(theta, X)
    velocity_norm = float(pieces.evaluate(np.array([theta_end]))[n, 0])
    return Run(theta, X, dX, E, velocity_norm, status, message, singularity, pieces.checkpoints())


def _message(status: Status, singularity: Singularity | None, theta_end: float, theta_max: float, max_steps: int,
             time_budget: float, failure: str) -> str:
    if status is Status.COMPLETED:
        return f"reached theta = {theta_max:g}"
    if singularity is not None:
        s = singularity
        return (
            f"stopped at theta = {s.theta:.6g}: {s.kind} singularity at x = {np.round(s.x, 6).tolist()} "
            f"(condition number {s.condition:.3g}, limit {s.limit:.3g})"
        )
    if status is Status.MAX_STEPS:
        return f"stopped at theta = {theta_end:.6g} after the maximum of {max_steps} steps"
    if status is Status.TIMEOUT:
        return f"stopped at theta = {theta_end:.6g}: the wall-clock budget of {time_budget:g} s ran out"
    return f"integration failed at theta = {theta_end:.6g}: {failure}"
