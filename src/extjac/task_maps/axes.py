r"""Components of a frame's task: which of its position and chart angles a task keeps.

A frame's full task point is (x, y, z, a₁, a₂, a₃): the position (m) and the chart's
angles (rad). A partial task keeps some of them, in that order, e.g. a planar arm's
``("x", "y")`` with the position chart, or ``("x", "y", "z", "yaw")`` with the ``zyx``
chart. The angles are named by their chart:

* ``log``: ``rx``, ``ry``, ``rz``, the rotation vector's components, kept together or
  not at all (one of them alone is no rotation coordinate);
* an Euler sequence: ``r`` and the axis letter, numbered where a letter repeats
  (``zxz``: ``rz1``, ``rx``, ``rz2``); ``zyx`` also takes ``yaw``, ``pitch``, ``roll``.

A kept subset of the rows of a task's Jacobian may lose rank where the full one does
not (a planar arm's z row is zero): :func:`task_rank` names the dependent components.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from .._validation import describe
from ..charts import Chart, EulerChart, LogChart
from .base import TaskMap

__all__ = ["POSITION_AXES", "AxesSelection", "TaskRank", "axis_names", "check_task_rank", "generic_rank",
           "select_axes", "task_rank"]

#: The position components, in the order of the task point.
POSITION_AXES = ("x", "y", "z")
#: Other names of the zyx chart's angles (Tait–Bryan yaw, pitch, roll).
_ALIASES = {"zyx": {"yaw": "rz", "pitch": "ry", "roll": "rx"}}
#: Singular values below this fraction of the largest count as zero (rank).
RANK_TOLERANCE = 1e-10


class AxesSelection(NamedTuple):
    """The components a task keeps.

    Attributes:
        names: Their names, in the order of the task point.
        rows: Their indices in the frame's full task point.
        position_rows: How many are positions (they come first).
        complete: Whether every component is kept (the full task).
    """

    names: tuple[str, ...]
    rows: tuple[int, ...]
    position_rows: int
    complete: bool


def angle_names(chart: Chart) -> tuple[str, ...]:
    """The names of ``chart``'s angles (empty for the position chart)."""
    if isinstance(chart, LogChart):
        return ("rx", "ry", "rz")
    if isinstance(chart, EulerChart):
        letters = chart.name
        return tuple(f"r{a}{i + 1}" if letters.count(a) > 1 else f"r{a}" for i, a in enumerate(letters))
    return tuple(f"a{i + 1}" for i in range(chart.n_angles))


def axis_names(chart: Chart) -> tuple[str, ...]:
    """Every component of a frame's task in ``chart``: the position axes, then the angles."""
    return POSITION_AXES + angle_names(chart)


def select_axes(chart: Chart, axes: Sequence[str] | None) -> AxesSelection:
    """The components ``axes`` names, checked and put in the task point's order.

    Args:
        chart: The task's orientation chart.
        axes: Component names (None: all of them).

    Raises:
        InvalidValueError: Not a list of names, an unknown or repeated name, or a part of
            the log chart's rotation vector.
    """
    from ..errors import InvalidValueError

    names = axis_names(chart)
    if axes is None:
        return AxesSelection(names, tuple(range(len(names))), 3, True)
    if isinstance(axes, (str, bytes)) or not isinstance(axes, Sequence) or not axes:
        raise InvalidValueError(f"axes must be a non-empty list of component names, got {describe(axes)}")
    aliases = _ALIASES.get(chart.name, {})
    rows: list[int] = []
    for axis in axes:
        name = aliases.get(axis, axis) if isinstance(axis, str) else axis
        if name not in names:
            also = f" (or {', '.join(aliases)})" if aliases else ""
            raise InvalidValueError(f"axes: {describe(axis)} is not a component of a frame's task in the "
                                    f"{chart.name} chart; components: {' '.join(names)}{also}")
        if names.index(name) in rows:
            raise InvalidValueError(f"axes: {name} is named twice")
        rows.append(names.index(name))
    rows.sort()
    kept = [r for r in rows if r >= 3]
    if isinstance(chart, LogChart) and 0 < len(kept) < 3:
        raise InvalidValueError("axes: the log chart's rx ry rz are one rotation vector, kept together or not at "
                                "all; for a single angle use an Euler chart (e.g. --chart zyx --axes x y z yaw)")
    selected = tuple(names[r] for r in rows)
    return AxesSelection(selected, tuple(rows), sum(r < 3 for r in rows), len(rows) == len(names))


class TaskRank(NamedTuple):
    """The rank of a task's Jacobian at one configuration.

    Attributes:
        rank: Its numerical rank (singular values above :data:`RANK_TOLERANCE` times
            the largest).
        m: Its number of rows (the task's components).
        dependent: The components that are combinations of the others there (empty
            at full rank): those a column-pivoted QR of Jᵀ leaves for last.
    """

    rank: int
    m: int
    dependent: tuple[str, ...]

    @property
    def full(self) -> bool:
        """Whether every component can be moved independently."""
        return self.rank == self.m


def task_rank(J: np.ndarray, names: Sequence[str]) -> TaskRank:
    """The rank of the task Jacobian J (m, n) and its dependent components (by ``names``)."""
    import scipy.linalg

    m = J.shape[0]
    s = np.linalg.svd(J, compute_uv=False)
    rank = int(np.sum(s > RANK_TOLERANCE * s[0])) if s.size and s[0] > 0 else 0
    if rank == m:
        return TaskRank(rank, m, ())
    _, _, order = scipy.linalg.qr(J.T, mode="economic", pivoting=True)
    return TaskRank(rank, m, tuple(names[i] for i in sorted(order[rank:])))


def generic_rank(task: TaskMap, samples: int = 8, seed: int = 0) -> TaskRank:
    """The task's highest rank over seeded configurations inside its joint limits (an
    unbounded joint within ±π): the rank it has almost everywhere, and the components
    dependent at every configuration tried."""
    limits = task.joint_limits
    lower, upper = np.maximum(limits.lower, -np.pi), np.minimum(limits.upper, np.pi)
    X = lower + (upper - lower) * np.random.default_rng(seed).random((samples, task.n))
    ranks = [task_rank(J, task.component_names) for J in task.spatial_jacobian(X)]
    return max(ranks, key=lambda r: r.rank)


def check_task_rank(task: TaskMap, x: np.ndarray, where: str = "the start configuration") -> TaskRank:
    """The rank of ``task`` at x, where every component can be moved independently: of
    its chart-free :meth:`~.base.TaskMap.spatial_jacobian` (the rank of J wherever the
    chart is regular, and defined where it is not).

    Raises:
        RankDeficientTaskError: The Jacobian loses rank at x: either everywhere (the
            message names the dependent components and the ones to keep with --axes),
            or at x only (a singular start: the message says so).
    """
    from ..errors import RankDeficientTaskError

    rank = task_rank(task.spatial_jacobian(x), task.component_names)
    if rank.full:
        return rank
    generic = generic_rank(task)
    if generic.full:
        one = len(rank.dependent) == 1
        what = "component {} is a combination" if one else "components {} are combinations"
        raise RankDeficientTaskError(
            f"{where} is singular for the task: its {what.format(' '.join(rank.dependent))} of the others there "
            f"(rank {rank.rank} of {rank.m}); start at a regular configuration (--x0)")
    names = task.component_names
    many = len(generic.dependent) > 1
    kept = " ".join(n for n in names if n not in generic.dependent)
    raise RankDeficientTaskError(
        f"the task's component{'s' if many else ''} {' '.join(generic.dependent)} cannot be moved independently "
        f"of the others anywhere (rank {generic.rank} of {generic.m} at every configuration tried); keep independent "
        f"components with --axes, e.g. --axes {kept}")
