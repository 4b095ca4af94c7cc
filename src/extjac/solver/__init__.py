"""The inverse-kinematics solver: :func:`solve` runs the continuous (Eq. 2) or discrete
(Eq. 3) algorithm for any right inverse and returns a :class:`Trajectory`."""

from .solver import (
    ATOL_RANGE,
    DEFAULT_ATOL,
    DEFAULT_GAMMA,
    DEFAULT_MAX_STEPS,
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
    solve,
)
from .trajectory import Trajectory

__all__ = [
    "ATOL_RANGE",
    "DEFAULT_ATOL",
    "DEFAULT_GAMMA",
    "DEFAULT_MAX_STEPS",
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
    "Trajectory",
    "solve",
]
