r"""Many point-to-point IK problems in one call: :func:`regulate_many`.

Each row is one regulation (:func:`extjac.regulation.regulate`: the discrete algorithm
x ← x − γ J#(x)(k(x) − y_d) until the task error is within tolerance), from its own
start toward its own target (or one target for all). With the compiled core the
whole batch runs in C++ without the GIL, on ``threads`` threads; with the Python
backend it is a loop over :func:`~extjac.regulation.regulate`. The answers are the
same either way, row for row.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import backend
from ._validation import as_points, integer
from .errors import BackendError, ShapeError
from .inverses import RightInverse
from .paths import check_task_values
from .regulation import (
    _CORE_STATUS,
    RegulateOptions,
    Regulation,
    RegulationSettings,
    check_regulation_settings,
    core_answer,
    regulate,
)
from .solver.system import check_operands
from .status import LimitViolation, Status
from .task_maps import TaskMap

__all__ = ["MAX_THREADS", "Regulations", "regulate_many"]

#: The most threads a batch may use.
MAX_THREADS = 256


@dataclass(frozen=True, eq=False)
class Regulations:
    """The answers of :func:`regulate_many`, one row per problem.

    Attributes:
        x: The last configurations (rad), shape (N, n).
        status: One :class:`~extjac.status.Status` per problem (only ``CONVERGED`` is a solution).
        iterations: Steps taken, shape (N,).
        position_error: ‖position part of k(x) − y_d‖ (m), shape (N,).
        orientation_error: ‖angle part of k(x) − y_d‖ (rad), shape (N,).
        condition: Condition number at each last step, shape (N,).
        limit_violation: Where each ``OUTSIDE_LIMITS`` answer leaves the limits, else None.
    """

    x: np.ndarray
    status: tuple[Status, ...]
    iterations: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    condition: np.ndarray
    limit_violation: tuple[LimitViolation | None, ...]

    @property
    def success(self) -> np.ndarray:
        """Which problems converged within the limits, shape (N,) bool."""
        return np.array([s is Status.CONVERGED for s in self.status], dtype=bool)

    def __len__(self) -> int:
        return len(self.status)

    def __getitem__(self, i: int) -> Regulation:
        """Problem i as a :class:`~extjac.regulation.Regulation`."""
        return Regulation(self.x[i].copy(), self.status[i], int(self.iterations[i]), float(self.position_error[i]),
                          float(self.orientation_error[i]), float(self.condition[i]), self.limit_violation[i])


def regulate_many(
    task_map: TaskMap,
    inverse: RightInverse,
    x0: ArrayLike,
    targets: ArrayLike,
    options: RegulateOptions | None = None,
    *,
    threads: int = 1,
) -> Regulations:
    """Solve N point-to-point problems: row i from ``x0[i]`` toward ``targets[i]``.

    Args:
        task_map, inverse: As for :func:`~extjac.regulation.regulate`.
        x0: Starts (rad), shape (N, n), or (n,) for one start shared by every target.
        targets: Targets y_d, shape (N, m), or (m,) for one target shared by every start.
        options: As for :func:`~extjac.regulation.regulate`
            (:class:`~extjac.regulation.RegulateOptions`), the same for every row.
        threads: Threads of the compiled core, 1 to :data:`MAX_THREADS` (``0``: one per core);
            the Python backend uses one.

    Returns:
        :class:`Regulations`, one row per problem (N = the larger of the two counts).

    Raises:
        ShapeError: Starts and targets of different counts (other than 1), or of the wrong width.
        InvalidValueError: As :func:`~extjac.regulation.regulate`, and a bad ``threads``.
    """
    check_operands(task_map, inverse)
    X0, _ = as_points(x0, task_map.n, "x0")
    Y, _ = as_points(targets, task_map.m, "targets")
    check_task_values(Y, "targets")
    N = max(X0.shape[0], Y.shape[0])
    if X0.shape[0] not in (1, N) or Y.shape[0] not in (1, N):
        raise ShapeError("targets", f"{X0.shape[0]} rows (one per start) or 1", Y.shape)
    threads = integer(threads, "threads", minimum=0, maximum=MAX_THREADS) or (os.cpu_count() or 1)
    settings = check_regulation_settings(task_map, inverse, options)
    core_task = task_map.core_task()
    core_inverse = None if core_task is None else inverse.core_inverse()
    X0 = np.ascontiguousarray(np.broadcast_to(X0, (N, task_map.n)))
    if core_inverse is None:
        rows = [regulate(task_map, inverse, X0[i], Y[min(i, Y.shape[0] - 1)], options) for i in range(N)]
        return _stacked(rows, task_map.n)
    return _core_batch(task_map, core_task, core_inverse, X0, Y, settings, threads)


def _core_batch(task_map: TaskMap, task: Any, inverse: Any, X0: np.ndarray, Y: np.ndarray,
                settings: RegulationSettings, threads: int) -> Regulations:
    """The batch in the compiled core, each row's answer read as :func:`regulate` reads it."""
    module = backend.core()
    if module is None:  # only if another thread switched the backend between two looks
        raise BackendError("the compiled core was switched off during a batch of regulations")
    box = settings.box
    lower, upper = (None, None) if box is None else (box.v_lower, box.v_upper)
    X, codes, iterations, errors, inside = module.regulate_many(task, inverse, X0, Y, *settings[:4], lower, upper,
                                                                settings.clamp, threads)
    status = [_CORE_STATUS[c] for c in codes.tolist()]
    violations: list[LimitViolation | None] = [None] * X.shape[0]
    # rows the Python side reads again: errors on the chart's branch, the limit violation
    special = np.flatnonzero((codes == _CHART_CODE) | ((codes == _CONVERGED_CODE) & (inside == 0)))
    for i in special.tolist():
        r = core_answer(task_map, X[i], Y[min(i, Y.shape[0] - 1)], int(codes[i]), int(iterations[i]),
                        (float(errors[i, 0]), float(errors[i, 1]), float(errors[i, 2])), bool(inside[i]), box)
        status[i], violations[i] = r.status, r.limit_violation
        errors[i, 0], errors[i, 1] = r.position_error, r.orientation_error
    return Regulations(X, tuple(status), iterations.astype(int), errors[:, 0].copy(), errors[:, 1].copy(),
                       errors[:, 2].copy(), tuple(violations))


#: The core's codes of a chart singularity and of convergence (see regulation._CORE_STATUS).
_CHART_CODE = _CORE_STATUS.index(Status.CHART_SINGULARITY)
_CONVERGED_CODE = _CORE_STATUS.index(Status.CONVERGED)


def _stacked(rows: list[Regulation], n: int) -> Regulations:
    """The rows as one :class:`Regulations`."""
    return Regulations(
        np.array([r.x for r in rows]).reshape(len(rows), n),
        tuple(r.status for r in rows),
        np.array([r.iterations for r in rows], dtype=int),
        np.array([r.position_error for r in rows], dtype=float),
        np.array([r.orientation_error for r in rows], dtype=float),
        np.array([r.condition for r in rows], dtype=float),
        tuple(r.limit_violation for r in rows),
    )
