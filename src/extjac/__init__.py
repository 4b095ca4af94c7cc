"""extjac: repeatable inverse kinematics for redundant robots.

Designs augmenting maps h whose extended Jacobian algorithm approximates the
Jacobian pseudo-inverse (Karpińska, Tchoń, Janiak 2012), for any URDF through
Pinocchio.
"""

from . import polycrank
from .charts import CHART_NAMES, Chart, EulerChart, PositionChart, get_chart
from .errors import (
    ChartError,
    ExtjacError,
    InvalidValueError,
    RobotLoadError,
    ShapeError,
    UnknownFrameError,
    UnknownJointError,
    UnknownRobotError,
    UnsupportedJointError,
    URDFError,
)
from .robot import JointMap, Robot, known_robot_names, load_robot, polycrank_urdf_path
from .task_maps import FrameKinematics, FrameTaskMap, TaskMap

__version__ = "0.1.0"

__all__ = [
    "CHART_NAMES",
    "Chart",
    "ChartError",
    "EulerChart",
    "ExtjacError",
    "FrameKinematics",
    "FrameTaskMap",
    "InvalidValueError",
    "JointMap",
    "PositionChart",
    "Robot",
    "RobotLoadError",
    "ShapeError",
    "TaskMap",
    "URDFError",
    "UnknownFrameError",
    "UnknownJointError",
    "UnknownRobotError",
    "UnsupportedJointError",
    "__version__",
    "get_chart",
    "known_robot_names",
    "load_robot",
    "polycrank",
    "polycrank_urdf_path",
]
