"""The inverse-kinematics solver: :func:`solve` runs the continuous (Eq. 2) or discrete
(Eq. 3) algorithm for any right inverse and returns a :class:`Trajectory`."""

from .solver import solve
from .trajectory import Trajectory

__all__ = ["Trajectory", "solve"]
