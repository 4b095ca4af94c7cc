r"""The augmenter contract: an augmenting map h: R^n → R^r and its differential.

An extended Jacobian algorithm stacks the task Jacobian J (m × n) with Dh (r × n),
r = n − m, into the square extended Jacobian [J; Dh]. Everything the solver needs
from an augmenter is :meth:`Augmenter.value` and :meth:`Augmenter.differential`,
batched over configurations; the rest (the robot and frame it was designed for) is
metadata used to refuse a map made for another task.

Augmenters are frozen: a changed setting is a new map (e.g.
:meth:`~extjac.augmenters.geometric.GeometricAugmenter.with_dh`), so the compiled twin
a map builds when it is made (:meth:`Augmenter.core_augmenter`) never goes stale.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import FrozenInstanceError, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import AugmenterError
from ..task_maps import TaskIdentity, TaskMap

__all__ = ["Augmenter", "DesignInfo"]


@dataclass(frozen=True)
class DesignInfo:
    """What an augmenting map was designed for.

    Attributes:
        robot: Robot name ("" if unknown: then any robot with n joints is accepted).
        frame: Task frame name ("" if unknown).
        chart: The chart used while designing (informative only: ω and h do not
            depend on the chart, so any chart may use the map).
        n: Number of joint coordinates.
        r: Number of augmenting functions.
    """

    robot: str = ""
    frame: str = ""
    chart: str = ""
    n: int = 0
    r: int = 1

    @classmethod
    def of_task(cls, task_map: TaskMap) -> DesignInfo:
        """What a map designed for ``task_map`` serves: its identity, n and r."""
        identity: TaskIdentity = task_map.identity
        return cls(identity.robot, identity.frame, identity.chart, task_map.n, task_map.redundancy)


class Augmenter(ABC):
    """An augmenting map h(x) ∈ R^r with differential Dh(x) ∈ R^{r×n}.

    Subclasses set ``info`` (a :class:`DesignInfo`) and their other fields once, in
    ``__init__``, through :meth:`_set` (assignment raises afterwards), and implement
    ``value`` and ``differential``; both accept x of shape (n,) or (N, n).
    """

    info: DesignInfo

    def __setattr__(self, name: str, value: object) -> None:
        raise FrozenInstanceError(
            f"cannot assign to {name!r}: a {type(self).__name__} is frozen; make a new one with the changed setting"
        )

    def __delattr__(self, name: str) -> None:
        raise FrozenInstanceError(f"cannot delete {name!r}: a {type(self).__name__} is frozen")

    def _set(self, **fields: object) -> None:
        """Set fields while the map is being made (``__init__``): the only writes it takes."""
        for name, value in fields.items():
            object.__setattr__(self, name, value)

    @property
    def n(self) -> int:
        """Number of joint coordinates."""
        return self.info.n

    @property
    def r(self) -> int:
        """Number of augmenting functions (the redundancy it serves)."""
        return self.info.r

    @property
    def name(self) -> str:
        """A short name for reports."""
        return type(self).__name__

    @property
    def fitted_region(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The box (lower, upper) of x the map was designed on, or None (no region:
        the default). Outside it the map is an extrapolation."""
        return None

    @abstractmethod
    def value(self, x: ArrayLike) -> np.ndarray:
        """h(x), shape (r,) or (N, r)."""

    @abstractmethod
    def differential(self, x: ArrayLike) -> np.ndarray:
        """Dh(x), shape (r, n) or (N, r, n)."""

    def differential_one(self, x: np.ndarray) -> np.ndarray:
        """Dh(x) at one validated configuration x of shape (n,): the solvers' hot path.

        Subclasses may answer it without the batch machinery; by default it is
        :meth:`differential`.
        """
        return self.differential(x)

    def core_augmenter(self) -> Any | None:
        """This map in the compiled core (an ``extjac._core.Augmenter``, built when the map
        was made), or None: then the solvers call :meth:`differential_one`. None by
        default and with the Python backend."""
        return None

    def check_compatible(self, task_map: TaskMap) -> None:
        """Refuse to serve a task it was not made for.

        The joint count and redundancy must match; the robot and frame must match
        when both are known (the task's ``identity``). The chart need not.

        Raises:
            AugmenterError: naming what the map was made for and what it was given.
        """
        robot, frame = task_map.identity.robot, task_map.identity.frame
        made = f"robot {self.info.robot or '?'!r}, frame {self.info.frame or '?'!r}, n = {self.n}, r = {self.r}"
        given = f"robot {robot or '?'!r}, frame {frame or '?'!r}, n = {task_map.n}, r = {task_map.redundancy}"
        problems: list[str] = []
        if self.n != task_map.n:
            problems.append("joint count")
        if self.r != task_map.redundancy:
            problems.append("redundancy")
        if self.info.robot and robot and self.info.robot != robot:
            problems.append("robot")
        if self.info.frame and frame and self.info.frame != frame:
            problems.append("frame")
        if problems:
            raise AugmenterError(
                f"augmenter made for {made} cannot serve {given} ({', '.join(problems)} differ)"
            )
