"""ω from a task map's Jacobian, for any robot: :class:`TaskCodistribution`, and the
greedy choice of its leaf coordinates at one configuration (:func:`greedy_leaf`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .. import backend
from .._validation import positive
from ..errors import CodistributionError
from .base import Codistribution, check_leaf, solve_or_inf

if TYPE_CHECKING:
    from ..task_maps import TaskMap

__all__ = ["TaskCodistribution", "greedy_leaf"]


def greedy_leaf(jacobian: np.ndarray, r: int) -> tuple[int, ...]:
    """The greedy leaf choice at one configuration, sorted 0-based coordinates.

    For each of the r forms in turn: the coordinate along which the remaining null
    space is most transverse (largest |component| of an orthonormal null basis),
    whose direction is then eliminated from the remaining null vectors.

    Args:
        jacobian: A Jacobian with J's null space at the configuration, shape (m, n).
        r: Number of leaf coordinates (the redundancy).
    """
    import scipy.linalg

    null = scipy.linalg.null_space(jacobian)  # (n, ≥ r)
    chosen: list[int] = []
    for _ in range(r):
        scores = np.abs(null).max(axis=1)
        scores[chosen] = -1.0
        j = int(np.argmax(scores))
        chosen.append(j)
        # remove the chosen direction from the remaining null vectors
        k = int(np.argmax(np.abs(null[j])))
        pivot = null[:, k] / null[j, k]
        null = np.delete(null - np.outer(pivot, null[j]), k, axis=1)
    return tuple(sorted(chosen))


class TaskCodistribution(Codistribution):
    """ω from a task map's Jacobian: works for any robot.

    Args:
        task_map: The task map (its chart-free ``spatial_jacobian`` is used).
        leaf: 0-based leaf coordinates, r of them. Default: for each form, the
            coordinate along which the null space is most transverse at
            ``reference`` (greedy on the orthonormal null basis).
        reference: Configuration used to choose default leaf coordinates (default:
            the task's reference configuration).
        singular_tol: See :class:`Codistribution`.

    Raises:
        CodistributionError: The task has no redundancy, or bad leaf coordinates.
    """

    def __init__(
        self,
        task_map: TaskMap,
        leaf: Sequence[int] | None = None,
        reference: ArrayLike | None = None,
        singular_tol: float = 1e-9,
    ) -> None:
        """See the class docstring."""
        self.task_map = task_map
        self.n = task_map.n
        self.r = task_map.redundancy
        self.singular_tol = positive(singular_tol, "singular_tol")
        if self.r < 1:
            raise CodistributionError(f"the task has no redundancy (n = {self.n}, m = {task_map.m}): no null space")
        self._task_jacobian = task_map.spatial_jacobian
        if leaf is None:
            reference = task_map.reference if reference is None else reference
            leaf = self._default_leaf(np.asarray(reference, dtype=float))
        self.leaf = check_leaf(leaf, self.n, self.r)
        self.others = tuple(j for j in range(self.n) if j not in self.leaf)

    def _default_leaf(self, x: np.ndarray) -> tuple[int, ...]:
        return greedy_leaf(self._task_jacobian(x), self.r)

    def orientation(self, points: np.ndarray) -> np.ndarray:
        """det(J_O) of the chart-free Jacobian, shape (N,)."""
        J = self._task_jacobian(points)
        return np.asarray(np.linalg.det(J[:, :, list(self.others)]))

    def __repr__(self) -> str:
        return f"TaskCodistribution({self.task_map!r}, leaf={self.leaf})"

    def evaluate_unchecked(self, points: np.ndarray) -> np.ndarray:
        """ω_O = −(J_O⁻¹ J_L)ᵀ, ω_L = I from the chart-free Jacobian; inf where J_O is singular."""
        core = self.task_map.core_task()
        if core is not None:  # the same forms, point by point in C++ on every core
            W = core.null_forms(np.ascontiguousarray(points, dtype=float), list(self.leaf), backend.threads())
            return np.asarray(W).reshape(points.shape[0], self.r, self.n)
        J = self._task_jacobian(points)  # (N, m, n)
        JO = J[:, :, list(self.others)]
        JL = J[:, :, list(self.leaf)]
        N = points.shape[0]
        w = np.zeros((N, self.r, self.n))
        sol = solve_or_inf(JO, -JL)  # (N, m, r); inf where a block is exactly singular
        w[:, :, list(self.others)] = np.swapaxes(sol, 1, 2)
        w[:, np.arange(self.r), list(self.leaf)] = 1.0
        return w
