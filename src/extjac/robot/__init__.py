"""Robots: a Pinocchio model with the map x = T v(q) + c to the algorithm's coordinates,
its joint limits in x, and the loaders (built-in names, example-robot-data, URDF files, models)."""

from .descriptions import BUILTIN_ROBOTS, polycrank_urdf_path
from .joint_map import JointMap
from .limits import JointLimits
from .loading import known_robot_names, load_robot
from .robot import Robot

__all__ = [
    "BUILTIN_ROBOTS",
    "JointLimits",
    "JointMap",
    "Robot",
    "known_robot_names",
    "load_robot",
    "polycrank_urdf_path",
]
