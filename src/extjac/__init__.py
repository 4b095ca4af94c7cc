"""extjac: repeatable inverse kinematics for redundant robots, for any URDF through Pinocchio.
The curated public API: robots, task maps, augmenting-map designs, right inverses, solvers, errors."""

from .augmenters import (
    Augmenter,
    FoliationDesign,
    GeometricAugmenter,
    MonomialBasis,
    PolynomialAugmenter,
    fit_variational,
    load_augmenter,
    optimise_foliation,
    save_design,
)
from .batch import Regulations, regulate_many
from .charts import CHART_NAMES, Chart, EulerChart, LogChart, PositionChart, get_chart
from .codistribution import Codistribution, DirectedCodistribution, TaskCodistribution
from .cyclic import RepeatResult, circle, repeat
from .errors import (
    AugmenterError,
    BackendError,
    ChartError,
    CodistributionError,
    ExtjacError,
    ExtjacWarning,
    FitError,
    InputFileError,
    Interrupted,
    InvalidValueError,
    OutOfTime,
    OutputError,
    RegionError,
    RobotLoadError,
    ShapeError,
    SingularityError,
    UnknownFrameError,
    UnknownJointError,
    UnknownRobotError,
    UnsupportedJointError,
    URDFError,
    ViewerError,
)
from .inverses import ExtendedJacobian, PseudoInverse, RightInverse
from .methods import MethodOptions, load_design, make_inverse
from .paper import polycrank
from .paths import CirclePath, ConstantTarget, FunctionPath, TaskPath
from .quadrature import Region
from .regulate import Regulation, regulate
from .robot import JointLimits, JointMap, Robot, known_robot_names, load_robot, polycrank_urdf_path
from .solver import Trajectory, solve
from .status import LimitViolation, Singularity, Status
from .task_maps import FrameKinematics, FrameTaskMap, TaskIdentity, TaskMap

__version__ = "0.1.0"

__all__ = [
    "CHART_NAMES",
    "Augmenter",
    "AugmenterError",
    "BackendError",
    "Chart",
    "ChartError",
    "CirclePath",
    "Codistribution",
    "CodistributionError",
    "ConstantTarget",
    "DirectedCodistribution",
    "EulerChart",
    "ExtendedJacobian",
    "ExtjacError",
    "ExtjacWarning",
    "FitError",
    "FoliationDesign",
    "FrameKinematics",
    "FrameTaskMap",
    "FunctionPath",
    "GeometricAugmenter",
    "InputFileError",
    "Interrupted",
    "InvalidValueError",
    "JointLimits",
    "JointMap",
    "LimitViolation",
    "LogChart",
    "MethodOptions",
    "MonomialBasis",
    "OutOfTime",
    "OutputError",
    "PolynomialAugmenter",
    "PositionChart",
    "PseudoInverse",
    "Region",
    "RegionError",
    "Regulation",
    "Regulations",
    "RepeatResult",
    "RightInverse",
    "Robot",
    "RobotLoadError",
    "ShapeError",
    "Singularity",
    "SingularityError",
    "Status",
    "TaskCodistribution",
    "TaskIdentity",
    "TaskMap",
    "TaskPath",
    "Trajectory",
    "URDFError",
    "UnknownFrameError",
    "UnknownJointError",
    "UnknownRobotError",
    "UnsupportedJointError",
    "ViewerError",
    "__version__",
    "circle",
    "fit_variational",
    "get_chart",
    "known_robot_names",
    "load_augmenter",
    "load_design",
    "load_robot",
    "make_inverse",
    "optimise_foliation",
    "polycrank",
    "polycrank_urdf_path",
    "regulate",
    "regulate_many",
    "repeat",
    "save_design",
    "solve",
]
