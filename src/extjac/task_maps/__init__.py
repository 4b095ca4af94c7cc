"""Task maps k(x), J(x): the :class:`TaskMap` contract, a regular reference configuration
for a task, and :class:`FrameTaskMap`, a robot frame's placement through Pinocchio."""

from .base import TaskIdentity, TaskMap
from .frame import FrameKinematics, FrameTaskMap
from .reference import (
    REFERENCE_COND_MAX,
    REFERENCE_COND_TARGET,
    REFERENCE_MARGIN,
    REFERENCE_RADIUS,
    ReferenceChoice,
    neighbourhood_condition,
    regular_reference,
    spatial_condition,
)

__all__ = [
    "REFERENCE_COND_MAX",
    "REFERENCE_COND_TARGET",
    "REFERENCE_MARGIN",
    "REFERENCE_RADIUS",
    "FrameKinematics",
    "FrameTaskMap",
    "ReferenceChoice",
    "TaskIdentity",
    "TaskMap",
    "neighbourhood_condition",
    "regular_reference",
    "spatial_condition",
]
