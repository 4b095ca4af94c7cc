r"""A closed path tracked by the controller at its rate, loop after loop: the drift
after each loop, the tracking errors, the motion, the step times and how it ended.

Drift is ‖x(k·T) − x(0)‖ at the end of loop k, sampled at the tick that ends it, so a
controller that lags one tick behind its target shows the lag as drift. The velocity
norm Σ‖Δx‖²/Δt is the discrete ∫‖ẋ‖² dt of the ODE's runs.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ChartError, InvalidValueError, OutOfTime, SingularityError, TrackingError
from ..paths import TaskPath
from ..solver.limit_checks import first_violation
from ..status import LimitViolation, Singularity, Status
from .controller import Controller
from .limits import SpeedViolation, position_message, speed_violation
from .tick import Tick
from .time_scaling import TimeLaw, scale_loop

__all__ = ["MAX_TICKS", "LoopResult", "loop_times", "run_loop"]

#: The most ticks one run keeps (its joint path alone is MAX_TICKS × n × 8 bytes).
MAX_TICKS = 2_000_000


@dataclass(frozen=True)
class LoopResult:
    """What :func:`run_loop` measured.

    Attributes:
        method: The design's name.
        rate: Control rate (Hz).
        drift: ‖x(kT) − x(0)‖ (rad) after each completed loop, shape (loops,).
        x: The configuration at every tick, the start first (rad), shape (K+1, n).
        time: The time of every tick (s), shape (K+1,).
        velocity_norm: Σ‖Δx‖²/Δt over the run (rad²/s).
        max_position_error: Largest ‖p − p_d‖ at a tick (m).
        max_orientation_error: Largest chart-angle error at a tick (rad).
        step_us: Time of each step call (µs), shape (K,).
        loop_durations: Each loop's duration after any time scaling (s).
        status: ``completed``, or why not.
        message: One line on how it ended.
        speed: The worst velocity-limit excess, or None.
        position: The worst position-limit excess, or None.
        singularity: Where the run met a singularity, or None.
    """

    method: str
    rate: float
    drift: np.ndarray
    x: np.ndarray
    time: np.ndarray
    velocity_norm: float
    max_position_error: float
    max_orientation_error: float
    step_us: np.ndarray
    loop_durations: tuple[float, ...]
    status: Status
    message: str
    speed: SpeedViolation | None = None
    position: LimitViolation | None = None
    singularity: Singularity | None = None

    @property
    def median_step_us(self) -> float:
        """The median step time (µs)."""
        return float(np.median(self.step_us)) if self.step_us.size else float("nan")

    @property
    def p999_step_us(self) -> float:
        """The 99.9th percentile of the step time (µs)."""
        return float(np.percentile(self.step_us, 99.9)) if self.step_us.size else float("nan")

    def to_dict(self) -> dict[str, Any]:
        """The numbers, JSON-ready."""
        return {
            "method": self.method, "rate": self.rate, "cycles": int(self.drift.size), "drift": self.drift.tolist(),
            "velocity_norm": self.velocity_norm, "max_position_error": self.max_position_error,
            "max_orientation_error": self.max_orientation_error,
            "median_step_us": self.median_step_us if self.step_us.size else None,
            "p999_step_us": self.p999_step_us if self.step_us.size else None,
            "loop_durations": list(self.loop_durations), "duration": float(sum(self.loop_durations)),
            "status": self.status.value, "message": self.message,
            "velocity_violation": None if self.speed is None else self.speed.to_dict(),
            "limit_violation": None if self.position is None else self.position.to_dict(),
            "singularity": None if self.singularity is None else self.singularity.to_dict(),
            "x_final": self.x[-1].tolist(),
        }


def loop_times(controller: Controller, path: TaskPath, cycles: int) -> list[TimeLaw]:
    """Each loop's time law: nominal (1 path unit a second), or slowed down where a joint
    would exceed its velocity limit (the controller's ``limits`` option ``"scale"``),
    from a dry run of the loops at nominal timing (the controller's state is restored)."""
    rate = controller.options.rate
    if path.period is None:
        raise InvalidValueError("a controller's loop needs a closed path with a period (its seconds a loop)")
    period = float(path.period)
    ticks = round(period * rate)
    if ticks < 3 or ticks * cycles > MAX_TICKS:
        raise InvalidValueError(f"a loop of {period:g} s at {rate:g} Hz is {period * rate:.6g} ticks, {cycles} loops "
                                f"{period * rate * cycles:.6g}: a loop needs at least 3 ticks, a run at most "
                                f"{MAX_TICKS:g}; change the period, the rate or the number of loops")
    thetas = np.arange(ticks + 1) * (period / ticks)
    nominal = TimeLaw(thetas[1:], ticks / rate, 1.0)
    if controller.options.limits != "scale":
        return [nominal] * cycles
    saved = controller.state
    targets = path.sample(np.tile(thetas[1:], cycles))[0]
    dry = controller.run(targets)
    controller.restore(saved)
    robot = controller.task_map.robot
    V = robot.joint_limits.displacements(np.vstack((saved.x[None], dry.x)))
    laws = []
    for k in range(cycles):
        part = V[k * ticks: (k + 1) * ticks + 1]
        laws.append(scale_loop(thetas, part, robot.velocity_limits, rate) if part.shape[0] == ticks + 1 else nominal)
    return laws


def run_loop(controller: Controller, path: TaskPath, cycles: int, deadline: float = float("inf")) -> LoopResult:
    """Track the closed ``path`` (its θ in seconds, one loop a period) ``cycles`` times
    from the controller's state, one :meth:`~Controller.step` a tick, each call timed;
    past ``deadline`` (a :func:`time.monotonic` instant) the run ends with ``timeout``.

    Raises:
        InvalidValueError: A path without a period, a loop shorter than 3 ticks, or a run
            longer than :data:`MAX_TICKS`.
    """
    rate = controller.options.rate
    laws = loop_times(controller, path, cycles)
    x0 = controller.state.x
    X, times, steps, position, orientation = [x0], [0.0], [], [], []
    drift: list[float] = []
    error: Exception | None = None
    t = 0.0
    for law in laws:
        targets = path.sample(law.theta)[0]
        for i, y in enumerate(targets):
            if i % 256 == 0 and time.monotonic() > deadline:
                error = OutOfTime(f"the time budget ran out at t = {t:.6g} s")
                break
            start = time.perf_counter_ns()
            try:
                controller.step(y)
            except (SingularityError, ChartError, TrackingError) as exc:
                error = exc
                break
            steps.append((time.perf_counter_ns() - start) * 1e-3)
            tick = controller.last_tick()
            X.append(tick.x)
            t += 1.0 / rate
            times.append(t)
            p_err, o_err = _errors(controller, tick, y)
            position.append(p_err)
            orientation.append(o_err)
        if error is not None:
            break
        drift.append(float(np.linalg.norm(X[-1] - x0)))
    return _result(controller, np.array(X), np.array(times), np.array(steps), np.array(drift),
                   (np.array(position), np.array(orientation)), laws, error)


def _errors(controller: Controller, tick: Tick, y: np.ndarray) -> tuple[float, float]:
    """The tick's position and orientation errors to the path's target: the tick's own,
    except where the velocity QP may have aimed it at a point behind the target."""
    if controller.options.limits != "qp":
        return tick.position_error, tick.orientation_error
    e = controller.task_map.error(tick.x, y)
    p = controller.task_map.position_rows
    return float(np.linalg.norm(e[:p])), float(np.linalg.norm(e[p:]))


def _result(controller: Controller, X: np.ndarray, times: np.ndarray, steps: np.ndarray, drift: np.ndarray,
            errors: tuple[np.ndarray, np.ndarray], laws: list[TimeLaw], error: Exception | None) -> LoopResult:
    """The result of a run from what it recorded: limits checked on the whole joint path,
    the status from the error that ended it (if any), the limits, or the QP's lag."""
    rate, robot = controller.options.rate, controller.task_map.robot
    limits = robot.joint_limits
    V = limits.displacements(X)
    names = limits.names
    checked = controller.options.limits != "ignore"
    speed = speed_violation(V, robot.velocity_limits, rate, names) if checked else None
    position = first_violation(limits, X, times) if checked else None  # its theta: the time (s)
    status, singularity = Status.COMPLETED, None
    message = f"{drift.size} loop{'' if drift.size == 1 else 's'}, {len(X) - 1} ticks at {rate:g} Hz"
    durations = tuple(law.duration for law in laws)
    if any(law.slowdown > 1.0 for law in laws):
        message += f" (slowed down to {max(durations):.4g} s a loop where a joint would exceed its velocity limit)"
    failed = f"stopped at t = {times[-1] + 1.0 / rate:.6g} s: {error}"  # the tick that failed
    if isinstance(error, SingularityError):
        singularity = error.singularity
        status, message = singularity.status, failed
    elif isinstance(error, ChartError):
        status, message = Status.CHART_SINGULARITY, failed
    elif isinstance(error, TrackingError):
        status, message = Status.NOT_CONVERGED, failed
    elif isinstance(error, OutOfTime):
        status, message = Status.TIMEOUT, f"stopped: {error}"
    elif speed is not None or position is not None:
        status = Status.OUTSIDE_LIMITS
        message = "; ".join([str(speed)] if speed is not None else [])
        if position is not None:
            message += ("; " if message else "") + position_message(position)
    elif controller.options.limits == "qp":
        status, message = _behind(controller, errors, len(X) - 1, message)
    dX = np.diff(X, axis=0)
    return LoopResult(
        controller.design.name, rate, drift, X, times, float(np.sum(dX**2) * rate),
        float(np.max(errors[0], initial=0.0)), float(np.max(errors[1], initial=0.0)), steps,
        durations, status, message, speed, position, singularity)


def _behind(controller: Controller, errors: tuple[np.ndarray, np.ndarray], ticks: int, message: str
            ) -> tuple[Status, str]:
    """The status of a run whose velocity QP may have held the arm back: completed if it
    caught up by the end, within the tracking tolerance; how far behind it was at most."""
    tol = controller.options.tracking_tolerance
    worst = float(max(np.max(errors[0], initial=0.0), np.max(errors[1], initial=0.0)))
    if worst <= tol:
        return Status.COMPLETED, message
    held = int(np.sum((errors[0] > tol) | (errors[1] > tol)))
    message += f"; the velocity QP held the arm back at {held} of {ticks} ticks, at most {worst:.3g} behind its target"
    if ticks and max(errors[0][-1], errors[1][-1]) <= tol:
        return Status.COMPLETED, message + ", caught up by the end"
    return Status.NOT_CONVERGED, message + (f", still {max(errors[0][-1], errors[1][-1]):.3g} behind at the end "
                                            "(time scaling, limits 'scale', slows the loop down instead)")
