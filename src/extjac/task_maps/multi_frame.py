r"""Task maps that stack several frames of one robot (e.g. Baxter's two grippers).

:class:`MultiFrameTaskMap` stacks the :class:`~extjac.task_maps.FrameTaskMap` of each
frame, all in one chart: for frames 1..F with tasks k_i: R^n → R^{m_i},

.. math::  k(x) = (k_1(x), \dots, k_F(x)),\qquad
           J(x) = \begin{bmatrix} J_1(x) \\ \vdots \\ J_F(x) \end{bmatrix},\qquad m = \sum_i m_i,

so with the ``log`` chart a two-frame task is k = (p_1, a_1, p_2, a_2): positions in m,
rotation vectors in rad. The spatial Jacobian and the angles' branch (``reference``)
are stacked and split the same way.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_point, as_points
from ..charts import Chart, get_chart
from ..errors import InvalidValueError, ShapeError
from ..robot import Robot
from ..robot.loading import frame_list
from .base import TaskIdentity
from .frame import FrameTaskMap
from .reference import RobotTaskMap

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["FRAME_SEPARATOR", "MultiFrameTaskMap", "RobotTask"]

#: What joins the frames' names in a multi-frame task's ``frame`` (its identity, summaries, files).
FRAME_SEPARATOR = "+"


class MultiFrameTaskMap(RobotTaskMap):
    """The stacked placements of several frames of one robot, in one chart.

    Args:
        robot: The robot.
        frames: The frames' names, in the order of the task's blocks.
        chart: Orientation chart of every frame (as for :class:`FrameTaskMap`; default ``log``).

    Attributes:
        robot: The robot.
        frames: The frames' names (tuple).
        frame: Their names joined by ``+`` (``"left_gripper+right_gripper"``).
        chart: The chart (one :class:`~extjac.charts.Chart`, shared by the frames).
        tasks: The :class:`FrameTaskMap` of each frame.
        offsets: Where each frame's block starts in k, shape (F,) (its position is
            k[o:o + 3]).
        blocks: Each frame's entries of k, as slices.

    Raises:
        InvalidValueError: ``frames`` not a list of distinct names; a frame fixed to the
            base; the stacked task larger than the robot (m > n).
        UnknownFrameError: A frame is not in the model (the message names it).
        ChartError: An unknown chart.
    """

    def __init__(self, robot: Robot, frames: Sequence[str], chart: str | Chart = "log"):
        names = frame_list(frames)
        chart_obj = get_chart(chart)
        self.tasks = tuple(FrameTaskMap(robot, f, chart_obj) for f in names)
        self.robot, self.frames, self.chart = robot, names, chart_obj
        self.frame = FRAME_SEPARATOR.join(names)
        sizes = [t.m for t in self.tasks]
        self.offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(int)
        self.blocks = tuple(slice(int(o), int(o) + s) for o, s in zip(self.offsets, sizes, strict=True))
        self.n, self.m = robot.nx, int(sum(sizes))
        if self.m > self.n:
            raise InvalidValueError(
                f"the task of {len(names)} frames has dimension {self.m} ({chart_obj.name} chart) but "
                f"{robot.name!r} has only {self.n} joints: it cannot be tracked; use fewer frames or a smaller "
                "task (e.g. --chart position)"
            )
        self.identity = TaskIdentity(robot.name, self.frame, chart_obj.name)
        self._freeze()

    @property
    def component_names(self) -> tuple[str, ...]:
        """Each frame's components, prefixed by its frame (``left_gripper.x``)."""
        return tuple(f"{t.frame}.{a}" for t in self.tasks for a in t.component_names)

    def __reduce__(self) -> tuple[type[MultiFrameTaskMap], tuple[Robot, tuple[str, ...], Chart]]:
        """Pickled as its robot, frames and chart: each frame's map is rebuilt where it is unpickled."""
        return (MultiFrameTaskMap, (self.robot, self.frames, self.chart))

    def __repr__(self) -> str:
        return f"MultiFrameTaskMap(robot={self.robot.name!r}, frames={list(self.frames)!r}, chart={self.chart.name!r})"

    def core_task(self) -> Any | None:
        """None: the compiled core serves one frame; the solvers call this map's Python
        methods (whose frames use the core where it is available)."""
        return None

    def _split_reference(self, reference: ArrayLike | None, N: int | None) -> list[Any]:
        """The reference's block of each frame (None for each without one).

        Raises:
            ShapeError: Not of shape (m,) or (N, m) (``N`` None: one point, (m,) only).
            InvalidValueError: NaN, inf, complex or non-numeric values.
        """
        if reference is None:
            return [None] * len(self.tasks)
        if N is None:
            ref = as_point(reference, self.m, "reference")
            return [ref[s] for s in self.blocks]
        pts, single = as_points(reference, self.m, "reference")
        if pts.shape[0] not in (1, N):
            raise ShapeError("reference", f"shape ({self.m},) or ({N}, {self.m})", np.shape(reference))
        return [pts[0, s] if single else pts[:, s] for s in self.blocks]

    def value(self, x: ArrayLike, reference: ArrayLike | None = None) -> np.ndarray:
        """k(x) = (k_1(x), ..., k_F(x)), shape (m,) or (N, m): a block a frame, its position (m)
        then its chart angles (rad)."""
        pts, single = as_points(x, self.n, "x")
        refs = self._split_reference(reference, pts.shape[0])
        k = np.concatenate([t.value(pts, r) for t, r in zip(self.tasks, refs, strict=True)], axis=1)
        return k[0] if single else k

    def jacobian(self, x: ArrayLike, reference: ArrayLike | None = None) -> np.ndarray:
        """J(x), the frames' Jacobians stacked, shape (m, n) or (N, m, n)."""
        return self.value_and_jacobian(x, reference)[1]

    def _batch_value_and_jacobian(
        self, x: ArrayLike, reference: ArrayLike | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """k(x) and J(x) together, each frame's computed once."""
        pts, single = as_points(x, self.n, "x")
        refs = self._split_reference(reference, pts.shape[0])
        parts = [t.value_and_jacobian(pts, r) for t, r in zip(self.tasks, refs, strict=True)]
        k = np.concatenate([p[0] for p in parts], axis=1)
        J = np.concatenate([p[1] for p in parts], axis=1)
        return (k[0], J[0]) if single else (k, J)

    def value_and_jacobian_one(
        self, x: np.ndarray, reference: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """k(x), J(x) at one validated configuration (n,) (``reference`` None or (m,)):
        each frame's one-point path (the core's where available), stacked. Nothing is
        checked here, as for :meth:`FrameTaskMap.value_and_jacobian_one`."""
        parts = [t.value_and_jacobian_one(x, None if reference is None else reference[s])
                 for t, s in zip(self.tasks, self.blocks, strict=True)]
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])

    def spatial_jacobian(self, x: ArrayLike) -> np.ndarray:
        """The frames' chart-free Jacobians stacked (position rows, then world angular
        velocity rows, a frame a block), shape (m, n) or (N, m, n)."""
        pts, single = as_points(x, self.n, "x")
        J = np.concatenate([t.spatial_jacobian(pts) for t in self.tasks], axis=1)
        return J[0] if single else J

    def target(self, placements: Sequence[pin.SE3 | ArrayLike]) -> np.ndarray:
        """The task point y_d of one placement a frame (as :meth:`FrameTaskMap.target`), stacked.

        Args:
            placements: A ``pinocchio.SE3`` or 4 × 4 matrix (world frame) for each frame, in order.

        Returns:
            Shape (m,).

        Raises:
            InvalidValueError: Not one placement a frame.
        """
        if isinstance(placements, np.ndarray) and placements.ndim == 3:
            placements = list(placements)
        if not isinstance(placements, Sequence) or len(placements) != len(self.tasks):
            got = len(placements) if isinstance(placements, Sequence) else type(placements).__name__
            raise InvalidValueError(f"placements: expected one for each of the {len(self.tasks)} frames "
                                    f"({', '.join(self.frames)}), got {got}")
        return np.concatenate([t.target(p) for t, p in zip(self.tasks, placements, strict=True)])


#: A robot's task: one frame's placement or several frames' stacked.
RobotTask: TypeAlias = FrameTaskMap | MultiFrameTaskMap
