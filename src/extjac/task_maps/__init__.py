"""Task maps k(x), J(x): the :class:`TaskMap` contract, a task's regular reference, a frame's
placement (:class:`FrameTaskMap`) and several frames' stacked (:class:`MultiFrameTaskMap`)."""

from .axes import POSITION_AXES, AxesSelection, TaskRank, axis_names, check_task_rank, select_axes, task_rank
from .base import TaskIdentity, TaskMap
from .frame import FrameKinematics, FrameTaskMap
from .multi_frame import FRAME_SEPARATOR, MultiFrameTaskMap, RobotTask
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
    "FRAME_SEPARATOR",
    "POSITION_AXES",
    "REFERENCE_COND_MAX",
    "REFERENCE_COND_TARGET",
    "REFERENCE_MARGIN",
    "REFERENCE_RADIUS",
    "AxesSelection",
    "FrameKinematics",
    "FrameTaskMap",
    "MultiFrameTaskMap",
    "ReferenceChoice",
    "RobotTask",
    "TaskIdentity",
    "TaskMap",
    "TaskRank",
    "axis_names",
    "check_task_rank",
    "neighbourhood_condition",
    "regular_reference",
    "select_axes",
    "spatial_condition",
    "task_rank",
]
