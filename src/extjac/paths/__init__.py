"""Desired task-space motions y_d(θ) for the solver: the TaskPath contract, constant targets and
user callables (base), closed loops (loops: circle, figure eight, polygon) and sampled paths (sampled, CSV)."""

from .base import (
    MAX_CSV_BYTES,
    MAX_PATH_POINTS,
    MAX_PATH_SIZE,
    MAX_PERIOD,
    MAX_TASK_DIMENSION,
    MAX_TASK_VALUE,
    MIN_PERIOD,
    ConstantTarget,
    FunctionPath,
    SelectedPath,
    TaskPath,
)

# bounded and check_task_values: the shared checks regulate and solver import from here, not in __all__
from .base import bounded as bounded
from .base import check_task_values as check_task_values
from .loops import CirclePath, Figure8Path, PolygonPath
from .sampled import SampledPath

__all__ = [
    "MAX_CSV_BYTES",
    "MAX_PATH_POINTS",
    "MAX_PATH_SIZE",
    "MAX_PERIOD",
    "MAX_TASK_DIMENSION",
    "MAX_TASK_VALUE",
    "MIN_PERIOD",
    "CirclePath",
    "ConstantTarget",
    "Figure8Path",
    "FunctionPath",
    "PolygonPath",
    "SampledPath",
    "SelectedPath",
    "TaskPath",
]
