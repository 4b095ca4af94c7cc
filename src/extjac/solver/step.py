r"""One step of the solvers at one configuration: the task map, its chart and the right inverse,

.. math::  \dot x = J^{\#}(x)\,\big(\dot y_d - \gamma\,(k(x) - y_d)\big),

in one call of the compiled core where it holds both the task map and the inverse,
else through their Python methods (:meth:`~extjac.task_maps.TaskMap.value_and_jacobian_one`,
:meth:`~extjac.inverses.RightInverse.apply_one`).
"""

from __future__ import annotations

import numpy as np

from ..inverses import OneStep, RightInverse
from ..task_maps import TaskMap

__all__ = ["one_step"]


def one_step(task_map: TaskMap, inverse: RightInverse, x: np.ndarray, y: np.ndarray, dy: np.ndarray | None = None,
             gamma: float = 1.0) -> tuple[OneStep, np.ndarray, np.ndarray]:
    """(J#(x)(dy − γ e) with its condition, J(x), e = k(x) − y) at one configuration.

    The arguments must be finite float arrays (x (n,), y and dy (m,)): nothing is
    checked here; ``dy`` None means 0 (a regulation step).

    Raises:
        ChartError: The chart is singular at x.
    """
    core_task = task_map.core_task()  # None with the Python backend
    if core_task is not None:
        core_inverse = inverse.core_inverse()
        if core_inverse is not None:
            dx, cond, sign, J, e = core_task.step(core_inverse, x, y, dy, gamma)  # dy None: 0
            return OneStep(dx, cond, sign), J, e
    k, J = task_map.value_and_jacobian_one(x, y)
    e = k - y
    try:
        step = inverse.apply_one(x, J, -gamma * e if dy is None else dy - gamma * e)
    except np.linalg.LinAlgError:
        step = OneStep(np.full(x.shape, np.nan), float("inf"), None)
    return step, J, e

