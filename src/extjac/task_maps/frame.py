r"""Task maps of a robot's frame through Pinocchio.

:class:`FrameTaskMap` realises the task-map contract for any robot through Pinocchio: the placement of
one frame, its position (m) followed by the angles of an orientation chart (rad),

.. math::  k(x) = (p(q),\ \mathrm{angles}(R(q))),\qquad
           J(x) = \begin{bmatrix} J_p(q) \\ E\,J_\omega(q) \end{bmatrix} T^{-1},

with q = q(x) through the robot's :class:`~extjac.robot.JointMap`, J_p and J_ω the
frame's linear and angular Jacobians in world axes, and E the chart's rate matrix. A
partial task keeps some of these components (:mod:`.axes`): the same rows of k and J.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .. import backend
from .._validation import as_points, check_finite, describe
from ..charts import Chart, EulerChart, LogChart, PositionChart, get_chart
from ..errors import InvalidValueError, ShapeError
from ..robot import Robot
from .axes import AxesSelection, select_axes
from .base import TaskIdentity
from .reference import RobotTaskMap

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["FrameKinematics", "FrameTaskMap"]


class FrameKinematics(NamedTuple):
    """Placement and Jacobians of a frame at N configurations.

    Attributes:
        position: Frame origin in world coordinates (m), shape (N, 3).
        rotation: Frame orientation in world coordinates, shape (N, 3, 3).
        linear: ∂position/∂x (m/rad), shape (N, 3, n).
        angular: World angular velocity per unit dx, shape (N, 3, n).
    """

    position: np.ndarray
    rotation: np.ndarray
    linear: np.ndarray
    angular: np.ndarray


def _check_arguments(robot: object, frame: object) -> None:
    """The types of a :class:`FrameTaskMap`'s robot and frame (the chart checks itself).

    Raises:
        InvalidValueError: ``robot`` not a Robot, ``frame`` neither a str nor None.
    """
    if not isinstance(robot, Robot):
        hint = f" (load it first: extjac.load_robot({describe(robot, 40)}))" if isinstance(robot, str) else ""
        raise InvalidValueError(f"robot must be an extjac.robot.Robot, got {type(robot).__name__}{hint}")
    if frame is not None and not isinstance(frame, str):
        raise InvalidValueError(
            f"frame must be a frame's name (a str) or None for the robot's default, got {type(frame).__name__}"
        )


class FrameTaskMap(RobotTaskMap):
    """Position and chart angles of one frame of a robot, through Pinocchio.

    Args:
        robot: The robot.
        frame: The frame's name (default: the robot's ``default_frame``).
        chart: Orientation chart: ``"position"``, ``"zxz"`` (the paper's), any other
            intrinsic Euler sequence, or a :class:`~extjac.charts.Chart`.
        axes: The components to keep (:mod:`.axes`: e.g. ``("x", "y")``, or ``("x", "y",
            "z", "yaw")`` with the ``zyx`` chart); None keeps all. A partial task runs on
            the Python reference (the compiled core holds whole frames); its kept angles
            alone take no reference branch: each is shifted by whole turns to the
            reference's.
        trackable: Refuse a task of more components than joints (False: a partial
            task's whole frame, evaluated only).

    Raises:
        InvalidValueError: ``robot`` not a :class:`~extjac.robot.Robot` (e.g. a robot's
            name: load it with :func:`extjac.load_robot`), ``frame`` neither a str nor None,
            ``axes`` not components of the chart's task; m > n where ``trackable``.
        UnknownFrameError: ``frame`` is not in the model (the message lists the frames).
        ChartError: ``chart`` is unknown or not a str or Chart (the message lists the charts).
    """

    def __init__(self, robot: Robot, frame: str | None = None, chart: str | Chart = "zxz",
                 axes: Sequence[str] | None = None, *, trackable: bool = True):
        import pinocchio as pin

        _check_arguments(robot, frame)
        self.robot = robot
        self.frame = robot.default_frame if frame is None else frame
        self.frame_id = robot.frame_id(self.frame)
        self.chart = get_chart(chart)
        self.selection: AxesSelection = select_axes(self.chart, axes)
        if self.selection.position_rows == len(self.selection.rows) and self.chart.n_angles:
            # positions alone are the position chart's task whatever the chart (one identity)
            self.chart = get_chart("position")
            self.selection = select_axes(self.chart, self.selection.names)
        self.n = robot.nx
        self.m = len(self.selection.rows)
        if robot.model.frames[self.frame_id].parentJoint == 0:
            moving = [f.name for f in robot.model.frames if f.parentJoint != 0]
            raise InvalidValueError(
                f"frame {self.frame!r} is fixed to the base of {robot.name!r}: no joint moves it; "
                f"frames that move: {', '.join(moving[-8:])}"
            )
        if self.m > self.n and trackable:
            raise InvalidValueError(
                f"the task has dimension {self.m} ({self.chart.name} chart) but {robot.name!r} has only "
                f"{self.n} joints: it cannot be tracked; use a smaller task (e.g. --chart position, or --axes "
                f"to keep some components)"
            )
        partial = not self.selection.complete
        label = f"{self.chart.name}[{' '.join(self.selection.names)}]" if partial else self.chart.name
        self.identity = TaskIdentity(robot.name, self.frame, label)
        #: The frame's task with every component (this map itself when it keeps them all).
        self.whole: FrameTaskMap = FrameTaskMap(robot, self.frame, self.chart, trackable=False) if partial else self
        self._data = robot.model.createData()
        self._pin = pin
        module = backend.compiled()
        self._twin = None if module is None or partial else _core_task(module, self)
        self._freeze()

    @property
    def axes(self) -> tuple[str, ...]:
        """The names of the task's components, in order (:mod:`.axes`)."""
        return self.selection.names

    @property
    def partial(self) -> bool:
        """Whether the task keeps only some of the frame's components."""
        return not self.selection.complete

    @property
    def position_rows(self) -> int:
        return self.selection.position_rows

    @property
    def component_names(self) -> tuple[str, ...]:
        return self.selection.names

    def __reduce__(self) -> tuple[type[FrameTaskMap], tuple[Robot, str, Chart, tuple[str, ...] | None]]:
        """Pickled as its robot, frame, chart and axes: the Pinocchio data, the compiled
        core's task and the cached reference are rebuilt where it is unpickled (a Dask worker)."""
        return (FrameTaskMap, (self.robot, self.frame, self.chart, self.axes if self.partial else None))

    def __repr__(self) -> str:
        axes = f", axes={self.axes!r}" if self.partial else ""
        return f"FrameTaskMap(robot={self.robot.name!r}, frame={self.frame!r}, chart={self.chart.name!r}{axes})"

    def core_task(self) -> Any | None:
        """This map's compiled twin (built with it), or None: with the Python backend, or
        for a chart of the user's own, which the core does not know."""
        return self._twin if backend.core() is not None else None

    def kinematics(self, x: ArrayLike) -> FrameKinematics:
        """Frame placement and world Jacobians (in x coordinates) at configurations x.

        Args:
            x: Shape (n,) or (N, n).

        Returns:
            :class:`FrameKinematics` with leading dimension N (1 for a single x).
        """
        pts, _ = as_points(x, self.n, "x")
        core = self.core_task()
        if core is not None:
            N = pts.shape[0]
            position, rotation, J6 = core.kinematics_batch(pts, backend.threads())
            J6 = J6.reshape(N, 6, self.n)
            return FrameKinematics(position, rotation.reshape(N, 3, 3), J6[:, :3], J6[:, 3:])
        return self._pinocchio_kinematics(pts)

    def _pinocchio_kinematics(self, pts: np.ndarray) -> FrameKinematics:
        """:meth:`kinematics` of checked configurations (N, n) through Pinocchio's Python API."""
        pin, model, data, fid = self._pin, self.robot.model, self._data, self.frame_id
        q_all = self.robot.q_from_x(pts)
        N = pts.shape[0]
        position = np.empty((N, 3))
        rotation = np.empty((N, 3, 3))
        J6 = np.empty((N, 6, self.n))
        # Pinocchio has no batched kinematics: one call a point (computeFrameJacobian runs
        # the forward kinematics too, so only the frame's placement is left to update)
        for i in range(N):
            J6[i] = pin.computeFrameJacobian(model, data, q_all[i], fid, pin.LOCAL_WORLD_ALIGNED)
            placement = pin.updateFramePlacement(model, data, fid)
            position[i] = placement.translation
            rotation[i] = placement.rotation
        J6 = J6 @ self.robot.joint_map.inverse_matrix  # J_x = J_v T^-1
        return FrameKinematics(position, rotation, J6[:, :3], J6[:, 3:])

    def spatial_jacobian(self, x: ArrayLike) -> np.ndarray:
        """The chart-free Jacobian: position rows, then world angular velocity rows.

        Its null space equals that of :meth:`jacobian` wherever the chart is regular,
        and it is defined everywhere (no gimbal lock): the null-space forms use it.

        Returns:
            Shape (m, n) or (N, m, n).
        """
        single = np.ndim(x) == 1
        if 0 < self._kept_angles < self.chart.n_angles:
            return self.jacobian(x)  # some angles alone: their chart rows (no world rows span them)
        kin = self.kinematics(x)
        J = kin.linear if self.chart.n_angles == 0 else np.concatenate([kin.linear, kin.angular], axis=1)
        if self.partial:
            J = J[:, list(self.selection.rows[: self.position_rows]) + ([3, 4, 5] if self._kept_angles else [])]
        return J[0] if single else J

    @property
    def _kept_angles(self) -> int:
        return self.m - self.position_rows

    def _select(self, k: np.ndarray, J: np.ndarray | None, reference: np.ndarray | None
                ) -> tuple[np.ndarray, np.ndarray | None]:
        """The kept rows of the whole frame's k (…, 3 + angles) and J; kept angles without
        the others shifted by whole turns to the reference's (…, m)."""
        rows = list(self.selection.rows)
        k = k[..., rows]
        J = None if J is None else J[..., rows, :]
        if reference is not None and 0 < self._kept_angles < self.chart.n_angles:
            p, a, r = self.position_rows, k[..., self.position_rows:], reference[..., self.position_rows:]
            k[..., p:] = a + 2 * np.pi * np.round((r - a) / (2 * np.pi))
        return k, J

    def _whole_reference(self, reference: np.ndarray | None) -> np.ndarray | None:
        """A reference (…, m) of a partial task as the whole frame's (…, 3 + angles), where its
        angles are all kept (the chart's branch then follows them), else None."""
        if reference is None or self._kept_angles < self.chart.n_angles:
            return None
        whole = np.zeros(reference.shape[:-1] + (3 + self.chart.n_angles,))
        whole[..., list(self.selection.rows)] = reference
        return whole

    def _reference_angles(self, reference: ArrayLike | None, N: int) -> np.ndarray | None:
        """The angles of a validated reference, (1, n_angles) or (N, n_angles), or None.

        Checked like x even where the chart has no angles (a bad argument is an
        error, not something silently ignored).

        Raises:
            ShapeError: Not of shape (m,) or (N, m).
            InvalidValueError: NaN, inf, complex or non-numeric values.
        """
        if reference is None:
            return None
        ref, _ = as_points(reference, self.m, "reference")
        if ref.shape[0] not in (1, N):
            raise ShapeError("reference", f"shape ({self.m},) or ({N}, {self.m})", np.shape(reference))
        if self._kept_angles < self.chart.n_angles:
            return None  # kept angles alone follow the reference by whole turns (_select)
        return ref[:, self.position_rows:]

    def _checked_reference(self, reference: ArrayLike | None, N: int) -> np.ndarray | None:
        """A validated reference as (1 or N, m), for :meth:`_select`'s turns."""
        return None if reference is None else as_points(reference, self.m, "reference")[0]

    def value_and_jacobian_one(
        self, x: np.ndarray, reference: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """k(x) and J(x) at one configuration: the solvers' hot path.

        ``x`` must be a finite float array of shape (n,) and ``reference`` None or of
        shape (m,): nothing is checked here (the public :meth:`value_and_jacobian`
        checks, then comes here for one point). The compiled twin answers where the
        core is active, else the Python reference with one point: Pinocchio's
        kinematics, then the chart's one-rotation angles and rows
        (:meth:`~extjac.charts.Chart.one`).
        """
        core = self.core_task()
        if core is not None:
            return core.value_and_jacobian(x, reference)
        if self.partial:
            k, J_whole = self.whole.value_and_jacobian_one(x, self._whole_reference(reference))
            k, J_kept = self._select(k, J_whole, reference)
            assert J_kept is not None
            return k, J_kept
        kin = self._pinocchio_kinematics(x[None])
        if self.chart.n_angles == 0:
            return kin.position[0], kin.linear[0]
        a, rows = self.chart.one(kin.rotation[0], kin.angular[0], None if reference is None else reference[3:])
        return np.concatenate((kin.position[0], a)), np.concatenate((kin.linear[0], rows))

    def target(self, placement: pin.SE3 | ArrayLike) -> np.ndarray:
        """The task point y_d of a frame placement: position, then chart angles.

        Args:
            placement: A ``pinocchio.SE3`` or a 4 × 4 homogeneous matrix (world frame).

        Returns:
            Shape (m,). With the ``log`` chart the angles are the rotation vector.
        """
        H = placement.homogeneous if isinstance(placement, self._pin.SE3) else np.asarray(placement, dtype=float)
        if H.shape != (4, 4):
            raise ShapeError("placement", "a pinocchio.SE3 or a 4 x 4 matrix", np.shape(H))
        check_finite(H, "placement")
        R = H[:3, :3]
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) <= 0:
            raise InvalidValueError("placement: the rotation block is not a rotation matrix")
        return self._select(np.concatenate([H[:3, 3], self.chart.angles(R[None])[0]]), None, None)[0]

    def _batch_value_and_jacobian(
        self, x: ArrayLike, reference: ArrayLike | None
    ) -> tuple[np.ndarray, np.ndarray]:
        single = np.ndim(x) == 1
        kin = self.kinematics(x)
        N = kin.position.shape[0]
        ref = self._reference_angles(reference, N)
        angles = self.chart.angles(kin.rotation, ref)
        k = np.concatenate([kin.position, angles], axis=1)
        if self.chart.n_angles:
            E = self.chart.rate_matrix(angles, kin.rotation, ref)
            J = np.concatenate([kin.linear, E @ kin.angular], axis=1)
        else:
            J = kin.linear
        if self.partial:
            k, J_kept = self._select(k, J, self._checked_reference(reference, N))
            assert J_kept is not None
            J = J_kept
        return (k[0], J[0]) if single else (k, J)

    def value(self, x: ArrayLike, reference: ArrayLike | None = None) -> np.ndarray:
        single = np.ndim(x) == 1
        kin = self.kinematics(x)
        N = kin.position.shape[0]
        angles = self.chart.angles(kin.rotation, self._reference_angles(reference, N))
        k = np.concatenate([kin.position, angles], axis=1)
        if self.partial:
            k = self._select(k, None, self._checked_reference(reference, N))[0]
        return k[0] if single else k

    def jacobian(self, x: ArrayLike, reference: ArrayLike | None = None) -> np.ndarray:
        return self.value_and_jacobian(x, reference)[1]


def _chart_parameter(chart: Chart) -> float | None:
    """The tolerance the core's chart takes (Euler: singular_tol, log: singular_margin),
    or None for a chart of the user's own, which the core does not hold."""
    if type(chart) is PositionChart:
        return 0.0
    if type(chart) is EulerChart:
        return float(chart.singular_tol)
    if type(chart) is LogChart:
        return float(chart.singular_margin)
    return None


def _core_task(module: Any, task: FrameTaskMap) -> Any | None:
    """The core's FrameTask for ``task``, or None for a chart the core does not know."""
    parameter = _chart_parameter(task.chart)
    if parameter is None:
        return None
    robot, jm = task.robot, task.robot.joint_map
    q_index, v_index, unbounded = robot.q_layout
    return module.FrameTask(
        robot.serialized_model, task.frame_id, task.chart.name, parameter, np.array(jm.matrix),
        np.array(jm.inverse_matrix), np.array(jm.offset), np.array(robot.q_neutral), q_index.tolist(),
        v_index.tolist(), unbounded.tolist(), jm.is_identity, robot.q_is_affine_in_x,
    )
