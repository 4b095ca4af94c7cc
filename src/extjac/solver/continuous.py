r"""The continuous algorithm (Eq. 2), integrated with scipy's DOP853 stepper.

The stepper is driven by hand: after every step the conditioning is checked (and a
crossing of ``cond_max`` located on the step's dense output by bisection), and the
step count and wall-clock budget are enforced, so a solve never hangs. The budget is
also checked at every evaluation of the right-hand side (a step of an expensive
inverse is abandoned when time is up) and while the result is sampled: what is left
to sample then is interpolated between the steps, so the run ends soon after its
deadline with what it computed. The velocity norm ∫ ‖dx/dθ‖² dθ is one more state of
the same ODE, as accurate as x itself.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterator
from typing import Any

import numpy as np

from .._deadline import deadline
from ..errors import ChartError, OutOfTime
from ..paths import TaskPath
from ..status import Singularity, Status
from .core_tracking import tracker
from .pieces import DenseOutput, Pieces, interpolate_rows
from .system import Budget, IKSystem, Run, limit_reached

__all__ = ["FIRST_SAMPLE_BATCH", "SAMPLE_BATCH_RANGE", "SAMPLE_BATCH_SECONDS", "run_continuous"]


#: How long (s) one batch of samples may take at the end of a run, between two looks
#: at the clock, and the fewest and most samples in a batch: the first batch is sized
#: from the measured cost of one right-hand side (at most ``FIRST_SAMPLE_BATCH``
#: samples), the next ones from the measured cost of a sample, so an expensive inverse
#: overshoots the budget by about one sample at most.
SAMPLE_BATCH_SECONDS = 0.05
SAMPLE_BATCH_RANGE = (1, 4096)
FIRST_SAMPLE_BATCH = 8


class _Stop(Exception):
    """Raised from the right-hand side to abandon the current step: the budget ran out
    (``singularity`` None), or the chart is singular at a trial point of the step."""

    def __init__(self, status: Status, singularity: Singularity | None = None):
        super().__init__(str(status))
        self.status, self.singularity = status, singularity


def _margin(system: IKSystem, log_limit: float, theta: float, x: np.ndarray) -> float:
    """log(cond_max) − log(cond): negative past the limit (and at a chart singularity)."""
    try:
        cond = system.condition(theta, x)
    except ChartError:
        return -1.0
    return log_limit - np.log(cond) if np.isfinite(cond) and cond > 0 else -1.0


def _crossing(
    system: IKSystem, log_limit: float, lo: float, hi: float, dense: DenseOutput, n: int
) -> tuple[float, float]:
    """The θ bracket [lo, hi] where the condition number crosses its limit (bisection):
    regular at lo, past the limit at hi, to 1e-12 of θ (or 60 halvings)."""
    for _ in range(60):
        if hi - lo <= 1e-12 * max(1.0, abs(hi)):
            break
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _margin(system, log_limit, mid, dense(mid)[:n]) >= 0 else (lo, mid)
    return lo, hi


def _slope(dense: DenseOutput, t_old: float, theta: float, n: int) -> np.ndarray:
    """dx/dθ at the end θ of a step, by a difference on its dense output."""
    h = 1e-6 * (theta - t_old)
    if not h > 0:
        return np.asarray(dense(theta))[:n] * 0.0
    return (np.asarray(dense(theta))[:n] - np.asarray(dense(theta - h))[:n]) / h


def run_continuous(
    system: IKSystem,
    x0: np.ndarray,
    theta_max: float,
    rtol: float,
    atol: float,
    n_samples: int,
    budget: Budget,
) -> Run:
    """Integrate Eq. 2 from x0 over [0, θmax] and sample the solution ``n_samples`` times,
    stopping (status ``MAX_STEPS`` or ``TIMEOUT``, the steps done kept) when the budget
    is spent."""
    from scipy.integrate import DOP853

    n = x0.shape[0]

    def rhs(theta: float, z: np.ndarray) -> np.ndarray:
        if budget.out_of_time():
            raise _Stop(Status.TIMEOUT)
        x = z[:n]
        try:
            dx = system.velocity(theta, x)[0].dx
        except ChartError:
            s = Singularity("chart", float("inf"), x, system.inverse.cond_max, float(theta))
            raise _Stop(s.status, s) from None
        return np.append(dx, dx @ dx)

    pieces = Pieces(np.append(x0, 0.0))
    began, evaluations = time.monotonic(), system.evaluations
    try:
        with deadline(budget.deadline):  # an expensive inverse gives up there too
            stepper = DOP853(rhs, 0.0, np.append(x0, 0.0), theta_max, rtol=rtol, atol=atol)
            pieces.slopes.append(np.array(stepper.f[:n]))
            status, singularity, failure = _integrate(system, stepper, pieces, budget)
    except _Stop as stop:
        status, singularity, failure = stop.status, stop.singularity, ""
    except OutOfTime:
        status, singularity, failure = Status.TIMEOUT, None, ""
    per_evaluation = (time.monotonic() - began) / max(1, system.evaluations - evaluations)
    system.reached(theta_max)
    if status is Status.FAILED:
        s = system.singularity_at(pieces.knots[-1], pieces.at_end()[:n])
        if not s.condition <= system.inverse.cond_max:
            singularity, status = s, s.status
        else:
            failure += f" (condition number {s.condition:.3g} there, limit {s.limit:.3g})"
    message = _message(status, singularity, pieces.knots[-1], theta_max, budget, failure)
    first = int(np.clip(SAMPLE_BATCH_SECONDS / max(per_evaluation, 1e-9), 1, FIRST_SAMPLE_BATCH))
    return _sampled(system, pieces, n_samples, status, singularity, message, budget, first)


def _integrate(
    system: IKSystem, stepper: Any, pieces: Pieces, budget: Budget
) -> tuple[Status, Singularity | None, str]:
    """Step until θmax, a limit, a failure or a singularity; the accepted steps go into
    ``pieces``. Returns the status, the singularity (if any) and the failure's reason.

    Where the compiled core can (:mod:`~extjac.solver.core_tracking`), it takes the
    steps, and this loop takes only those it hands back (a singularity, a failure)."""
    n = pieces.start.size - 1
    log_limit = float(np.log(system.inverse.cond_max))
    core = tracker(system)
    steps = 0
    stops = breakpoints(system.path, stepper.t_bound)
    stepper.t_bound = next(stops, stepper.t_bound)
    while True:
        if stepper.status != "running":
            bound = next(stops, None)
            if bound is None:
                return Status.COMPLETED, None, ""
            stepper.t_bound, stepper.status = bound, "running"  # on from the break, f and h kept
        limit = limit_reached(steps, budget)
        if limit:
            return limit, None, ""
        if core is not None:  # the core's steps, up to the first one that needs the code below
            steps += core.advance(stepper, pieces, budget.max_steps - steps, budget)
            limit = None if stepper.status != "running" else limit_reached(steps, budget)
            if limit:
                return limit, None, ""
            if stepper.status != "running":
                continue
        t_old = stepper.t
        failure = stepper.step()  # scipy's reason when the step fails, else None
        steps += 1
        if stepper.status == "failed" or not np.all(np.isfinite(stepper.y)):
            return Status.FAILED, None, (failure or "the integration produced non-finite values").rstrip(".")
        dense = stepper.dense_output()
        if not np.all(np.isfinite(dense(0.5 * (t_old + stepper.t)))):
            return Status.FAILED, None, "the integration produced non-finite values inside a step"
        if _margin(system, log_limit, stepper.t, stepper.y[:n]) < 0:
            lo, hi = _crossing(system, log_limit, t_old, stepper.t, dense, n)
            singularity = system.singularity_at(hi, dense(hi)[:n])
            end = lo if singularity.kind == "chart" else hi  # the chart cannot be sampled at hi
            pieces.add(end, dense, _slope(dense, t_old, end, n))
            return singularity.status, singularity, ""
        pieces.add(stepper.t, dense, np.array(stepper.f[:n]))
        system.reached(stepper.t)


def breakpoints(path: TaskPath, theta_max: float) -> Iterator[float]:
    """Where the integration stops and goes on, in order, θmax last: the path's
    :attr:`~extjac.paths.TaskPath.breaks` in (0, θmax) (each period's, for a closed
    path). A step across a point where a derivative of y_d jumps is not of DOP853's
    order, and its error estimate misses that: the steps end there instead."""
    breaks = np.sort(np.asarray(path.breaks, dtype=float))
    period = path.period
    if breaks.size and period is not None:
        for k in itertools.count():
            for b in breaks + k * period:
                if b >= theta_max:
                    yield theta_max
                    return
                if b > 0:
                    yield float(b)
    yield from (float(b) for b in breaks if 0 < b < theta_max)
    yield theta_max


def _sampled(system: IKSystem, pieces: Pieces, n_samples: int, status: Status, singularity: Singularity | None,
             message: str, budget: Budget, first: int) -> Run:
    """The run sampled at ``n_samples`` evenly spaced θ from 0 to where it ended.

    x comes from the steps' dense output; dx/dθ and the task error are evaluated at
    the samples in batches (see :data:`SAMPLE_BATCH_SECONDS`; ``first`` samples in the
    first one) until the deadline, which also abandons a batch under way. Past
    it dx/dθ is interpolated between the steps and the error between its values at the
    steps (forward kinematics alone), and a run that had completed is ``TIMEOUT``: the
    budget ran out while it was sampled. The same interpolation covers samples where
    the chart turns singular between two regular steps.
    """
    n = pieces.start.size - 1
    theta_end = pieces.knots[-1]
    theta = np.linspace(0.0, theta_end, max(2, n_samples)) if theta_end > 0 else np.zeros(1)
    X = pieces.evaluate(theta)[:n].T.copy()
    dX, E = np.empty_like(X), np.empty((theta.size, system.task_map.m))
    core = tracker(system)
    sample = system.sample if core is None else core.sample
    done, batch, gimbal_lock = 0, first, False
    while done < theta.size and not budget.out_of_time():
        part = slice(done, min(theta.size, done + batch))
        began = time.monotonic()
        try:
            with deadline(budget.deadline):
                dX[part], E[part] = sample(theta[part], X[part])
        except ChartError:
            gimbal_lock = True
            break
        except OutOfTime:
            break
        now = time.monotonic()
        per_sample = max((now - began) / (part.stop - done), 1e-9)
        seconds = min(SAMPLE_BATCH_SECONDS, budget.deadline - now)
        batch = int(np.clip(seconds / per_sample, *SAMPLE_BATCH_RANGE))
        done = part.stop
    if done < theta.size:
        dX[done:] = pieces.slopes_at(theta[done:])
        E[done:] = _errors_between_knots(system, pieces, theta[done:], X[done:])
        note = f"dx/dtheta interpolated between the solver's steps after theta = {theta[done]:.6g}"
        if gimbal_lock:
            message = f"{message}; the chart is singular between two steps: {note}"
        elif status is Status.COMPLETED:
            status = Status.TIMEOUT
            message = f"{message}, but the wall-clock budget ran out while the trajectory was sampled: {note}"
        else:
            message = f"{message}; {note}"
    bad = ~np.all(np.isfinite(dX), axis=1)
    if np.any(bad):  # samples where the inverse is singular between two regular steps
        dX[bad] = pieces.slopes_at(theta[bad])
    velocity_norm = float(pieces.evaluate(np.array([theta_end]))[n, 0])
    return Run(theta, X, dX, E, velocity_norm, status, message, singularity, pieces.checkpoints())


def _errors_between_knots(system: IKSystem, pieces: Pieces, theta: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Task errors at the samples θ (x = X) once time is up: exact at no more points than
    the steps that cover them (the forward kinematics there), interpolated in between."""
    n = pieces.start.size - 1
    knots = np.array(pieces.knots)
    first = max(0, int(np.searchsorted(knots, theta[0], side="right")) - 1)
    at = knots[first:]
    if at.size >= theta.size:
        return system.errors(theta, X)
    return interpolate_rows(theta, at, system.errors(at, pieces.evaluate(at)[:n].T))


def _message(status: Status, singularity: Singularity | None, theta_end: float, theta_max: float, budget: Budget,
             failure: str) -> str:
    if status is Status.COMPLETED:
        return f"reached theta = {theta_max:g}"
    if singularity is not None:
        s = singularity
        return (
            f"stopped at theta = {s.theta:.6g}: {s.kind} singularity at x = {np.round(s.x, 6).tolist()} "
            f"(condition number {s.condition:.3g}, limit {s.limit:.3g})"
        )
    if status is Status.MAX_STEPS:
        return f"stopped at theta = {theta_end:.6g} after the maximum of {budget.max_steps} steps"
    if status is Status.TIMEOUT:
        return f"stopped at theta = {theta_end:.6g}: the wall-clock budget of {budget.seconds:g} s ran out"
    return f"integration failed at theta = {theta_end:.6g}: {failure}"
