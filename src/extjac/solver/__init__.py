"""The inverse-kinematics solver: :func:`solve` runs the continuous (Eq. 2) or discrete
(Eq. 3) algorithm for any right inverse, as its :class:`SolveOptions` say, and returns a :class:`Trajectory`."""

from .options import (
    ATOL_RANGE,
    DEFAULT_ATOL,
    DEFAULT_GAMMA,
    DEFAULT_MAX_STEPS,
    DEFAULT_N_SAMPLES,
    DEFAULT_RTOL,
    DEFAULT_STEP,
    DEFAULT_THETA_MAX,
    DEFAULT_TIME_BUDGET,
    DEFAULT_TOLERANCE,
    MAX_DISCRETE_GAIN,
    MAX_GAMMA,
    MAX_N_SAMPLES,
    MAX_STEPS_LIMIT,
    RTOL_RANGE,
    THETA_MAX_RANGE,
    SolveOptions,
)
from .solver import solve
from .trajectory import Trajectory

__all__ = [
    "ATOL_RANGE",
    "DEFAULT_ATOL",
    "DEFAULT_GAMMA",
    "DEFAULT_MAX_STEPS",
    "DEFAULT_N_SAMPLES",
    "DEFAULT_RTOL",
    "DEFAULT_STEP",
    "DEFAULT_THETA_MAX",
    "DEFAULT_TIME_BUDGET",
    "DEFAULT_TOLERANCE",
    "MAX_DISCRETE_GAIN",
    "MAX_GAMMA",
    "MAX_N_SAMPLES",
    "MAX_STEPS_LIMIT",
    "RTOL_RANGE",
    "THETA_MAX_RANGE",
    "SolveOptions",
    "Trajectory",
    "solve",
]
