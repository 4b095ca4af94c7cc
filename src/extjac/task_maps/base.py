r"""The task-map contract: :class:`TaskMap`, what the solvers, the null-space forms,
the designs and the reports rely on: ``value`` and ``jacobian`` (batched over N
configurations, and at one point), the sizes ``m`` (task) and ``n`` (joints), the
joint limits in x, a reference configuration, a chart-free Jacobian with J's null
space, and the task's identity (robot, frame, chart).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .._frozen import Frozen
from .._validation import as_points
from ..robot import JointLimits

__all__ = ["TaskIdentity", "TaskMap"]


class TaskIdentity(NamedTuple):
    """What a task is: the robot, the frame and the chart ("" where a map has none).

    Augmenters record it when they are designed and refuse to serve another task.
    """

    robot: str = ""
    frame: str = ""
    chart: str = ""


class TaskMap(Frozen, ABC):
    """A task map k: R^n → R^m with Jacobian J = Dk, batched over configurations.

    The contract every design, solver and report relies on. Subclasses set ``n`` and
    ``m`` and implement :meth:`value` and :meth:`jacobian`; they override the rest
    where they know better (a robot's task knows its limits, reference configuration,
    identity, and a chart-free Jacobian). The robots' maps are frozen (a changed frame
    or chart is a new map): they end their ``__init__`` with ``self._freeze()``.

    Attributes:
        n: Joint-space dimension.
        m: Task-space dimension.
        identity: What the task is (robot, frame, chart); empty by default.
    """

    n: int
    m: int
    identity: TaskIdentity = TaskIdentity()

    @property
    def redundancy(self) -> int:
        """r = n − m."""
        return self.n - self.m

    @property
    def component_names(self) -> tuple[str, ...]:
        """A name for each component of the task point (default k1 … km)."""
        return tuple(f"k{i + 1}" for i in range(self.m))

    @property
    def position_rows(self) -> int:
        """How many of the task point's first components are positions (m); the rest
        are angles (rad). By default the first min(3, m)."""
        return min(3, self.m)

    @property
    def joint_limits(self) -> JointLimits:
        """The joint limits, in x (default: none)."""
        return JointLimits.unbounded(self.n)

    @property
    def reference(self) -> np.ndarray:
        """A regular reference configuration x (rad), shape (n,) (default: zeros)."""
        return np.zeros(self.n)

    def spatial_jacobian(self, x: ArrayLike) -> np.ndarray:
        """A Jacobian with the null space of J that is defined wherever k is regular
        (no chart singularity), shape (m, n) or (N, m, n): the null-space forms use it.

        By default :meth:`jacobian` itself.
        """
        return self.jacobian(x)

    @abstractmethod
    def value(self, x: ArrayLike, reference: ArrayLike | None = None) -> np.ndarray:
        """k(x), shape (m,) or (N, m).

        Args:
            x: Configurations, shape (n,) or (N, n).
            reference: A task point (m,) or points (N, m) whose angle branch the angles
                should follow; ignored by maps without angles.
        """

    @abstractmethod
    def jacobian(self, x: ArrayLike, reference: ArrayLike | None = None) -> np.ndarray:
        """J(x) = Dk(x), shape (m, n) or (N, m, n), on the branch chosen by ``reference``."""

    def value_and_jacobian(
        self, x: ArrayLike, reference: ArrayLike | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """k(x) and J(x) together (subclasses may share the work)."""
        return self.value(x, reference), self.jacobian(x, reference)

    def value_and_jacobian_one(
        self, x: np.ndarray, reference: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """k(x), J(x) at one validated configuration (n,): the solvers' hot path.

        Maps may answer it without their batch checks; by default it is
        :meth:`value_and_jacobian`.
        """
        return self.value_and_jacobian(x, reference)

    def core_task(self) -> Any | None:
        """This map's compiled twin (``extjac._core.FrameTask``), or None: then the
        solvers call its Python methods. None by default, and whenever the Python
        backend is selected (:mod:`extjac.backend`)."""
        return None

    def error(self, x: ArrayLike, target: ArrayLike) -> np.ndarray:
        """k(x) − y_d with the angles of k(x) on the branch nearest the target."""
        target = self._check_target(target)
        return self.value(x, reference=target) - target

    def _check_target(self, target: ArrayLike) -> np.ndarray:
        arr, single = as_points(target, self.m, "target")
        return arr[0] if single else arr
