"""The inverse-kinematics solver: :func:`solve` runs the continuous (Eq. 2) or discrete
(Eq. 3) algorithm for any right inverse and returns a :class:`Trajectory`."""

from .solver import (
    DEFAULT_GAMMA,
    DEFAULT_MAX_STEPS,
    DEFAULT_RTOL,
    DEFAULT_STEP,
    DEFAULT_THETA_MAX,
    DEFAULT_TIME_BUDGET,
    DEFAULT_TOLERANCE,
    solve,
)
from .trajectory import Trajectory

__all__ = [
    "DEFAULT_GAMMA",
    "DEFAULT_MAX_STEPS",
    "DEFAULT_RTOL",
    "DEFAULT_STEP",
    "DEFAULT_THETA_MAX",
    "DEFAULT_TIME_BUDGET",
    "DEFAULT_TOLERANCE",
    "Trajectory",
    "solve",
]
