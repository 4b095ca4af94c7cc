"""Task-space motions y_d(θ): the TaskPath contract, targets, callables and selections (base), loops
(loops), sampled paths (sampled, CSV) and the straight approach to a loop's start (approach)."""

from .approach import (
    APPROACH_ANGULAR_SPEED,
    APPROACH_SPEED,
    MIN_APPROACH_DURATION,
    ApproachPath,
    approach_duration,
)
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
    "APPROACH_ANGULAR_SPEED",
    "APPROACH_SPEED",
    "MAX_CSV_BYTES",
    "MAX_PATH_POINTS",
    "MAX_PATH_SIZE",
    "MAX_PERIOD",
    "MAX_TASK_DIMENSION",
    "MAX_TASK_VALUE",
    "MIN_APPROACH_DURATION",
    "MIN_PERIOD",
    "ApproachPath",
    "CirclePath",
    "ConstantTarget",
    "Figure8Path",
    "FunctionPath",
    "PolygonPath",
    "SampledPath",
    "SelectedPath",
    "TaskPath",
    "approach_duration",
]
