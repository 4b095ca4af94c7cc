r"""Cyclic tasks: track a closed task-space path many times and measure the drift.

The users' pain this answers: a redundant arm repeating a closed path with the
pseudo-inverse drifts in its null space, cycle after cycle. An extended Jacobian
is repeatable: every cycle brings the joints back to where they started.
:func:`repeat` tracks a path of period P for N cycles from the same start,

.. math::  \frac{dx}{d\theta} = J^{\#}(x)\Big(\frac{dy_d}{d\theta} - \gamma\,(k(x) - y_d(\theta))\Big),

and reports ‖x(kP) − x_s‖ for k = 1..N, x_s the loop's own start. Paths:
:class:`~extjac.paths.CirclePath`, or any user callable θ ↦ (y_d(θ), dy_d/dθ) through
:class:`~extjac.paths.FunctionPath`.

Honest tracking: the task error is checked at every sample against the tolerance,
each frame's position (m) and orientation (rad) apart; a run that passes it anywhere is
``NOT_TRACKING``, one whose joint limits clamping held a joint is ``CLAMPED``. A loop
that does not start at the tool's pose k(x0) gets an approach first: a straight line
in task coordinates to the loop's first point (:class:`~extjac.paths.ApproachPath`,
its θ-length from :func:`~extjac.paths.approach_duration`); x_s is where it ends.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._validation import as_point, describe, integer
from .errors import InvalidValueError
from .inverses import RightInverse
from .paths import ApproachPath, CirclePath, SelectedPath, TaskPath, approach_duration
from .solver import (
    DEFAULT_GAMMA,
    DEFAULT_MAX_STEPS,
    DEFAULT_TIME_BUDGET,
    DEFAULT_TOLERANCE,
    MAX_N_SAMPLES,
    THETA_MAX_RANGE,
    SolveOptions,
    Trajectory,
    solve,
)
from .solver.options import check_setting
from .solver.system import check_operands
from .solver.tracking_checks import frame_errors, tracking_check
from .status import Status, TrackingCheck
from .task_maps import FrameTaskMap, TaskMap

__all__ = ["MAX_CYCLES", "Approach", "ApproachRun", "RepeatOptions", "RepeatResult", "circle", "plan_approach",
           "repeat"]

#: The most cycles of one run.
MAX_CYCLES = 10_000


@dataclass(frozen=True)
class RepeatOptions:
    """How :func:`repeat` tracks its loops; every field is checked when the options are
    made, as :class:`~extjac.solver.SolveOptions` checks the field of the same name.

    Attributes:
        samples_per_cycle: Trajectory samples per cycle (cycle ends are samples),
            1 to ``MAX_N_SAMPLES - 1`` (``samples_per_cycle × cycles`` below the
            solver's sample limit, checked by :func:`repeat`).
        gamma: Gain of the error feedback, in (0, :data:`~extjac.solver.MAX_GAMMA`].
        max_steps: Largest number of integrator steps over all cycles.
        time_budget: Wall-clock budget in seconds (> 0), for the whole run.
        tolerance: Task error (m for the positions, rad for the angles) the tracking
            must stay within at every sample (> 0); a loop whose first point is
            further than that from the tool's pose gets an approach.
        limits: ``"report"`` (a motion that leaves the joint limits is
            ``OUTSIDE_LIMITS``), ``"clamp"`` (a motion clamping changed is
            ``CLAMPED``) or ``"ignore"``, as for :class:`~extjac.solver.SolveOptions`.
        approach: Whether a loop that does not start at the tool's pose gets an
            approach (True), or is refused (False: an :class:`InvalidValueError`).

    Raises:
        InvalidValueError: A field out of its range (the message names it, its value
            and the range).
    """

    samples_per_cycle: int = 100
    gamma: float = DEFAULT_GAMMA
    max_steps: int = DEFAULT_MAX_STEPS
    time_budget: float = DEFAULT_TIME_BUDGET
    tolerance: float = DEFAULT_TOLERANCE
    limits: str = "report"
    approach: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "samples_per_cycle", integer(self.samples_per_cycle, "samples_per_cycle", minimum=1,
                                                              maximum=MAX_N_SAMPLES - 1))
        for name in ("gamma", "max_steps", "time_budget", "tolerance", "limits"):
            object.__setattr__(self, name, check_setting(name, getattr(self, name)))
        if not isinstance(self.approach, (bool, np.bool_)):
            raise InvalidValueError(f"approach must be True or False, got {describe(self.approach)}")
        object.__setattr__(self, "approach", bool(self.approach))


_DEFAULT_OPTIONS = RepeatOptions()


@dataclass(frozen=True, eq=False)
class Approach:
    """The approach a loop gets when it does not start at the tool's pose.

    Attributes:
        path: The straight line from k(x0) to the loop's first point y_d(0).
        length: The largest distance (m) a frame's position travels.
        angle: The largest distance (rad) a frame's chart angles travel.
        duration: Its θ-length T (:func:`~extjac.paths.approach_duration`: the
            tool's speed and the angles' rate bounded).
        tolerance: The task error the loop's start was compared with.
    """

    path: ApproachPath
    length: float
    angle: float
    duration: float
    tolerance: float

    def __str__(self) -> str:
        return (f"an approach of {self.length:.3g} m and {self.angle:.3g} rad (theta-length {self.duration:.4g}) "
                "from the tool's pose to the loop's first point")

    def refusal(self, option: str, note: str = "") -> str:
        """One line: the loop starts off the tool's pose, and ``option`` (the caller's
        name for what runs no approach) leaves the approach out; ``note`` follows the
        advice to leave ``option`` out."""
        return (f"the loop starts {self.length:.3g} m and {self.angle:.3g} rad from the tool's pose at x0, beyond the "
                f"tolerance {self.tolerance:g}, and {option} runs no approach to it: leave {option} out{note}, or "
                "start the loop at the tool's pose")

    def to_dict(self) -> dict[str, Any]:
        """The plan, JSON-ready."""
        return {"length": self.length, "angle": self.angle, "duration": self.duration,
                "start": self.path.start.tolist(), "end": self.path.end.tolist()}


def plan_approach(task_map: TaskMap, x0: ArrayLike, path: TaskPath, tolerance: float) -> Approach | None:
    """The approach from the tool's pose k(x0) to the loop's first point y_d(0), or None
    when the loop starts there: every frame's position within ``tolerance`` (m) and
    its chart angles within ``tolerance`` (rad).

    Raises:
        ShapeError, InvalidValueError: A bad x0, a path of another dimension, or a
            tolerance that is not a positive number.
        ChartError: The chart is singular at x0 (measured from the loop's first point).
    """
    check_operands(task_map)
    x = as_point(x0, task_map.n, "x0")
    tol = float(check_setting("tolerance", tolerance))  # type: ignore[arg-type]
    first = np.asarray(path(0.0)[0], dtype=float)
    if first.shape != (task_map.m,):
        raise InvalidValueError(f"the path has dimension {first.size}, the task has {task_map.m}")
    tool = task_map.value(x, reference=first)  # the angles on the branch nearest the loop's
    position, orientation = (float(e[0]) for e in frame_errors(task_map, (tool - first)[None]))
    if position <= tol and orientation <= tol:
        return None
    duration = approach_duration(position, orientation)
    return Approach(ApproachPath(tool, first, duration), position, orientation, duration, tol)


@dataclass(frozen=True, eq=False)
class ApproachRun:
    """The approach as run before the loops.

    Attributes:
        plan: What was planned.
        trajectory: Its motion, from x0 to the loops' start.
        tracking: Its task error at every sample against the tolerance.
        status: ``COMPLETED``, or why not (then the loops do not run).
        message: How it ended.
    """

    plan: Approach
    trajectory: Trajectory
    tracking: TrackingCheck
    status: Status
    message: str

    def to_dict(self) -> dict[str, Any]:
        """The plan and the run, JSON-ready."""
        return {**self.plan.to_dict(), "status": self.status.value, "message": self.message,
                "tracking": self.tracking.to_dict(), "velocity_norm": self.trajectory.velocity_norm,
                "x_end": self.trajectory.x_final.tolist()}


@dataclass(frozen=True, eq=False)
class RepeatResult:
    """The outcome of a cyclic task.

    Attributes:
        method: Name of the right inverse.
        period: θ-length of one cycle.
        drift: ‖x(kP) − x_s‖ (rad) after each completed cycle k = 1..N, shape (N,),
            x_s the loops' start (x0, or the end of the approach).
        trajectory: The loops' motion (the approach's, if it failed and no loop ran).
        velocity_norm: ∫ ‖dx/dθ‖² dθ over all cycles.
        max_tracking_error: Largest ‖k(x) − y_d‖ along the motion.
        status: ``COMPLETED``, or why not: the solver's status, ``CLAMPED`` (clamping
            held a joint at a limit), ``NOT_TRACKING`` (the task error passed the
            tolerance at a sample), or the approach's if it failed.
        cycle_ends: x (rad) after each completed cycle, shape (N, n).
        message: How it ended, in words.
        tracking: The task error at every sample of the loops against the tolerance.
        approach: The approach run before the loops, or None (the loop starts at the tool's pose).
        start: x_s, where the loops start (rad), shape (n,).
    """

    method: str
    period: float
    drift: np.ndarray
    trajectory: Trajectory
    velocity_norm: float
    max_tracking_error: float
    status: Status
    cycle_ends: np.ndarray
    message: str
    tracking: TrackingCheck
    approach: ApproachRun | None
    start: np.ndarray

    @property
    def largest_drift(self) -> float:
        """The largest ‖x(kP) − x_s‖ (rad) after a cycle; 0 before any cycle completed."""
        return float(max(self.drift, default=0.0))

    @property
    def drift_per_cycle(self) -> np.ndarray:
        """Increase of the distance from the start in each cycle (first: the first distance)."""
        return np.diff(np.concatenate([[0.0], self.drift]))

    def to_dict(self) -> dict[str, Any]:
        """The numbers, JSON-ready."""
        return {
            "method": self.method,
            "period": self.period,
            "cycles": int(self.drift.size),
            "drift": self.drift.tolist(),
            "velocity_norm": self.velocity_norm,
            "velocity_norm_per_cycle": self.velocity_norm / max(1, self.drift.size),
            "max_tracking_error": self.max_tracking_error,
            "tracking": self.tracking.to_dict(),
            "status": self.status.value,
            "message": self.message,
            "approach": None if self.approach is None else self.approach.to_dict(),
            "x_loop_start": self.start.tolist(),
            "x_cycle_ends": self.cycle_ends.tolist(),
            "x_final": self.trajectory.x_final.tolist(),
            "limit_violation": (None if self.trajectory.limit_violation is None
                                else self.trajectory.limit_violation.to_dict()),
            "clamp": None if self.trajectory.clamp is None else self.trajectory.clamp.to_dict(),
        }


def circle(
    task_map: TaskMap, x0: ArrayLike, radius: float, period: float = 10.0, normal: ArrayLike = (0, 0, 1)
) -> CirclePath | SelectedPath:
    """A circle of the tool position through k(x0), orientation held (see CirclePath).

    Raises:
        ShapeError, InvalidValueError: A bad x0 (one point of n finite values), radius,
            period or normal.
    """
    check_operands(task_map)
    x = as_point(x0, task_map.n, "x0")
    if isinstance(task_map, FrameTaskMap) and task_map.partial:
        whole = CirclePath(task_map.whole.value(x), radius=radius, period=period, normal=normal)
        return SelectedPath(whole, task_map.selection.rows)
    return CirclePath(task_map.value(x), radius=radius, period=period, normal=normal)


def repeat(
    task_map: TaskMap,
    inverse: RightInverse,
    x0: ArrayLike,
    path: TaskPath,
    cycles: int = 5,
    options: RepeatOptions | None = None,
    *,
    progress: Callable[[int, int], None] | None = None,
    started: float | None = None,
) -> RepeatResult:
    """Track a closed path ``cycles`` times and measure the joint drift.

    A loop that does not start at the tool's pose k(x0) (a frame's position or angles
    further than ``options.tolerance`` from y_d(0)) first gets an approach
    (:func:`plan_approach`), run with the same inverse and settings; the loops then
    start where it ends, and the drift is measured from there.

    Args:
        task_map: The task.
        inverse: The right inverse (PseudoInverse, ExtendedJacobian(h), ...).
        x0: Start configuration (rad), one point.
        path: A closed :class:`~extjac.paths.TaskPath` with a ``period``.
        cycles: Number of cycles, 1 to :data:`MAX_CYCLES`; ``period × cycles`` is the
            run's θmax (at most that of :func:`~extjac.solver.solve`).
        options: How the loops are tracked (:class:`RepeatOptions`: samples per cycle,
            γ, the step and time limits, the task tolerance, what to do with the
            joint limits, the approach); default ``RepeatOptions()``.
        progress: Called as ``progress(done, 100)`` with the percentage of the cycles done.
        started: The :func:`time.monotonic` instant the time budget counts from
            (default: this call), for the approach and the loops together.

    Returns:
        The :class:`RepeatResult`. Its status is ``COMPLETED`` only when the loops ran
        to the end inside the limits, clamping (if asked) never held a joint, and the
        task error was within the tolerance at every sample (the approach's too).

    Raises:
        InvalidValueError: Not a closed path, a bad count or options, a run longer
            than the solver allows (as for :func:`~extjac.solver.solve`), or a loop
            off the tool's pose with ``options.approach`` False.
        ShapeError: x0 is not one point of n values.
    """
    check_operands(task_map, inverse)
    period, cycles, options = _checked(path, cycles, options)
    begin = time.monotonic() if started is None else started
    x0 = as_point(x0, task_map.n, "x0")
    plan = plan_approach(task_map, x0, path, options.tolerance)
    if plan is not None and not options.approach:
        raise InvalidValueError(plan.refusal("approach=False"))
    lead = None if plan is None else _run_approach(task_map, inverse, x0, plan, options, begin, period)
    if lead is not None and lead.status is not Status.COMPLETED:
        return RepeatResult(inverse.name, period, np.zeros(0), lead.trajectory, lead.trajectory.velocity_norm,
                            float(lead.trajectory.error_norm.max()), lead.status, np.zeros((0, x0.size)),
                            f"the approach to the loop's start: {lead.message}", lead.tracking, lead, x0)
    x_start = x0 if lead is None else lead.trajectory.x_final
    per_cycle = options.samples_per_cycle
    run = SolveOptions(gamma=options.gamma, theta_max=period * cycles, n_samples=per_cycle * cycles + 1,
                       max_steps=options.max_steps, time_budget=options.time_budget, tolerance=options.tolerance,
                       limits=options.limits)
    traj = solve(task_map, inverse, x_start, path, run, progress=progress, started=begin)
    tracking = tracking_check(task_map, traj.theta, traj.task_error, options.tolerance)
    status, message = _honest(traj, tracking)
    done = int(np.floor(traj.theta[-1] / period + 1e-9))
    idx = [int(np.argmin(np.abs(traj.theta - period * k))) for k in range(1, done + 1)]
    ends = traj.x[idx].reshape(len(idx), x0.shape[0])
    return RepeatResult(
        method=inverse.name, period=float(period), drift=np.linalg.norm(ends - x_start, axis=1), trajectory=traj,
        velocity_norm=traj.velocity_norm, max_tracking_error=float(traj.error_norm.max()), status=status,
        cycle_ends=ends, message=message, tracking=tracking, approach=lead, start=x_start,
    )


def _checked(path: object, cycles: object, options: object) -> tuple[float, int, RepeatOptions]:
    """The path's period, the number of cycles and the options, checked together."""
    if not isinstance(path, TaskPath):
        raise InvalidValueError(f"path must be a TaskPath (e.g. CirclePath, FunctionPath), got {type(path).__name__}")
    raw = path.period
    if (isinstance(raw, bool) or not isinstance(raw, (int, float, np.integer, np.floating))
            or not (np.isfinite(raw) and raw > 0)):
        raise InvalidValueError(
            "the path has no period: give a closed path (e.g. CirclePath, or FunctionPath(..., period=P))")
    period = float(raw)
    count = integer(cycles, "cycles", minimum=1, maximum=MAX_CYCLES)
    if options is None:
        options = _DEFAULT_OPTIONS
    elif not isinstance(options, RepeatOptions):
        raise InvalidValueError(f"options must be RepeatOptions(...) or None, got {describe(options)}")
    per_cycle = options.samples_per_cycle
    if per_cycle * count + 1 > MAX_N_SAMPLES:
        raise InvalidValueError(f"samples_per_cycle * cycles must be below {MAX_N_SAMPLES}, got "
                                f"{per_cycle} * {count} = {per_cycle * count}")
    if period * count > THETA_MAX_RANGE[1]:
        raise InvalidValueError(f"period * cycles (the run's theta_max) must be at most {THETA_MAX_RANGE[1]:g}, got "
                                f"{period:g} * {count} = {period * count:g}")
    return period, count, options


def _run_approach(task_map: TaskMap, inverse: RightInverse, x0: np.ndarray, plan: Approach, options: RepeatOptions,
                  begin: float, period: float) -> ApproachRun:
    """The approach run with the loops' inverse and settings, sampled as densely as a loop
    (at least 11 samples)."""
    samples = int(min(MAX_N_SAMPLES, max(11, np.ceil(options.samples_per_cycle * plan.duration / period) + 1)))
    run = SolveOptions(gamma=options.gamma, theta_max=plan.duration, n_samples=samples, max_steps=options.max_steps,
                       time_budget=options.time_budget, tolerance=options.tolerance, limits=options.limits)
    traj = solve(task_map, inverse, x0, plan.path, run, started=begin)
    tracking = tracking_check(task_map, traj.theta, traj.task_error, options.tolerance)
    status, message = _honest(traj, tracking)
    return ApproachRun(plan, traj, tracking, status, message)


def _honest(traj: Trajectory, tracking: TrackingCheck) -> tuple[Status, str]:
    """The status of a run along a path: the solver's if it was cut short or ended wrong,
    else ``CLAMPED`` if clamping held a joint, else ``NOT_TRACKING`` if the task error
    passed the tolerance at a sample, else ``COMPLETED``."""
    status, message = traj.status, traj.message
    if status is not Status.COMPLETED:
        notes = [str(r) for r in (traj.clamp, None if tracking.within else tracking) if r is not None]
        return status, "; ".join([message, *notes])
    if traj.clamp is not None:
        return Status.CLAMPED, f"{message}, but {traj.clamp}: the motion is not the design's"
    if not tracking.within:
        return Status.NOT_TRACKING, f"{message}, but {tracking}"
    return Status.COMPLETED, message
