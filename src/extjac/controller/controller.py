r"""The fixed-rate controller: one frozen object per robot, task, design and rate that
steps a repeatable arm tick by tick.

Each tick solves the design's system F(x) = 0 for the next target by Newton's method
warm-started from the last tick (:mod:`.tick`), to ``tolerance`` in every row: with
an extended Jacobian design the augmenting rows h(x) − h₀ are fed back as the task
rows are, so neither a lag nor round-off accumulates from loop to loop. The compiled
core runs the whole tick (kinematics, Jacobian, chart, h and Dh, the solve) in one
call; without it the numpy reference does (same numbers to round-off).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .. import backend
from .._frozen import Frozen
from .._validation import as_point, as_points
from ..errors import ChartError, InvalidValueError, SingularityError, TrackingError
from ..inverses import ExtendedJacobian, PseudoInverse
from ..task_maps import FrameTaskMap
from .designs import ControllerDesign, Posture, design_kind
from .options import ControllerOptions
from .result import ControllerRun
from .state import ControllerState
from .tick import Tick, design_rows, reference_tick
from .velocity_qp import QP_MARGIN, progress_step

__all__ = ["Controller"]


class Controller(Frozen):
    """A fixed-rate repeatable IK controller.

    Args:
        task_map: The task (robot, frame, chart).
        design: A :class:`~extjac.inverses.PseudoInverse`, an
            :class:`~extjac.inverses.ExtendedJacobian` or a
            :class:`~extjac.controller.Posture` baseline.
        options: Rate, tolerances, limits (default :class:`ControllerOptions`).
        x0: The start configuration (rad), shape (n,) (default: the task's reference).

    Raises:
        InvalidValueError: A design of another kind, or x0 not finite.
        AugmenterError: An extended Jacobian design made for another task.

    Example:
        >>> ctl = Controller(task, ExtendedJacobian(h), ControllerOptions(rate=1000.0), x0)  # doctest: +SKIP
        >>> q = ctl.step(target)  # doctest: +SKIP
    """

    def __init__(self, task_map: FrameTaskMap, design: ControllerDesign, options: ControllerOptions | None = None,
                 x0: ArrayLike | None = None):
        if not isinstance(task_map, FrameTaskMap):
            raise InvalidValueError(f"a controller runs the task of one frame (a FrameTaskMap), "
                                    f"got {type(task_map).__name__}")
        self.kind = design_kind(design)
        if options is not None and options.limits == "qp" and isinstance(design, Posture):
            raise InvalidValueError("limits 'qp' runs the pseudo-inverse and extended Jacobian designs; the posture "
                                    "baseline's pull is not a row to keep: use limits 'scale' or 'report'")
        if isinstance(design, ExtendedJacobian):
            design.check_task(task_map)
        self.task_map, self.design = task_map, design
        self.options = ControllerOptions() if options is None else options
        self._twin = _core_controller(task_map, design, self.options)
        # x, anchor, tick, the last Tick and its TickRows (the reference path)
        self._state: list[Any] = [None, None, 0, None, None]
        # what step calls, chosen once: the twin's own entry where nothing wraps it (a
        # Python frame less on every tick of a user's loop)
        self._step: Callable[[np.ndarray], np.ndarray] = (
            self._limited_step if self.options.limits == "qp"
            else self._twin.step if self._twin is not None else self._reference_step)
        self._freeze()
        self.reset(task_map.reference if x0 is None else x0)

    # ------------------------------------------------------------------ state
    def anchor_of(self, x0: np.ndarray) -> np.ndarray:
        """What the design holds fixed from x0: h(x0), x0 itself (posture) or nothing (pinv)."""
        if isinstance(self.design, ExtendedJacobian):
            return np.array(self.design.augmenter.value(x0), dtype=float).reshape(-1)
        if isinstance(self.design, Posture):
            return x0.copy()
        return np.zeros(0)

    def reset(self, x0: ArrayLike) -> None:
        """Start (again) at x0 (rad, shape (n,)): tick 0, the anchor taken there."""
        x = as_point(x0, self.task_map.n, "x0")
        self.restore(ControllerState(x, self.anchor_of(x), 0))

    @property
    def state(self) -> ControllerState:
        """The state between ticks (a copy): save it to carry on after a restart."""
        if self._twin is not None:
            x, anchor, tick = self._twin.state()
            return ControllerState(x, anchor, int(tick), self.owner)
        x, anchor, tick = self._state[:3]
        return ControllerState(x.copy(), anchor.copy(), tick, self.owner)

    @property
    def owner(self) -> str:
        """What this controller's states belong to: robot/frame/design kind."""
        identity = self.task_map.identity
        return f"{identity.robot}/{identity.frame}/{self.kind}"

    def restore(self, state: ControllerState) -> None:
        """Carry on from a saved state.

        Raises:
            InvalidValueError: The state does not fit this controller (its sizes).
        """
        if not isinstance(state, ControllerState):
            raise InvalidValueError(f"restore takes a ControllerState (e.g. ControllerState.loads(text)), "
                                    f"got {type(state).__name__}")
        if state.owner and state.owner != self.owner:
            raise InvalidValueError(f"the state belongs to {state.owner}; this controller is {self.owner}")
        if type(state.tick) is not int or state.tick < 0:
            raise InvalidValueError(f"the state's tick must be an integer ≥ 0, got {state.tick!r}")
        x = as_point(state.x, self.task_map.n, "state x")
        anchor = np.asarray(state.anchor, dtype=float).reshape(-1)
        size = self.anchor_of(x).size
        if anchor.size != size or not np.all(np.isfinite(anchor)):
            raise InvalidValueError(f"the state's anchor has {anchor.size} values; this {self.kind} controller "
                                    f"holds {size} finite values")
        if self._twin is not None:
            self._twin.reset(x, anchor, int(state.tick))
        self._state[:] = [x.copy(), anchor.copy(), int(state.tick), None, None]

    # ------------------------------------------------------------------ ticks
    def step(self, target: np.ndarray) -> np.ndarray:
        """Advance one tick to ``target`` (the task value, shape (m,)) and return the
        robot's configuration q there (Pinocchio's, shape (nq,)).

        Raises:
            InvalidValueError: A target of the wrong size or not finite.
            SingularityError: The inverted matrix is singular at an iterate.
            ChartError: The orientation chart is singular at an iterate.
            TrackingError: The target cannot be reached within the tracking tolerance.
        """
        return self._step(target)

    def _limited_step(self, target: np.ndarray) -> np.ndarray:
        """:meth:`step` within the velocity limits: the plain tick where it is slow enough
        (and reaches its target), else the velocity QP's share of the way, then Newton to
        that intermediate target. On any failure the state is the last tick's."""
        saved = self.state
        robot = self.task_map.robot
        v_of_x = robot.joint_map.inverse_matrix
        limit = robot.velocity_limits / self.options.rate
        try:
            q = self.step_unlimited(target)
            if np.all(np.abs(v_of_x @ (self.state.x - saved.x)) <= limit * (1 + 1e-9)):
                return q
        except TrackingError:  # too far for one tick: the QP's share of the way may be reachable
            pass
        self.restore(saved)
        y = as_point(target, self.task_map.m, "target")
        try:
            k, A, F = design_rows(self.task_map, self.design, saved.x, y, saved.anchor)
            dx, s = progress_step(A, F, v_of_x, QP_MARGIN * limit)
            if s is None:
                raise TrackingError(saved.tick + 1, float(np.max(np.abs(F))), self.options.tracking_tolerance, 0)
            self.restore(ControllerState(saved.x + dx, saved.anchor, saved.tick))
            return self.step_unlimited(k - s * (k - y))
        except Exception:
            self.restore(saved)
            raise

    def step_unlimited(self, target: np.ndarray) -> np.ndarray:
        """:meth:`step` without the velocity QP, whatever the ``limits`` option."""
        if self._twin is not None:
            return self._twin.step(target)
        return self._reference_step(target)

    def _reference_step(self, target: np.ndarray) -> np.ndarray:
        """:meth:`step_unlimited` on the numpy reference."""
        return self.task_map.robot.q_from_x(self._reference(target).x)

    def tick(self, target: ArrayLike) -> Tick:
        """:meth:`step`, returning what the tick did (x, iterations, residual, errors)."""
        self.step(as_point(target, self.task_map.m, "target"))
        return self.last_tick()

    def _reference(self, target: ArrayLike) -> Tick:
        """One tick of the numpy reference (:func:`~.tick.reference_tick`), checked."""
        y = as_point(target, self.task_map.m, "target")
        x, anchor, count, _, rows = self._state
        self._state[4] = None  # a tick that fails drops the last tick's rows, as the core does
        tick, rows = reference_tick(self.task_map, self.design, x, y, anchor, self.options, rows=rows)
        if not (tick.position_error <= self.options.tracking_tolerance
                and tick.orientation_error <= self.options.tracking_tolerance and np.all(np.isfinite(tick.x))):
            error = max(tick.position_error, tick.orientation_error)
            raise TrackingError(count + 1, error, self.options.tracking_tolerance, tick.iterations)
        self._state[:] = [tick.x.copy(), anchor, count + 1, tick, rows]
        return tick

    def run(self, targets: ArrayLike) -> ControllerRun:
        """Step through ``targets`` (K, m), one tick each, in one call; a tick that fails
        ends the run there (its error in the result, the state at the last good tick)."""
        Y, _ = as_points(targets, self.task_map.m, "targets")
        if self._twin is not None and self.options.limits != "qp":
            X, stats, seconds, error = self._twin.run(Y)
            return _run_of(X, stats, seconds, error)
        ticks: list[Tick] = []
        seconds_list: list[float] = []
        failure: Exception | None = None
        for y in Y:
            start = time.perf_counter()
            try:
                self.step(y)
                ticks.append(self.last_tick())
            except (SingularityError, ChartError, TrackingError) as exc:
                failure = exc
                break
            seconds_list.append(time.perf_counter() - start)
        n = self.task_map.n
        X = np.array([t.x for t in ticks]).reshape(len(ticks), n)
        stats = np.array([t[1:] for t in ticks], dtype=float).reshape(len(ticks), 5)
        return _run_of(X, stats, np.array(seconds_list), failure)

    def last_tick(self) -> Tick:
        """What the last tick did.

        Raises:
            InvalidValueError: No tick was taken since the start or the last restore.
        """
        if self._twin is not None:
            x, iterations, residual, position, orientation, condition = self._twin.last()
            if iterations < 0:
                raise InvalidValueError("no tick was taken since the controller started or was restored")
            return Tick(x, int(iterations), residual, position, orientation, condition)
        last = self._state[3]
        if last is None:
            raise InvalidValueError("no tick was taken since the controller started or was restored")
        return last

    def __repr__(self) -> str:
        return f"Controller({self.task_map!r}, {self.kind}, rate={self.options.rate:g} Hz)"


def _run_of(X: np.ndarray, stats: np.ndarray, seconds: np.ndarray, error: Exception | None) -> ControllerRun:
    """A run from its configurations, its ticks' (iterations, residual, position error,
    orientation error, condition) as the columns of ``stats`` and their times."""
    return ControllerRun(X, stats[:, 0].astype(int), stats[:, 1], stats[:, 2], stats[:, 3], stats[:, 4], seconds,
                         error)


def _core_controller(task_map: FrameTaskMap, design: ControllerDesign, options: ControllerOptions) -> Any | None:
    """The compiled twin (``extjac._core.Controller``), or None: no core, a chart or an
    augmenter the core does not hold, or the Python backend selected when it is made."""
    module = backend.core()
    task = task_map.core_task()
    if module is None or task is None:
        return None
    augmenter = None
    if isinstance(design, ExtendedJacobian):
        augmenter = design.augmenter.core_augmenter()
        if augmenter is None:
            return None
    damping = design.damping if isinstance(design, PseudoInverse) else 0.0
    gain = design.gain if isinstance(design, Posture) else 0.0
    return module.Controller(task, design_kind(design), augmenter, damping, gain, options.tolerance,
                             options.max_iterations, options.tracking_tolerance, options.cond_max)
