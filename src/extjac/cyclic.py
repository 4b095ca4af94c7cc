r"""Cyclic tasks: track a closed task-space path many times and measure the drift.

The users' pain this answers: a redundant arm repeating a closed path with the
pseudo-inverse drifts in its null space, cycle after cycle. An extended Jacobian
is repeatable: every cycle brings the joints back to where they started.
:func:`repeat` tracks a path of period P for N cycles from the same start,

.. math::  \frac{dx}{d\theta} = J^{\#}(x)\Big(\frac{dy_d}{d\theta} - \gamma\,(k(x) - y_d(\theta))\Big),

and reports ‖x(kP) − x0‖ for k = 1..N. Paths: :class:`~extjac.paths.CirclePath`, or
any user callable θ ↦ (y_d(θ), dy_d/dθ) through :class:`~extjac.paths.FunctionPath`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._validation import as_point, describe, integer
from .errors import InvalidValueError
from .inverses import RightInverse
from .paths import CirclePath, SelectedPath, TaskPath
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
from .status import Status
from .task_maps import FrameTaskMap, TaskMap

__all__ = ["MAX_CYCLES", "RepeatOptions", "RepeatResult", "circle", "repeat"]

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
        tolerance: Task error (m and rad) the tracking must end within (> 0).
        limits: ``"report"`` (a motion that leaves the joint limits is
            ``OUTSIDE_LIMITS``), ``"clamp"`` or ``"ignore"``, as for
            :class:`~extjac.solver.SolveOptions`.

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

    def __post_init__(self) -> None:
        object.__setattr__(self, "samples_per_cycle", integer(self.samples_per_cycle, "samples_per_cycle", minimum=1,
                                                              maximum=MAX_N_SAMPLES - 1))
        for name in ("gamma", "max_steps", "time_budget", "tolerance", "limits"):
            object.__setattr__(self, name, check_setting(name, getattr(self, name)))


_DEFAULT_OPTIONS = RepeatOptions()


@dataclass(frozen=True, eq=False)
class RepeatResult:
    """The outcome of a cyclic task.

    Attributes:
        method: Name of the right inverse.
        period: θ-length of one cycle.
        drift: ‖x(kP) − x0‖ (rad) after each completed cycle k = 1..N, shape (N,).
        trajectory: The whole motion.
        velocity_norm: ∫ ‖dx/dθ‖² dθ over all cycles.
        max_tracking_error: Largest ‖k(x) − y_d‖ along the motion.
        status: The solver's status (``COMPLETED``, or why it stopped or failed).
        cycle_ends: x (rad) after each completed cycle, shape (N, n).
    """

    method: str
    period: float
    drift: np.ndarray
    trajectory: Trajectory
    velocity_norm: float
    max_tracking_error: float
    status: Status
    cycle_ends: np.ndarray

    @property
    def largest_drift(self) -> float:
        """The largest ‖x(kP) − x0‖ (rad) after a cycle; 0 before any cycle completed."""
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
            "status": self.status.value,
            "message": self.trajectory.message,
            "x_cycle_ends": self.cycle_ends.tolist(),
            "x_final": self.trajectory.x_final.tolist(),
            "limit_violation": (None if self.trajectory.limit_violation is None
                                else self.trajectory.limit_violation.to_dict()),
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
    """Track a closed path ``cycles`` times from x0 and measure the joint drift.

    Args:
        task_map: The task.
        inverse: The right inverse (PseudoInverse, ExtendedJacobian(h), ...).
        x0: Start configuration (rad), one point; the path should start at k(x0).
        path: A closed :class:`~extjac.paths.TaskPath` with a ``period``.
        cycles: Number of cycles, 1 to :data:`MAX_CYCLES`; ``period × cycles`` is the
            run's θmax (at most that of :func:`~extjac.solver.solve`).
        options: How the loops are tracked (:class:`RepeatOptions`: samples per cycle,
            γ, the step and time limits, the task tolerance, what to do with the
            joint limits); default ``RepeatOptions()``.
        progress: Called as ``progress(done, 100)`` with the percentage of the cycles done.
        started: The :func:`time.monotonic` instant the time budget counts from
            (default: this call), as for :func:`~extjac.solver.solve`.

    Raises:
        InvalidValueError: Not a closed path, a bad count or options, or a run longer
            than the solver allows (as for :func:`~extjac.solver.solve`).
        ShapeError: x0 is not one point of n values.
    """
    check_operands(task_map, inverse)
    if not isinstance(path, TaskPath):
        raise InvalidValueError(f"path must be a TaskPath (e.g. CirclePath, FunctionPath), got {type(path).__name__}")
    raw = path.period
    if (isinstance(raw, bool) or not isinstance(raw, (int, float, np.integer, np.floating))
            or not (np.isfinite(raw) and raw > 0)):
        raise InvalidValueError(
            "the path has no period: give a closed path (e.g. CirclePath, or FunctionPath(..., period=P))")
    period = float(raw)
    cycles = integer(cycles, "cycles", minimum=1, maximum=MAX_CYCLES)
    if options is None:
        options = _DEFAULT_OPTIONS
    elif not isinstance(options, RepeatOptions):
        raise InvalidValueError(f"options must be RepeatOptions(...) or None, got {describe(options)}")
    per_cycle = options.samples_per_cycle
    if per_cycle * cycles + 1 > MAX_N_SAMPLES:
        raise InvalidValueError(f"samples_per_cycle * cycles must be below {MAX_N_SAMPLES}, got "
                                f"{per_cycle} * {cycles} = {per_cycle * cycles}")
    if period * cycles > THETA_MAX_RANGE[1]:
        raise InvalidValueError(f"period * cycles (the run's theta_max) must be at most {THETA_MAX_RANGE[1]:g}, got "
                                f"{period:g} * {cycles} = {period * cycles:g}")
    x0 = as_point(x0, task_map.n, "x0")
    run = SolveOptions(gamma=options.gamma, theta_max=period * cycles, n_samples=per_cycle * cycles + 1,
                       max_steps=options.max_steps, time_budget=options.time_budget, tolerance=options.tolerance,
                       limits=options.limits)
    traj = solve(task_map, inverse, x0, path, run, progress=progress, started=started)
    done = int(np.floor(traj.theta[-1] / period + 1e-9))
    idx = [int(np.argmin(np.abs(traj.theta - period * k))) for k in range(1, done + 1)]
    ends = traj.x[idx].reshape(len(idx), x0.shape[0])
    drift = np.linalg.norm(ends - x0, axis=1)
    return RepeatResult(
        method=inverse.name,
        period=float(period),
        drift=drift,
        trajectory=traj,
        velocity_norm=traj.velocity_norm,
        max_tracking_error=float(traj.error_norm.max()),
        status=traj.status,
        cycle_ends=ends,
    )
