"""extjac: repeatable inverse kinematics for redundant robots, for any URDF through Pinocchio.
The names a user needs: a robot, its task, a right inverse (designed or not), the runs, the fit."""

from . import paper  # noqa: F401  (registers the paper's POLYCRANK as a known task)
from .augmenters import FitOptions, GeometricAugmenter, MonomialBasis, fit_variational, load_augmenter, plan_fit
from .cyclic import RepeatOptions, circle, repeat
from .errors import ExtjacError
from .inverses import ExtendedJacobian, PseudoInverse
from .methods import make_inverse
from .paper import polycrank
from .quadrature import Region
from .regulation import RegulateOptions, regulate
from .robot import Robot, load_robot
from .solver import SolveOptions, Trajectory, solve
from .status import Status
from .task_maps import FrameTaskMap, MultiFrameTaskMap

__version__ = "0.1.0"

__all__ = [
    "ExtendedJacobian",
    "ExtjacError",
    "FitOptions",
    "FrameTaskMap",
    "GeometricAugmenter",
    "MonomialBasis",
    "MultiFrameTaskMap",
    "PseudoInverse",
    "Region",
    "RegulateOptions",
    "RepeatOptions",
    "Robot",
    "SolveOptions",
    "Status",
    "Trajectory",
    "circle",
    "fit_variational",
    "load_augmenter",
    "load_robot",
    "make_inverse",
    "plan_fit",
    "polycrank",
    "regulate",
    "repeat",
    "solve",
]
