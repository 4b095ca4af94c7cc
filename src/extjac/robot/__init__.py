"""Robots: a Pinocchio model with the map x = T v(q) + c to the algorithm's coordinates,
its joint limits in x, and the loaders (built-in names, example-robot-data, URDF files, models)."""

from .descriptions import BUILTIN_ROBOTS, polycrank_urdf_path
from .floating import floating_base_joints
from .joint_map import JointMap
from .limits import JointLimits
from .loading import chain_joints, close_robot_names, keep_moving_joints, known_robot_names, load_robot, moving_joints
from .robot import FRAME_TYPE_PREFERENCE, Robot, find_frame, reference_inside_limits

__all__ = [
    "BUILTIN_ROBOTS",
    "FRAME_TYPE_PREFERENCE",
    "JointLimits",
    "JointMap",
    "Robot",
    "chain_joints",
    "close_robot_names",
    "find_frame",
    "floating_base_joints",
    "keep_moving_joints",
    "known_robot_names",
    "load_robot",
    "moving_joints",
    "polycrank_urdf_path",
    "reference_inside_limits",
]
